"""`ersfd-rig run-up` prints the summary `analyze` and the report print: faults with their times and
speeds, and a single-direction run says which direction its one curve is.

The run-up's summary record (:func:`run_up_summary_record`, from the live node's curve and the
fault events the simulator announced) and an analyze-style record of a recording (the same
events read back) go through the one formatter; the expected lines are written out here from
the events' own values.
"""
import numpy as np
import pytest

from ersfd_rig.analysis.run_summary import summarize, summary_record
from ersfd_rig.analysis.run_up import ChannelCurve, curve_result
from ersfd_rig.analysis.run_up_result import RunUpReport, ramp_direction, run_up_summary_record
from ersfd_rig.analysis.samples import FaultEventSample
from ersfd_rig.physics import load_parameters
from ersfd_rig.views.report import run_up_text, summary_markdown, summary_text

W1 = 122.914   # rad/s, Table 1
SPEEDS = np.arange(100.0, 140.0, 0.1)
FAULTS = [
    FaultEventSample(t=3.25, kind="blade_loss", spec="blade_loss:delta=2e-3,angle=60@speed=130",
                     description="blade loss: unbalance +2e-3 kg m at 60 deg", speed=130.0, active=True),
    FaultEventSample(t=8.0, kind="probe", spec="probe:channel=damper_x,mode=stuck,duration=2@time=8",
                     description="probe damper_x stuck", speed=131.875, active=True),
    FaultEventSample(t=10.0, kind="probe", spec="probe:channel=damper_x,mode=stuck,duration=2@time=8",
                     description="probe damper_x stuck", speed=132.5, active=False),
]
FAULT_LINES = [
    "fault at t = 3.250 s, 130.00 rad/s: blade loss: unbalance +2e-3 kg m at 60 deg "
    "(blade_loss:delta=2e-3,angle=60@speed=130)",
    "fault at t = 8.000 s, 131.88 rad/s: probe damper_x stuck (probe:channel=damper_x,mode=stuck,duration=2@time=8)",
    "fault ended at t = 10.000 s, 132.50 rad/s: probe damper_x stuck "
    "(probe:channel=damper_x,mode=stuck,duration=2@time=8)",
]


@pytest.fixture(scope="module")
def params():
    return load_parameters()


@pytest.fixture(scope="module")
def figures(params):
    """The summary of a live curve of the rig's six channels: one resonance at 120 rad/s each."""
    r = SPEEDS / 120.0
    h = 50e-6 * r * r / (1.0 - r * r + 2j * 0.02 * r)
    flat = np.full(SPEEDS.size, 1e-7)
    names = params.probe_channels()[0]
    live = curve_result(SPEEDS, [ChannelCurve(n, np.abs(h), np.mod(-np.angle(h), 2 * np.pi), flat, flat)
                                 for n in names], (160.0, 185.0), revolutions=400, blocks_received=900,
                        samples_received=180_000, t_end=21.0)
    return summarize(live, W1)


def fact_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("fault")]


def test_run_up_prints_the_faults_with_times_and_speeds(params, figures):
    record = run_up_summary_record(figures, params, None, FAULTS, direction="run_up")
    assert fact_lines(summary_text(record)) == FAULT_LINES
    # analyze's record of a recording with the same events lists them alike
    analyzed = summary_record(figures, source="run.mcap", complete_file=True, parameters_from="recording",
                              damper_type="ersfd", theory=None, contacts=None, faults=[f.to_dict() for f in FAULTS])
    assert fact_lines(summary_text(analyzed)) == FAULT_LINES
    assert [f"- {line}" for line in FAULT_LINES] == [l for l in summary_markdown(record, {}).splitlines()
                                                     if l.startswith("- fault")]


def test_the_run_up_text_carries_the_summary_with_its_faults(params, figures):
    record = run_up_summary_record(figures, params, None, FAULTS, direction="run_up")
    blocks = dict(blocks_published=900, blocks_received=900, blocks_lost=0, samples_published=180_000,
                  samples_received=180_000, samples_lost=0)
    report = RunUpReport(success=True, message="run-up completed", damper="ersfd", w1=W1,
                         goal=dict(start_speed=100.0, end_speed=140.0, ramp_rate=1.0), critical_speeds=[],
                         peaks=[], theory=[], blocks=blocks, real_time_factor=9.8, wall_time=4.1,
                         pace=dict(target=10.0, achieved=9.8, held_back_by="", waited_s={}),
                         output_dir="out", recording_paths=[], views_path=None, report_path=None,
                         exit_codes={}, summary=record)
    text = run_up_text(report)
    assert fact_lines(text) == FAULT_LINES
    assert text.splitlines()[:2] == ["run-up completed",
                                     "ramp 100.00 -> 140.00 rad/s at 1 rad/s^2, real-time factor 9.8 (4.1 s wall)"]
    assert "faults" not in report.to_dict()   # result.json's keys stay as they were


def test_a_run_without_faults_keeps_the_schema(params, figures):
    record = run_up_summary_record(figures, params, None, direction="run_up")
    assert "faults" not in record and "keyphasor_lost_blocks" not in record
    assert fact_lines(summary_text(record)) == []


def test_a_run_down_names_its_one_direction(params, figures):
    assert ramp_direction(150.0, 110.0) == "run_down" and ramp_direction(110.0, 150.0) == "run_up"
    down = run_up_summary_record(figures, params, None, direction=ramp_direction(150.0, 110.0))
    assert down["directions"] == []    # the JSON keeps its meaning: no direction has a curve of its own
    [line] = [l for l in summary_text(down).splitlines() if l.startswith("measured speeds")]
    assert line == "measured speeds: 100.0 .. 139.9 rad/s; directions: one (run_down), the whole run's curve"
    up = run_up_summary_record(figures, params, None, direction="run_up")
    assert "directions: one (run_up), the whole run's curve" in summary_text(up)


def test_directions_of_their_own_are_listed():
    both = summarize(_result(), W1, directions={"run_up": _result(), "run_down": _result()})
    record = summary_record(both, source="run.mcap", complete_file=True, parameters_from="recording",
                            damper_type="ersfd", theory=None, contacts=None)
    assert "; directions: run_down, run_up" in summary_text(record)
    assert "ramp_direction" not in record


def _result():
    r = SPEEDS / 120.0
    h = 50e-6 * r * r / (1.0 - r * r + 2j * 0.02 * r)
    flat = np.full(SPEEDS.size, 1e-7)
    return curve_result(SPEEDS, [ChannelCurve("damper_x", np.abs(h), np.mod(-np.angle(h), 2 * np.pi), flat, flat)])
