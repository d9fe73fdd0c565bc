"""A node process's main: signals, crash reports, dying with the launcher, receive buffers for
bursts of large messages, a quiet shutdown.

:func:`run` is every node module's ``main()`` (and ``ersfd-rig bridge``'s): the node spins until
SIGINT/SIGTERM, then its ``close()``, the delivery of what it published, its destruction and the
context's shutdown follow in order.
"""
from __future__ import annotations

import faulthandler
import gc
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .parent_process import die_with_parent
from .shutdown import ShutdownSignals
from .socket_buffers import enlarge_receive_buffers


ACK_TIMEOUT = 1.0
"""s (wall): at shutdown, how long a process waits in all for its reliable readers to acknowledge
what its nodes published (:func:`deliver_published`). A reader of a killed node stays matched
until its lease runs out, so the wait is bounded."""


def deliver_published(nodes, timeout: float = ACK_TIMEOUT) -> bool:
    """Wait until every reliable reader has acknowledged all that ``nodes`` published, ``timeout``
    s at most in all; whether they all had.

    A node's last messages may still be in flight, or lost and awaiting the writer's next
    heartbeat; they are delivered only while the writer exists, so the process waits before it
    destroys its publishers (the launcher keeps the recorders listening until then)."""
    deadline = time.monotonic() + timeout
    for node in nodes:
        for publisher in node.publishers:
            left = deadline - time.monotonic()
            if left <= 0.0 or not publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                return False
    return True


def freeze_startup_objects() -> None:
    """Collect, then exempt every object alive now from later garbage collections (``gc.freeze``).

    A node imports numpy, scipy, numba and rclpy: a great many objects that live as long as the
    process. Python's full (generation 2) collections traverse them all, each time, and those
    pauses are the tail of the curve latency. Frozen, they are never traversed again.
    """
    gc.collect()
    gc.freeze()


def start_node_process() -> None:
    """What every node process does once its signal handlers are set (after ``rclpy.init``): a
    crash in a C extension leaves every thread's Python stack in its log (``faulthandler``), and
    it dies with the launcher (:func:`die_with_parent`)."""
    faulthandler.enable()
    die_with_parent()


def run(node_factory, args=None, executor_factory=None, after_spin=None) -> int:
    """Create the node, spin it until SIGINT/SIGTERM (:class:`ShutdownSignals`), then shut down
    quietly (exit code 0).

    ``node_factory()`` builds the node after rclpy.init; a configuration error (ValueError) is
    printed as one line and gives exit code 2. ``after_spin(node, executor)``, if given, runs
    once the spin has ended, with the context still up (the recorder takes the messages the
    middleware still holds). The node's ``close()`` (if any) runs before the node is destroyed.
    """
    after = None if after_spin is None else (lambda nodes, executor: after_spin(nodes[0], executor))
    name = getattr(node_factory, "__name__", "node")
    return run_nodes(lambda: [node_factory()], args, executor_factory, after, name=name)


def run_nodes(nodes_factory, args=None, executor_factory=None, after_spin=None, name: str = "node",
              poll: float | None = None) -> int:
    """:func:`run` for several nodes in one process (one executor, one DDS participant): a rig
    host. ``nodes_factory()`` returns the list of nodes (it may start their shared work);
    ``after_spin(nodes, executor)`` as in :func:`run`; every node's ``close()`` runs, in reverse
    order, before any is destroyed. ``poll`` [s]: an executor without guard conditions
    (rclpy's EventsExecutor) looks for a shutdown request this often instead of being woken."""
    signals = ShutdownSignals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    start_node_process()
    nodes = []
    executor = (executor_factory or SingleThreadedExecutor)()
    code = 0
    try:
        nodes = list(nodes_factory())
        enlarge_receive_buffers()   # the participant's sockets exist now (socket_buffers says why)
        if poll is None:
            signals.attach(nodes[0])
        for node in nodes:
            executor.add_node(node)
        freeze_startup_objects()
        signals.spin(executor, poll)
        if after_spin is not None:
            after_spin(nodes, executor)
    except ValueError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        code = 2
    finally:
        for node in reversed(nodes):
            close = getattr(node, "close", None)
            if close is not None:
                close()
        if nodes and rclpy.ok():   # close() may publish a last message (the simulator's STOPPED state)
            deliver_published(nodes)
        executor.shutdown(timeout_sec=2.0)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
