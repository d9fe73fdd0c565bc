"""The views' batches of time series: at most MAX_BATCH_SPAN of simulated time each, whatever the
wall time between them, and every sample in the file (read back from the .rrd)."""
from types import SimpleNamespace

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from ersfd_rig.views import paths
from ersfd_rig.views.rerun_views import MAX_BATCH_SPAN, RunUpViews

FS = 1000.0   # Hz: the session's waveform history rate
CALL = 2.0    # s of simulated time per waveforms call (a 2 s probe block at max pace)


def _speed_chunks(rrd):
    """(first, last sim_time [s], samples) of each chunk logged to the speed entity."""
    spans = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path != paths.SPEED or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        t = np.array(batch.column(batch.schema.names.index("sim_time")).cast(pa.int64()).to_pylist()) / 1e9
        spans.append((t.min(), t.max(), t.size))
    return sorted(spans)


def test_a_backlog_goes_out_in_batches_of_at_most_the_span(tmp_path):
    """The wall-time limit never passes (min_flush_wall 1e9 s), as when a worker catches up on a
    backlog at once: the span alone cuts the batches."""
    rrd = tmp_path / "batches.rrd"
    views = RunUpViews.open(rrd, min_flush_wall=1e9)
    session = SimpleNamespace(channel_names=("disk_x",), pairs=(), spectra=[],
                              history=SimpleNamespace(forces=[]))
    views.start(session)
    n = int(CALL * FS)
    total = 120.0   # s simulated
    for k in range(int(total / CALL)):
        t = k * CALL + np.arange(n) / FS
        views.waveforms(session, t, np.full(n, 100.0), np.zeros((1, n)))
    views.close()
    spans = _speed_chunks(rrd)
    assert sum(s[2] for s in spans) == int(total * FS)   # every sample, once
    assert len(spans) >= total / (MAX_BATCH_SPAN + CALL)
    # a batch closes with the call that reaches the span: at most the span and one call
    assert max(last - first for first, last, _ in spans) <= MAX_BATCH_SPAN + CALL
