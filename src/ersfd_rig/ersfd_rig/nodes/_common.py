"""Helpers the rig's nodes share: described parameters, message conversions, QoS, a clean main.

Nothing here knows about a particular node; each node module declares its own parameters.
"""
from __future__ import annotations

import array
import ctypes
import faulthandler
import math
import os
import signal
import sys
import threading
import time

import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from builtin_interfaces.msg import Duration, Time

PROBE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
"""Probe blocks and bearing forces: reliable with a deep queue, so a busy subscriber rides out
scheduling hiccups; a sustained overload shows as gaps in ProbeBlock.sequence."""

STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE)
"""Rig state and /clock-rate topics."""

LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""The latest value is kept for late joiners (the curve, the speed set-point)."""

EVENT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""Events (fault_events): the last 100 kept for late joiners, so a recorder has every one."""

SETPOINT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""A subscriber that needs every speed set-point, not only the latest (the analysis node: its curve
starts at the RAMP one). With depth 1, a node busy with a backlog of probe blocks at full speed
found only the DWELL set-point that had overwritten the RAMP one, and never started the curve."""


COALESCE = 0.004
"""s (wall): how long a draining subscription that found its queue empty waits once for more."""
DRAIN_LIMIT = 64
"""Most messages one wake-up of a draining subscription takes (so timers and other topics still run)."""
DRAIN_WALL = 0.1
"""s (wall): a draining subscription takes no more messages once a wake-up has lasted this long.
Probe blocks of 1 s took the analysis node tens of ms each: 64 of them kept a RAMP set-point
waiting for seconds, and the curves published meanwhile held blocks from before the ramp."""


def create_draining_subscription(node, msg_type, topic: str, callback, qos, *, raw: bool = False,
                                 with_info: bool = False, on_batch=None, coalesce: float = COALESCE,
                                 limit: int = DRAIN_LIMIT, max_wall: float = DRAIN_WALL):
    """A subscription that, once woken, takes every message already queued (up to ``limit``).

    rclpy's executors rebuild the whole wait set in Python for every message they take, one
    message per subscription per wait: at the rig's rates (1,000 probe blocks per wall second at
    20x real time, plus forces, state and clock) that rebuild, not the callback, was most of a
    node's CPU. This takes the queue the way ``rclpy.wait_for_message`` takes a message, so one
    rebuild serves a burst; and a wake-up that finds nothing behind its first message waits
    ``coalesce`` s once (sleeping, no CPU) to let a burst build up: latency up to ``coalesce``
    for one rebuild per ~``coalesce`` x rate messages instead of one per message.

    ``callback(msg)`` (``callback(msg, info)`` with ``with_info``) runs once per message, in
    order; ``on_batch()``, if given, after the messages of one wake-up. A wake-up ends after
    ``limit`` messages or ``max_wall`` s, whichever first, so the node's other subscriptions
    and timers are served between long messages.
    """
    holder = []

    def take(left: int, deadline: float) -> int:
        sub = holder[0]
        while left > 0 and time.monotonic() < deadline:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                break
            callback(*taken) if with_info else callback(taken[0])
            left -= 1
        return left

    def take_queued(started: float) -> None:
        deadline = started + max_wall
        left = take(limit - 1, deadline)
        if left == limit - 1 and coalesce > 0 and time.monotonic() + coalesce < deadline:
            time.sleep(coalesce)
            take(left, deadline)
        if on_batch is not None:
            on_batch()

    # rclpy picks message-only or message-and-info delivery from the callback's signature
    if with_info:
        def on_message(msg, info):
            started = time.monotonic()
            callback(msg, info)
            take_queued(started)
    else:
        def on_message(msg):
            started = time.monotonic()
            callback(msg)
            take_queued(started)

    holder.append(node.create_subscription(msg_type, topic, on_message, qos, raw=raw))
    return holder[0]


# --- parameters ------------------------------------------------------------------------------

def declare(node, name: str, default, description: str, lo=None, hi=None, read_only: bool = False):
    """Declare a parameter with a ParameterDescriptor; ``lo``/``hi`` add a Floating/IntegerRange.

    rclpy enforces the range on every later change and rejects it with a reason naming the
    bounds; node-specific checks go in the node's on-set-parameters callback.
    """
    descriptor = ParameterDescriptor(name=name, description=description, read_only=read_only)
    if lo is not None:
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise TypeError(f"parameter {name}: a range needs a numeric default, got {default!r}")
        if isinstance(default, int):
            descriptor.type = ParameterType.PARAMETER_INTEGER
            descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        else:
            descriptor.type = ParameterType.PARAMETER_DOUBLE
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                                  step=0.0)]
    return node.declare_parameter(name, default, descriptor).value


# --- messages --------------------------------------------------------------------------------

def float_array(values) -> array.array:
    """A float64 ``array.array`` (what rosidl fields take without a per-element Python check)."""
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


def as_numpy(field) -> np.ndarray:
    """A float64[] message field as a numpy array (zero-copy for array.array)."""
    return np.frombuffer(field, dtype=np.float64) if isinstance(field, array.array) else np.asarray(field, float)


def time_msg(nanoseconds: int) -> Time:
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def duration_msg(nanoseconds: int) -> Duration:
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return Duration(sec=sec, nanosec=nsec)


def seconds(stamp) -> float:
    """A builtin_interfaces Time or Duration as seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def finite(value: float, fallback: float = 0.0) -> float:
    """``value`` if finite, else ``fallback``: nothing the rig publishes is NaN."""
    value = float(value)
    return value if math.isfinite(value) else fallback


