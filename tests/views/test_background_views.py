"""BackgroundViews: the views' calls made on a worker thread log what they log on the caller's own."""
import threading
from collections import Counter

import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from ersfd_rig.analysis.offline import analyze_recording
from ersfd_rig.views.background import BackgroundViews, ViewsError
from ersfd_rig.views.rerun_views import RunUpViews

TIMEOUT = 10.0   # s, for waits that end at once when the code is right


def _values(column: pa.Array) -> list:
    if pa.types.is_duration(column.type) or pa.types.is_timestamp(column.type):
        column = column.cast(pa.int64())   # ns, exactly
    return column.to_pylist()


def _rows(rrd) -> Counter:
    """Every logged row of the recording store but its row id and log time: (entity, static, each column's value).
    Chunking depends on when batches were sent, the rows do not."""
    rows = Counter()
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path == "/__properties":   # the recording's start time
            continue
        batch = chunk.to_record_batch()
        columns = [(name, _values(batch.column(i))) for i, name in enumerate(batch.schema.names)
                   if "RowId" not in name and name != "log_time"]   # wall clock
        for r in range(batch.num_rows):
            rows[(chunk.entity_path, chunk.is_static, repr([(name, values[r]) for name, values in columns]))] += 1
    return rows


def test_a_recording_analysed_through_background_views_logs_the_same_rows(recording, tmp_path):
    direct, background = tmp_path / "direct.rrd", tmp_path / "background.rrd"
    for rrd, wrap in ((direct, lambda v: v), (background, BackgroundViews)):
        analysis = analyze_recording(recording["path"], views=lambda: wrap(RunUpViews.open(rrd)), theory_points=21)
        analysis.views.close()
    expected, got = _rows(direct), _rows(background)
    assert sum(expected.values()) > 1000
    roots = {entity.split("/")[1] for entity, _, _ in expected}
    assert {"bode", "polar", "orbit", "spectrum", "cascade", "time", "events"} <= roots
    assert got == expected


class _Calls:
    """A views object that notes its calls and the thread each ran on."""

    def __init__(self, fail_on: str | None = None, gate: threading.Event | None = None):
        self.calls, self.threads, self.closed = [], set(), False
        self.fail_on, self.gate = fail_on, gate

    def log(self, value) -> None:
        if self.gate is not None:
            assert self.gate.wait(TIMEOUT)
        if value == self.fail_on:
            raise OSError(f"disk full at {value}")
        self.calls.append(value)
        self.threads.add(threading.get_ident())

    def close(self) -> None:
        self.closed = True


def test_calls_run_in_order_on_one_other_thread_and_close_waits_for_them():
    inner = _Calls()
    views = BackgroundViews(inner)
    for i in range(500):
        views.log(i)
    views.close()
    assert inner.calls == list(range(500))
    assert len(inner.threads) == 1 and threading.get_ident() not in inner.threads
    assert inner.closed


def test_a_failed_call_is_raised_from_the_next_one_and_the_views_are_still_closed():
    inner = _Calls(fail_on="b")
    views = BackgroundViews(inner)
    views.log("a")
    views.log("b")
    views.log("c")   # made after the failure: not run
    with pytest.raises(ViewsError, match=r"views\.log failed: disk full at b") as caught:
        views.drain()
    assert isinstance(caught.value.__cause__, OSError)
    with pytest.raises(ViewsError):
        views.log("d")
    with pytest.raises(ViewsError):
        views.close()
    assert inner.calls == ["a"] and inner.closed


def test_a_full_queue_makes_the_caller_wait_instead_of_dropping_a_call():
    gate = threading.Event()
    inner = _Calls(gate=gate)
    views = BackgroundViews(inner, max_pending=2)
    views.log(0)                 # taken by the worker, which waits at the gate
    views.log(1)
    views.log(2)                 # the queue holds two calls now
    returned = threading.Event()
    caller = threading.Thread(target=lambda: (views.log(3), returned.set()))
    caller.start()
    assert not returned.wait(0.3)   # a queue that dropped or grew would have returned at once
    gate.set()
    assert returned.wait(TIMEOUT)
    caller.join(TIMEOUT)
    views.close()
    assert inner.calls == [0, 1, 2, 3]


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match=r"max_pending: must be an integer >= 1 call, got 0"):
        BackgroundViews(_Calls(), max_pending=0)
    views = BackgroundViews(_Calls())
    with pytest.raises(AttributeError, match="fail_on is not a method"):
        views.fail_on
    views.close()
    with pytest.raises(ViewsError, match="closed"):
        views.log(1)


HOLD = 0.3   # s: long enough for a worker that ignored caller_first to have run the calls


def test_inside_caller_first_no_call_starts_and_all_run_in_order_after_it():
    inner = _Calls()
    views = BackgroundViews(inner)
    with views.caller_first():
        for i in range(5):
            views.log(i)
        with views.caller_first():   # nested: leaving the inner one does not free the worker
            views.log(5)
        views.log(6)
        threading.Event().wait(HOLD)
        assert inner.calls == []
    views.drain()
    assert inner.calls == list(range(7))
    views.close()


def test_a_full_queue_inside_caller_first_lets_the_worker_run_and_then_holds_it_again():
    inner = _Calls()
    views = BackgroundViews(inner, max_pending=2)
    done = threading.Event()

    def caller():
        with views.caller_first():
            for i in range(10):
                views.log(i)      # beyond two pending calls: waits for the worker, which may run
            threading.Event().wait(HOLD)
            ran_inside.append(len(inner.calls))
            views.drain()         # waits for them too, inside: they run
            ran_inside.append(len(inner.calls))
        done.set()

    ran_inside: list[int] = []
    thread = threading.Thread(target=caller)
    thread.start()
    assert done.wait(TIMEOUT)     # a worker held while the caller waits for it would never return
    thread.join(TIMEOUT)
    # the two calls still pending (and one the worker had taken) waited: the worker was held again
    assert 10 - 3 <= ran_inside[0] < 10
    assert ran_inside[1] == 10 and inner.calls == list(range(10))
    views.close()


def test_close_inside_caller_first_runs_the_pending_calls():
    inner = _Calls()
    views = BackgroundViews(inner)
    with views.caller_first():
        views.log("a")
        views.close()
    assert inner.calls == ["a"] and inner.closed
