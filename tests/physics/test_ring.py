"""The dynamic ring (damper.ring_state = dynamic): the massless ring's balance against an
independent solve of two films in series, the identical-films symmetry, the locked ring, the
boss stiffness formula and the parameter checks."""
import math

import numpy as np
import pytest
import scipy.optimize

from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics import oil_film as of
from ersfd_rig.physics import ring
from ersfd_rig.physics.parameters import ParameterError, load_parameters
from ersfd_rig.physics.ring_states import SUSPENSION
from ring_films import RingLayer, assert_settles_on  # noqa: E402  (tests/ is on sys.path)

DYNAMIC = load_parameters().replace(**{"damper.ring_state": "dynamic"})


def _series_by_root(model, journal, ring_xy):
    """The ring velocity w that balances the two films, by scipy's root finder on
    F_in(u_j - u_r, v_j - w) = F_out(u_r, w), and the inner film's force on the journal."""
    inner, outer = RingLayer(model, model.inner_clearance), RingLayer(model, model.outer_clearance)
    xd, yd, vx, vy = journal
    xr, yr = ring_xy

    def balance(w):
        fi = inner.force(xd - xr, yd - yr, vx - w[0], vy - w[1])
        fo = outer.force(xr, yr, w[0], w[1])
        return [fi[0] - fo[0], fi[1] - fo[1]]

    scale = 1e-2 * math.hypot(vx, vy)   # m/s: the ring moves much slower than the journal
    sol = scipy.optimize.root(lambda w: np.array(balance(w * scale)), x0=[0.0, 0.0], method="lm",
                              options=dict(xtol=1e-15, ftol=1e-15))
    w = sol.x * scale
    assert np.abs(balance(w)).max() < 1e-9, sol.message
    fi = inner.force(xd - xr, yd - yr, vx - w[0], vy - w[1])
    return w, fi[0], fi[1]


@pytest.mark.parametrize("case", [
    # journal (x, y, vx, vy) [m, m/s], ring centre (x, y) [m]: forward and backward whirl, radial
    # squeeze, suspension, inner bosses bearing (e3 > c_in = 2.5e-4 m), outer (e2 > c_out = 5e-5 m), both
    ((1.0e-4, 0.5e-4, -0.006, 0.012), (1.0e-6, 0.3e-6)),
    ((-0.8e-4, 1.2e-4, 0.010, 0.004), (-2.0e-5, 1.0e-5)),
    ((1.5e-4, -0.5e-4, 0.002, -0.001), (0.5e-6, -2.0e-5)),
    ((2.6e-4, 0.0, 0.003, -0.02), (3.0e-6, 1.0e-6)),
    ((1.0e-4, 0.0, 0.003, 0.02), (5.5e-5, 1.0e-6)),
    ((3.1e-4, 0.0, 0.003, 0.02), (5.2e-5, 1.0e-6)),
])
def test_massless_ring_equals_two_films_in_series_solved_independently(case):
    thick = DYNAMIC.replace(**{"damper.ring_thickness": 0.5e-3})
    model = of.FilmModel.from_parameters(thick.damper)
    journal, centre = case
    w, fx, fy = _series_by_root(model, journal, centre)
    out = ring.ring_xy(model.vector, *journal, *centre)
    e3 = math.hypot(journal[0] - centre[0], journal[1] - centre[1])
    e2 = math.hypot(*centre)
    inner, outer = e3 > model.inner_clearance, e2 > model.outer_clearance
    assert out[5] == (3 if inner and outer else 1 if inner else 2 if outer else 0)
    assert out[10] == pytest.approx(w[0], rel=1e-8, abs=1e-12)
    assert out[11] == pytest.approx(w[1], rel=1e-8, abs=1e-12)
    assert out[0] == pytest.approx(fx, rel=1e-8) and out[1] == pytest.approx(fy, rel=1e-8)


def test_identical_films_keep_the_ring_midway():
    """c = 2 h00: c_in = c_out, so the massless ring sits halfway between journal and housing
    through a run-up from rest (its centre starts at the housing's, the journal's too)."""
    rig = DYNAMIC.replace(**{"damper.clearance": 1.0e-4, "damper.viscosity": 3.0e-4, "unbalance.delta": 4.0e-3})
    c = ig.Simulation(rig, start="rest", omega0=100.0).advance(0.5, 130.0, 60.0, 2000.0)
    u = ig.station_displacement(c.q, rig.station_z("damper"))
    assert np.abs(u).max() > 0.3 * rig.damper.clearance
    np.testing.assert_allclose(c.ring, 0.5 * u, rtol=0, atol=1e-6 * rig.damper.clearance)