def finite_array(values) -> np.ndarray:
    """``values`` as float64 with every non-finite entry 0: :func:`finite` for a whole array."""
    values = np.asarray(values, dtype=np.float64)
    return np.where(np.isfinite(values), values, 0.0)


# --- process entry point ---------------------------------------------------------------------

def freeze_startup_objects() -> None:
    """Collect, then exempt every object alive now from later garbage collections (``gc.freeze``).

    A node imports numpy, scipy, numba and rclpy: some 100,000 objects that live as long as the
    process. Python's full (generation 2) collections traverse them all, each time: measured in
    the analysis node, 50-120 ms with the rig at 20x real time, every few seconds, which is
    the tail of the curve latency. Frozen, they are never traversed again.
    """
    import gc

    gc.collect()
    gc.freeze()


PR_SET_PDEATHSIG = 1   # prctl(2) option, <linux/prctl.h>


def start_node_process() -> None:
    """What every node process does once its signal handlers are set (after ``rclpy.init``): a
    crash in a C extension leaves every thread's Python stack in its log (``faulthandler``), and
    it dies with the launcher (:func:`die_with_parent`)."""
    faulthandler.enable()
    die_with_parent()


def die_with_parent() -> None:
    """If a launcher started this process (``ERSFD_RIG_PARENT_PID`` set, see
    :data:`ersfd_rig.launcher.PARENT_ENV`), have the kernel send SIGTERM when that parent exits,
    so a node never outlives a command that crashed; exit at once if it already has. Elsewhere
    (``ros2 run``/``ros2 launch``, not Linux) nothing changes."""
    from ersfd_rig.launcher import PARENT_ENV

    parent = os.environ.get(PARENT_ENV, "")
    if not parent or not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != int(parent):   # the parent died before prctl took effect
        raise SystemExit(f"launcher (pid {parent}) exited before this node started")


