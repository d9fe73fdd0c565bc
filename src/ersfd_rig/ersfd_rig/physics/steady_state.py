"""Amplitude-frequency curves of the unbalance response (paper eq. 29-40, model.md).

**Harmonic balance (exact for circular synchronous orbits).** The rotor and the film are
axisymmetric, so a circular orbit whirling at the spin speed w is an exact steady solution. With
``u_d = x_d + i y_d`` the damper-station amplitude (eq. 18 coordinates, :mod:`linear`) and the film
force on the left-hand side ``F_x + i F_y = k_f(e) u_d`` where ``k_f(e) = (F_r + i F_t) / e``
(eq. 12, whirl rate w, e_dot = 0), the linear solution ``u_d = G_u - H k_f u_d`` gives one scalar
equation per speed::

    e |1 + k_f(e) H(w)| = |G_u(w)|      (H: damper receptance [m/N], G_u: unbalance response [m])

Every root in (0, e_max) is found (a fine grid in e, local extrema checked, brentq): one outside
the jump region, three inside it. Each root's stability comes from the eigenvalues of the
Jacobian of the full nonlinear 8-state system (film forces with their velocity terms) in the
frame rotating at w, where the circular orbit is a fixed point.

**Single-mode averaging (the paper's eq. 29-38, corrected).** The response is confined to the
first forward synchronous mode phi (eq. 24-26) with modal mass, stiffness, damping and the
damper's modal displacement; the averaged amplitude equation is Duffing-like::

    [(w_n^2 - w^2) a + F_r / m_n]^2 + [(c_n / m_n) w a + F_t / m_n]^2 = (delta w^2 phi_1 / m_n)^2

(phi scaled to a unit damper-station displacement, so e = a). It is the same scalar equation
with the one-mode receptance, solved by the same root finder, so the two curves compare directly.

**The dynamic ring (``damper.ring_state = dynamic``, :mod:`ring`).** On a circular synchronous
orbit the journal (complex amplitude U) and the massless ring (V) whirl together; each film's
relative vector is a circle, so ``F_in = k_in(a) (U - V)`` and ``F_out = k_out(b) V`` with
a = |U - V|, b = |V| (k of each film as above). The two coupled complex equations are the ring's
balance ``k_in(a) (U - V) = k_out(b) V`` and the rotor's ``U = G_u - H k_in(a) (U - V)``. The
balance gives ``V = U k_in / (k_in + k_out)``, so the journal sees the films in series,
``k_s = k_in k_out / (k_in + k_out)``, and, since |F_out(b)| grows
monotonically with b, b is the one root of ``|F_out(b)| = |F_in(a)|`` (bisection). A ring with
mass (``damper.ring_density``) adds its inertia on the circular orbit, ``k_in (U - V) = (k_out -
m_r w^2) V``: k_out is taken as ``k_out - m_r w^2`` (0.07 kg at Table 1: m_r w^2 ~ 1e3 N/m
against k_out ~ 1e7 N/m, so the monotonicity holds); the stability is that of the massless
ring's right-hand side (the ring's own fast mode, rate |B| / m_r, decays). What remains is
one real equation in a, ``E(a) |1 + k_s H| = |G_u|`` with ``E = a |k_in + k_out| / |k_out|``,
solved for every root as above (the boss rows' forces join each film's k); stability from the rotating-frame Jacobian of the integrator's own
10-state right-hand side (rotor and ring centre). The boss rows are axisymmetric contacts, so the
circular orbit stays an exact solution through every contact state. With the ring's seepage
holes (``damper.seepage = holes``, :mod:`seepage`) the films' forces depend on both amplitudes
through the holes' flow, so the orbits are the roots without seepage (v_d = 0), each followed by
Newton's method (scipy hybr) to the fixed point of that same right-hand side, holes included: the
holes' flow is small on a massless ring (the pressures on its two faces nearly balance), so the
roots move a little and none is born or lost; a root that does not converge is left out (the
right-hand side is the massless ring's, so with holes a ring's inertia is left out).

Clearances: ``clearance`` is always ``damper.clearance`` (the paper's c); ``eps = e / c_s`` with
c_s the clearance the journal's film squeezes in the ring state (:func:`squeezed_clearance`,
``oil_film.FilmModel.squeezed_clearance``), as in the time-domain film samples.

Contact: a root with e >= c_s sits in the rub region, where the film force function supplies the
contact (rub) force; nothing here returns NaN. The film is evaluated through a force function
``f(xd, yd, vxd, vyd) -> FilmForce`` (fields fx, fy, state, contact; model.md's sign: the film's
reaction on the left-hand side), by default :func:`ersfd_rig.physics.oil_film.film_force`.
"""
from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import scipy.linalg
import scipy.optimize