def test_ring_locked_to_the_housing_equals_the_sfd_of_the_inner_clearance():
    """A boss height of 0.1 um locks the ring: its outer film (clearance 2 h00) damps (c / 2 h00)^3
    = 3e9 times more than the inner one. The journal then squeezes the inner film alone, of
    clearance c_in + h00 = c: the plain SFD of that clearance (a different code path)."""
    locked = {"damper.boss_height": 1.0e-7, "unbalance.delta": 1.0e-2}
    dyn = ig.run_up(DYNAMIC.replace(**locked), 100.0, 150.0, 50.0, 1000.0)
    ref = ig.run_up(load_parameters().replace(**locked, **{"damper.type": "sfd"}), 100.0, 150.0, 50.0, 1000.0)
    scale = np.abs(ref.q[:, :2]).max()
    assert scale > 0.3 * 3.0e-4
    np.testing.assert_allclose(dyn.q[:, :2], ref.q[:, :2], rtol=0, atol=2e-4 * scale)
    assert np.abs(dyn.ring).max() < 2e-3 * scale


def test_boss_stiffness_is_the_fixed_fixed_beam_formula():
    d = DYNAMIC.damper
    span = 2 * math.pi * d.radius / d.boss_count
    assert of.FilmModel.from_parameters(d).boss_stiffness == pytest.approx(
        192 * d.ring_modulus * d.length * d.ring_thickness ** 3 / 12 / span ** 3, rel=1e-14)


@pytest.mark.parametrize("override, words", [
    ({"damper.boss_height": 0.0}, "damper.boss_height = 0 m"),
    ({"damper.boss_height": 4e-4}, "damper.boss_height = 0.0004 m"),
    ({"damper.viscosity": 0.0}, "damper.viscosity = 0 Pa s"),
    ({"damper.ring_thickness": 0.0}, "damper.ring_thickness = 0 m"),
])
def test_dynamic_ring_needs_two_films_and_a_ring(override, words):
    with pytest.raises(ParameterError, match=words):
        of.FilmModel.from_parameters(DYNAMIC.replace(**override).damper)


def test_film_force_refuses_the_dynamic_ring():
    with pytest.raises(ParameterError, match="dynamic"):
        of.film_force(of.FilmModel.from_parameters(DYNAMIC.damper), 1e-4, 0.0, 0.0, 0.01)


def test_older_rig_files_without_the_ring_keys_load_with_their_defaults():
    data = load_parameters().to_dict()
    del data["damper"]["boss_count"], data["damper"]["ring_modulus"]
    p = load_parameters(data)
    assert (p.damper.boss_count, p.damper.ring_modulus) == (12, 2.1e11)


def _rotor(over=None):
    from ersfd_rig.physics.rotor import RotorModel

    return RotorModel.from_parameters(DYNAMIC.replace(**(over or {})))


@pytest.mark.parametrize("over, w", [({}, 115.0),
                                     ({"damper.clearance": 1.0e-4, "damper.viscosity": 3.0e-4,
                                       "unbalance.delta": 4.0e-3}, 115.0),
                                     ({"unbalance.delta": 2.0e-2}, 125.0)])
def test_time_domain_settles_on_the_rings_harmonic_balance(over, w):
    """At constant speed the integrated rig (rotor and ring) settles on the ring's steady circular
    orbit within 1 % (journal and ring radii), and that orbit is a fixed point of the integrator's
    own right-hand side in the rotating frame; the last case has both boss rows bearing."""
    from ersfd_rig.physics import steady_state as ss

    rotor = _rotor(over)
    orbits = [o for o in ss.harmonic_balance(rotor, w).orbits if o.stable]
    assert len(orbits) == 1
    o = orbits[0]
    fixed = ss.ring_rotating_rhs(rotor, w)(ss.ring_orbit_state(rotor, o.q, o.ring))
    assert np.abs(fixed[4:8]).max() < 1e-9 * w * w * o.e and np.abs(fixed[8:]).max() < 1e-9 * w * o.e
    assert_settles_on(rotor.params, rotor, o, w, rel=1e-2)


