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
from ersfd_rig.physics.ring_states import BOTH_BOSSES, SUSPENSION

DYNAMIC = load_parameters().replace(**{"damper.ring_state": "dynamic"})


def _single(model: of.FilmModel, clearance: float) -> of.FilmModel:
    """One film of the ring on its own: the dynamic model's film constants with one clearance,
    the boss row's stiffness as its contact stiffness."""
    return of.FilmModel(damper_type="ersfd", ring_state="both_bosses", a=model.a, squeezed_clearance=clearance,
                        inner_clearance=clearance, outer_clearance=0.0, seepage_velocity=model.seepage_velocity,
                        eps_max=model.eps_max, contact_stiffness=model.boss_stiffness, series=False,
                        state=BOTH_BOSSES)


def _series_by_root(model, journal, ring_xy):
    """The ring velocity w that balances the two films, by scipy's root finder on
    F_in(u_j - u_r, v_j - w) = F_out(u_r, w), and the inner film's force on the journal."""
    inner, outer = _single(model, model.inner_clearance), _single(model, model.outer_clearance)
    xd, yd, vx, vy = journal
    xr, yr = ring_xy

    def balance(w):
        fi = of.film_force(inner, xd - xr, yd - yr, vx - w[0], vy - w[1])
        fo = of.film_force(outer, xr, yr, w[0], w[1])
        return [float(fi.fx - fo.fx), float(fi.fy - fo.fy)]

    scale = 1e-2 * math.hypot(vx, vy)   # m/s: the ring moves much slower than the journal
    sol = scipy.optimize.root(lambda w: np.array(balance(w * scale)), x0=[0.0, 0.0], method="lm",
                              options=dict(xtol=1e-15, ftol=1e-15))
    w = sol.x * scale
    assert np.abs(balance(w)).max() < 1e-9, sol.message
    fi = of.film_force(inner, xd - xr, yd - yr, vx - w[0], vy - w[1])
    return w, float(fi.fx), float(fi.fy)


@pytest.mark.parametrize("case", [
    # journal (x, y, vx, vy) [m, m/s], ring centre (x, y) [m]: forward and backward whirl, radial squeeze
    ((1.0e-4, 0.5e-4, -0.006, 0.012), (1.0e-6, 0.3e-6)),
    ((-0.8e-4, 1.2e-4, 0.010, 0.004), (-2.0e-5, 1.0e-5)),
    ((1.5e-4, -0.5e-4, 0.002, -0.001), (0.5e-6, -2.0e-5)),
    ((2.0e-4, 0.0, 0.003, -0.02), (3.0e-5, 1.0e-5)),
])
def test_massless_ring_equals_two_films_in_series_solved_independently(case):
    thick = DYNAMIC.replace(**{"damper.ring_thickness": 0.5e-3})
    model = of.FilmModel.from_parameters(thick.damper)
    journal, centre = case
    w, fx, fy = _series_by_root(model, journal, centre)
    out = ring.ring_xy(model.vector, *journal, *centre)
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
    """An outer clearance of 1 um (boss height) locks the ring: its film's damping is (c_in/c_out)^3
    = 3e7 times the inner one's. The journal then squeezes the inner film alone, the forced
    outer_bosses state's single film of clearance c_in = c - h00 (a different code path)."""
    locked = {"damper.boss_height": 1.0e-6, "unbalance.delta": 1.0e-2}
    dyn = ig.run_up(DYNAMIC.replace(**locked), 100.0, 150.0, 50.0, 1000.0)
    ref = ig.run_up(load_parameters().replace(**locked, **{"damper.ring_state": "outer_bosses"}),
                    100.0, 150.0, 50.0, 1000.0)
    scale = np.abs(ref.q[:, :2]).max()
    assert scale > 0.3 * 3.0e-4
    np.testing.assert_allclose(dyn.q[:, :2], ref.q[:, :2], rtol=0, atol=2e-4 * scale)
    assert np.abs(dyn.ring).max() < 2e-3 * scale
    assert np.all(dyn.film_state == SUSPENSION)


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
