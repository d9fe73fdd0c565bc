"""The steady-state curve: film-off limit, nonlinear residual, stability versus time domain, jumps,
rub, and the single-mode averaging curve beside the harmonic balance."""
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ersfd_rig.commands.common import _jsonable
from ersfd_rig.physics import linear, steady_state as ss
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel

W1 = 122.914  # rad/s, model.md

# A rig with a jump region: Table 1 with a larger unbalance and lighter support damping.
JUMP_RIG = {"unbalance.delta": 0.01, "supports.zeta1": 0.005}


def _rig(overrides=None):
    rotor = RotorModel.from_parameters(load_parameters(None, overrides))
    return rotor, ss.default_film(rotor)


def _closed_form(rotor, w, z):
    """Forward complex amplitude at station z from the real 4x4 harmonic system (no film)."""
    d, phase = rotor.params.unbalance.delta, rotor.params.unbalance.phase
    D = rotor.K - w * w * rotor.M + 1j * w * (rotor.C + w * rotor.G)
    F = d * w * w * np.exp(1j * phase) * np.array([1.0, -1j, 0.0, 0.0])  # Fx = cos, Fy = sin
    ux, uy = rotor.station_matrix(z) @ np.linalg.solve(D, F)
    return (ux + 1j * uy) / 2


@pytest.mark.parametrize("w", [0.6 * W1, 0.98 * W1, W1, 1.03 * W1, 1.4 * W1])
def test_film_off_equals_the_linear_solution(w):
    rotor, film = _rig({"damper.viscosity": 0.0, "unbalance.phase": 0.7})
    sol = ss.harmonic_balance(rotor, w, film)
    assert len(sol.orbits) == 1
    o = sol.orbits[0]
    ud = _closed_form(rotor, w, rotor.damper_z)
    assert o.e == pytest.approx(abs(ud), rel=1e-6)
    assert o.disk_amplitude == pytest.approx(abs(_closed_form(rotor, w, 0.0)), rel=1e-6)
    assert o.station_amplitudes["support3"] == pytest.approx(abs(_closed_form(rotor, w, -0.62)), rel=1e-6)
    assert np.exp(-1j * o.phase_lag) == pytest.approx(ud / abs(ud) * np.exp(-0.7j), rel=1e-6)
    assert o.fr == 0.0 and o.ft == 0.0 and not o.contact and o.stable


def test_rotating_frame_eigenvalues_match_the_linear_ones_without_film():
    rotor, film = _rig({"damper.viscosity": 0.0})
    w = 1.2 * W1
    o = ss.harmonic_balance(rotor, w, film).orbits[0]
    rot = ss.rotating_eigenvalues(rotor, film, w, ss.orbit_state(rotor, o.q))
    lab = np.linalg.eigvals(linear.state_matrix(rotor, w))
    # a frame rotation shifts the whirl frequencies by -+w but keeps every growth rate
    assert np.sort(rot.real) == pytest.approx(np.sort(lab.real), rel=1e-5)
    assert o.max_growth_rate == pytest.approx(lab.real.max(), rel=1e-5)


@pytest.fixture(scope="module")
def jump():
    rotor, film = _rig(JUMP_RIG)
    return rotor, film, ss.harmonic_balance(rotor, 1.05 * W1, film)


def test_jump_region_has_three_roots_with_the_middle_unstable(jump):
    rotor, film, sol = jump
    eps = [o.eps for o in sol.orbits]
    assert len(eps) == 3, eps
    assert [o.stable for o in sol.orbits] == [True, False, True]
    assert eps[0] < 0.6 < eps[1] < eps[2] < 1.0


