"""The steady-state results: orbits, the solutions at one speed, jumps, tracked branches, curves.

Each result converts to plain dicts (``to_dict``) for the commands' JSON; every solver builds its
orbits through :func:`steady_orbit`, so all of them report the same quantities the same way.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ersfd_rig.physics import linear
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state.circular_film import squeezed_clearance
from ersfd_rig.physics.units import RPM_PER_RAD_S

@dataclass(frozen=True)
class SteadyOrbit:
    """One steady circular synchronous orbit at speed ``omega`` [rad/s].

    ``e``: damper-station orbit radius [m]; ``eps`` = e / c_s [-] (squeezed clearance); ``phase_lag``: angle [rad] by
    which the damper orbit lags the unbalance (in (-pi, pi]); ``disk_amplitude`` [m];
    ``station_amplitudes``: probe name -> radius [m]; ``fr``, ``ft``: film forces [N] (eq. 10-11);
    ``state``: ring state code (ring_states); ``contact``: rub (e > c_s); ``stable``: all rotating-frame
    eigenvalues have negative real part; ``max_growth_rate``: their largest real part [1/s];
    ``q``: the orbit's complex amplitudes [q1, q2] [m] (eq. 18); ``ring``: the dynamic ring
    centre's complex amplitude V [m] (None for the other ring models).
    """

    omega: float
    e: float
    eps: float
    phase_lag: float
    disk_amplitude: float
    station_amplitudes: dict
    fr: float
    ft: float
    state: int
    contact: bool
    stable: bool | None
    max_growth_rate: float | None
    q: np.ndarray = field(repr=False)
    ring: complex | None = None

    def to_dict(self) -> dict:
        out = dict(omega=self.omega, e=self.e, eps=self.eps, phase_lag=self.phase_lag,
                   disk_amplitude=self.disk_amplitude, station_amplitudes=dict(self.station_amplitudes),
                   fr=self.fr, ft=self.ft, state=self.state, contact=self.contact, stable=self.stable,
                   max_growth_rate=self.max_growth_rate)
        if self.ring is not None:
            out["ring_amplitude"] = abs(self.ring)
        return out


@dataclass(frozen=True)
class SpeedSolution:
    """All steady orbits at one speed: ``omega`` [rad/s], ``omega_1`` = w / w1 [-], ``rpm``."""

    omega: float
    omega_1: float
    orbits: tuple

    @property
    def rpm(self) -> float:
        return self.omega * RPM_PER_RAD_S

    def to_dict(self) -> dict:
        return dict(omega=self.omega, omega_1=self.omega_1, rpm=self.rpm,
                    orbits=[o.to_dict() for o in self.orbits])


@dataclass(frozen=True)
class Jump:
    """A jump of the tracked orbit between two speeds [rad/s] (``direction``: run_up | run_down)."""

    direction: str
    omega_from: float
    omega_to: float
    e_from: float
    e_to: float
    w1: float

    def to_dict(self) -> dict:
        return dict(direction=self.direction, omega_from=self.omega_from, omega_to=self.omega_to,
                    omega_1_from=self.omega_from / self.w1, omega_1_to=self.omega_to / self.w1,
                    e_from=self.e_from, e_to=self.e_to)


@dataclass(frozen=True)
class TrackedBranch:
    """The orbit a slow run-up or run-down follows: e [m] at each speed of the curve (ascending)."""

    direction: str
    e: np.ndarray
    jumps: tuple

    def peak(self, speeds: np.ndarray) -> tuple[float, float]:
        """(omega [rad/s], e [m]) of the largest tracked amplitude."""
        i = int(np.argmax(self.e))
        return float(speeds[i]), float(self.e[i])


@dataclass(frozen=True)
class AmplitudeFrequencyCurve:
    """Steady orbits over a speed range: ``method`` is harmonic_balance or single_mode_averaging.

    ``clearance``: the damper clearance c [m]; ``squeezed_clearance``: c_s [m], the reference of eps.
    """

    method: str
    w1: float
    clearance: float
    squeezed_clearance: float
    solutions: tuple
    run_up: TrackedBranch
    run_down: TrackedBranch
    modal: dict | None = None

    @property
    def speeds(self) -> np.ndarray:
        return np.array([s.omega for s in self.solutions])

    @property
    def jumps(self) -> tuple:
        return self.run_up.jumps + self.run_down.jumps

    def peak(self) -> dict:
        """Largest run-up amplitude: omega [rad/s], Omega_1, e [m], eps."""
        w, e = self.run_up.peak(self.speeds)
        return dict(omega=w, omega_1=w / self.w1, e=e, eps=e / self.squeezed_clearance)

    def to_dict(self) -> dict:
        out = dict(method=self.method, w1=self.w1, clearance=self.clearance,
                   squeezed_clearance=self.squeezed_clearance, peak=self.peak(),
                   jumps=[j.to_dict() for j in self.jumps],
                   run_up_e=self.run_up.e, run_down_e=self.run_down.e,
                   solutions=[s.to_dict() for s in self.solutions])
        if self.modal is not None:
            out["modal"] = dict(self.modal)
        return out


def steady_orbit(rotor: RotorModel, omega: float, ud: complex, q: np.ndarray, force, probes: dict,
                 growth: float | None) -> SteadyOrbit:
    """The SteadyOrbit of damper amplitude ``ud`` [m] and coordinates ``q``; ``growth`` [1/s] or None."""
    c_s = squeezed_clearance(rotor)
    return SteadyOrbit(
        omega=float(omega), e=float(abs(ud)), eps=float(abs(ud) / c_s),
        phase_lag=float(-np.angle(ud * np.exp(-1j * rotor.unbalance.reference_phase))),
        disk_amplitude=float(abs(q[0])),
        station_amplitudes={n: float(abs(linear.station_vector(rotor, z) @ q)) for n, z in probes.items()},
        fr=float(force.fx), ft=float(force.fy), state=int(force.state), contact=bool(force.contact),
        stable=None if growth is None else growth < 0.0, max_growth_rate=growth, q=q)


def probe_stations(rotor: RotorModel) -> dict:
    return {p.name: rotor.params.station_z(p.station) for p in rotor.params.probes}
