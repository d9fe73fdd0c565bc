"""The ring in the Rerun views: the journal's and the ring centre's orbits and the contact-state
fractions against speed, read back from the .rrd."""
from types import SimpleNamespace

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from ersfd_rig.analysis.samples import ForceSample
from ersfd_rig.views import paths
from ersfd_rig.views.rerun_views import RunUpViews, speed_index

W = 120.0   # rad/s, whirl (and shaft) speed at every sample


def _run(n=2000, fs=1000.0):
    """Speed ramps 100 -> 140 rad/s; the ring bears on both rows (state 3) from 118 to 126 rad/s,
    its centre on a circle 0.3 of the journal's, 0.4 rad behind."""
    t = np.arange(n) / fs
    speeds = 100.0 + 40.0 * t / t[-1]
    states = np.where((speeds >= 118.0) & (speeds < 126.0), 3, 0)
    journal = 1e-4 * np.stack([np.cos(W * t), np.sin(W * t)], axis=1)
    ring = 3e-5 * np.stack([np.cos(W * t - 0.4), np.sin(W * t - 0.4)], axis=1)
    forces = [ForceSample(t=float(ti), support_force_x=(0.0,) * 3, support_force_y=(0.0,) * 3,
                          damper_force_radial=0.0, damper_force_tangential=0.0, eccentricity=1e-4,
                          eccentricity_ratio=1 / 3, whirl_rate=W, contact_state=int(s), rub=bool(s == 3),
                          rub_force=0.0, contact_event_count=0, damper_x=float(j[0]), damper_y=float(j[1]),
                          ring_x=float(r[0]), ring_y=float(r[1]))
               for ti, s, j, r in zip(t, states, journal, ring)]
    history = SimpleNamespace(forces=forces, waveforms=lambda: (t, speeds, np.zeros((0, n))))
    return SimpleNamespace(channel_names=(), pairs=(), spectra=[], history=history), speeds, states, journal, ring


def _rows(rrd, entity, column):
    """(sim_time or speed_rpm index, value) rows logged to ``entity`` (not static)."""
    out = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        timeline = "sim_time" if "sim_time" in names else "speed_rpm"
        idx = batch.column(names.index(timeline)).cast(pa.int64()).to_pylist()
        out += list(zip(idx, batch.column(names.index(column)).to_pylist()))
    return sorted(out, key=lambda r: r[0])


def _log_forces(session, rrd):
    """The session's force samples through the live views into ``rrd``, as the analysis node does."""
    views = RunUpViews.open(rrd, min_flush_wall=0.0)
    views.start(session)
    for f in session.history.forces:
        views.forces(session, f, False)
    views.finish(session, {})
    views.close()
    return rrd


def test_ring_orbit_and_state_fractions_are_in_the_file(tmp_path):
    session, speeds, states, journal, ring = _run()
    rrd = _log_forces(session, tmp_path / "ring.rrd")
    # orbits: the last batch's last revolution (2 pi / W = 52 ms: 53 samples at 1 kHz), um, y flipped
    for name, xy in (("journal", journal), ("ring", ring)):
        rows = _rows(rrd, f"{paths.RING_ORBIT}/{name}", "LineStrips2D:strips")
        assert len(rows) >= 3   # one per batch (0.5 s of simulated time)
        strip = np.array(rows[-1][1][0])
        expected = 1e6 * xy[-strip.shape[0]:] * [1.0, -1.0]
        assert 52 <= strip.shape[0] <= 54
        np.testing.assert_allclose(strip, expected, rtol=1e-6)
    # fractions: "both bosses" is 1 in the bins wholly inside 118-126 rad/s and 0 in those outside
    rows = {name: _rows(rrd, f"{paths.RING_STATES}/{name}", "Scalars:scalars")
            for name in ("suspension", "inner_bosses", "outer_bosses", "both_bosses")}
    edges = np.linspace(100.0, 140.0, 41)
    centres = 0.5 * (edges[1:] + edges[:-1])
    assert [r[0] for r in rows["both_bosses"]] == speed_index(centres).tolist()
    both = np.array([r[1][0] for r in rows["both_bosses"]])
    susp = np.array([r[1][0] for r in rows["suspension"]])
    inside = (edges[:-1] >= 118.0) & (edges[1:] <= 126.0)
    outside = (edges[1:] <= 118.0) | (edges[:-1] >= 126.0)
    assert inside.sum() == 8 and np.all(both[inside] == 1.0) and np.all(both[outside] == 0.0)
    np.testing.assert_allclose(both + susp, 1.0, rtol=0, atol=1e-12)
    assert all(r[1][0] == 0.0 for name in ("inner_bosses", "outer_bosses") for r in rows[name])


def test_no_ring_orbit_when_the_ring_does_not_move(tmp_path):
    session, *_ = _run(500)
    for i, f in enumerate(session.history.forces):
        session.history.forces[i] = ForceSample(**{**f.__dict__, "ring_x": 0.0, "ring_y": 0.0})
    rrd = _log_forces(session, tmp_path / "still.rrd")
    assert not _rows(rrd, f"{paths.RING_ORBIT}/ring", "LineStrips2D:strips")
    assert _rows(rrd, f"{paths.RING_STATES}/suspension", "Scalars:scalars")
