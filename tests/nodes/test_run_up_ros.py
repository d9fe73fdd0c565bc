"""A full run-up through the three node processes (simulator, ramp controller, analysis) and the
recorder, started by the launcher's code on this session's isolated ROS domain."""
import json
from pathlib import Path

import numpy as np
import pytest

from ersfd_rig.commands.run_up import RunUpOptions, execute
from ersfd_rig.physics import load_parameters, steady_state
from ersfd_rig.physics.rotor import RotorModel

W_START, W_END = 112.0, 134.0   # rad/s, a narrow window around w1 = 122.914 rad/s
RATE = 1.0                      # rad/s^2, slow: the steady-state peak within 2 %


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("run_up")
    return execute(RunUpOptions(start=W_START, end=W_END, rate=RATE, real_time_factor=10.0, output=str(out),
                                record=True))


def steady_state_peak_speed():
    """Harmonic-balance peak speed [rad/s] of Table 1 (physics library, independent of the nodes)."""
    rotor = RotorModel.from_parameters(load_parameters())
    curve = steady_state.harmonic_balance_curve(rotor, np.linspace(W_START, W_END, 441), stability=False)
    return curve.peak()["omega"]


def test_critical_speed_matches_the_steady_state_peak(report):
    assert report.success, report.message
    w_theory = steady_state_peak_speed()
    damper = [c for c in report.critical_speeds if c["channel"].startswith("damper")]
    assert len(damper) == 2          # the X and Y probes see one resonance
    for c in damper:
        assert c["speed"] == pytest.approx(w_theory, rel=0.02)
        assert c["amplification_factor"] > 5.0
        assert c["separation"]["position"] == "below"


def test_measured_peak_amplitude_is_near_the_theory_curve(report):
    [damper] = [t for t in report.theory if t["station"] == "damper"]
    assert abs(damper["amplitude_error_percent"]) < 3.0
    assert abs(damper["speed_error_percent"]) < 2.0


def test_zero_lost_probe_blocks_at_10_khz(report):
    b = report.blocks
    assert b["blocks_lost"] == 0 and b["samples_lost"] == 0
    # the ramp alone is 22 s of simulated time: 220,000 samples per channel at 10 kHz, in blocks of
    # whole 20 ms (200 samples) that grow with the pace (0.1 s at 10x)
    assert b["samples_received"] >= (W_END - W_START) / RATE * 10_000
    assert b["samples_received"] % 200 == 0 and b["blocks_received"] < b["samples_received"] / 200


def test_nodes_exit_cleanly_and_the_run_is_recorded(report):
    logs = Path(report.output_dir) / "logs"   # a crash's stacks (faulthandler) are in its log
    assert report.exit_codes == {"simulator": 0, "ramp_controller": 0, "analysis": 0, "recorder": 0}, "\n".join(
        f"--- {name} exited {code}:\n{(logs / f'{name}.log').read_text()[-4000:]}"
        for name, code in report.exit_codes.items() if code)
    [bag] = report.recording_paths
    assert list(Path(bag).glob("*.mcap")), f"no MCAP file in {bag}"
    saved = json.loads((Path(report.output_dir) / "result.json").read_text())
    assert saved["critical_speeds"] == json.loads(json.dumps(report.critical_speeds))
    assert len(saved["curve"]["speeds"]) > 100
    for log in Path(report.output_dir, "logs").glob("*.log"):
        text = log.read_text()
        assert "Traceback" not in text and "terminate called" not in text, log


def test_the_recorded_bearing_forces_carry_the_seepage_velocity_of_every_sample(report):
    """Table 1 gives v_d (damper.seepage = given): every sample of every BearingForces block says it."""
    from ersfd_rig.recording import BagReader

    [bag] = report.recording_paths
    v_d = load_parameters().damper.seepage_velocity
    blocks = [m for _, m in BagReader(bag).decoded(["/bearing_forces"])]
    assert len(blocks) > 100
    assert all(len(m.seepage_velocity) == m.samples for m in blocks)
    assert {v for m in blocks for v in m.seepage_velocity} == {v_d}


def test_with_seepage_holes_the_forces_carry_the_flow_of_each_sample(tmp_path):
    """damper.seepage = holes: BearingForces.seepage_velocity is the flow the film pressures drive
    through the holes at each sample (physics: tests/physics/test_seepage.py), not the given v_d."""
    from ersfd_rig.recording import BagReader

    overrides = ["damper.ring_state=dynamic", "damper.seepage=holes", "damper.hole_diameter=3e-3"]
    run = execute(RunUpOptions(start=118.0, end=126.0, rate=4.0, real_time_factor=0.0, output=str(tmp_path),
                               overrides=overrides, views=False, report=False))
    assert run.success, run.message
    [bag] = run.recording_paths
    blocks = [m for _, m in BagReader(bag).decoded(["/bearing_forces"])]
    v = np.concatenate([np.asarray(m.seepage_velocity) for m in blocks])
    e = np.concatenate([np.asarray(m.eccentricity) for m in blocks])
    assert v.size > 100 and np.isfinite(v).all()
    assert load_parameters().damper.seepage_velocity == 0.0   # Table 1's given v_d
    assert np.abs(v).max() > 1e-6   # m/s, as the physics test's orbits drive
    # at max pace the rig runs at rest (e = 0, a still film: q = 0) for as long as the goal takes
    # to arrive, a wall-time share of the samples; once the journal orbits, a value per sample
    orbiting = v[e > 0.0]
    assert orbiting.size > 100 and np.all(v[e == 0.0] == 0.0)
    assert np.unique(orbiting).size > orbiting.size // 2


