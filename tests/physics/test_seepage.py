"""Seepage through the ring's holes (damper.seepage = holes): the kernel's balance against an
independent solve from quadrature of the two films' pressure fields, the d_h -> 0 limit, the
steady state against the time domain and the parameter checks."""
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics import oil_film as of
from ersfd_rig.physics import ring
from ersfd_rig.physics.parameters import ParameterError, load_parameters
from ring_films import assert_settles_on  # noqa: E402  (tests/ is on sys.path)

HOLES = load_parameters().replace(**{"damper.ring_state": "dynamic", "damper.seepage": "holes"})


class _QuadratureFilm:
    """A pi-film of clearance c from its short-bearing pressure (eq. 4) by quadrature over the half
    [pi, 2 pi] (backward whirl: [0, pi]), h = c + e cos(theta), theta from the thickest point; with
    a boss row (k_b beyond the gap)."""

    def __init__(self, d, c, gap, k_b):
        self.mu, self.R, self.L, self.c, self.gap, self.k_b = d.viscosity, d.radius, d.length, c, gap, k_b

    def _half(self, vt):
        return (math.pi, 2 * math.pi) if vt >= 0.0 else (0.0, math.pi)

    def _p(self, th, z, e, edot, vt, vd):
        h = self.c + e * math.cos(th)
        return 6 * self.mu / h ** 3 * (z * z - self.L ** 2 / 4) * (vt * math.sin(th) + edot * math.cos(th) + vd)

    def rt(self, e, edot, vt, vd):
        """(F_r, F_t) [N]: -R int int p (cos, sin)(theta) dtheta dz (restoring, opposing the whirl)."""
        lo, hi = self._half(vt)
        zl = self.L / 2
        out = []
        for trig in (math.cos, math.sin):
            val, _ = scipy.integrate.dblquad(lambda z, th: self._p(th, z, e, edot, vt, vd) * trig(th),
                                             lo, hi, -zl, zl, epsabs=0, epsrel=1e-11)
            out.append(-self.R * val)
        return out[0] + self.k_b * max(e - self.gap, 0.0), out[1]

    def mean_pressure(self, e, edot, vt, vd):
        """Circumferential mean of the pressure at z = 0 [Pa] (zero over the cavitated half)."""
        lo, hi = self._half(vt)
        val, _ = scipy.integrate.quad(lambda th: self._p(th, 0.0, e, edot, vt, vd), lo, hi, epsabs=0, epsrel=1e-12)
        return val / (2 * math.pi)

    def xy(self, px, py, vx, vy, vd):
        """(F_x, F_y) by eq. 12 and the mean pressure, at relative position p [m], velocity v [m/s]."""
        e = math.hypot(px, py)
        ux, uy = px / e, py / e
        edot, vt = ux * vx + uy * vy, ux * vy - uy * vx
        fr, ft = self.rt(e, edot, vt, vd)
        return fr * ux - ft * uy, fr * uy + ft * ux, self.mean_pressure(e, edot, vt, vd)


def _independent(d, model, journal, centre):
    """(w, q, F_in): ring velocity, inner seepage velocity and the force on the journal from
    scipy's root of: the two films' forces balance, and the short-tube law
    32 mu h01 v / d^2 + rho v |v| / (2 C_d^2) = p_in - p_out with q = n_h (pi d^2 / 4) v / (2 pi R L)."""
    h00 = model.boss_height
    inner = _QuadratureFilm(d, model.inner_clearance + h00, model.inner_clearance, model.boss_stiffness)
    outer = _QuadratureFilm(d, model.outer_clearance + h00, model.outer_clearance, model.boss_stiffness)
    xd, yd, vx, vy = journal
    xr, yr = centre
    beta = d.hole_count * math.pi * d.hole_diameter ** 2 / 4 / (2 * math.pi * d.radius * d.length)
    vs, ps = 1e-2 * math.hypot(vx, vy), 1e4

    def equations(x):
        wx, wy, v = x[0] * vs, x[1] * vs, x[2] * vs
        q = beta * v
        fi = inner.xy(xd - xr, yd - yr, vx - wx, vy - wy, q)
        fo = outer.xy(xr, yr, wx, wy, -q)
        law = 32 * d.viscosity * d.ring_thickness * v / d.hole_diameter ** 2 \
            + d.oil_density * v * abs(v) / (2 * d.discharge_coefficient ** 2)
        return [fi[0] - fo[0], fi[1] - fo[1], (law - (fi[2] - fo[2])) / ps]

    sol = scipy.optimize.root(equations, x0=[0.0, 0.0, 0.0], method="hybr", options=dict(xtol=1e-13))
    assert np.abs(equations(sol.x)).max() < 1e-7, sol.message   # N, and 1e-3 Pa
    wx, wy, v = sol.x * vs
    fi = inner.xy(xd - xr, yd - yr, vx - wx, vy - wy, beta * v)
    return (wx, wy), beta * v, fi[:2]