from ersfd_rig.physics import linear
from ersfd_rig.physics.rotor import RotorModel

FilmForceFunction = Callable[..., object]
"""``f(xd, yd, vxd, vyd)`` [m, m, m/s, m/s] -> object with fx, fy [N], state (int), contact (bool)."""

_J = np.array([[0.0, -1.0], [1.0, 0.0]])
_J4 = scipy.linalg.block_diag(_J, _J)   # rotation generator of (x, y) and (theta_x, theta_y)
_J4_SQ = _J4 @ _J4


def squeezed_clearance(rotor: RotorModel) -> float:
    """c_s [m]: the clearance the journal's film squeezes in the rig's ring state (eps = e / c_s)."""
    from ersfd_rig.physics import oil_film

    return oil_film.FilmModel.from_parameters(rotor.params.damper).squeezed_clearance


def default_film(rotor: RotorModel) -> FilmForceFunction:
    """The rig's film force: :func:`oil_film.film_force` bound to the damper parameters."""
    from ersfd_rig.physics import oil_film

    model = oil_film.FilmModel.from_parameters(rotor.params.damper)
    return functools.partial(oil_film.film_force, model)


# --- the scalar amplitude equation ---------------------------------------------------------

@dataclass(frozen=True)
class _Circular:
    """Film force on a circular orbit of radius e whirling at w (e_dot = 0), evaluated on the x-axis."""

    film: FilmForceFunction
    omega: float

    def __call__(self, e):
        e = np.asarray(e, float)
        f = self.film(e, np.zeros_like(e), np.zeros_like(e), e * self.omega)
        return f

    def stiffness(self, e):
        """k_f(e) = (F_r + i F_t) / e [N/m]: at (e, 0) eq. 12 gives F_x = F_r, F_y = F_t."""
        f = self(e)
        return (np.asarray(f.fx) + 1j * np.asarray(f.fy)) / np.asarray(e, float)

    @property
    def scalar_stiffness(self) -> Callable[[float], complex] | None:
        """k_f(e) for one e > 0 [m] straight from the numba kernel when the film is the rig's own
        (:func:`default_film`): the same kernel and arithmetic as :meth:`stiffness`; else None."""
        vector = _film_vector(self.film)
        if vector is None:
            return None
        from ersfd_rig.physics.oil_film import film_xy

        w = self.omega

        def k(e):
            fx, fy = film_xy(vector, e, 0.0, 0.0, e * w)[:2]
            return complex(fx, fy) / e

        return k


def _film_vector(film) -> np.ndarray | None:
    """The kernel vector of a :func:`default_film` (a partial of oil_film.film_force), else None."""
    from ersfd_rig.physics import oil_film

    if (isinstance(film, functools.partial) and film.func is oil_film.film_force and not film.keywords
            and len(film.args) == 1 and isinstance(film.args[0], oil_film.FilmModel)):
        return film.args[0].vector
    return None


class _Stiffness:
    """``k_f`` of a :class:`_Circular` as the vectorised callable the root finder takes, carrying
    the scalar path as ``.scalar`` (None when the film has none)."""

    def __init__(self, circ: "_Circular"):
        self._circ = circ
        self.scalar = circ.scalar_stiffness

    def __call__(self, e):
        return self._circ.stiffness(e)


def _residual(kf, H: complex, G: complex, e):
    """r(e) = e |1 + k_f(e) H| - |G| [m]: zero on a steady circular orbit."""
    return np.asarray(e) * np.abs(1.0 + kf(e) * H) - abs(G)


def _scalar_residual(kf, H: complex, G: complex) -> Callable[[float], float]:
    """r(e) of :func:`_residual` for one e [m], through ``kf.scalar`` when the film has a scalar
    path (the same kernel without the array wrapping: the same numbers, faster)."""
    scalar = getattr(kf, "scalar", None)
    if scalar is None:
        return lambda v: float(_residual(kf, H, G, v))
    g = abs(G)
    return lambda v: v * abs(1.0 + scalar(v) * H) - g


