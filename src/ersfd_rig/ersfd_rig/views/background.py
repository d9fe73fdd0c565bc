"""Views on a thread of their own, so the analysis node's probe callback hands their work over and goes on.

Logging to Rerun converts every batch, orbit and spectrum to Arrow in Python; on the probe
callback's thread that work delayed the curve updates of the blocks queued behind it.
:class:`BackgroundViews` wraps a views object (:class:`~.rerun_views.RunUpViews`) and makes every
call to it on one worker thread, in the order the calls were made: the views log exactly what
they would have logged on the caller's thread.

Contract:

- the wrapped methods return nothing (a call returns at once, before the work is done);
- arguments are not copied: a caller passes values it does not change afterwards (the session's
  samples, orbit snapshots, spectra and curve points are new objects, never mutated; ``start``,
  ``restart`` and ``finish`` read the session only for what is fixed by the time they are made);
- at most ``max_pending`` calls wait; a caller beyond that waits for the worker, so the views
  slow the caller (and, through its progress reports, the simulator) instead of growing without
  bound or dropping anything;
- a call that raised on the worker is raised again, as :class:`ViewsError` with it as the cause,
  from the caller's next call or from :meth:`close`; the calls after it are not made (the views'
  state is unknown), and :meth:`close` still closes the wrapped views, so a file stays readable;
- :meth:`close` waits for every pending call, then closes the wrapped views on the caller's thread;
- inside :meth:`caller_first` the worker starts no call (one already started finishes): the
  caller's own work there does not wait for the views' turn at the interpreter lock. The calls
  wait for the caller's next gap, or for a full queue (the caller's next call then lets them run,
  and waits as above), so the views lag the caller by at most ``max_pending`` calls.
"""
from __future__ import annotations

import contextlib
import queue
import threading

DEFAULT_MAX_PENDING = 1_000
"""calls; the analysis node makes about four per probe block (its waveforms, its bearing-force
block, a spectrum, curve points; an orbit every few rad/s), so the views may lag it by about 200
blocks (at max pace, of up to 2 s each). The calls' arguments are what the session keeps anyway,
or decimated from it."""


class ViewsError(Exception):
    """A views call failed on the worker thread (its exception is ``__cause__``). Not a RuntimeError:
    ``ros.node_process.run`` reads those as a shutdown race."""


class BackgroundViews:
    """Runs ``views``' method calls on one worker thread (module docstring)."""

    def __init__(self, views, max_pending: int = DEFAULT_MAX_PENDING, name: str = "views"):
        if int(max_pending) < 1:
            raise ValueError(f"max_pending: must be an integer >= 1 call, got {max_pending!r}")
        self._views = views
        self.address = getattr(views, "address", None)
        self._calls: queue.Queue = queue.Queue(maxsize=int(max_pending))
        self._failure: BaseException | None = None
        self._failure_call = ""
        self._closed = False
        self._caller_free = threading.Event()   # set: the worker may start a call
        self._caller_free.set()
        self._caller_depth = 0
        self._worker = threading.Thread(target=self._work, name=name, daemon=True)
        self._worker.start()

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        method = getattr(self._views, name)
        if not callable(method):
            raise AttributeError(f"{type(self._views).__name__}.{name} is not a method; BackgroundViews passes "
                                 "only method calls")

        def call(*args, **kwargs) -> None:
            self._raise_failure()
            if self._closed:
                raise ViewsError(f"views.{name}: the views are closed")
            item = (name, method, args, kwargs)
            try:
                self._calls.put_nowait(item)
            except queue.Full:
                with self._caller_waiting():
                    self._calls.put(item)

        call.__name__ = name
        setattr(self, name, call)   # found directly next time
        return call

    @contextlib.contextmanager
    def caller_first(self):
        """While inside, the worker starts no call (module docstring). Entered on the caller's
        thread, the one that makes the calls; may be nested."""
        self._caller_depth += 1
        self._caller_free.clear()
        try:
            yield
        finally:
            self._caller_depth -= 1
            if self._caller_depth == 0:
                self._caller_free.set()

    @contextlib.contextmanager
    def _caller_waiting(self):
        """The caller waits for the worker: let it run even inside :meth:`caller_first`."""
        self._caller_free.set()
        try:
            yield
        finally:
            if self._caller_depth:
                self._caller_free.clear()

    def drain(self) -> None:
        """Wait until every call made so far has run; raise a failure of any of them."""
        with self._caller_waiting():
            self._calls.join()
        self._raise_failure()

    def close(self) -> None:
        """Run the pending calls, stop the worker and close the wrapped views (once)."""
        if self._closed:
            return
        self._closed = True
        with self._caller_waiting():
            self._calls.put(None)
            self._worker.join()
        try:
            self._raise_failure()
        finally:
            self._views.close()

    def _work(self) -> None:
        while True:
            item = self._calls.get()
            self._caller_free.wait()
            try:
                if item is None:
                    return
                name, method, args, kwargs = item
                if self._failure is None:
                    try:
                        method(*args, **kwargs)
                    except BaseException as exc:   # kept for the caller, who decides
                        self._failure_call, self._failure = name, exc
            finally:
                self._calls.task_done()

    def _raise_failure(self) -> None:
        if self._failure is not None:
            raise ViewsError(f"views.{self._failure_call} failed: {self._failure}") from self._failure
