"""The rigs' theory curves solved off the start path: one worker thread, one solve per distinct rig.

A host of N analysis nodes (:mod:`ersfd_rig.nodes.rig_host`) would otherwise solve N
harmonic-balance curves (:func:`~ersfd_rig.analysis.theory.theory_curves`) one after the other
before any of its rigs takes a probe block. A node hands its solve to a :class:`TheorySolver`
instead, becomes ready at once, and takes the curve when :meth:`TheoryJob.done` says it is there.

- One worker thread solves the jobs in the order they were submitted (the solve is mostly Python
  and holds the GIL: more threads would not finish sooner, only slow the probe callbacks more).
- Jobs are keyed by what the theory depends on (the caller's ``key``: the rig's parameters and the
  speed grid): rigs with identical parameters share one job and one result.
- :meth:`TheoryJob.result` is the barrier where the theory must be there (a run's curve starts):
  a job the worker has not begun is solved at once in the caller's thread; one it is solving is
  waited for. The worker skips a job that is already taken.

A solve that raises keeps its exception: :meth:`TheoryJob.result` raises it, as the solve at start
would have.
"""
from __future__ import annotations

import collections
import threading
from typing import Callable, Hashable


class TheoryJob:
    """One theory solve: ``solve()`` run once, by the worker or by the first caller that needs it."""

    def __init__(self, solve: Callable[[], object]):
        self._solve = solve
        self._claim = threading.Lock()      # held by whoever runs the solve
        self._finished = threading.Event()
        self._value = None
        self._error: BaseException | None = None

    def done(self) -> bool:
        """True once the solve has finished (its value or its error is there)."""
        return self._finished.is_set()

    def run(self) -> bool:
        """Solve now in this thread unless someone else has begun or finished (then return at
        once); True if this call ran the solve."""
        if not self._claim.acquire(blocking=False):
            return False
        try:
            if self._finished.is_set():
                return False
            try:
                self._value = self._solve()
            except Exception as exc:   # kept for result(): the node reports it where it needs the theory
                self._error = exc
            self._finished.set()
            return True
        finally:
            self._claim.release()

    def result(self):
        """The solve's value (solved here if nobody has begun; waited for if the worker is on it)."""
        self.run()
        self._finished.wait()
        if self._error is not None:
            raise self._error
        return self._value


class TheorySolver:
    """A worker thread solving :class:`TheoryJob` s in submission order, one job per key."""

    def __init__(self, name: str = "theory-solver"):
        self._jobs: dict[Hashable, TheoryJob] = {}
        self._queue: collections.deque[TheoryJob] = collections.deque()
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._name = name
        self._worker: threading.Thread | None = None

    def submit(self, key: Hashable, solve: Callable[[], object]) -> TheoryJob:
        """The job of ``key``: the existing one if a rig with the same key asked before, else a new
        one queued for the worker (started on the first submission)."""
        with self._lock:
            job = self._jobs.get(key)
            if job is None:
                job = self._jobs[key] = TheoryJob(solve)
                self._queue.append(job)
                self._wake.notify()
            if self._worker is None:
                self._worker = threading.Thread(target=self._loop, name=self._name, daemon=True)
                self._worker.start()
            return job

    def _loop(self) -> None:
        while True:
            with self._lock:
                while not self._queue:
                    self._wake.wait()
                job = self._queue.popleft()
            job.run()   # returns at once for a job a caller took


_SHARED: TheorySolver | None = None
_SHARED_LOCK = threading.Lock()


def shared_solver() -> TheorySolver:
    """The process's one solver (every hosted analysis node of a host submits to it)."""
    global _SHARED
    with _SHARED_LOCK:
        if _SHARED is None:
            _SHARED = TheorySolver()
        return _SHARED
