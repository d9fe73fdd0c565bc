"""Time integration: convergence order, linear steady state, chunking, contact, divergence, inputs."""

import numpy as np
import pytest
import scipy.linalg

from ersfd_rig.physics import _integrator_kernels as kn
from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics.parameters import ParameterError, load_parameters
from ersfd_rig.physics.rotor import RotorModel

BASE = load_parameters()
FILM_OFF = BASE.replace(**{"damper.viscosity": 0.0})
W = 100.0  # rad/s, constant speed of the linear checks


def steady_linear(params, w):
    """Complex amplitude Q of the steady unbalance response: (K - w^2 M + i w (C + w G)) Q = F."""
    r = RotorModel.from_parameters(params)
    Z = r.K - w ** 2 * r.M + 1j * w * (r.C + w * r.G)
    F = params.unbalance.delta * w ** 2 * np.exp(1j * params.unbalance.phase) * np.array([1, -1j, 0, 0])
    return np.linalg.solve(Z, F), r


def exact_linear(params, w, t):
    """Exact state (len(t), 8) from rest at constant speed w: steady part plus the free decay."""
    Q, r = steady_linear(params, w)
    Minv = np.linalg.inv(r.M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ r.K, -Minv @ (r.C + w * r.G)]])
    yp = lambda tt: np.concatenate([(Q * np.exp(1j * w * tt)).real, (1j * w * Q * np.exp(1j * w * tt)).real])
    return np.array([yp(tt) + scipy.linalg.expm(A * tt) @ (-yp(0.0)) for tt in t])


def test_fixed_step_dormand_prince_is_fifth_order():
    rp, _, film = ig.rig_vector(FILM_OFF)
    fp = film.vector
    pr = ig.SpeedProfile.make(0.0, W, 0.0, W, 0.0)
    t_end = 0.2
    ref = exact_linear(FILM_OFF, W, [t_end])[0]
    errors = []
    for h in (2e-3, 1e-3, 5e-4):
        y, f, K, ynew = np.zeros(8), np.zeros(8), np.zeros((7, 8)), np.zeros(8)
        t = 0.0
        for _ in range(int(round(t_end / h))):
            kn.rhs(rp, fp, pr, 0, t, y, f)
            kn._step(rp, fp, pr, 0, t, y, f, h, K, ynew)
            y[:] = ynew
            t += h
        errors.append(np.linalg.norm((y - ref)[:4]) / np.linalg.norm(ref[:4]))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 4.6) & (orders < 5.6)), (errors, orders)


def test_adaptive_error_falls_with_the_tolerance():
    t = np.arange(1, 2001) / 10000.0
    ref = exact_linear(FILM_OFF, W, t[::200])
    errs = []
    for rtol in (1e-7, 1e-8, 1e-9, 1e-10):   # (looser: the step is set by stability, not error)
        sim = ig.Simulation(FILM_OFF, omega0=W, rtol=rtol)
        c = sim.advance(0.2, W, 0.0, 10000)
        got = np.concatenate([c.q, c.q_dot], axis=1)[::200]
        errs.append(np.max(np.abs(got - ref)[:, :2]) / np.max(np.abs(ref[:, :2])))
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 4) & (ratios < 30)), errs  # tolerance proportionality: ~10x a decade
    assert errs[-1] < 1e-8


def test_film_off_steady_unbalance_response_matches_closed_form():
    Q, rotor = steady_linear(FILM_OFF, W)
    sim = ig.Simulation(FILM_OFF, omega0=W, rtol=1e-9)
    sim.advance(12.0, W, 0.0, 100.0)           # transients decay (first mode: zeta = 0.02)
    c = sim.advance(0.2, W, 0.0, 5000.0)
    expect = (Q[None, :] * np.exp(1j * W * c.t)[:, None]).real
    assert np.max(np.abs(c.q - expect)) <= 1e-6 * np.max(np.abs(expect))
    np.testing.assert_allclose(c.phi, W * c.t, rtol=1e-14)
    np.testing.assert_array_equal(c.omega, W)
    # the linear-orbit start is that same orbit
    q0, _ = ig.linear_orbit(FILM_OFF, W)
    np.testing.assert_allclose(q0, Q.real, rtol=1e-12)
    # support reactions are k_i u + c_i u' at each support
    z1 = rotor.support_z[0]
    u1 = ig.station_displacement(c.q, z1)
    v1 = ig.station_displacement(c.q_dot, z1)
    np.testing.assert_allclose(c.support_force[:, 0], rotor.support_stiffness[0] * u1
                               + rotor.support_damping[0] * v1, rtol=1e-9, atol=1e-9)


