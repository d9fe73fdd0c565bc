"""The nonlinear rig in the frame rotating at the spin speed w, where a circular orbit is a fixed point.

The rotor and the film are axisymmetric and the unbalance turns with the frame, so a circular
synchronous orbit is a fixed point of the rotating-frame equations; its stability is that of the
eigenvalues of their Jacobian (central differences). Two systems: the 8-state rotor with a film
force function (eq. 15), and the integrator's own 10-state right-hand side with the dynamic ring's
centre.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.linalg

from ersfd_rig.physics import _integrator_kernels as kn
from ersfd_rig.physics.integrator import rig_vector
from ersfd_rig.physics.oil_film import film_xy
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state.circular_film import FilmForceFunction, film_kernel_vector

J = np.array([[0.0, -1.0], [1.0, 0.0]])
J4 = scipy.linalg.block_diag(J, J)   # rotation generator of (x, y) and (theta_x, theta_y)
J4_SQ = J4 @ J4


def orbit_state(rotor: RotorModel, q: np.ndarray) -> np.ndarray:
    """Real 8-state [q, 0] at t = 0 of the circular orbit with complex amplitudes q = [q1, q2] (eq. 18).

    In the frame rotating at w the orbit is this fixed point (zero rotating-frame velocity).
    """
    q1, q2 = q
    l2 = rotor.damper_z
    return np.array([q1.real, q1.imag, -q2.imag / l2, q2.real / l2, 0, 0, 0, 0], float)


def lab_rhs(rotor: RotorModel, film: FilmForceFunction, omega: float) -> Callable:
    """Right-hand side ``s' = f(t, s)`` of the nonlinear 8-state system at constant speed (eq. 15)."""
    Minv = np.linalg.inv(rotor.M)
    T = rotor.damper_matrix
    C = rotor.C + omega * rotor.G
    vector = film_kernel_vector(film)
    if vector is not None:   # the rig's own film: its kernel directly (the same numbers)
        def film_fxy(xd, yd, vxd, vyd):
            return film_xy(vector, xd, yd, vxd, vyd)[:2]
    else:
        def film_fxy(xd, yd, vxd, vyd):
            f = film(xd, yd, vxd, vyd)
            return float(f.fx), float(f.fy)

    last = [None, None]   # (t, unbalance force at t): the rotating frame asks at t = 0 only

    def rhs(t, s):
        q, v = s[:4], s[4:]
        xd, yd = T @ q
        vxd, vyd = T @ v
        fx, fy = film_fxy(float(xd), float(yd), float(vxd), float(vyd))
        if last[0] != t:
            last[0], last[1] = t, rotor.unbalance_force(omega * t, omega)
        force = last[1] - C @ v - rotor.K @ q - T.T @ np.array([fx, fy])
        return np.concatenate([v, Minv @ force])

    return rhs


def rotating_rhs(rotor: RotorModel, film: FilmForceFunction, omega: float) -> Callable:
    """Autonomous ``s_r' = f(s_r)`` in the frame rotating at w (both (x, y) and (theta_x, theta_y) rotate).

    With ``q = R(w t) q_r``: lab velocity ``q_r' + w J q_r`` and
    ``q_r'' = q''_lab - 2 w J q_r' - w^2 J^2 q_r``, evaluated at t = 0 (the system is axisymmetric
    and the unbalance turns with the frame, so this holds at every t).
    """
    lab = lab_rhs(rotor, film, omega)

    def rhs(s):
        qr, vr = s[:4], s[4:]
        v_lab = vr + omega * (J4 @ qr)
        acc = lab(0.0, np.concatenate([qr, v_lab]))[4:]
        return np.concatenate([vr, acc - 2 * omega * (J4 @ vr) - omega ** 2 * (J4_SQ @ qr)])

    return rhs


def jacobian(fun: Callable, x: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of ``fun`` at x with per-component steps."""
    n = x.size
    out = np.empty((n, n))
    for j in range(n):
        dx = np.zeros(n)
        dx[j] = steps[j]
        out[:, j] = (fun(x + dx) - fun(x - dx)) / (2 * steps[j])
    return out


def rotating_eigenvalues(rotor: RotorModel, film: FilmForceFunction, omega: float, state: np.ndarray) -> np.ndarray:
    """Eigenvalues [1/s] of the rotating-frame Jacobian at ``state`` (a circular orbit)."""
    c = rotor.params.damper.clearance
    h = 1e-7 * c
    l2 = rotor.damper_z
    scale = np.array([1, 1, 1 / l2, 1 / l2, omega, omega, omega / l2, omega / l2])
    return np.linalg.eigvals(rotating_jacobian(rotor, film, omega, state, h * scale))


def rotating_jacobian(rotor: RotorModel, film: FilmForceFunction, omega: float, state: np.ndarray,
                      steps: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of :func:`rotating_rhs` at ``state`` with per-component steps.

    The same differences as :func:`jacobian`, with the 2n perturbed states evaluated together as
    rows (one film call for all): the rotating-frame right-hand side of :func:`rotating_rhs`,
    ``q_r'' = M^-1 (f_u(0) - (C + w G) v_lab - K q_r - T^T F) - 2 w J v_r - w^2 J^2 q_r``.
    """
    n = state.size
    X = np.concatenate([state + np.diag(steps), state - np.diag(steps)])
    qr, vr = X[:, :4], X[:, 4:]
    T = rotor.damper_matrix
    v_lab = vr + omega * (qr @ J4.T)
    d = qr @ T.T
    vd = v_lab @ T.T
    f = film(d[:, 0], d[:, 1], vd[:, 0], vd[:, 1])
    F = np.stack([np.asarray(f.fx, float), np.asarray(f.fy, float)], axis=1)
    C = rotor.C + omega * rotor.G
    force = rotor.unbalance_force(0.0, omega) - v_lab @ C.T - qr @ rotor.K.T - F @ T
    acc = force @ np.linalg.inv(rotor.M).T
    rhs = np.concatenate([vr, acc - 2 * omega * (vr @ J4.T) - omega ** 2 * (qr @ J4_SQ.T)], axis=1)
    return ((rhs[:n] - rhs[n:]) / (2 * steps[:, None])).T


def ring_rotating_rhs(rotor: RotorModel, omega: float) -> Callable:
    """The integrator's own 10-state right-hand side (rotor and ring centre) in the frame rotating
    at w, at constant speed (see :func:`rotating_rhs`; the ring's centre rotates with the frame)."""
    rp, _, film = rig_vector(rotor.params)
    fp = film.vector
    pr = np.zeros(kn.PR_SIZE)
    pr[kn.PR_WA], pr[kn.PR_TARGET], pr[kn.PR_TR] = omega, omega, np.inf
    J2 = J

    def rhs(s):
        qr, vr, rr = s[:4], s[4:8], s[8:10]
        y = np.concatenate([qr, vr + omega * (J4 @ qr), rr, [0.0, 0.0, np.nan]])   # no carried ring velocity
        dy = np.zeros(kn.N_ALLOC)
        kn.rhs(rp, fp, pr, 0, 0.0, y, dy)
        acc = dy[4:8] - 2 * omega * (J4 @ vr) - omega ** 2 * (J4 @ J4 @ qr)
        return np.concatenate([vr, acc, dy[8:10] - omega * (J2 @ rr)])

    return rhs


def ring_orbit_state(rotor: RotorModel, q: np.ndarray, ring: complex) -> np.ndarray:
    """10-state fixed point in the rotating frame: :func:`orbit_state` and the ring centre (Re V, Im V)."""
    return np.concatenate([orbit_state(rotor, q), [ring.real, ring.imag]])
