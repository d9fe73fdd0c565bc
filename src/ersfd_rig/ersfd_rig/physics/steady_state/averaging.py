"""Single-mode averaging (the paper's eq. 29-38, corrected): the response in the first forward mode.

The response is confined to the first forward synchronous mode phi (eq. 24-26) with modal mass,
stiffness, damping and the damper's modal displacement; the averaged amplitude equation is
Duffing-like::

    [(w_n^2 - w^2) a + F_r / m_n]^2 + [(c_n / m_n) w a + F_t / m_n]^2 = (delta w^2 phi_1 / m_n)^2

(phi scaled to a unit damper-station displacement, so e = a). It is the same scalar equation as
harmonic balance's (:mod:`.harmonic_balance`) with the one-mode receptance, solved by the same
root finder (:mod:`.roots`), so the two curves compare directly. The dynamic ring enters through
its series films (:class:`.ring_balance.RingCircular`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ersfd_rig.physics import linear
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state.circular_film import (CircularFilm, FilmForceFunction, FilmStiffness,
                                                          default_film, film_model, squeezed_clearance)
from ersfd_rig.physics.steady_state.results import (AmplitudeFrequencyCurve, SpeedSolution, probe_stations,
                                                    steady_orbit)
from ersfd_rig.physics.steady_state.ring_balance import RingCircular, RingOrbitForce
from ersfd_rig.physics.steady_state.roots import amplitude_roots, residual_roots
from ersfd_rig.physics.steady_state.rotating_frame import jacobian
from ersfd_rig.physics.steady_state.tracking import make_curve

@dataclass(frozen=True)
class ModalModel:
    """First forward synchronous mode phi (eq. 24-26), scaled to a unit damper displacement.

    ``mass`` m_n [kg] (with the synchronous gyroscopic inertia J_d - J_p), ``stiffness`` k_n [N/m],
    ``damping`` c_n [N s/m], ``frequency`` w_n = sqrt(k_n / m_n) [rad/s] (= w1), ``disk`` phi_1 [-]
    (disk displacement per unit damper displacement).
    """

    shape: np.ndarray
    mass: float
    stiffness: float
    damping: float
    disk: float

    @property
    def frequency(self) -> float:
        return float(np.sqrt(self.stiffness / self.mass))

    def to_dict(self) -> dict:
        return dict(mass=self.mass, stiffness=self.stiffness, damping=self.damping,
                    frequency=self.frequency, disk_per_damper=self.disk)


def first_forward_mode(rotor: RotorModel) -> ModalModel:
    """Modal mass, stiffness and damping of the first forward synchronous mode, no film."""
    sys0 = linear.complex_system(rotor, 0.0, undamped=True)
    M_eff = (sys0.Mc - 1j * sys0.Gc).real     # diag(m, (J_d - J_p) / l2^2)
    K = sys0.Kc.real
    lam, vec = scipy.linalg.eig(K, M_eff)
    ok = np.isfinite(lam) & (lam.real > 0) & (np.abs(lam.imag) <= 1e-9 * np.abs(lam))
    phi = vec[:, np.flatnonzero(ok)[np.argmin(lam.real[ok])]].real
    phi = phi / (linear.station_vector(rotor, rotor.damper_z).real @ phi)
    C = linear.to_complex(rotor, rotor.C).real
    return ModalModel(shape=phi, mass=float(phi @ M_eff @ phi), stiffness=float(phi @ K @ phi),
                      damping=float(phi @ C @ phi), disk=float(phi[0]))


def single_mode_averaging(rotor: RotorModel, omega: float, film: FilmForceFunction | None = None,
                          mode: ModalModel | None = None, w1: float | None = None) -> SpeedSolution:
    """Steady amplitudes of the averaged single-mode equation at ``omega`` [rad/s].

    Stability from the averaged (slow-flow) equation of the complex modal amplitude A
    (``z = phi A exp(i w t)``, A'' neglected): ``mu A' = f_n - Lambda(|A|) A`` with
    ``mu = phi^T (2 i w M + C + w G) phi`` and ``Lambda = k_n - w^2 m_n + i w c_n + k_f(|A|)``.
    The dynamic ring: the same with the ring's series films (:func:`ring_single_mode_averaging`).
    """
    if film is None and film_model(rotor).dynamic:
        return ring_single_mode_averaging(rotor, omega, mode, w1)
    film = default_film(rotor) if film is None else film
    mode = first_forward_mode(rotor) if mode is None else mode
    w1 = linear.first_critical_speed(rotor) if w1 is None else w1
    c = squeezed_clearance(rotor)
    circ = CircularFilm(film, omega)
    lin = mode.stiffness - omega ** 2 * mode.mass + 1j * omega * mode.damping
    f_n = complex(mode.shape @ linear.unbalance_vector(rotor, omega))   # phi^T F_u: disk and couple
    H1, G1 = 1.0 / lin, f_n / lin
    sysw = linear.complex_system(rotor, omega)
    phi = mode.shape
    mu = phi @ (2j * omega * sysw.Mc + sysw.Cc + omega * sysw.Gc) @ phi
    probes = probe_stations(rotor)

    def slow_flow(v):
        A = v[0] + 1j * v[1]
        dA = (f_n - (lin + complex(circ.stiffness(max(abs(A), 1e-15 * c)))) * A) / mu
        return np.array([dA.real, dA.imag])

    orbits = []
    for e in amplitude_roots(FilmStiffness(circ), H1, G1, c):
        k = complex(circ.stiffness(e))
        A = f_n / (lin + k)
        lam = np.linalg.eigvals(jacobian(slow_flow, np.array([A.real, A.imag]), np.full(2, 1e-7 * c)))
        growth = float(lam.real.max())
        q = phi * A
        force = circ(e)
        orbits.append(steady_orbit(rotor, omega, A, q, force, probes, growth))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def ring_single_mode_averaging(rotor: RotorModel, omega: float, mode: ModalModel | None = None,
                               w1: float | None = None) -> SpeedSolution:
    """:func:`single_mode_averaging` with the dynamic ring: the journal's film stiffness is the
    ring's series k(a) of :class:`RingCircular`, roots in the inner film's amplitude a; the slow
    flow's k_f(|A|) near each root follows a through the local slope of E(a)."""
    mode = first_forward_mode(rotor) if mode is None else mode
    w1 = linear.first_critical_speed(rotor) if w1 is None else w1
    model = film_model(rotor)
    c_f = model.inner_clearance + model.boss_height
    circ = RingCircular.of(rotor, omega)
    lin = mode.stiffness - omega ** 2 * mode.mass + 1j * omega * mode.damping
    f_n = complex(mode.shape @ linear.unbalance_vector(rotor, omega))   # phi^T F_u: disk and couple
    sysw = linear.complex_system(rotor, omega)
    phi = mode.shape
    mu = phi @ (2j * omega * sysw.Mc + sysw.Cc + omega * sysw.Gc) @ phi
    probes = probe_stations(rotor)
    orbits = []
    for a in residual_roots(circ.residual(1.0 / lin, f_n / lin), abs(f_n / lin), c_f):
        da = 1e-6 * a
        (E0, E1), (k0, _), (b, _), _ = circ.solve(np.array([a, a + da]))
        slope = (E1 - E0) / da
        k = complex(k0)
        A = f_n / (lin + k)

        def slow_flow(v, a=a, E0=E0, slope=slope):
            amp = abs(v[0] + 1j * v[1])
            kk = complex(circ.solve(np.array([a + (amp - E0) / slope]))[1][0])
            dA = (f_n - (lin + kk) * (v[0] + 1j * v[1])) / mu
            return np.array([dA.real, dA.imag])

        lam = np.linalg.eigvals(jacobian(slow_flow, np.array([A.real, A.imag]), np.full(2, 1e-7 * c_f)))
        force = RingOrbitForce(k, abs(A), float(a), float(b), model.inner_clearance, model.outer_clearance,
                           model.squeezed_clearance)
        V = complex(circ.solve(np.array([a]))[3][0]) * A
        orbits.append(dataclasses.replace(steady_orbit(rotor, omega, A, phi * A, force, probes,
                                                        float(lam.real.max())), ring=V))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def single_mode_curve(rotor: RotorModel, speeds, film: FilmForceFunction | None = None) -> AmplitudeFrequencyCurve:
    """The single-mode averaging amplitude-frequency curve over ``speeds`` [rad/s]."""
    if film is None and not film_model(rotor).dynamic:
        film = default_film(rotor)
    mode = first_forward_mode(rotor)
    w1 = linear.first_critical_speed(rotor)
    speeds = np.sort(np.asarray(speeds, float))
    sols = [single_mode_averaging(rotor, w, film, mode, w1) for w in speeds]
    return make_curve("single_mode_averaging", rotor, sols, w1, modal=mode.to_dict())