def test_chunked_equals_one_shot():
    kw = dict(omega0=0.5 * 122.914, start="orbit")
    one = ig.Simulation(BASE, **kw).advance(0.6, 180.0, 80.0, 5000)
    sim = ig.Simulation(BASE, **kw)
    parts = [sim.advance(0.15, 180.0, 80.0, 5000) for _ in range(4)]
    for name in ("t", "q", "q_dot", "phi", "omega", "film_fx", "film_eps"):
        joined = np.concatenate([getattr(p, name) for p in parts])
        np.testing.assert_allclose(joined, getattr(one, name), rtol=1e-13, atol=0.0, err_msg=name)
    assert sum(p.steps for p in parts) == one.steps
    # a new command at a chunk boundary continues from the exact state there: the same as a
    # fresh run started from that state
    q_b, qd_b = sim.state
    w_b, _, phi_b = sim.speed
    hold = sim.advance(0.05, 0.0, 0.0, 5000)
    assert np.all(hold.omega == w_b) and np.all(hold.alpha == 0.0)
    fresh = ig.Simulation(BASE, start=(q_b, qd_b), omega0=w_b, phi0=phi_b, t0=sim.time - 0.05)
    ref = fresh.advance(0.05, 0.0, 0.0, 5000)
    np.testing.assert_allclose(hold.q, ref.q, rtol=0, atol=1e-5 * np.max(np.abs(ref.q)))


def test_speed_ramp_lands_on_target_and_holds():
    sim = ig.Simulation(BASE, omega0=60.0)
    c = sim.advance(1.0, 100.0, 50.0, 1000)
    reach = 40.0 / 50.0
    before, after = c.t < reach - 1e-9, c.t > reach + 1e-9
    np.testing.assert_allclose(c.omega[before], 60.0 + 50.0 * c.t[before], rtol=1e-14)
    np.testing.assert_allclose(c.omega[after], 100.0)
    assert np.all(c.alpha[before] == 50.0) and np.all(c.alpha[after] == 0.0)
    phi_reach = 60.0 * reach + 0.5 * 50.0 * reach ** 2
    np.testing.assert_allclose(c.phi[after], phi_reach + 100.0 * (c.t[after] - reach), rtol=1e-13)


def test_rub_gives_contact_events_not_nan():
    heavy = BASE.replace(**{"unbalance.delta": 10.0})
    sim = ig.Simulation(heavy, omega0=150.0)
    c = sim.advance(0.1, 150.0, 0.0, 20000)
    arrays = [c.q, c.q_dot, c.film_fx, c.film_fy, c.film_fr, c.film_eps, c.support_force]
    assert all(np.all(np.isfinite(a)) for a in arrays)
    assert c.contact.any() and c.contact_events >= 1
    assert c.film_eps.max() > 1.0
    assert np.all(c.film_state[c.contact] == 3)


def test_runaway_raises_divergence_error_with_time_and_reason():
    soft = BASE.replace(**{"unbalance.delta": 10.0, "damper.viscosity": 0.0, "damper.contact_stiffness": 1.0})
    sim = ig.Simulation(soft, omega0=150.0)
    with pytest.raises(ig.DivergenceError, match="eccentricity") as info:
        sim.advance(0.5, 150.0, 0.0, 1000)
    assert 0.0 < info.value.time < 0.5


def test_batch_matches_single_rigs():
    rigs = [BASE.replace(**{"damper.clearance": c}) for c in (2.5e-4, 3.0e-4, 3.5e-4)]
    batch = ig.simulate_batch(rigs, 0.3, 150.0, 100.0, 2000, omega0=100.0, start="orbit")
    assert batch.q.shape == (3, 600, 4) and batch.stations.shape == (3, 600, 1, 2)
    for r, p in enumerate(rigs):
        single = ig.Simulation(p, omega0=100.0, start="orbit").advance(0.3, 150.0, 100.0, 2000)
        np.testing.assert_allclose(batch.q[r], single.q, rtol=1e-9, atol=1e-15)
    assert not np.allclose(batch.q[0], batch.q[2])


def test_rolling_element_supports_match_linear_for_small_motion():
    small = BASE.replace(**{"unbalance.delta": 1e-5, "damper.viscosity": 0.0})
    rolling = small.replace(**{"supports.model": "rolling_element"})
    lin = ig.Simulation(small, omega0=W, start="orbit").advance(0.5, W, 0.0, 2000)
    rol = ig.Simulation(rolling, omega0=W, start="orbit").advance(0.5, W, 0.0, 2000)
    amp = np.max(np.abs(lin.q[:, 0]))
    assert np.max(np.abs(rol.q[:, 0] - lin.q[:, 0])) < 0.02 * amp
    assert np.all(np.isfinite(rol.support_force))


