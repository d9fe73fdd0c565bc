"""The model's 1X response at a recording's stations and speeds, on the recording's own ramp.

Choice: the **time-domain model** (the batched integrator, :class:`ersfd_rig.physics.integrator.
BatchSimulation`, as ``campaign.variant`` uses it), not the harmonic-balance steady state plus
a lag correction. The integrator ramps the model at the recording's ramp rate alpha, so the
ramp's transient lag (the later, lower peak of a fast ramp) is in the model exactly, at any
rate, and the model follows the branch the ramp follows through the squeeze film's jumps as the
machine does. It is also the cheaper of the two here: one run-up through the first critical
costs a few hundredths of a second and the fit's Jacobian integrates all its rigs (one per
coordinate, per recording) in one batch, where the harmonic balance at some 300 measured
speeds costs about 0.2 s per rig.

Per rig and recording:

1. The ramp starts from the rig's steady linearised orbit (``start="orbit"``) one revolution's
   worth of speed before the recording's first analysed speed (a rig ramps out of a dwell at
   its start speed), and runs at ``|alpha|`` one revolution beyond the last;
2. each probe channel reads the projection of its station's displacement on its direction (the
   recording's station map: z [m], direction [rad]), sampled at :data:`SAMPLES_PER_REVOLUTION`
   per revolution of the top speed;
3. the 1X vector at each measured speed omega_k is the rig's order-tracking definition
   (``analysis.order_tracking``) on the model's signal, ``C = (1/pi) int x exp(-i phi) dphi``
   over the one revolution centred where the model's ramp passes omega_k (the measured cell
   is the mean of the revolutions whose mean speed fell in it: the same to second order in the
   cell width). The running integral in phi is the trapezoid rule, read at the window's ends by
   linear interpolation.

Accuracy: :data:`MODEL_RTOL` keeps the 1X within about 1e-4 of a rtol 1e-9 integration at
Table 1 (tests/identification), well below the 2 % and 5 % the fits are asked for.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ersfd_rig.physics.units import TWO_PI

MODEL_RTOL = 1e-6                 # integrator tolerance of the model's run-up
SAMPLES_PER_REVOLUTION = 32       # at the top speed of the batch
MAX_STEP = 0.01                   # s, the integrator's largest step


class ModelError(RuntimeError):
    """The model's run-up failed (diverged) for a parameter set."""


def _lead(measured) -> float:
    """Speed [rad/s] of one revolution of the recording's ramp at its start."""
    r = measured.ramp
    return abs(r.alpha) * TWO_PI / max(min(r.w_start, r.w_end), 1.0)


def _plan(measured):
    """(w0, w_target [rad/s], |alpha| [rad/s^2], duration [s]) of the model's ramp."""
    r = measured.ramp
    lead = _lead(measured)
    sign = 1.0 if r.alpha > 0 else -1.0
    w0, target = r.w_start - sign * lead, r.w_end + sign * 2.0 * lead
    return w0, target, abs(r.alpha), abs(target - w0) / abs(r.alpha)


def _channel_signals(stations: np.ndarray, index: np.ndarray, orientations: np.ndarray) -> np.ndarray:
    """(n_ch, n) probe readings [m] from station displacements (n, n_st, 2)."""
    ux, uy = stations[:, index, 0].T, stations[:, index, 1].T
    return ux * np.cos(orientations)[:, None] + uy * np.sin(orientations)[:, None]


def one_x(t, phi, omega_start, alpha, x, speeds) -> np.ndarray:
    """(n_ch, len(speeds)) 1X vectors [m] of signals ``x`` (n_ch, n) at shaft angles ``phi`` (n,)
    [rad, increasing or decreasing], one revolution centred where the ramp ``omega_start +
    alpha (t - t[0])`` reaches each of ``speeds`` [rad/s] (module docstring, step 3)."""
    z = x * np.exp(-1j * phi)[None, :]
    dphi = np.diff(phi)
    cum = np.concatenate([np.zeros((x.shape[0], 1), complex),
                          np.cumsum(0.5 * (z[:, 1:] + z[:, :-1]) * dphi[None, :], axis=1)], axis=1)
    tk = t[0] + (np.asarray(speeds, float) - omega_start) / alpha
    phik = np.interp(tk, t, phi)
    lo, hi = phik - math.pi, phik + math.pi
    out = np.empty((x.shape[0], tk.size), complex)
    for j in range(x.shape[0]):
        ends = np.interp(hi, phi, cum[j].real) + 1j * np.interp(hi, phi, cum[j].imag)
        starts = np.interp(lo, phi, cum[j].real) + 1j * np.interp(lo, phi, cum[j].imag)
        out[j] = (ends - starts) / math.pi
    return out


def model_responses(cases: Sequence[tuple], rtol: float = MODEL_RTOL,
                    samples_per_revolution: float = SAMPLES_PER_REVOLUTION) -> list[np.ndarray]:
    """The model's 1X of each case ``(RigParameters, MeasuredResponse)``, all integrated in one
    batch: a list of (n_channels, n_speeds) complex arrays [m, 0-pk], in case order.
    Raises :class:`ModelError` when a rig's run-up diverges."""
    from ersfd_rig.physics.integrator import BatchSimulation, DivergenceError

    plans = [_plan(m) for _, m in cases]
    top = max(max(p[0], p[1]) for p in plans)
    fs = 10.0 * math.ceil(samples_per_revolution * top / TWO_PI / 10.0)
    z_all = sorted({float(z) for _, m in cases for z in m.axial_positions})
    duration = max(p[3] for p in plans)
    try:
        sim = BatchSimulation([p for p, _ in cases], start="orbit", omega0=[p[0] for p in plans], rtol=rtol,
                              max_step=MAX_STEP)
        chunk = sim.advance(duration + 1.0 / fs, [p[1] for p in plans], [p[2] for p in plans], fs, stations=z_all)
    except DivergenceError as exc:
        raise ModelError(f"the model's run-up diverged at t = {exc.time:.4g} s: {exc.reason}") from None
    t = np.concatenate([[0.0], chunk.t])
    out = []
    for r, ((params, m), plan) in enumerate(zip(cases, plans)):
        index = np.array([z_all.index(float(z)) for z in m.axial_positions])
        state0 = chunk.stations[r, :1] * 0.0
        x = _channel_signals(chunk.stations[r], index, m.orientations)
        # the first sample is at t = 1/fs: the start speed's phase is t = 0, phi = 0 (its orbit)
        q0 = _start_station(params, plan[0], z_all)[None]
        x0 = _channel_signals(q0, index, m.orientations)
        x = np.concatenate([x0, x], axis=1)
        phi = np.concatenate([[0.0], chunk.phi[r]])
        n_ramp = int(np.searchsorted(t, plan[3] + 0.5 / fs)) + 1
        del state0
        out.append(one_x(t[:n_ramp], phi[:n_ramp], plan[0], math.copysign(plan[2], m.ramp.alpha),
                         x[:, :n_ramp], m.speeds))
    return out


def _start_station(params, omega0: float, z_all) -> np.ndarray:
    """(n_st, 2) station displacements [m] at t = 0 on the start orbit (phi = 0)."""
    from ersfd_rig.physics.integrator import linear_orbit, station_displacements

    q, _ = linear_orbit(params, omega0, 0.0)
    return station_displacements(q, z_all)