@pytest.mark.parametrize("over, case", [
    # forward whirl, backward whirl with squeeze, the inner bosses bearing (e3 > c_in = 2.5e-4 m);
    # a thicker outer film (h00 = 1e-4 m) where the outer film's pressure matters more
    ({}, ((1.0e-4, 0.5e-4, -0.006, 0.012), (1.0e-6, 0.3e-6))),
    ({}, ((-0.8e-4, 1.2e-4, 0.010, 0.004), (-2.0e-5, 1.0e-5))),
    ({}, ((2.6e-4, 0.0, 0.003, -0.02), (3.0e-6, 1.0e-6))),
    ({"damper.boss_height": 1.0e-4, "damper.hole_diameter": 2.0e-3}, ((1.0e-4, 0.5e-4, -0.006, 0.012), (2.0e-5, 0.3e-5))),
])
def test_holes_balance_equals_the_independent_quadrature_solve(over, case):
    rig = HOLES.replace(**over)
    model = of.FilmModel.from_parameters(rig.damper)
    journal, centre = case
    w, q, f = _independent(rig.damper, model, journal, centre)
    out = ring.ring_xy(model.vector, *journal, *centre)
    assert abs(q) > 1e-6   # m/s: the holes carry a flow that matters (squeeze velocities ~1e-2 m/s)
    assert out[13] == pytest.approx(q, rel=1e-7)
    assert out[10] == pytest.approx(w[0], rel=1e-7, abs=1e-12)
    assert out[11] == pytest.approx(w[1], rel=1e-7, abs=1e-12)
    assert out[0] == pytest.approx(f[0], rel=1e-7) and out[1] == pytest.approx(f[1], rel=1e-7)


def test_vanishing_holes_give_the_results_of_no_seepage():
    """d_h = 1 nm: the holes' conductance ~d^4 vanishes, so a run-up equals the given v_d = 0's
    (1e-9 of the orbit), through the holes' code path."""
    tiny = HOLES.replace(**{"damper.hole_diameter": 1.0e-9, "unbalance.delta": 2.0e-2})
    none = tiny.replace(**{"damper.seepage": "given", "damper.seepage_velocity": 0.0})
    a = ig.run_up(tiny, 110.0, 130.0, 40.0, 1000.0)
    b = ig.run_up(none, 110.0, 130.0, 40.0, 1000.0)
    scale = np.abs(b.q[:, :2]).max()
    np.testing.assert_allclose(a.q[:, :2], b.q[:, :2], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(a.ring, b.ring, rtol=0, atol=1e-9 * scale)


def test_time_domain_settles_on_the_harmonic_balance_with_holes():
    """Both boss rows bearing (delta = 0.02 kg m, 125 rad/s) with 3 mm holes: the holes move the
    ring's steady orbit (by 11 % against no seepage), and the integrated rig settles on the
    steady state with the holes within 1e-4 (journal and ring radii)."""
    from ersfd_rig.physics import steady_state as ss
    from ersfd_rig.physics.rotor import RotorModel

    rig = HOLES.replace(**{"unbalance.delta": 2.0e-2, "damper.hole_diameter": 3.0e-3})
    w = 125.0
    rotor = RotorModel.from_parameters(rig)
    orbits = [o for o in ss.harmonic_balance(rotor, w).orbits if o.stable]
    dry = [o for o in ss.harmonic_balance(RotorModel.from_parameters(rig.replace(**{"damper.seepage": "given"})),
                                          w).orbits if o.stable]
    assert len(orbits) == len(dry) == 1
    o = orbits[0]
    assert abs(abs(o.ring) / abs(dry[0].ring) - 1) > 0.05
    assert_settles_on(rig, rotor, o, w, rel=1e-4)


def test_holes_need_the_dynamic_ring():
    with pytest.raises(ParameterError, match="damper.seepage = 'holes' needs damper.ring_state = 'dynamic'"):
        of.FilmModel.from_parameters(load_parameters().replace(**{"damper.seepage": "holes"}).damper)


@pytest.mark.parametrize("key, value, words", [("damper.seepage", "orifice", "damper.seepage"),
                                               ("damper.hole_diameter", 0.0, "damper.hole_diameter"),
                                               ("damper.hole_count", 0, "damper.hole_count"),
                                               ("damper.discharge_coefficient", 1.5, "damper.discharge_coefficient")])
def test_bad_hole_keys_are_named(key, value, words):
    with pytest.raises(ParameterError, match=words):
        load_parameters().replace(**{key: value})


def test_each_sample_reports_the_holes_flow_at_its_state_and_the_given_v_d_without_holes():
    """Chunk.film_vd (published as BearingForces.seepage_velocity): with holes, at samples through a
    run-up across the bosses, the independent solve's q at the sample's journal and ring state
    (1e-6); with the given v_d, exactly that v_d; an SFD, 0."""
    rig = HOLES.replace(**{"unbalance.delta": 2.0e-2, "damper.hole_diameter": 3.0e-3})
    c = ig.run_up(rig, 110.0, 130.0, 40.0, 200.0)
    model = of.FilmModel.from_parameters(rig.damper)
    l2 = rig.rotor.l2
    vd = c.q_dot[:, 0] + l2 * c.q_dot[:, 3], c.q_dot[:, 1] - l2 * c.q_dot[:, 2]
    picks = np.linspace(1, c.t.size - 1, 5).astype(int)
    assert np.abs(c.film_vd).max() > 1e-6   # m/s: the holes carry a flow that matters
    for k in picks:
        journal = (c.journal[k, 0], c.journal[k, 1], vd[0][k], vd[1][k])
        _, q, _ = _independent(rig.damper, model, journal, tuple(c.ring[k]))
        assert c.film_vd[k] == pytest.approx(q, rel=1e-6, abs=1e-12)
    given = rig.replace(**{"damper.seepage": "given", "damper.seepage_velocity": 2.5e-3})
    assert set(ig.run_up(given, 110.0, 112.0, 40.0, 200.0).film_vd.tolist()) == {2.5e-3}
    sfd = load_parameters().replace(**{"damper.type": "sfd", "damper.seepage_velocity": 2.5e-3})
    assert set(ig.run_up(sfd, 110.0, 112.0, 40.0, 200.0).film_vd.tolist()) == {0.0}
