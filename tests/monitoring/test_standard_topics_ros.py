"""A real run-up seen by a process that imports only common_interfaces: it receives the forces
(WrenchStamped), the 1X numbers (JointState) and the diagnostics, and sees the damper probes'
vibration zone go from A to at least C through the critical speed."""
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ersfd_rig.commands.run_up import RunUpOptions, execute
from ersfd_rig.physics import load_parameters, steady_state
from ersfd_rig.physics.rotor import RotorModel

W_START, W_END, RATE = 110.0, 131.0, 1.0   # rad/s, rad/s^2: through w1 = 122.9 rad/s (1174 rpm) and past its peak
SUBSCRIBER = Path(__file__).with_name("_standard_subscriber.py")
# Zone limits chosen against the harmonic-balance damper orbit (test_limits_force_a_c_crossing
# checks it): A/B above the response at the ramp's start, B/C below the resonance peak.
LIMITS = {"monitoring.zone_ab": 2400.0, "monitoring.zone_bc": 3600.0, "monitoring.zone_cd": 13200.0,
          "monitoring.min_speed_rpm": 1000.0, "monitoring.alert": 1.0e-3, "monitoring.danger": 2.0e-3}
RPM = 60 / (2 * np.pi)


def _harmonic_balance_pp(speeds):
    """Damper orbit diameter [m] (= pk-pk on any probe axis of a circular orbit) at ``speeds``."""
    from ersfd_rig.physics import linear

    params = load_parameters()
    rotor = RotorModel.from_parameters(params)
    curve = steady_state.harmonic_balance_curve(rotor, np.asarray(speeds, float), stability=False)
    b = linear.station_vector(rotor, params.station_z("damper"))
    return np.array([2 * max(abs(complex(b @ o.q)) for o in s.orbits) for s in curve.solutions])


def test_limits_force_a_to_c_crossing():
    start_pp, peak_pp = _harmonic_balance_pp([W_START, 123.0])
    assert start_pp < LIMITS["monitoring.zone_ab"] / np.sqrt(W_START * RPM) * 1e-6
    assert peak_pp > 1.2 * LIMITS["monitoring.zone_bc"] / np.sqrt(123.0 * RPM) * 1e-6


def _wait_for_ready(sub) -> None:
    before = []
    for line in iter(sub.stderr.readline, b""):
        if line.strip() == b"ready":
            return
        before.append(line.decode(errors="replace"))
    raise AssertionError(f"the subscriber exited before it was ready: {''.join(before)}")


@pytest.fixture(scope="module")
def seen(tmp_path_factory):
    out = tmp_path_factory.mktemp("standard")
    sub = subprocess.Popen([sys.executable, str(SUBSCRIBER)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           env=dict(os.environ), start_new_session=True)
    try:
        _wait_for_ready(sub)   # subscribed before the rig starts
        report = execute(RunUpOptions(start=W_START, end=W_END, rate=RATE, real_time_factor=5.0, output=str(out),
                                      overrides=[f"{k}={v}" for k, v in LIMITS.items()], record=False,
                                      views=False, report=False,
                                      node_parameters={"analysis": {"diagnostics_period": 0.2}}))
        assert report.success, report.message
    finally:   # the rig has stopped: the subscriber takes what is left for it, then prints
        sub.send_signal(signal.SIGINT)
        stdout, stderr = sub.communicate(timeout=30)
    assert sub.returncode == 0, stderr.decode()
    return json.loads(stdout)


def test_the_subscriber_needs_no_ersfd_package(seen):
    assert seen["ersfd_modules"] == []


def test_forces_arrive_per_support_and_film_with_their_frames(seen):
    for name, frame in [("support1", "support1"), ("support2", "support2"), ("support3", "support3"),
                        ("damper_film", "damper")]:
        got = seen["forces"][name]
        assert len(got) > 50, name
        assert {g[0] for g in got} == {frame}
        assert max(np.hypot(g[1], g[2]) for g in got) > 1.0, name   # N: the unbalance loads every support


def test_1x_numbers_follow_the_resonance(seen):
    rows = [r for r in seen["order_tracking"] if r["speed_rpm"] > W_START * RPM]
    assert len(rows) > 100
    speed = np.array([r["speed_rpm"] for r in rows]) / RPM
    amp = np.array([r["damper_x/amplitude_1x_um_pp"] for r in rows])
    # the measured 1X peak is where the harmonic-balance one is, within the ramp's lag (2 %)
    grid = np.linspace(W_START, W_END, 105)
    theory_peak = grid[np.argmax(_harmonic_balance_pp(grid))]
    assert speed[np.argmax(amp)] == pytest.approx(theory_peak, rel=0.02)
    assert all(0.0 <= r["damper_x/phase_1x_deg"] < 360.0 for r in rows)


def test_damper_probe_zone_goes_from_a_to_at_least_c(seen):
    statuses = seen["diagnostics"]["probe damper_x"]
    zones = [s["zone"] for s in statuses if s["level"] != 3]
    assert "A" in zones
    first_a = zones.index("A")
    assert any(z in ("C", "D") for z in zones[first_a:]), zones
    worst = max((s for s in statuses if s["zone"] in ("C", "D")), key=lambda s: float(s["overall_um_pp"]))
    assert worst["level"] >= 1 and float(worst["overall_um_pp"]) >= float(worst["boundary_bc_um_pp"])
    assert {"simulator", "damper", "analysis"} <= set(seen["diagnostics"])
