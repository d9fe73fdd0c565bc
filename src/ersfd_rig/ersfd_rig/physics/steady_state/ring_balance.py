"""Harmonic balance of the rig with the dynamic ring (``damper.ring_state = dynamic``, :mod:`ring`).

On a circular synchronous orbit the journal (complex amplitude U) and the massless ring (V) whirl
together; each film's relative vector is a circle, so ``F_in = k_in(a) (U - V)`` and
``F_out = k_out(b) V`` with a = |U - V|, b = |V| (k of each film as in :mod:`.circular_film`).
The two coupled complex equations are the ring's balance ``k_in(a) (U - V) = k_out(b) V`` and
the rotor's ``U = G_u - H k_in(a) (U - V)``. The balance gives ``V = U k_in / (k_in + k_out)``,
so the journal sees the films in series, ``k_s = k_in k_out / (k_in + k_out)``, and, since
|F_out(b)| grows monotonically with b, b is the one root of ``|F_out(b)| = |F_in(a)|``
(bracketed regula falsi). A ring with mass (``damper.ring_density``) adds its inertia on the
circular orbit, ``k_in (U - V) = (k_out - m_r w^2) V``: k_out is taken as ``k_out - m_r w^2``
(0.07 kg at Table 1: m_r w^2 ~ 1e3 N/m against k_out ~ 1e7 N/m, so the monotonicity holds); the
stability is that of the massless ring's right-hand side (the ring's own fast mode, rate
|B| / m_r, decays). What remains is one real equation in a, ``E(a) |1 + k_s H| = |G_u|`` with
``E = a |k_in + k_out| / |k_out|``, solved for every root (:mod:`.roots`; the boss rows' forces
join each film's k); stability from the rotating-frame Jacobian of the integrator's own 10-state
right-hand side (rotor and ring centre, :mod:`.rotating_frame`). The boss rows are axisymmetric
contacts, so the circular orbit stays an exact solution through every contact state.

With the ring's seepage holes (``damper.seepage = holes``, :mod:`seepage`) the films' forces
depend on both amplitudes through the holes' flow, so the orbits are the roots without seepage
(v_d = 0), each followed by Newton's method (scipy hybr) to the fixed point of that same
right-hand side, holes included: the holes' flow is small on a massless ring (the pressures on
its two faces nearly balance), so the roots move a little and none is born or lost; a root that
does not converge is left out (the right-hand side is the massless ring's, so with holes a
ring's inertia is left out).
"""
from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.optimize

from ersfd_rig.physics import _integrator_kernels as kn
from ersfd_rig.physics import linear, oil_film
from ersfd_rig.physics.integrator import rig_vector
from ersfd_rig.physics.boss_contact import boss_force
from ersfd_rig.physics.ring import ring_films
from ersfd_rig.physics.ring_states import BOTH_BOSSES, INNER_BOSSES, OUTER_BOSSES, SUSPENSION
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state.circular_film import film_model
from ersfd_rig.physics.steady_state.results import SpeedSolution, probe_stations, steady_orbit
from ersfd_rig.physics.steady_state.roots import residual_roots
from ersfd_rig.physics.steady_state.rotating_frame import J4, jacobian, ring_orbit_state, ring_rotating_rhs

@dataclass(frozen=True)
class RingCircular:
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
    def of(cls, rotor: RotorModel, omega: float) -> "RingCircular":
        model = film_model(rotor)
        inner, outer = ring_films(model)
        return cls(inner, outer, float(omega), (model.inner_clearance, model.outer_clearance),
                   model.boss_stiffness, model.ring_mass * float(omega) ** 2)

    def _k(self, model, e):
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


class RingOrbitForce:
    """fx, fy (= F_r, F_t on the x-axis), state and rub of a steady ring orbit (SteadyOrbit's force)."""

    def __init__(self, k: complex, E: float, a: float, b: float, inner_clearance: float,
                 outer_clearance: float, clearance: float):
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
    if film_model(rotor).hole_viscous > 0.0:
        return _ring_with_holes(rotor, omega, stability, w1)
    circ = RingCircular.of(rotor, omega)
    H = linear.receptance(rotor, omega)
    G = linear.unbalance_response(rotor, omega)
    D = linear.synchronous_dynamic_stiffness(rotor, omega)
    Fu = linear.unbalance_vector(rotor, omega)
    bvec = linear.station_vector(rotor, rotor.damper_z)
    probes = probe_stations(rotor)
    model = film_model(rotor)
    l2 = rotor.damper_z
    orbits = []
    for a in residual_roots(circ.residual(H, G), abs(G), model.inner_clearance + model.boss_height):
        E, k, b, share = (v.item() for v in circ.solve(np.array([a])))
        ud = G / (1.0 + k * H)
        q = np.linalg.solve(D, Fu - k * bvec * ud)
        V = share * ud
        growth = ring_growth(rotor, omega, ring_orbit_state(rotor, q, V)) if stability else None
        force = RingOrbitForce(k, abs(ud), float(a), float(b), model.inner_clearance, model.outer_clearance,
                           model.squeezed_clearance)
        orbits.append(dataclasses.replace(steady_orbit(rotor, omega, ud, q, force, probes, growth), ring=V))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))


def ring_growth(rotor: RotorModel, omega: float, x: np.ndarray) -> float:
    """Largest real part [1/s] of the rotating-frame Jacobian's eigenvalues at the 10-state x."""
    l2, c = rotor.damper_z, rotor.params.damper.clearance
    scale = 1e-7 * c * np.array([1, 1, 1 / l2, 1 / l2, omega, omega, omega / l2, omega / l2, 1, 1])
    return float(np.linalg.eigvals(jacobian(ring_rotating_rhs(rotor, omega), x, scale)).real.max())


class KernelForce:
    """fx, fy (= F_r, F_t about the journal's displacement), state and rub flag of the integrator's
    own damper kernel at a rotating-frame fixed point x (10-state)."""

    def __init__(self, rotor: RotorModel, omega: float, x: np.ndarray):
        rp, _, film = rig_vector(rotor.params)
        y = np.concatenate([x[:4], omega * (J4 @ x[:4]), x[8:10], [0.0, 0.0, np.nan]])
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
        growth = ring_growth(rotor, omega, x) if stability else None
        orbit = steady_orbit(rotor, omega, complex(bvec @ q), q, KernelForce(rotor, omega, x), probe_stations(rotor),
                              growth)
        orbits.append(dataclasses.replace(orbit, ring=complex(x[8], x[9])))
    return SpeedSolution(omega=float(omega), omega_1=float(omega / w1), orbits=tuple(orbits))