@functools.lru_cache(maxsize=8)
def _root_grid(grid_points: int) -> tuple[np.ndarray, np.ndarray]:
    """(eps grid in (0, 1), extension factors beyond 1) of :func:`amplitude_roots` (read-only)."""
    eps = np.concatenate([np.linspace(1e-4, 0.95, grid_points),
                          1.0 - np.geomspace(0.05, 1e-5, grid_points // 4)[1:]])
    extension = 1.0 + np.geomspace(1e-5, 1.0, 40)
    eps.flags.writeable = False
    extension.flags.writeable = False
    return eps, extension


def amplitude_roots(kf: Callable, H: complex, G: complex, clearance: float,
                    grid_points: int = 400) -> np.ndarray:
    """All roots e [m] of ``e |1 + k_f(e) H| = |G|`` on (0, e_max), ascending.

    ``kf``: vectorised k_f(e) [N/m]; ``clearance`` [m], the squeezed clearance c_s, scales the grid
    (denser towards e = c_s); e_max grows beyond c_s into the rub region until the residual is positive.
    """
    return residual_roots(lambda e: _residual(kf, H, G, e), abs(G), clearance, grid_points,
                          scalar=_scalar_residual(kf, H, G))


def residual_roots(residual: Callable, response: float, clearance: float, grid_points: int = 400,
                   scalar: Callable[[float], float] | None = None) -> np.ndarray:
    """All roots x [m] of a vectorised amplitude residual r(x) [m] on (0, x_max), ascending
    (:func:`amplitude_roots`' grid and bracketing; ``response`` |G| [m] only names the error;
    ``scalar``: r for one x, if faster than the vectorised one)."""
    c = clearance
    eps, extension = _root_grid(grid_points)
    e = eps * c
    r = residual(e)
    factor = 1.0
    while r[-1] <= 0.0:
        if factor > 1e4:
            raise ValueError(f"no steady orbit below e = {e[-1]:.3g} m: the unbalance response "
                             f"|G_u| = {response:.3g} m is beyond the rub model's reach")
        e_new = c * factor * extension
        e = np.concatenate([e, e_new])
        r = np.concatenate([r, residual(e_new)])
        factor *= 2.0
    f = scalar if scalar is not None else (lambda v: float(residual(np.asarray(v))))
    brackets = []
    negative = r <= 0.0
    # sign changes between grid points, and (where the sign does not change) interior local
    # extrema on the wrong side of zero, which may hide a root pair between grid points
    change = negative[:-1] != negative[1:]
    inner = np.zeros(len(e) - 1, dtype=bool)
    mid = r[1:-1]
    is_min = (mid > 0) & (mid < r[:-2]) & (mid <= r[2:])
    is_max = (mid <= 0) & (mid > r[:-2]) & (mid >= r[2:])
    inner[1:] = is_min | is_max
    for i in np.flatnonzero(change | inner):
        if change[i]:
            brackets.append((e[i], e[i + 1]))
        else:
            # a root pair between grid points: a local minimum above zero or maximum below zero
            lo, hi = e[i - 1], e[i + 1]
            sign = 1.0 if is_min[i - 1] else -1.0
            opt = scipy.optimize.minimize_scalar(lambda v: sign * f(v), bounds=(lo, hi),
                                                 method="bounded", options=dict(xatol=1e-12 * c))
            if opt.fun < 0:  # f crosses zero at the extremum: two roots
                brackets += [(lo, opt.x), (opt.x, hi)]
    roots = [scipy.optimize.brentq(f, a, b, xtol=1e-14 * c, rtol=1e-13) for a, b in brackets]
    return np.unique(np.round(np.asarray(roots) / (1e-12 * c)) * (1e-12 * c))


# --- results -------------------------------------------------------------------------------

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
        return self.omega * linear.RPM_PER_RAD_S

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


# --- the 8-state system in the rotating frame ----------------------------------------------------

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
    vector = _film_vector(film)
    if vector is not None:   # the rig's own film: its kernel directly (the same numbers)
        from ersfd_rig.physics.oil_film import film_xy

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
        v_lab = vr + omega * (_J4 @ qr)
        acc = lab(0.0, np.concatenate([qr, v_lab]))[4:]
        return np.concatenate([vr, acc - 2 * omega * (_J4 @ vr) - omega ** 2 * (_J4_SQ @ qr)])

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
    v_lab = vr + omega * (qr @ _J4.T)
    d = qr @ T.T
    vd = v_lab @ T.T
    f = film(d[:, 0], d[:, 1], vd[:, 0], vd[:, 1])
    F = np.stack([np.asarray(f.fx, float), np.asarray(f.fy, float)], axis=1)
    C = rotor.C + omega * rotor.G
    force = rotor.unbalance_force(0.0, omega) - v_lab @ C.T - qr @ rotor.K.T - F @ T
    acc = force @ np.linalg.inv(rotor.M).T
    rhs = np.concatenate([vr, acc - 2 * omega * (vr @ _J4.T) - omega ** 2 * (qr @ _J4_SQ.T)], axis=1)
    return ((rhs[:n] - rhs[n:]) / (2 * steps[:, None])).T


# --- harmonic balance ------------------------------------------------------------------------------

def _steady_orbit(rotor: RotorModel, omega: float, ud: complex, q: np.ndarray, force, probes: dict,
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


def _probe_z(rotor: RotorModel) -> dict:
    return {p.name: rotor.params.station_z(p.station) for p in rotor.params.probes}


def harmonic_balance(rotor: RotorModel, omega: float, film: FilmForceFunction | None = None,
                     stability: bool = True, w1: float | None = None,
                     system: linear.ComplexSystem | None = None) -> SpeedSolution:
    """Every steady circular orbit at speed ``omega`` [rad/s] with its stability (the rig's own
    damper when ``film`` is None, the dynamic ring included).

    ``system``: the rotor's ``linear.complex_system(rotor, 0.0)`` if already built (its matrices
    do not depend on the speed; a curve builds it once).
    """
    if film is None and _film_model(rotor).dynamic:
        return ring_harmonic_balance(rotor, omega, stability, w1)
    film = default_film(rotor) if film is None else film
    w1 = linear.first_critical_speed(rotor) if w1 is None else w1
    system = linear.complex_system(rotor, 0.0) if system is None else system
    c = squeezed_clearance(rotor)
    circ = _Circular(film, omega)
    b = linear.station_vector(rotor, rotor.damper_z)
    # the same operations as linear.synchronous_dynamic_stiffness, receptance and unbalance_response
    D = dataclasses.replace(system, omega=float(omega)).dynamic_stiffness(1j * omega)
    Fu = linear.unbalance_vector(rotor, omega)
    H = complex(b @ np.linalg.solve(D, b))
    G = complex(b @ np.linalg.solve(D, Fu))
    probes = _probe_z(rotor)
    orbits = []
    for e in amplitude_roots(_Stiffness(circ), H, G, c):
        k = complex(circ.stiffness(e))
        ud = G / (1.0 + k * H)
        q = np.linalg.solve(D, Fu - k * b * ud)
        force = circ(e)
        growth = None
        if stability:
            growth = float(rotating_eigenvalues(rotor, film, omega, orbit_state(rotor, q)).real.max())
        orbits.append(_steady_orbit(rotor, omega, ud, q, force, probes, growth))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def tracked_candidates(orbits: Sequence[SteadyOrbit]) -> list[float]:
    """The damper radii e [m] a slow ramp can stay on at one speed: the stable orbits', else all."""
    return [o.e for o in orbits if o.stable is not False] or [o.e for o in orbits]


def branch_jumps(direction: str, omegas: Sequence[float], candidates: Sequence[Sequence[float]],
                 tracked: Sequence[float], w1: float) -> tuple:
    """The jumps of a tracked branch, in the order the ramp meets them (``direction``).

    ``omegas`` [rad/s] the speeds where the branch is defined, ascending; ``candidates`` the
    :func:`tracked_candidates` at each; ``tracked`` [m] the e the branch follows there. A jump is
    recorded when the previous speed's candidate nearest to the tracked e is not the one tracked
    there (the tracked branch folded away).
    """
    order = range(len(omegas)) if direction == "run_up" else range(len(omegas) - 1, -1, -1)
    jumps, prev_i = [], None
    for i in order:
        if prev_i is not None:
            prev, now = tracked[prev_i], tracked[i]
            if min(candidates[prev_i], key=lambda v: abs(v - now)) != prev:
                jumps.append(Jump(direction, float(omegas[prev_i]), float(omegas[i]), prev, now, w1))
        prev_i = i
    return tuple(jumps)


def _track(direction: str, solutions: Sequence[SpeedSolution], w1: float) -> TrackedBranch:
    """Follow the orbit a slow ramp stays on: the nearest stable orbit, jumping when its branch ends
    (:func:`branch_jumps`)."""
    order = range(len(solutions)) if direction == "run_up" else range(len(solutions) - 1, -1, -1)
    candidates = [tracked_candidates(s.orbits) for s in solutions]
    e_track = np.full(len(solutions), np.nan)
    prev = None
    for i in order:
        cand = candidates[i]
        if not cand:
            continue
        prev = e_track[i] = min(cand) if prev is None else min(cand, key=lambda v: abs(v - prev))
    defined = [i for i in range(len(solutions)) if candidates[i]]
    jumps = branch_jumps(direction, [solutions[i].omega for i in defined], [candidates[i] for i in defined],
                         [float(e_track[i]) for i in defined], w1)
    return TrackedBranch(direction, np.nan_to_num(e_track, nan=0.0), jumps)


def _curve(method, rotor, solutions, w1, modal=None) -> AmplitudeFrequencyCurve:
    return AmplitudeFrequencyCurve(method=method, w1=w1, clearance=rotor.params.damper.clearance,
                                   squeezed_clearance=squeezed_clearance(rotor),
                                   solutions=tuple(solutions), run_up=_track("run_up", solutions, w1),
                                   run_down=_track("run_down", solutions, w1), modal=modal)


def harmonic_balance_curve(rotor: RotorModel, speeds, film: FilmForceFunction | None = None,
                           stability: bool = True) -> AmplitudeFrequencyCurve:
    """The harmonic-balance amplitude-frequency curve over ``speeds`` [rad/s], with jumps."""
    if film is None and not _film_model(rotor).dynamic:
        film = default_film(rotor)
    w1 = linear.first_critical_speed(rotor)
    speeds = np.sort(np.asarray(speeds, float))
    system = linear.complex_system(rotor, 0.0)
    sols = [harmonic_balance(rotor, w, film, stability, w1, system) for w in speeds]
    return _curve("harmonic_balance", rotor, sols, w1)


# --- the dynamic ring's harmonic balance ------------------------------------------------------

def _film_model(rotor: RotorModel):
    from ersfd_rig.physics import oil_film

    return oil_film.FilmModel.from_parameters(rotor.params.damper)


@dataclass(frozen=True)
class _RingCircular:
    """The dynamic ring on circular orbits whirling at ``omega``, in terms of the inner film's
    relative amplitude a [m] (module docstring): the journal's amplitude E [m], its total film
    stiffness k [N/m] (series films plus rub), the ring's amplitude b [m] and V / U."""

    inner: object
    outer: object
    omega: float
    gaps: tuple           # m, (c_in, c_out): where the boss rows begin to bear
    boss_stiffness: float
    ring_inertia: float = 0.0   # N/m, m_r omega^2: the ring's inertia on its circular orbit

    @classmethod
    def of(cls, rotor: RotorModel, omega: float) -> "_RingCircular":
        from ersfd_rig.physics.ring import ring_films

        model = _film_model(rotor)
        inner, outer = ring_films(model)
        return cls(inner, outer, float(omega), (model.inner_clearance, model.outer_clearance),
                   model.boss_stiffness, model.ring_mass * float(omega) ** 2)

    def _k(self, model, e):
        from ersfd_rig.physics import oil_film
        from ersfd_rig.physics.ring import boss_force

        f = oil_film.film_force(model, e, 0.0 * e, 0.0 * e, e * self.omega)
        inner = model is self.inner
        gap = self.gaps[0] if inner else self.gaps[1]
        k = (np.asarray(f.fx) + boss_force(e, gap, self.boss_stiffness) + 1j * np.asarray(f.fy)) / e
        return k if inner else k - self.ring_inertia

    @functools.cached_property
    def _outer_table(self):
        """(b, log |F_out(b)|) on a geometric grid of b [m] (|F_out| grows monotonically with b)."""
        b = self.gaps[1] * np.geomspace(1e-9, 1e3, 3000)
        return b, np.log(np.abs(self._k(self.outer, b)) * b)

    def _outer_amplitude(self, force):
        """b with |F_out(b)| = force [N], |F_out| growing monotonically with b: bracketed by the
        neighbours in :attr:`_outer_table` (beyond it, by doubling), then the Illinois variant of
        regula falsi on log |F_out| - log force (superlinear; to 1e-14 relative in b)."""
        target = np.log(force)
        g = lambda b: np.log(np.abs(self._k(self.outer, b)) * b) - target
        grid, table = self._outer_table
        i = np.clip(np.searchsorted(table, target), 1, grid.size - 1)
        lo, hi = grid[i - 1], grid[i]
        g_lo, g_hi = table[i - 1] - target, table[i] - target
        for _ in range(200):
            low = g_hi < 0.0
            if not low.any():
                break
            hi = np.where(low, 2.0 * hi, hi)
            g_hi = np.where(low, g(hi), g_hi)
        side = np.zeros(force.shape)
        b = hi
        for _ in range(100):
            b = np.where(g_hi != g_lo, hi - g_hi * (hi - lo) / (g_hi - g_lo), 0.5 * (lo + hi))
            b = np.clip(b, lo, hi)
            g_b = g(b)
            done = (np.abs(g_b) < 1e-14) | (hi - lo < 1e-14 * hi)
            if done.all():
                break
            up = g_b < 0.0
            lo, g_lo = np.where(up, b, lo), np.where(up, g_b, g_lo)
            hi, g_hi = np.where(up, hi, b), np.where(up, g_hi, g_b)
            # Illinois: halve the stale end's value when the same side moves twice
            g_hi = np.where(up & (side > 0), 0.5 * g_hi, g_hi)
            g_lo = np.where(~up & (side < 0), 0.5 * g_lo, g_lo)
            side = np.where(up, 1.0, -1.0)
        return b

    def solve(self, a):
        """(E, k, b, V/U) at inner relative amplitudes a [m] (arrays)."""
        a = np.asarray(a, float)
        k_in = self._k(self.inner, a)
        b = self._outer_amplitude(np.abs(k_in) * a)
        k_out = self._k(self.outer, b)
        E = a * np.abs(k_in + k_out) / np.abs(k_out)
        return E, k_in * k_out / (k_in + k_out), b, k_in / (k_in + k_out)

    def residual(self, H: complex, G: complex) -> Callable:
        def r(a):
            E, k, _, _ = self.solve(a)
            return E * np.abs(1.0 + k * H) - abs(G)
        return r


def ring_rotating_rhs(rotor: RotorModel, omega: float) -> Callable:
    """The integrator's own 10-state right-hand side (rotor and ring centre) in the frame rotating
    at w, at constant speed (see :func:`rotating_rhs`; the ring's centre rotates with the frame)."""
    from ersfd_rig.physics import _integrator_kernels as kn
    from ersfd_rig.physics.integrator import rig_vector

    rp, _, film = rig_vector(rotor.params)
    fp = film.vector
    pr = np.zeros(kn.PR_SIZE)
    pr[kn.PR_WA], pr[kn.PR_TARGET], pr[kn.PR_TR] = omega, omega, np.inf
    J2 = _J

    def rhs(s):
        qr, vr, rr = s[:4], s[4:8], s[8:10]
        y = np.concatenate([qr, vr + omega * (_J4 @ qr), rr, [0.0, 0.0, np.nan]])   # no carried ring velocity
        dy = np.zeros(kn.N_ALLOC)
        kn.rhs(rp, fp, pr, 0, 0.0, y, dy)
        acc = dy[4:8] - 2 * omega * (_J4 @ vr) - omega ** 2 * (_J4 @ _J4 @ qr)
        return np.concatenate([vr, acc, dy[8:10] - omega * (J2 @ rr)])

    return rhs


def ring_orbit_state(rotor: RotorModel, q: np.ndarray, ring: complex) -> np.ndarray:
    """10-state fixed point in the rotating frame: :func:`orbit_state` and the ring centre (Re V, Im V)."""
    return np.concatenate([orbit_state(rotor, q), [ring.real, ring.imag]])


class _RingForce:
    """fx, fy (= F_r, F_t on the x-axis), state and rub of a steady ring orbit (SteadyOrbit's force)."""

    def __init__(self, k: complex, E: float, a: float, b: float, inner_clearance: float,
                 outer_clearance: float, clearance: float):
        from ersfd_rig.physics.ring_states import BOTH_BOSSES, INNER_BOSSES, OUTER_BOSSES, SUSPENSION

        self.fx, self.fy = (k * E).real, (k * E).imag
        inner, outer = a > inner_clearance, b > outer_clearance
        self.state = BOTH_BOSSES if inner and outer else INNER_BOSSES if inner else \
            OUTER_BOSSES if outer else SUSPENSION
        self.contact = inner and outer


def ring_harmonic_balance(rotor: RotorModel, omega: float, stability: bool = True,
                          w1: float | None = None) -> SpeedSolution:
    """Every steady circular orbit of the rig with the dynamic ring at ``omega`` [rad/s], each with
    the ring centre's complex amplitude V [m] (``SteadyOrbit.ring``)."""
    w1 = linear.first_critical_speed(rotor) if w1 is None else w1
    if _film_model(rotor).hole_viscous > 0.0:
        return _ring_with_holes(rotor, omega, stability, w1)
    circ = _RingCircular.of(rotor, omega)
    H = linear.receptance(rotor, omega)
    G = linear.unbalance_response(rotor, omega)
    D = linear.synchronous_dynamic_stiffness(rotor, omega)
    Fu = linear.unbalance_vector(rotor, omega)
    bvec = linear.station_vector(rotor, rotor.damper_z)
    probes = _probe_z(rotor)
    model = _film_model(rotor)
    l2 = rotor.damper_z
    orbits = []
    for a in residual_roots(circ.residual(H, G), abs(G), model.inner_clearance + model.boss_height):
        E, k, b, share = (v.item() for v in circ.solve(np.array([a])))
        ud = G / (1.0 + k * H)
        q = np.linalg.solve(D, Fu - k * bvec * ud)
        V = share * ud
        growth = _ring_growth(rotor, omega, ring_orbit_state(rotor, q, V)) if stability else None
        force = _RingForce(k, abs(ud), float(a), float(b), model.inner_clearance, model.outer_clearance,
                           model.squeezed_clearance)
        orbits.append(dataclasses.replace(_steady_orbit(rotor, omega, ud, q, force, probes, growth), ring=V))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def _ring_growth(rotor: RotorModel, omega: float, x: np.ndarray) -> float:
    """Largest real part [1/s] of the rotating-frame Jacobian's eigenvalues at the 10-state x."""
    l2, c = rotor.damper_z, rotor.params.damper.clearance
    scale = 1e-7 * c * np.array([1, 1, 1 / l2, 1 / l2, omega, omega, omega / l2, omega / l2, 1, 1])
    return float(np.linalg.eigvals(jacobian(ring_rotating_rhs(rotor, omega), x, scale)).real.max())


class _KernelForce:
    """fx, fy (= F_r, F_t about the journal's displacement), state and rub flag of the integrator's
    own damper kernel at a rotating-frame fixed point x (10-state)."""

    def __init__(self, rotor: RotorModel, omega: float, x: np.ndarray):
        from ersfd_rig.physics import _integrator_kernels as kn
        from ersfd_rig.physics.integrator import rig_vector

        rp, _, film = rig_vector(rotor.params)
        y = np.concatenate([x[:4], omega * (_J4 @ x[:4]), x[8:10], [0.0, 0.0, np.nan]])
        _, _, self.fx, self.fy, _, state, contact, *_ = kn.damper(rp, film.vector, 0.0, y)
        self.state, self.contact = int(state), bool(contact)


def _ring_with_holes(rotor: RotorModel, omega: float, stability: bool, w1: float) -> SpeedSolution:
    """The dynamic ring's orbits with seepage holes: each root without seepage followed to the
    fixed point of the integrator's right-hand side with the holes (module docstring)."""
    dry = RotorModel.from_parameters(rotor.params.replace(**{"damper.seepage": "given", "damper.seepage_velocity": 0.0}))
    fun = ring_rotating_rhs(rotor, omega)
    l2, c = rotor.damper_z, rotor.params.damper.clearance
    free = np.array([0, 1, 2, 3, 8, 9])
    unit = c * np.array([1, 1, 1 / l2, 1 / l2, 1, 1])
    res_unit = c * np.array([omega ** 2] * 4 + [omega] * 2)
    bvec = linear.station_vector(rotor, rotor.damper_z)
    orbits = []
    for o in ring_harmonic_balance(dry, omega, stability=False, w1=w1).orbits:
        x0 = ring_orbit_state(rotor, o.q, o.ring)

        def residual(z, x0=x0):
            x = x0.copy()
            x[free] = z * unit
            return fun(x)[4:10] / res_unit

        sol = scipy.optimize.root(residual, x0[free] / unit, method="hybr", options=dict(xtol=1e-13))
        if np.abs(residual(sol.x)).max() > 1e-9:
            continue
        x = x0.copy()
        x[free] = sol.x * unit
        q = np.array([x[0] + 1j * x[1], l2 * (x[3] - 1j * x[2])])
        growth = _ring_growth(rotor, omega, x) if stability else None
        orbit = _steady_orbit(rotor, omega, complex(bvec @ q), q, _KernelForce(rotor, omega, x), _probe_z(rotor),
                              growth)
        orbits.append(dataclasses.replace(orbit, ring=complex(x[8], x[9])))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


# --- single-mode averaging (eq. 29-38, corrected) -------------------------------------------------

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
    if film is None and _film_model(rotor).dynamic:
        return ring_single_mode_averaging(rotor, omega, mode, w1)
    film = default_film(rotor) if film is None else film
    mode = first_forward_mode(rotor) if mode is None else mode
    w1 = linear.first_critical_speed(rotor) if w1 is None else w1
    c = squeezed_clearance(rotor)
    circ = _Circular(film, omega)
    lin = mode.stiffness - omega ** 2 * mode.mass + 1j * omega * mode.damping
    f_n = complex(mode.shape @ linear.unbalance_vector(rotor, omega))   # phi^T F_u: disk and couple
    H1, G1 = 1.0 / lin, f_n / lin
    sysw = linear.complex_system(rotor, omega)
    phi = mode.shape
    mu = phi @ (2j * omega * sysw.Mc + sysw.Cc + omega * sysw.Gc) @ phi
    probes = _probe_z(rotor)

    def slow_flow(v):
        A = v[0] + 1j * v[1]
        dA = (f_n - (lin + complex(circ.stiffness(max(abs(A), 1e-15 * c)))) * A) / mu
        return np.array([dA.real, dA.imag])

    orbits = []
    for e in amplitude_roots(_Stiffness(circ), H1, G1, c):
        k = complex(circ.stiffness(e))
        A = f_n / (lin + k)
        lam = np.linalg.eigvals(jacobian(slow_flow, np.array([A.real, A.imag]), np.full(2, 1e-7 * c)))
        growth = float(lam.real.max())
        q = phi * A
        force = circ(e)
        orbits.append(_steady_orbit(rotor, omega, A, q, force, probes, growth))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def ring_single_mode_averaging(rotor: RotorModel, omega: float, mode: ModalModel | None = None,
                               w1: float | None = None) -> SpeedSolution:
    """:func:`single_mode_averaging` with the dynamic ring: the journal's film stiffness is the
    ring's series k(a) of :class:`_RingCircular`, roots in the inner film's amplitude a; the slow
    flow's k_f(|A|) near each root follows a through the local slope of E(a)."""
    mode = first_forward_mode(rotor) if mode is None else mode
    w1 = linear.first_critical_speed(rotor) if w1 is None else w1
    model = _film_model(rotor)
    c_f = model.inner_clearance + model.boss_height
    circ = _RingCircular.of(rotor, omega)
    lin = mode.stiffness - omega ** 2 * mode.mass + 1j * omega * mode.damping
    f_n = complex(mode.shape @ linear.unbalance_vector(rotor, omega))   # phi^T F_u: disk and couple
    sysw = linear.complex_system(rotor, omega)
    phi = mode.shape
    mu = phi @ (2j * omega * sysw.Mc + sysw.Cc + omega * sysw.Gc) @ phi
    probes = _probe_z(rotor)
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
        force = _RingForce(k, abs(A), float(a), float(b), model.inner_clearance, model.outer_clearance,
                           model.squeezed_clearance)
        V = complex(circ.solve(np.array([a]))[3][0]) * A
        orbits.append(dataclasses.replace(_steady_orbit(rotor, omega, A, phi * A, force, probes,
                                                        float(lam.real.max())), ring=V))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def single_mode_curve(rotor: RotorModel, speeds, film: FilmForceFunction | None = None) -> AmplitudeFrequencyCurve:
    """The single-mode averaging amplitude-frequency curve over ``speeds`` [rad/s]."""
    if film is None and not _film_model(rotor).dynamic:
        film = default_film(rotor)
    mode = first_forward_mode(rotor)
    w1 = linear.first_critical_speed(rotor)
    speeds = np.sort(np.asarray(speeds, float))
    sols = [single_mode_averaging(rotor, w, film, mode, w1) for w in speeds]
    return _curve("single_mode_averaging", rotor, sols, w1, modal=mode.to_dict())