def test_the_output_directory_is_the_golden_one(report):
    """result.json, summary.json and report.md as the golden run's, apart from times, paths and
    the run-to-run timing spread (tests/nodes/golden.py says what is compared how). The
    golden was made by ``ersfd-rig run-up`` with this module's W_START, W_END, RATE and real-time
    factor, so the CLI path and this in-process one must give the same directory."""
    from golden import compare_run

    differences = compare_run(Path(report.output_dir))
    assert not differences, "\n".join(differences)


@pytest.fixture(scope="module")
def report_max(tmp_path_factory, report):
    """The same run-up as fast as the consumers allow, with a CPU burner taking one of the cores."""
    from ros_harness import CpuBurner

    out = tmp_path_factory.mktemp("run_up_max")
    with CpuBurner(240.0):
        return execute(RunUpOptions(start=W_START, end=W_END, rate=RATE, real_time_factor=0.0, output=str(out),
                                    record=True, report=False, max_bag_size=MAX_BAG_SIZE))


MAX_BAG_SIZE = 5_000_000   # B: the max-pace run's recording splits into several files
"""The recording holds at least the ramp's 22 s of probe blocks (about 14 MB); what comes after
the DWELL set-point depends on how soon the result arrives (3 s of simulated time in one run, 69 s
in another), so the size is chosen for the ramp alone: at least three files."""
SPLIT_SLACK = 2 * 1024 * 1024
"""B a split file may exceed MAX_BAG_SIZE by: the size is checked between chunks, so the last chunk
(closed at 1 MiB, plus the message that filled it: a probe block of at most 0.5 MB at max pace)
and the file's summary section come on top."""


def test_the_recording_splits_into_files_of_the_size_asked_for(report_max):
    """``--max-bag-size``: one bag directory of several files, each but the last reaching the size
    and exceeding it by at most the chunk it was checked after; the tests below read it as one
    (the zero-loss count of recorded_blocks, analyze's rebuild of the node's curve)."""
    import yaml

    [bag] = report_max.recording_paths
    info = yaml.safe_load((Path(bag) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = [Path(bag) / f for f in info["relative_file_paths"]]
    assert sorted(files) == sorted(Path(bag).glob("*.mcap"))
    assert len(files) >= 3, files
    for path in files[:-1]:
        assert MAX_BAG_SIZE <= path.stat().st_size <= MAX_BAG_SIZE + SPLIT_SLACK, path


def test_as_fast_as_possible_beside_a_cpu_burner_loses_nothing(report_max):
    assert report_max.success, report_max.message
    b = report_max.blocks
    assert b["blocks_lost"] == 0 and b["samples_lost"] == 0
    assert b["samples_received"] >= (W_END - W_START) / RATE * 10_000
    recorded = b["recording"]
    assert recorded["blocks_lost"] == 0 and recorded["corrupt_chunks"] == 0
    assert recorded["first_sequence"] == 0 and recorded["probe_blocks"] == recorded["last_sequence"] + 1
    pace = report_max.pace
    assert pace["target"] == 0.0 and pace["achieved"] > 0 and pace["held_back_by"]
    assert set(pace["waited_s"]) == {"analysis", "recorder"}


def test_the_fast_curve_is_its_recording_s_and_the_10x_run_s(report_max, report):
    """Every block the node used is in the recording: ``analyze`` of it rebuilds the node's curve
    exactly. Against the 10x run (the same rig; the ramp set-point lands at a slightly different
    simulated instant, so the samples are not bit-equal): the same critical speeds to one 0.1 rad/s
    grid cell and peaks to 0.5 %."""
    from ersfd_rig.analysis.offline import analyze_recording

    offline = analyze_recording(report_max.recording_paths[0], rrd=False, theory=False)
    assert offline.live_check is not None and offline.live_check.equal, offline.live_check
    assert offline.result.blocks_lost == 0
    fast = {c["channel"]: c for c in report_max.critical_speeds}
    slow = {c["channel"]: c for c in report.critical_speeds}
    assert set(fast) == set(slow)
    for name, c in slow.items():
        assert fast[name]["speed"] == pytest.approx(c["speed"], abs=0.1 + 1e-9), name
        assert fast[name]["peak_amplitude"] == pytest.approx(c["peak_amplitude"], rel=5e-3), name
