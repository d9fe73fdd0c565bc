"""Real-time scheduling for a thread that must wake on time: the player's release loop.

A replay releases each message at an absolute wall deadline (:mod:`.playback`), but a thread of
the default policy (SCHED_OTHER) that sleeps until then is only run when the kernel's fair
scheduler gets to it. On a loaded machine that is tens of milliseconds late: with two CPU-bound
processes (even at nice 19) in the player's session (its autogroup) beside a loaded 2-core
machine, a bare release loop woke up to ~140 ms late, and within 0.25 ms under SCHED_FIFO
(README, "Replay timing"). So the loop asks for the lowest real-time priority, SCHED_FIFO 1,
for as long as it runs: it sleeps nearly always, so it takes little CPU from anyone, and
Linux's real-time throttling (sched_rt_runtime_us) still bounds it.

Only the calling thread changes (Linux applies the policy per thread); threads it creates
inside inherit it. ``ersfd-rig play`` enters it before rclpy.init, so the middleware's threads
run at the same priority: a lock one of them holds is then never held up by the load while the
release loop's publish waits for it (a priority inversion that left one message ~100 ms late
when only the loop was real-time). Where the OS does not permit it (no CAP_SYS_NICE and no
RLIMIT_RTPRIO, or not Linux) the loop runs at the default policy and says so
(:attr:`TimingPriority.realtime` False), as ``ros2 bag play`` always does.
"""
from __future__ import annotations

import os

REALTIME_PRIORITY = 1
"""SCHED_FIFO priority asked for: the lowest, above every SCHED_OTHER thread and below any
real-time work the machine already runs."""


class TimingPriority:
    """Context manager: the calling thread at SCHED_FIFO :data:`REALTIME_PRIORITY` inside, its
    previous policy restored on exit. ``realtime`` says whether the OS granted it."""

    def __init__(self, enabled: bool = True):
        self.enabled = enabled
        self.realtime = False
        self._previous = None

    def __enter__(self) -> "TimingPriority":
        if not self.enabled or not hasattr(os, "sched_setscheduler"):
            return self
        previous = (os.sched_getscheduler(0), os.sched_getparam(0))
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
        except OSError:   # EPERM: not permitted here; the default policy stays
            return self
        self._previous, self.realtime = previous, True
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            policy, param = self._previous
            os.sched_setscheduler(0, policy, param)
            self._previous = None
