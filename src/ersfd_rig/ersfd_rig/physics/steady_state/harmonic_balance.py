"""Harmonic balance: every steady circular synchronous orbit and its stability (exact for circular orbits).

The rotor and the film are axisymmetric, so a circular orbit whirling at the spin speed w is an
exact steady solution. With ``u_d = x_d + i y_d`` the damper-station amplitude (eq. 18
coordinates, :mod:`ersfd_rig.physics.linear`) and the film force on the left-hand side
``F_x + i F_y = k_f(e) u_d`` where ``k_f(e) = (F_r + i F_t) / e`` (eq. 12, whirl rate w,
e_dot = 0), the linear solution ``u_d = G_u - H k_f u_d`` gives one scalar equation per speed::

    e |1 + k_f(e) H(w)| = |G_u(w)|      (H: damper receptance [m/N], G_u: unbalance response [m])

Every root in (0, e_max) is found (:mod:`.roots`): one outside the jump region, three inside it.
Each root's stability comes from the eigenvalues of the Jacobian of the full nonlinear 8-state
system (film forces with their velocity terms) in the frame rotating at w, where the circular
orbit is a fixed point (:mod:`.rotating_frame`). The rig's dynamic ring is solved by
:mod:`.ring_balance`.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ersfd_rig.physics import linear
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state.circular_film import (CircularFilm, FilmForceFunction, FilmStiffness,
                                                          default_film, film_model, squeezed_clearance)
from ersfd_rig.physics.steady_state.results import (AmplitudeFrequencyCurve, SpeedSolution, probe_stations,
                                                    steady_orbit)
from ersfd_rig.physics.steady_state.ring_balance import ring_harmonic_balance
from ersfd_rig.physics.steady_state.roots import amplitude_roots
from ersfd_rig.physics.steady_state.rotating_frame import orbit_state, rotating_eigenvalues
from ersfd_rig.physics.steady_state.tracking import make_curve

def harmonic_balance(rotor: RotorModel, omega: float, film: FilmForceFunction | None = None,
                     stability: bool = True, w1: float | None = None,
                     system: linear.ComplexSystem | None = None) -> SpeedSolution:
    """Every steady circular orbit at speed ``omega`` [rad/s] with its stability (the rig's own
    damper when ``film`` is None, the dynamic ring included).

    ``system``: the rotor's ``linear.complex_system(rotor, 0.0)`` if already built (its matrices
    do not depend on the speed; a curve builds it once).
    """
    if film is None and film_model(rotor).dynamic:
        return ring_harmonic_balance(rotor, omega, stability, w1)
    film = default_film(rotor) if film is None else film
    w1 = linear.first_critical_speed(rotor) if w1 is None else w1
    system = linear.complex_system(rotor, 0.0) if system is None else system
    c = squeezed_clearance(rotor)
    circ = CircularFilm(film, omega)
    b = linear.station_vector(rotor, rotor.damper_z)
    # the same operations as linear.synchronous_dynamic_stiffness, receptance and unbalance_response
    D = dataclasses.replace(system, omega=float(omega)).dynamic_stiffness(1j * omega)
    Fu = linear.unbalance_vector(rotor, omega)
    H = complex(b @ np.linalg.solve(D, b))
    G = complex(b @ np.linalg.solve(D, Fu))
    probes = probe_stations(rotor)
    orbits = []
    for e in amplitude_roots(FilmStiffness(circ), H, G, c):
        k = complex(circ.stiffness(e))
        ud = G / (1.0 + k * H)
        q = np.linalg.solve(D, Fu - k * b * ud)
        force = circ(e)
        growth = None
        if stability:
            growth = float(rotating_eigenvalues(rotor, film, omega, orbit_state(rotor, q)).real.max())
        orbits.append(steady_orbit(rotor, omega, ud, q, force, probes, growth))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def harmonic_balance_curve(rotor: RotorModel, speeds, film: FilmForceFunction | None = None,
                           stability: bool = True) -> AmplitudeFrequencyCurve:
    """The harmonic-balance amplitude-frequency curve over ``speeds`` [rad/s], with jumps."""
    if film is None and not film_model(rotor).dynamic:
        film = default_film(rotor)
    w1 = linear.first_critical_speed(rotor)
    speeds = np.sort(np.asarray(speeds, float))
    system = linear.complex_system(rotor, 0.0)
    sols = [harmonic_balance(rotor, w, film, stability, w1, system) for w in speeds]
    return make_curve("harmonic_balance", rotor, sols, w1)