def test_every_root_satisfies_the_nonlinear_8_state_equations(jump):
    rotor, film, sol = jump
    w = sol.omega
    J4 = np.kron(np.eye(2), np.array([[0.0, -1.0], [1.0, 0.0]]))
    rhs = ss.lab_rhs(rotor, film, w)
    for o in sol.orbits:
        q0 = ss.orbit_state(rotor, o.q)[:4]
        # the lab-frame circular orbit q(t) = R(w t) q0: q' = w J q0, q'' = -w^2 q0
        s = rhs(0.0, np.concatenate([q0, w * J4 @ q0]))
        assert np.abs(s[4:] + w * w * q0).max() < 1e-8 * w * w * np.abs(q0).max()
        # eccentricity and film forces of the record agree with the film at that state
        xd, yd = rotor.damper_matrix @ q0
        assert np.hypot(xd, yd) == pytest.approx(o.e, rel=1e-9)
        f = film(xd, yd, *(rotor.damper_matrix @ (w * J4 @ q0)))
        assert np.hypot(float(f.fx), float(f.fy)) == pytest.approx(np.hypot(o.fr, o.ft), rel=1e-9)


def test_stability_agrees_with_a_time_domain_run(jump):
    """Lab-frame solve_ivp from a 0.2 % perturbed orbit: stable roots return, the unstable diverges."""
    rotor, film, sol = jump
    w = sol.omega
    J4 = np.kron(np.eye(2), np.array([[0.0, -1.0], [1.0, 0.0]]))
    rhs = ss.lab_rhs(rotor, film, w)
    for o in sol.orbits:
        q0 = ss.orbit_state(rotor, o.q)[:4]
        start = np.concatenate([1.002 * q0, w * J4 @ q0])
        t_end = 4.0 if o.stable else 3.0
        t_eval = np.linspace(t_end - 2 * np.pi / w, t_end, 9)
        run = solve_ivp(rhs, (0.0, t_end), start, method="LSODA", rtol=1e-8, atol=1e-12, t_eval=t_eval)
        assert run.status == 0
        # deviation from the ideal orbit R(w t) q0, over the last revolution
        dev = []
        for t, y in zip(run.t, run.y.T):
            c, s = np.cos(w * t), np.sin(w * t)
            R = np.kron(np.eye(2), np.array([[c, -s], [s, c]]))
            dev.append(np.linalg.norm(y[:4] - R @ q0))
        ratio = max(dev) / (0.002 * np.linalg.norm(q0))
        if o.stable:
            assert ratio < 0.7, (o.eps, ratio)
        else:
            assert ratio > 5.0, (o.eps, ratio)


def test_run_up_and_run_down_jump_at_different_speeds():
    rotor, film = _rig(JUMP_RIG)
    curve = ss.harmonic_balance_curve(rotor, np.linspace(0.9 * W1, 1.2 * W1, 61), film, stability=True)
    up, down = curve.run_up.jumps, curve.run_down.jumps
    assert len(up) == 1 and len(down) == 1
    assert up[0].e_to < up[0].e_from and down[0].e_to > down[0].e_from   # jump down / jump up
    assert down[0].omega_to < up[0].omega_from                          # hysteresis
    multi = [s.omega for s in curve.solutions if len(s.orbits) == 3]
    assert multi and down[0].omega_from <= min(multi) + 1e-9 and up[0].omega_from >= max(multi) - 1e-9
    json.dumps(_jsonable(curve), allow_nan=False)


def test_rub_region_gives_finite_contact_orbits():
    # no film and an unbalance whose linear response (~6e-4 m) exceeds c: the rub force holds it
    rotor, film = _rig({"unbalance.delta": 0.02, "damper.viscosity": 0.0})
    sol = ss.harmonic_balance(rotor, W1, film)
    assert sol.orbits and all(o.contact and o.eps > 1.0 for o in sol.orbits)
    values = [v for o in sol.orbits for v in (o.e, o.fr, o.ft, o.disk_amplitude, o.max_growth_rate)]
    assert np.all(np.isfinite(values))
    assert sol.orbits[0].eps < 1.01   # 1e9 N/m rub stiffness: a shallow penetration


