"""A balancing rig made of the batched integrator: each balance speed is one rig of a
:class:`~ersfd_rig.physics.integrator.BatchSimulation`, started on the linearised orbit and held
at its speed; the probes read as :class:`~ersfd_rig.physics.probes.ProbeModel` makes them, the
1X by the dwell rule of :mod:`one_x`. The same procedure as over ROS, without the node set, for
tests and quick studies; and the rig's linear 1X per unit plane mass (the trial-mass rule)."""
from __future__ import annotations

import math

import numpy as np

from ersfd_rig.analysis.balancing.notation import angle_deg
from ersfd_rig.analysis.balancing.one_x import DwellRule, SpeedReading, one_x
from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics.probes import ProbeModel

SAMPLE_RATE = 2000.0   # Hz: 100 samples per revolution at 126 rad/s


def with_plane_masses(params, masses):
    """``params`` with ``masses`` ((plane, complex m r [kg m]), ...) added to unbalance.masses."""
    extra = [dict(plane=p, mass_radius=abs(m), angle_deg=angle_deg(m)) for p, m in masses if m != 0]
    return params.replace(**{"unbalance.masses": params.to_dict()["unbalance"]["masses"] + extra})


class SimulatedRig:
    """``measure(label, masses, speeds)`` on the batched integrator (module docstring)."""

    def __init__(self, params, rule: DwellRule = DwellRule()):
        self.params = params
        self.rule = rule
        self.probes = ProbeModel(params)
        self.channel_names = self.probes.channel_names

    def measure(self, label, masses, speeds):
        rig = with_plane_masses(self.params, masses)
        speeds = [float(w) for w in speeds]
        sim = ig.BatchSimulation([rig] * len(speeds), start="orbit", omega0=speeds)
        z = [rig.station_z(s) for s in self.probes.stations]
        sim.advance(self.rule.min_dwell, speeds, 0.0, SAMPLE_RATE, stations=z)
        dwell = np.full(len(speeds), self.rule.min_dwell)
        previous, done = [None] * len(speeds), [None] * len(speeds)
        while any(d is None for d in done):
            window = max(self.rule.window(w) for w in speeds)
            c = sim.advance(window, speeds, 0.0, SAMPLE_RATE, stations=z)
            dwell += window
            for i, w in enumerate(speeds):
                if done[i] is not None:
                    continue
                x = self.probes.readings(c.stations[i], c.phi[i])
                current = one_x(x, c.phi[i])
                if self.rule.settled(previous[i], current) or dwell[i] >= self.rule.max_dwell:
                    done[i] = SpeedReading(w, current, float(dwell[i]), self.rule.settled(previous[i], current))
                previous[i] = current
        return done, ""


def linear_influence(params, plane, omega: float) -> np.ndarray:
    """(C,) complex 1X per probe channel [m] per 1 kg m at ``plane`` and angle 0, of the linearised
    rig (film as its centred damping, :func:`ersfd_rig.physics.integrator.linear_orbit`)."""
    unit = params.replace(**{"unbalance.delta": 0.0,
                             "unbalance.masses": [dict(plane=plane, mass_radius=1.0, angle_deg=0.0)]})
    q_re, _ = ig.linear_orbit(unit, omega)
    q_im, _ = ig.linear_orbit(unit, omega, phi=-math.pi / 2)
    Q = q_re + 1j * q_im                      # q = Re(Q e^{i phi})
    _, positions, angles = unit.probe_channels()
    z, th = np.array(positions), np.array(angles)
    qx, qy = Q[0] + z * Q[3], Q[1] - z * Q[2]
    return qx * np.cos(th) + qy * np.sin(th)
