"""The rig driver against a rig that follows set-points as the simulator does (omega moves at the
commanded acceleration towards the target): the speed it gives follows the profile, the coast
within the chord bound of its docstring; faults and wear steps go out when due."""
import math

import pytest

from ersfd_rig.fleet.driver import Injection, RigDriver, SpeedCommand
from ersfd_rig.fleet.scenario import rig_timeline
from ersfd_rig.fleet.schema import parse_fleet
from ersfd_rig.physics.parameters import load_parameters

BASE = load_parameters()
DT = 0.01   # s between the caller's steps


def _timeline(**extra):
    spec = parse_fleet({"duration": 400.0, "rigs": [{"name": "r", **extra.pop("rig", {})}],
                        "profiles": {"p": [{"ramp": {"to": 170.0, "duration": 30.0}}, {"hold": {"duration": 20.0}},
                                           {"trip": {}}]}, "profile": "p", **extra})
    return rig_timeline(spec, BASE, 0)


def _follow(driver, until):
    """(t, omega) of a set-point follower stepped every DT, and every command sent with its time."""
    w, target, accel, t = 0.0, 0.0, 0.0, 0.0
    trace, sent = [], []
    while t <= until:
        for c in driver.step(t).commands:
            sent.append((t, c))
            if isinstance(c, SpeedCommand):
                target, accel = c.speed, c.acceleration
        trace.append((t, w))             # omega at t; the command acts over [t, t + DT]
        if accel > 0:
            w += math.copysign(min(accel * DT, abs(target - w)), target - w)
        t = round(t + DT, 9)
    return trace, sent


def test_ramp_hold_and_trip_follow_the_profile():
    timeline = _timeline()
    trace, sent = _follow(RigDriver(timeline), 320.0)
    coast = timeline.profile.coast
    bound = 1.0 ** 2 * (170.0 + coast.friction / coast.viscous) / (8 * coast.tau ** 2)
    speeds = [c for _, c in sent if isinstance(c, SpeedCommand)]
    assert speeds[0] == SpeedCommand(170.0, pytest.approx(170.0 / 30.0), "ramp")
    assert speeds[1] == SpeedCommand(170.0, 0.0, "hold")
    worst = 0.0
    for t, w in trace:
        expected = timeline.profile.speed(t)
        tolerance = 1e-6 if t < 50.0 else bound + 1e-9
        worst = max(worst, abs(w - expected) - tolerance)
    assert worst <= 0.0
    assert trace[-1][1] == pytest.approx(0.0, abs=1e-9)   # at rest after t_stop (about 226 s after the trip)


def test_faults_and_wear_steps_are_sent_when_due():
    timeline = _timeline(wear={"unbalance_growth": {"rate": 1e-6}, "update_interval": 25.0},
                         rig={"faults": [{"at": 40.0, "fault": "rub:clearance=2e-4"}]})
    driver = RigDriver(timeline)
    _, sent = _follow(driver, 60.0)
    injections = [(t, c) for t, c in sent if isinstance(c, Injection)]
    assert [(round(t, 6), c.event) for t, c in injections] == [(25.0, "wear"), (40.0, "fault"), (50.0, "wear")]
    assert injections[1][1].spec == "rub:clearance=2e-4"
    assert injections[0][1].spec.startswith("wear:delta=")
