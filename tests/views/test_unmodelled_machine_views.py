"""The report and the Rerun views of a machine the rig does not model (tests/measured_run.py):
every imported probe pair gets its figures and entity paths, and no model figure appears."""
import contextlib
import io
import json
import sys
from pathlib import Path

import matplotlib.image as mpimg
import pytest
from rerun.chunk import RrdReader

from ersfd_rig.analysis.channel_set import NO_RIG_MODEL
from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.analysis.samples import ProbeBlockData
from ersfd_rig.analysis.session import RunUpSession
from ersfd_rig.analysis.theory import theory_curves
from ersfd_rig.cli import main
from ersfd_rig.commands.analyze import analyze_with_views
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.recording import BagReader
from ersfd_rig.views import paths
from ersfd_rig.views.rerun_views import RunUpViews

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import measured_run as run  # noqa: E402  (tests/ holds the generator shared with the ROS test)

PAIR_FIGURES = ("bode", "polar", "orbits", "cascade")
RAMP_RATE = 20.0   # rad/s^2: 5 s of signal, enough for every figure and view


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    return run.write_recording(tmp_path_factory.mktemp("measured") / "run.mcap", ramp_rate=RAMP_RATE)


@pytest.fixture(scope="module")
def report(recording, tmp_path_factory):
    """``ersfd-rig report --json`` of the run, in this process (tests/views/test_report.py runs the
    command line in a child; this one's figures are what matter here)."""
    out = tmp_path_factory.mktemp("report")
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert main(["report", str(recording["path"]), "-o", str(out), "--json"]) == 0
    return out, json.loads(stdout.getvalue())


def test_report_draws_every_imported_pair_and_no_rig_figure(report):
    out, listing = report
    expected = sorted([f"{f}_{p}.png" for p in run.PAIRS for f in PAIR_FIGURES] + ["waveforms.png"])
    assert sorted(Path(p).name for p in listing["figures"].values()) == expected   # no forces/contact: none recorded
    for name in expected:
        gray = mpimg.imread(out / name)[..., :3].mean(axis=2)
        assert gray.std() > 0.05 and (gray < 0.5).mean() > 0.005, f"{name} looks blank"


def test_report_says_what_is_missing(report):
    out, _ = report
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rig_model_missing"] == NO_RIG_MODEL and summary["w1_rad_s"] is None
    markdown = (out / "report.md").read_text()
    assert NO_RIG_MODEL in markdown and "w1 =" not in markdown
    for c in summary["critical_speeds"]:
        assert f"| {c['direction']} | {c['channel']} | {c['speed_rpm']:.0f} | {c['speed_rad_s']:.2f} | n/a |" in markdown
    assert NO_RIG_MODEL in (out / "report.html").read_text()


def _entities(rrd: Path) -> set[str]:
    return {str(chunk.entity_path) for chunk in RrdReader(rrd).stream()}


def test_rerun_views_log_every_channel_and_pair(recording, tmp_path):
    rrd = tmp_path / "run.rrd"
    analysis = analyze_with_views(recording["path"], rrd=rrd)
    assert analysis.theory is None
    entities = _entities(rrd)
    for name in run.channels():
        assert f"{paths.amplitude(name)}/run_up" in entities, name
        assert f"{paths.phase(name)}/run_up" in entities, name
        assert f"{paths.waveform(name)}" in entities, name
        assert not any(e.startswith(f"{paths.amplitude(name)}/theory") for e in entities), name
    for pair in run.PAIRS:
        assert any(e.startswith(paths.orbit(pair)) for e in entities), pair
        assert any(e.startswith(paths.cascade(pair)) for e in entities), pair


def test_views_prepared_for_the_rig_follow_a_session_of_another_machine(recording, tmp_path):
    """What the live node does when the stream's channels are not its rig file's: the views it
    prepared for the rig's probes (with the rig's theory) get a session of the imported ones.
    Truth: the offline analysis of the same blocks (its own views, never prepared for the rig)."""
    params = load_parameters()
    names, z, angles = params.probe_channels()
    rig_theory = theory_curves(params, [100.0, 150.0, 200.0], names, z, angles)
    rrd = tmp_path / "live.rrd"
    views = RunUpViews.open(rrd, theory=rig_theory)
    views.prepare(names)
    session = RunUpSession(run.channels(), views=views)
    for _, msg in BagReader(recording["path"]).decoded():
        session.feed_block(ProbeBlockData.from_message(msg))
    results = session.finish()
    views.close()
    offline = analyze_recording(recording["path"], theory=False).direction_results
    assert results["run_up"].speeds.tolist() == offline["run_up"].speeds.tolist()
    entities = _entities(rrd)
    for name in run.channels():
        assert f"{paths.amplitude(name)}/run_up" in entities, name
        assert not any(e.startswith(f"{paths.amplitude(name)}/theory") for e in entities), name
    for pair in run.PAIRS:
        assert any(e.startswith(paths.orbit(pair)) for e in entities), pair