def test_single_mode_averaging_against_harmonic_balance_near_the_peak():
    """Near w1 the first forward mode carries the response, so the averaging curve comes close.

    Measured with the shipped film: Table 1, run-up peak eps 0.3270 (harmonic balance) vs 0.3282
    (averaging), +0.34 %; over 0.5-1.5 w1 at most 0.67 % apart (at 1.5 w1, where the conical mode's
    share grows). Jump rig (JUMP_RIG): peaks 0.9186 vs 0.9076 (-1.2 %), run-up jump one 0.005 w1
    grid step later in the averaging curve. The tolerances below are about twice those.
    """
    rotor, film = _rig()
    speeds = np.linspace(0.8 * W1, 1.2 * W1, 81)
    hb = ss.harmonic_balance_curve(rotor, speeds, film, stability=False)
    av = ss.single_mode_curve(rotor, speeds, film)
    p_hb, p_av = hb.peak(), av.peak()
    assert p_av["eps"] == pytest.approx(p_hb["eps"], rel=0.01)
    assert abs(p_av["omega"] - p_hb["omega"]) <= speeds[1] - speeds[0] + 1e-9
    mode = ss.first_forward_mode(rotor)
    assert mode.frequency == pytest.approx(W1, abs=5e-4)   # modal w_n = w1 (eq. 24)

    rotor, film = _rig(JUMP_RIG)
    speeds = np.linspace(1.0 * W1, 1.1 * W1, 21)
    hb = ss.harmonic_balance_curve(rotor, speeds, film, stability=False)
    av = ss.single_mode_curve(rotor, speeds, film)
    assert av.peak()["eps"] == pytest.approx(hb.peak()["eps"], rel=0.025)
    (j_hb,), (j_av,) = hb.run_up.jumps, av.run_up.jumps
    assert abs(j_av.omega_from - j_hb.omega_from) <= 2 * (speeds[1] - speeds[0]) + 1e-9


def test_curve_command_json_and_bad_speeds(capsys):
    from ersfd_rig import cli

    assert cli.main(["curve", "--points", "5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["linear"]["w1"] == pytest.approx(W1, abs=5e-4)
    assert len(out["harmonic_balance"]["solutions"]) == 5
    assert cli.main(["curve", "--from", "200", "--to", "100"]) == 2
    assert "--to = 100 rad/s must exceed --from = 200 rad/s" in capsys.readouterr().err
    assert cli.main(["curve", "--points", "1"]) == 2
    assert cli.main(["curve", "--set", "damper.clearance=-1"]) == 2
    assert "damper.clearance = -1" in capsys.readouterr().err


@pytest.mark.parametrize("ring_state", ["reduced", "inner_bosses", "outer_bosses"])
def test_theory_eps_is_the_films_eps_at_the_same_orbit(ring_state):
    """eps means e over the squeezed clearance in the theory as in the film kernel: the film's own
    eps at each steady orbit's radius equals the orbit's eps (inner_bosses squeezes c_out = h00, so
    e / damper.clearance would be 6 times smaller for Table 1)."""
    from ersfd_rig.physics import oil_film

    rotor, film = _rig({"damper.ring_state": ring_state})
    w = 0.9 * W1
    orbits = ss.harmonic_balance(rotor, w, film, stability=False).orbits
    assert orbits
    model = oil_film.FilmModel.from_parameters(rotor.params.damper)
    for o in orbits:
        f = oil_film.film_force(model, o.e, 0.0, 0.0, o.e * w)
        assert o.eps == pytest.approx(float(f.eps), rel=1e-12)
    curve = ss.harmonic_balance_curve(rotor, [0.8 * W1, w], film, stability=False)
    peak = curve.peak()
    assert peak["eps"] == pytest.approx(float(oil_film.film_force(model, peak["e"], 0.0, 0.0, 0.0).eps), rel=1e-12)
    if ring_state == "inner_bosses":
        d = rotor.params.damper
        assert curve.squeezed_clearance == d.boss_height and curve.clearance == d.clearance
