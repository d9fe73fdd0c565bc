"""Every study through a real Dask LocalCluster of 2 worker processes, at reduced resolution.

The study output is checked against truths computed another way: the closed-form linear peak
(the real 4x4 synchronous response of the integrator's ``linear_orbit``, not the complex
receptance the harmonic balance uses), the time-domain run-up (integrated and order-tracked,
against the harmonic balance: within 2 %), and trends the model must show.
"""
import csv
import dataclasses
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize

from ersfd_rig.campaign import cluster, output, reproduction, studies
from ersfd_rig.physics.parameters import ParameterError, load_parameters

HERE = Path(__file__).resolve().parent
POINTS = 9                 # speeds per curve (the peak is refined between grid points anyway)
RUNUP_TOLERANCE = 0.02     # slow-ramp run-up peak vs harmonic-balance peak, relative: what the slow ramp's lag leaves
LINEAR_TOLERANCE = 1e-6    # viscosity 0: harmonic-balance peak vs the closed-form linear peak


@pytest.fixture(scope="module")
def client():
    """A client of a real LocalCluster with 2 worker processes, run in a child process (see
    cluster_process.py) and reached by its address, as ``--scheduler`` does."""
    proc = subprocess.Popen([sys.executable, str(HERE / "cluster_process.py"), "2"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        address = proc.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:"), address
        with cluster.dask_client(address) as c:
            c.wait_for_workers(2, timeout=60)
            assert len(c.scheduler_info()["workers"]) == 2
            yield c
    finally:
        proc.stdin.close()
        proc.wait(timeout=60)


@pytest.fixture(scope="module")
def base():
    return load_parameters()


def _run(client, study, base, options, out):
    campaign = cluster.run_campaign(study, base, options, out, client=client)
    path, _ = output.write_study(out, study, options, campaign)
    return json.loads(path.read_text()), path.parent


@pytest.fixture(scope="module")
def campaigns(client, base, tmp_path_factory):
    """Every paper study, harmonic balance only, written as the command writes it: name -> (doc, dir)."""
    out = tmp_path_factory.mktemp("studies")
    options = cluster.Options(points=POINTS, time_domain=False)
    return {name: _run(client, studies.paper_study(name, base), base, options, out) for name in studies.PAPER_STUDIES}


@pytest.fixture(scope="module")
def extremes(client, base, tmp_path_factory):
    """The first and last variant of every family with their run-ups: name -> (doc, dir). (The
    run-ups of whole families cost minutes: ``study all`` and bench/bench_studies.py run them.)"""
    out = tmp_path_factory.mktemp("extremes")
    options = cluster.Options(points=POINTS)
    done = {}
    for name in studies.PAPER_STUDIES:
        st = studies.paper_study(name, base)
        st = dataclasses.replace(st, variants=(st.variants[0], st.variants[-1]), searches=())
        done[name] = _run(client, st, base, options, out)
    return done


@pytest.mark.parametrize("name", list(studies.PAPER_STUDIES))
def test_study_files_parse_and_hold_the_variants_asked_for(name, campaigns, base):
    doc, folder = campaigns[name]
    asked = studies.paper_study(name, base)
    assert [v["label"] for v in doc["variants"]] == [v.label for v in asked.variants]
    assert [v["overrides"] for v in doc["variants"]] == [json.loads(json.dumps(v.overrides)) for v in asked.variants]
    for v in doc["variants"]:
        assert v["status"] == "ok", v
        with (folder / v["csv"]["hb"]).open() as f:
            rows = list(csv.DictReader(f))
        speeds = sorted({float(r["omega_rad_s"]) for r in rows})
        assert len(speeds) == POINTS
        w1 = v["linear"]["w1"]
        lo, hi = asked.omega_1_range
        assert speeds[0] == pytest.approx(lo * w1, rel=1e-9) and speeds[-1] == pytest.approx(hi * w1, rel=1e-9)
        on_up = [float(r["journal_um_0pk"]) for r in rows if r["on_run_up"] == "1"]
        assert len(on_up) == POINTS
        # the refined peak is at least the grid maximum of its branch, and close above it
        peak = v["hb"]["peak"]["journal"]
        assert max(on_up) <= peak["um_0pk"] * (1 + 1e-12)
        assert peak["um_pp"] == pytest.approx(2 * peak["um_0pk"], rel=1e-12)
        assert "runup" not in v and "runup" not in v["csv"]
    assert (folder / f"{name}.json").exists()


@pytest.mark.parametrize("name", list(studies.PAPER_STUDIES))
def test_slow_ramp_run_up_peaks_within_2_percent_of_the_harmonic_balance(name, extremes, campaigns):
    doc, folder = extremes[name]
    assert len(doc["variants"]) == 2
    same = {v["label"]: v for v in campaigns[name][0]["variants"]}
    for v in doc["variants"]:
        assert v["status"] == "ok", v
        # the same variant with and without its run-up: the same harmonic balance
        assert v["hb"] == same[v["label"]]["hb"]
        for station in ("journal", "disk"):
            assert v["runup"]["ratio"][station] == pytest.approx(1.0, abs=RUNUP_TOLERANCE), (v["label"], station)
        runup = output.read_csv(folder / v["csv"]["runup"])
        assert len(runup["t_s"]) > 50 and np.all(np.diff(runup["t_s"]) > 0)
        assert max(runup["journal_um_0pk"]) == pytest.approx(v["runup"]["peak"]["journal"]["um_0pk"], rel=1e-9)
        duration = v["runup"]["duration"]
        assert runup["t_s"][-1] == pytest.approx(duration, abs=0.1)
        assert runup["omega_rad_s"][-1] == pytest.approx(v["linear"]["w1"] * doc["study"]["omega_1_range"][1], rel=2e-3)


def test_larger_unbalance_gives_a_larger_and_later_peak(campaigns):
    doc, _ = campaigns["fig5c"]
    vs = sorted(doc["variants"], key=lambda v: v["value"])
    amp = [v["hb"]["peak"]["journal"]["um_0pk"] for v in vs]
    speed = [v["hb"]["peak"]["journal"]["omega_1"] for v in vs]
    assert np.all(np.diff(amp) > 0) and np.all(np.diff(speed) > 0)
    # the film hardens: the amplitude grows less than in proportion to delta (linear: exactly)
    assert amp[-1] / amp[0] < vs[-1]["value"] / vs[0]["value"]


def test_sfd_and_ersfd_under_each_mapping_give_different_curves(campaigns):
    doc, folder = campaigns["fig4"]
    by = {}
    for v in doc["variants"]:
        by.setdefault(v["group"], {})["ersfd" if "ERSFD" in v["label"] else "sfd"] = v
    assert sorted(by) == ["A", "B", "C"]
    for group, pair in by.items():
        sfd, ersfd = (output.read_csv(folder / pair[k]["csv"]["hb"]) for k in ("sfd", "ersfd"))
        up = lambda c: np.array([a for a, f in zip(c["journal_um_0pk"], c["on_run_up"]) if f == 1.0])
        diff = np.max(np.abs(up(sfd) - up(ersfd)) / up(sfd))
        assert diff > 0.02, (group, diff)
        assert pair["ersfd"]["hb"]["peak"]["journal"]["um_0pk"] != pytest.approx(
            pair["sfd"]["hb"]["peak"]["journal"]["um_0pk"], rel=0.02), group
    assert {s["mapping"] for s in doc["searches"]} == {"A", "B", "C"}
    for s in doc["searches"]:
        assert s["status"] == "ok"
        if s["found"]:   # the root is a root: the ratio at the last evaluations brackets the target
            assert s["at"]["ratio"] == pytest.approx(s["target"], abs=0.01)


def test_the_paper_reproduction_verdicts_come_from_the_numbers(campaigns):
    doc, _ = campaigns["fig5c"]
    assert reproduction.verdict(doc).startswith("**holds**")
    flipped = json.loads(json.dumps(doc))
    big = max(flipped["variants"], key=lambda v: v["value"])
    big["hb"]["peak"]["journal"]["um_0pk"] = 0.1          # the largest unbalance now gives the smallest peak
    assert not reproduction.verdict(flipped).startswith("**holds**")
    text = reproduction.markdown([d for d, _ in campaigns.values()])
    for name in studies.PAPER_STUDIES:
        assert f"`ersfd-rig study {name}`" in text


def _closed_form_linear_peak(params, lo, hi):
    """Peak damper-station amplitude [m] and speed [rad/s] of the linear rig without film, from
    the real 4x4 synchronous response (integrator.linear_orbit), maximised by bounded Brent."""
    from ersfd_rig.physics.integrator import linear_orbit

    def amp(w):
        q, _ = linear_orbit(params, w)
        q90, _ = linear_orbit(params, w, phi=np.pi / 2)
        l2 = params.rotor.l2
        x = np.array([q[0] + l2 * q[3], q90[0] + l2 * q90[3]])
        return float(np.hypot(*x))
    grid = np.linspace(lo, hi, 401)
    i = int(np.argmax([amp(w) for w in grid]))
    opt = scipy.optimize.minimize_scalar(lambda w: -amp(w), bounds=(grid[i - 1], grid[i + 1]), method="bounded",
                                         options=dict(xatol=1e-9 * hi))
    return -opt.fun, opt.x


def test_viscosity_zero_gives_the_closed_form_linear_peak(client, base, tmp_path):
    st = studies.custom_study(base, ["damper.viscosity=0,0"], zipped=True)   # the same rig twice: one cached
    options = cluster.Options(points=POINTS, time_domain=False)
    result = cluster.run_campaign(st, base, options, tmp_path, client=client)
    assert result.computed == 1 and result.cached == 1
    v = result.variants[0]
    w1 = v["linear"]["w1"]
    amp, w = _closed_form_linear_peak(base.replace(**{"damper.viscosity": 0.0}), 0.8 * w1, 1.2 * w1)
    assert v["hb"]["peak"]["journal"]["um_0pk"] * 1e-6 == pytest.approx(amp, rel=LINEAR_TOLERANCE)
    assert v["hb"]["peak"]["journal"]["omega"] == pytest.approx(w, rel=1e-5)
    assert "runup" not in v


def test_a_diverging_variant_is_reported_and_the_campaign_finishes(client, base, tmp_path):
    # a huge unbalance and an almost absent rub contact: the journal runs away beyond 50 x the play
    st = studies.custom_study(base, ["unbalance.delta=3.5e-3,10", "damper.contact_stiffness=1e9,1e-3"], zipped=True)
    result = cluster.run_campaign(st, base, cluster.Options(points=POINTS, omega_1_range=(0.95, 1.05)), tmp_path,
                                  client=client)
    good, bad = result.variants
    assert good["status"] == "ok" and good["runup"]["ratio"]["journal"] == pytest.approx(1.0, abs=RUNUP_TOLERANCE)
    assert bad["status"] == "failed" and "diverged" in bad["reason"], bad
    assert bad["overrides"] == {"unbalance.delta": 10, "damper.contact_stiffness": 1e-3}
    assert [f["label"] for f in result.failed] == [bad["label"]]
    assert not list((tmp_path / "cache").glob(f"{bad['key']}.json"))   # a failure is not cached


def test_a_rerun_of_an_interrupted_campaign_recomputes_only_the_missing_variants(client, base, tmp_path):
    st = studies.custom_study(base, ["supports.zeta1=0.01:0.04:4"])
    options = cluster.Options(points=POINTS, time_domain=False)
    first = cluster.run_campaign(st, base, options, tmp_path, client=client)
    assert first.computed == 4 and first.cached == 0
    files = sorted((tmp_path / "cache").glob("*.json"))
    assert len(files) == 4
    for f in files[:2]:          # the interruption: two variants never finished
        f.unlink()
    second = cluster.run_campaign(st, base, options, tmp_path, client=client)
    assert second.computed == 2 and second.cached == 2
    strip = lambda r: {k: v for k, v in r.items() if k != "seconds"}
    assert [strip(r) for r in second.variants] == [strip(r) for r in first.variants]
    # another rate or resolution is another computation
    third = cluster.run_campaign(st, base, cluster.Options(points=POINTS + 2, time_domain=False), tmp_path,
                                 client=client)
    assert third.computed == 4


def test_custom_grid_and_zip(base):
    grid = studies.custom_study(base, ["supports.zeta1=0.01:0.03:3", "damper.clearance=2e-4,3e-4"])
    assert len(grid.variants) == 6
    assert grid.variants[1].overrides == {"supports.zeta1": 0.01, "damper.clearance": 3e-4}
    zipped = studies.custom_study(base, ["supports.zeta1=0.01:0.03:2", "damper.clearance=2e-4,3e-4"], zipped=True)
    assert [v.overrides for v in zipped.variants] == [{"supports.zeta1": 0.01, "damper.clearance": 2e-4},
                                                      {"supports.zeta1": 0.03, "damper.clearance": 3e-4}]
    with pytest.raises(ParameterError, match="equal length"):
        studies.custom_study(base, ["supports.zeta1=0.01:0.03:3", "damper.clearance=2e-4,3e-4"], zipped=True)


def test_tasks_are_batches_not_single_variants():
    assert cluster.batch_size(10_000, 2) == cluster.MAX_BATCH
    assert -(-10_000 // cluster.batch_size(10_000, 2)) == 157
    assert cluster.batch_size(7, 2) == 1 and cluster.batch_size(40, 2) == 5


def test_the_scheduler_address_that_does_not_answer_fails_fast():
    t0 = time.monotonic()
    with pytest.raises(cluster.ClusterError, match="does not answer"):
        with cluster.dask_client("tcp://127.0.0.1:9"):
            pass
    assert time.monotonic() - t0 < 10.0