@pytest.mark.parametrize("kwargs, match", [
    (dict(sample_rate=60000), "sample_rate"),
    (dict(sample_rate=0), "sample_rate"),
    (dict(acceleration=-1.0), "acceleration"),
    (dict(target_speed=float("nan")), "target_speed"),
    (dict(duration=0.0), "duration"),
    (dict(duration=1e-6), "shorter than one sample"),
    (dict(stations=("nowhere",)), "stations"),
])
def test_invalid_commands_fail_loudly(kwargs, match):
    sim = ig.Simulation(BASE)
    args = dict(duration=0.01, target_speed=100.0, acceleration=10.0, sample_rate=1000)
    args.update(kwargs)
    with pytest.raises(ParameterError, match=match):
        sim.advance(**args)


def test_invalid_construction_fails_loudly():
    with pytest.raises(ParameterError, match="start"):
        ig.Simulation(BASE, start="spinning")
    with pytest.raises(ParameterError, match="rtol"):
        ig.Simulation(BASE, rtol=0.5)
    with pytest.raises(ParameterError, match="omega0"):
        ig.Simulation(BASE, omega0=-1.0)
    with pytest.raises(ParameterError, match="RigParameters"):
        ig.Simulation({"rotor": {}})
    with pytest.raises(ParameterError, match="alpha"):
        ig.run_up(BASE, 60.0, 180.0, 0.0, 1000)


def one_x_per_revolution(chunk):
    """1X amplitude [m] of the damper orbit per whole revolution and the mean speed there."""
    z = chunk.stations[:, 0, 0] + 1j * chunk.stations[:, 0, 1]
    rev = np.floor(chunk.phi / (2 * np.pi)).astype(int)
    demod = z * np.exp(-1j * chunk.phi)
    ids = np.unique(rev)[1:-1]
    amp = np.array([abs(demod[rev == r].mean()) for r in ids])
    speed = np.array([chunk.omega[rev == r].mean() for r in ids])
    return speed, amp


def test_slow_run_up_peak_matches_the_steady_state_curve():
    from ersfd_rig.physics import steady_state
    w1 = 122.914
    rotor = RotorModel.from_parameters(BASE)
    curve = steady_state.harmonic_balance_curve(rotor, np.linspace(0.8 * w1, 1.3 * w1, 201), stability=False)
    peak = curve.peak()
    slow = ig.run_up(BASE, 0.8 * w1, 1.3 * w1, 0.5, 2000, stations=("damper",))
    speed, amp = one_x_per_revolution(slow)
    assert amp.max() == pytest.approx(peak["e"], rel=0.01)
    assert speed[amp.argmax()] == pytest.approx(peak["omega"], rel=0.01)
    # a faster ramp lowers and delays the 1X peak (model.md: quantified, not hidden)
    fast = ig.run_up(BASE, 0.8 * w1, 1.3 * w1, 4.0, 2000, stations=("damper",))
    f_speed, f_amp = one_x_per_revolution(fast)
    assert f_amp.max() < amp.max() and f_speed[f_amp.argmax()] > speed[amp.argmax()]


def test_all_stations_at_once_equal_the_one_station_formula():
    """station_displacements (the chunk's stations) vs station_displacement per station, exactly;
    x = x_c + z theta_y, y = y_c - z theta_x at each z (model.md)."""
    from ersfd_rig.physics.integrator import station_displacement, station_displacements

    q = np.random.default_rng(7).standard_normal((3, 40, 4))
    zs = (0.25, 0.0, -0.4)
    out = station_displacements(q, zs)
    assert out.shape == (3, 40, 3, 2)
    for s, z in enumerate(zs):
        np.testing.assert_array_equal(out[..., s, :], station_displacement(q, z))
    np.testing.assert_array_equal(out[..., 0, 0], q[..., 0] + 0.25 * q[..., 3])
    assert station_displacements(q, ()).shape == (3, 40, 0, 2)


def test_chunk_carries_eccentricity_whirl_rate_and_rub_force():
    """film_e, film_whirl and film_rub_force against the damper-station kinematics of the samples
    (e = |(x_d, y_d)|, phidot = (x_d y_d' - y_d x_d') / e^2) and the rub law k (e - c_s) beyond c_s."""
    heavy = BASE.replace(**{"unbalance.delta": 10.0})
    c = ig.Simulation(heavy, omega0=150.0).advance(0.05, 150.0, 0.0, 20000)
    l2 = heavy.station_z("damper")
    u = ig.station_displacement(c.q, l2)
    v = ig.station_displacement(c.q_dot, l2)
    e = np.hypot(u[:, 0], u[:, 1])
    np.testing.assert_allclose(c.film_e, e, rtol=1e-14)
    np.testing.assert_allclose(c.film_whirl, (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / e ** 2, rtol=1e-12)
    clearance = heavy.damper.clearance
    expected = np.where(e > clearance, heavy.damper.contact_stiffness * (e - clearance), 0.0)
    assert c.contact.any() and not c.contact.all()
    np.testing.assert_allclose(c.film_rub_force, expected, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(c.film_eps, e / clearance, rtol=1e-14)