def test_run_up_leaves_suspension_where_the_orbit_reaches_the_boss_gap_and_returns():
    """A slow run-up (1 rad/s^2) with an unbalance whose orbit crosses the boss gaps near w1: the
    state leaves suspension within 1 rad/s of the speed where the tracked steady orbit first
    bears on the bosses, and returns to suspension after the critical speed, within 1.5 rad/s of
    where it comes off them (the ramp lags the steady state: 3.1 rad/s at 5 rad/s^2, 1.7 at 2)."""
    from ersfd_rig.physics import steady_state as ss
    from ersfd_rig.physics.linear import first_critical_speed

    rotor = _rotor({"unbalance.delta": 2.0e-2})
    speeds = np.arange(114.0, 136.01, 0.5)
    curve = ss.harmonic_balance_curve(rotor, speeds, stability=False)   # one orbit per speed here
    bearing = np.array([min(s.orbits, key=lambda o: abs(o.e - e)).state != SUSPENSION
                        for s, e in zip(curve.solutions, curve.run_up.e)])
    on, off = speeds[np.argmax(bearing)], speeds[len(bearing) - np.argmax(bearing[::-1])]
    c = ig.run_up(rotor.params, 112.0, 136.0, 1.0, 100.0)
    moving = c.film_state != SUSPENSION
    t_on, t_off = c.omega[np.argmax(moving)], c.omega[len(moving) - np.argmax(moving[::-1])]
    assert bearing.any() and moving.any()
    assert abs(t_on - on) < 1.0
    assert t_off > first_critical_speed(rotor) and abs(t_off - off) < 1.5
    assert not moving[c.omega > t_off + 1.0].any()


def test_energy_balance_over_a_steady_orbit():
    """Unbalance power = support dissipation + the power the two films dissipate (inner on the
    journal's motion relative to the ring, outer on the ring's), to 1e-3 on a steady orbit; each
    film's force from its own single-film model with the ring velocity from the samples."""
    rig = DYNAMIC.replace(**{"damper.clearance": 1.0e-4, "damper.viscosity": 3.0e-4, "unbalance.delta": 4.0e-3})
    w = 115.0
    sim = ig.Simulation(rig, start="orbit", omega0=w)
    sim.advance(6.0, w, 0.0, 500.0)
    fs = 20000.0
    c = sim.advance(2 * math.pi / w * 4, w, 0.0, fs)
    from ersfd_rig.physics.rotor import RotorModel

    rotor = RotorModel.from_parameters(rig)
    d = rig.unbalance.delta
    fu = d * w * w * np.stack([np.cos(c.phi + rig.unbalance.phase), np.sin(c.phi + rig.unbalance.phase)], axis=1)
    p_unbalance = np.mean(np.sum(fu * c.q_dot[:, :2], axis=1))
    p_supports = sum(ci * np.mean(np.sum(ig.station_displacement(c.q_dot, z) ** 2, axis=1))
                     for ci, z in zip(rotor.support_damping, rotor.support_z))
    model = of.FilmModel.from_parameters(rig.damper)
    inner, outer = RingLayer(model, model.inner_clearance), RingLayer(model, model.outer_clearance)
    u = ig.station_displacement(c.q, rotor.damper_z)
    v = ig.station_displacement(c.q_dot, rotor.damper_z)
    wr = np.gradient(c.ring, 1.0 / fs, axis=0, edge_order=2)
    p_films = []
    for k in range(2, c.t.size - 2):
        rel = v[k] - wr[k]
        fi = inner.force(*(u[k] - c.ring[k]), *rel)
        fo = outer.force(*c.ring[k], *wr[k])
        p_films.append(fi[0] * rel[0] + fi[1] * rel[1] + fo[0] * wr[k, 0] + fo[1] * wr[k, 1])
    assert p_unbalance > 0
    assert np.mean(p_films) == pytest.approx(p_unbalance - p_supports, rel=1e-3)


def test_a_batch_mixing_reduced_and_dynamic_rigs_equals_their_single_runs():
    """State lengths 8 and 10 side by side: each row steps exactly as it does alone."""
    reduced = load_parameters()
    batch = ig.BatchSimulation([reduced, DYNAMIC], start="orbit", omega0=110.0).advance(0.5, 130.0, 10.0, 1000.0)
    for row, rig in enumerate((reduced, DYNAMIC)):
        alone = ig.Simulation(rig, start="orbit", omega0=110.0).advance(0.5, 130.0, 10.0, 1000.0)
        assert np.array_equal(batch.q[row], alone.q) and np.array_equal(batch.ring[row], alone.ring)
    assert not batch.ring[0].any() and batch.ring[1].any()


@pytest.mark.parametrize("inner, outer, name", [(False, False, "suspension"), (True, False, "inner_bosses"),
                                                (False, True, "outer_bosses"), (True, True, "both_bosses")])
def test_contact_state_of_the_boss_flags_is_the_named_state(inner, outer, name):
    from ersfd_rig.physics.ring_states import CONTACT_STATES, contact_state

    assert CONTACT_STATES[contact_state(inner, outer)] == name
