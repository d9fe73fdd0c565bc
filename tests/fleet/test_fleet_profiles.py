"""Operating profiles: ramps and holds by hand, the coast-down against an ODE solver."""
import math

import pytest
from scipy.integrate import solve_ivp

from ersfd_rig.fleet.profiles import CoastDown, Profile
from ersfd_rig.physics.parameters import ParameterError

COAST = CoastDown(inertia=30.0, friction=2.0, viscous=0.5)


def test_coast_down_matches_the_drag_ode():
    """J_p dw/dt = -(a + b w), integrated numerically (rtol 1e-10), against the closed form."""
    w0 = 170.0
    stop = COAST.stop_time(w0)
    sol = solve_ivp(lambda t, w: [-(COAST.friction + COAST.viscous * w[0]) / COAST.inertia], (0.0, stop),
                    [w0], rtol=1e-10, atol=1e-10, dense_output=True)
    for t in (0.0, 10.0, 60.0, 150.0, 0.99 * stop):
        assert COAST.speed(w0, t) == pytest.approx(sol.sol(t)[0], abs=1e-6)
    assert abs(sol.y[0, -1]) < 1e-6            # the ODE reaches 0 at t_stop
    assert COAST.speed(w0, stop + 10.0) == 0.0  # and stays at rest
    assert COAST.tau == 60.0


def test_profile_segments_follow_each_other():
    p = Profile([{"ramp": {"to": 170.0, "duration": 30.0}}, {"hold": {"duration": 60.0}},
                 {"change": {"to": 180.0, "duration": 10.0}}, {"trip": {}}], COAST)
    assert p.speed(0.0) == 0.0
    assert p.speed(15.0) == pytest.approx(85.0)
    assert p.speed(50.0) == 170.0
    assert p.speed(95.0) == pytest.approx(175.0)
    assert p.speed(100.0 + 60.0) == pytest.approx((180.0 + 4.0) * math.exp(-1.0) - 4.0)
    assert p.end == pytest.approx(100.0 + COAST.stop_time(180.0))
    assert p.speed(p.end + 100.0) == 0.0
    assert [s.kind for s in p.segments] == ["ramp", "hold", "change", "trip"]


def test_a_short_coast_ends_at_its_speed_and_holds_it():
    p = Profile([{"ramp": {"to": 100.0, "duration": 0.0}}, {"coast": {"duration": 30.0}},
                 {"hold": {"duration": 10.0}}], COAST)
    w = COAST.speed(100.0, 30.0)
    assert p.speed(35.0) == pytest.approx(w)
    assert p.segments[2].w0 == pytest.approx(w)


def test_bad_segments_name_key_value_and_range():
    with pytest.raises(ParameterError, match=r"profile\[0\]: ramp.to = -5 rad/s; allowed: a number in \[0, 10000\] rad/s"):
        Profile([{"ramp": {"to": -5, "duration": 1}}], COAST)
    with pytest.raises(ParameterError, match=r"profile\[1\] = \{'spin'"):
        Profile([{"hold": {"duration": 1}}, {"spin": {}}], COAST)
    with pytest.raises(ParameterError, match=r"hold: key 'to' unknown"):
        Profile([{"hold": {"duration": 1, "to": 3}}], COAST)