class ShutdownSignals:
    """SIGINT and SIGTERM as a request to stop, which the main thread carries out itself.

    rclpy's own handlers shut the context down from a thread of their own (its deferred
    signal handler) while the executor may be waiting on, or taking from, the node's entities
    in the main thread. That race showed as a failed ``take_message`` ("Unable to convert call
    argument") and, rarely, a SIGSEGV of a node stopped by SIGINT (a CI run's ramp controller).
    Here rclpy installs none (``SignalHandlerOptions.NO``): Python's handler writes the signal
    to a pipe (``signal.set_wakeup_fd``) from whichever thread the kernel chose, a watcher
    thread reads it, sets :attr:`requested` and triggers a guard condition of the node, which
    ends the executor's wait; :meth:`spin` then returns, and the caller destroys the node and
    shuts the context down in order. No KeyboardInterrupt is raised anywhere (inside a numba
    kernel one surfaced as a SystemError). Create it in the main thread, before rclpy.init.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.requested = threading.Event()
        self._guard = None
        read_end, write_end = os.pipe()
        os.set_blocking(write_end, False)   # required by set_wakeup_fd
        for signum in self.SIGNALS:
            signal.signal(signum, lambda *_: None)
        signal.set_wakeup_fd(write_end, warn_on_full_buffer=False)
        threading.Thread(target=self._watch, args=(read_end,), name="shutdown-signals", daemon=True).start()

    def attach(self, node) -> None:
        """Wake the executor that spins ``node`` when a signal comes (also one already come)."""
        self._guard = node.create_guard_condition(lambda: None)
        if self.requested.is_set():
            self._guard.trigger()

    def spin(self, executor) -> None:
        """Spin ``executor`` until a signal was requested."""
        while not self.requested.is_set():
            executor.spin_once()

    def _watch(self, read_end: int) -> None:
        os.read(read_end, 1)
        self.requested.set()
        guard = self._guard   # read after the flag: attach() sees the flag or this sees the guard
        if guard is not None:
            guard.trigger()


def run(node_factory, args=None, executor_factory=None) -> int:
    """Create the node, spin it until SIGINT/SIGTERM (:class:`ShutdownSignals`), then shut down
    quietly (exit code 0).

    ``node_factory()`` builds the node after rclpy.init; a configuration error (ValueError) is
    printed as one line and gives exit code 2. The node's ``close()`` (if any) runs before the
    node is destroyed.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    signals = ShutdownSignals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    start_node_process()
    node = None
    executor = (executor_factory or SingleThreadedExecutor)()
    code = 0
    try:
        node = node_factory()
        signals.attach(node)
        executor.add_node(node)
        freeze_startup_objects()
        signals.spin(executor)
    except ValueError as exc:
        print(f"{getattr(node_factory, '__name__', 'node')}: error: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            close = getattr(node, "close", None)
            if close is not None:
                close()
        executor.shutdown(timeout_sec=2.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


# --- the rig ---------------------------------------------------------------------------------

def declare_rig(node):
    """Declare ``rig_file``, ``rig_overrides`` and ``damper_type`` (read-only) and load the rig.

    ``rig_file``: YAML parameter file ('' = the shipped Table 1 rig); ``rig_overrides``:
    ``key=value`` strings as the CLI's ``--set``; ``damper_type``: '' (as the file), ersfd or sfd.
    Raises ParameterError (a ValueError) naming the bad key.
    """
    from ersfd_rig.physics.parameters import ParameterError, load_parameters, parse_overrides

    rig_file = declare(node, "rig_file", "", "rig parameter YAML file; empty: the shipped Table 1 rig",
                       read_only=True)
    overrides = declare(node, "rig_overrides", [""], "KEY=VALUE overrides of the rig file, as --set",
                        read_only=True)
    damper = declare(node, "damper_type", "", "damper model: ersfd | sfd; empty: as the rig file",
                     read_only=True)
    items = parse_overrides([o for o in overrides if o])
    if damper:
        if damper not in ("ersfd", "sfd"):
            raise ParameterError(f"parameter damper_type = {damper!r}; allowed: ersfd, sfd (or empty)")
        items["damper.type"] = damper
    return load_parameters(rig_file or None, items)


# --- back-pressure (ersfd_rig.back_pressure) ----------------------------------------------------

PROGRESS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""``probe_progress`` as a consumer publishes it: its latest report, also for a producer that starts later."""

PROGRESS_SUBSCRIPTION_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                                       reliability=ReliabilityPolicy.RELIABLE,
                                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""``probe_progress`` as a producer takes it. The topic has no key, so a reader's keep_last depth
holds the newest reports of all consumers together: with depth 1 the analysis node's report
overwrote the recorder's before the simulator took it, and the simulator waited for ever for a
recorder that had long caught up (measured: stalled at 18 blocks)."""

PROGRESS_HEARTBEAT = 0.5
"""s (wall): a consumer repeats its latest report this often even without progress, so no report
lost on the way can leave a producer waiting."""

PROGRESS_PERIOD = 0.01
"""s (wall): a consumer reports its progress at most this often while it takes blocks; what a
burst leaves unreported goes out with :meth:`ProgressReporter.flush` at the burst's end."""

PROGRESS_TICK = 0.1
"""s (wall): period of the reporter's timer (announcement, heartbeat, a report left pending).
Its only timer: at 100 Hz, timers like it were most of an idle node's CPU (a wait-set rebuild
in Python per wake-up)."""


class ProgressReporter:
    """A required consumer's side of the back-pressure: call :meth:`taken` with each probe
    block's sequence and :meth:`flush` when a burst of them ends; the progress goes out on
    ``probe_progress`` at most every PROGRESS_PERIOD during a burst and at once at its end.
    Before the first block it announces itself (next sequence 0) once the watched probes
    ``subscription`` has matched a publisher, so a producer waiting for it starts only when its
    blocks reach it. Thread-safe: the recorder reports from its writer thread."""

    def __init__(self, node, consumer: str, subscription=None):
        from ersfd_msgs.msg import ConsumerProgress

        self._msg = ConsumerProgress(consumer=consumer)
        self._publisher = node.create_publisher(ConsumerProgress, "probe_progress", PROGRESS_QOS)
        self.subscription = subscription   # the probes subscription (set later by a recorder)
        self._lock = threading.Lock()
        self._announced = False
        self._dirty = False
        self._last = 0.0
        node.create_timer(PROGRESS_TICK, self._tick)

    def taken(self, sequence: int) -> None:
        with self._lock:
            msg = self._msg
            msg.next_sequence = max(msg.next_sequence, int(sequence) + 1)
            msg.blocks_taken += 1
            self._dirty = self._announced = True
            if time.monotonic() - self._last >= PROGRESS_PERIOD:
                self._publish()

    def flush(self) -> None:
        """Report what :meth:`taken` left unreported (call at the end of a burst of blocks)."""
        with self._lock:
            if self._dirty:
                self._publish()

    def _tick(self) -> None:
        with self._lock:
            if not self._announced and self.subscription is not None and self.subscription.get_publisher_count() > 0:
                self._announced = True
                self._dirty = True
            if self._announced and (self._dirty or time.monotonic() - self._last >= PROGRESS_HEARTBEAT):
                self._publish()

    def _publish(self) -> None:
        self._dirty = False
        self._last = time.monotonic()
        self._msg.stamp = time_msg(time.time_ns())
        self._publisher.publish(self._msg)
