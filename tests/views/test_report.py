"""`ersfd-rig report` writes every figure as a real plot, and its numbers equal `analyze --json`."""
import json

import matplotlib.image as mpimg
import pytest

from conftest import THEORY_POINTS, run_cli

FIGURES = ["bode_damper", "polar_damper", "orbits_damper", "cascade_damper", "bode_disk", "polar_disk",
           "orbits_disk", "cascade_disk", "waveforms", "forces", "contact"]


@pytest.fixture(scope="module")
def report(recording, tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    done = run_cli("report", recording["path"], "-o", out, "--theory-points", THEORY_POINTS, "--json")
    assert done.returncode == 0, done.stderr
    return out, json.loads(done.stdout)


@pytest.fixture(scope="module")
def analyze_json(recording):
    done = run_cli("analyze", recording["path"], "--json", "--no-rrd", "--theory-points", THEORY_POINTS)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # --json: no progress bar, nothing but JSON
    return json.loads(done.stdout)


def test_every_figure_is_a_real_plot(report):
    out, listing = report
    assert sorted(p.rsplit("/", 1)[1] for p in listing["figures"].values()) == sorted(f"{f}.png" for f in FIGURES)
    for name in FIGURES:
        image = mpimg.imread(out / f"{name}.png")
        height, width = image.shape[:2]
        assert width >= 800 and height >= 500, name
        gray = image[..., :3].mean(axis=2)
        assert gray.std() > 0.05, f"{name} looks blank (pixel std {gray.std():.3f})"
        assert (gray < 0.5).mean() > 0.005, f"{name} has almost no ink"


def test_summary_numbers_equal_analyze_json(report, analyze_json):
    out, _ = report
    summary = json.loads((out / "summary.json").read_text())
    expected = analyze_json["summary"]
    assert summary == expected
    assert expected["critical_speeds"] and expected["peaks"]
    markdown = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    for c in expected["critical_speeds"]:
        row = f"| {c['direction']} | {c['channel']} | {c['speed_rpm']:.0f} | {c['speed_rad_s']:.2f} | {c['omega_1']:.4f} |"
        assert row in markdown
        assert f"{c['peak_amplitude_pp_um']:.1f}" in html
    for p in expected["peaks"]:
        assert f"| {p['channel']} | {p['speed_rpm']:.0f} | {p['omega_1']:.4f} | {p['amplitude_pp_um']:.1f} |" in markdown
    for name in FIGURES:
        assert f"({name}.png)" in markdown and f"src='{name}.png'" in html
    assert f"{expected['contacts']['events']} rub event(s)" in markdown


def test_text_summary_names_the_figures_engineers_ask_for(recording):
    done = run_cli("analyze", recording["path"], "--no-rrd", "--no-theory")
    assert done.returncode == 0, done.stderr
    text = done.stdout
    for needle in ("critical speeds", "Omega_1", "1X pk-pk [um]", "AF", "SM [%]", "rub event", "w1 ="):
        assert needle in text
    assert done.stderr == ""  # not a terminal: no progress bar
