"""One rclpy node of its own context, spun in a daemon thread, and its careful teardown.

A client used from a user's script (:class:`~ersfd_rig.nodes.run_up_client.RunUpClient`,
:class:`~ersfd_rig.nodes.fleet_client.FleetClient`, the balancing client's probe node) needs
callbacks served while the script's own thread waits or sends: a ``SingleThreadedExecutor``
turns ``spin_once`` in a thread of its own until a stop event is set. Its own
``rclpy.Context`` keeps it apart from any other rclpy use in the process (a second client, a
test's node) and lets it shut down alone.

Teardown is the delicate part. Destroying rclpy entities while another thread spins them is a
segfault (ros2/rclpy#255, #260), so :meth:`SpinThread.close` first stops the thread and joins it
for up to ``close_wait`` s. If a callback hangs past that, the entities are left for the process's
exit with a warning on stderr (a later ``close()`` finishes the teardown once the thread has
stopped). Otherwise the executor shuts down first (it drops its wait in progress, which holds
the entities in use), then the given entities, the node and the context go.

Create the node's entities between construction and :meth:`SpinThread.start`, so the first
wait already holds them. Times are wall seconds.
"""
from __future__ import annotations

import sys
import threading

import rclpy
from rclpy.executors import SingleThreadedExecutor

from .lean_node import LeanNode

SPIN_PERIOD = 0.05   # s (wall) the spin thread waits for work per turn: how soon it sees the stop event
CLOSE_WAIT = 5.0     # s (wall) close() waits for the spin thread to stop
EXECUTOR_SHUTDOWN_WAIT = 2.0   # s (wall) close() gives the stopped executor to finish its work


class SpinThread:
    """``node`` (named ``node_name`` under ``namespace``) on its own ``context``, spun by
    ``executor`` in a daemon thread from :meth:`start` until :meth:`close`; a context manager
    (start on enter, close on exit). Module docstring for the teardown."""

    def __init__(self, node_name: str, namespace: str = "", close_wait: float = CLOSE_WAIT,
                 spin_period: float = SPIN_PERIOD):
        if not close_wait > 0:
            raise ValueError(f"close_wait = {close_wait} s; must be > 0 s")
        if not spin_period > 0:
            raise ValueError(f"spin_period = {spin_period} s; must be > 0 s")
        self.close_wait, self.spin_period = float(close_wait), float(spin_period)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        try:
            self.node = LeanNode(node_name, context=self.context, namespace=namespace)
            self.executor = SingleThreadedExecutor(context=self.context)
            self.executor.add_node(self.node)
        except BaseException:   # e.g. an invalid node name: the context is not left initialised
            rclpy.try_shutdown(context=self.context)
            raise
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=node_name, daemon=True)
        self._owned: list = []
        self.closed = False

    def own(self, entity):
        """Destroy ``entity`` (anything with ``destroy()``, e.g. an action client, which
        ``destroy_node`` leaves alone) before the node at :meth:`close`; returns it."""
        self._owned.append(entity)
        return entity

    def start(self) -> "SpinThread":
        """Start spinning (once; a second call does nothing)."""
        if self._thread.ident is None and not self._stop.is_set():
            self._thread.start()
        return self

    def running(self) -> bool:
        """Whether the spin thread is alive."""
        return self._thread.is_alive()

    def close(self) -> bool:
        """Stop spinning and destroy the owned entities, the node and the context; True once done.

        False, with a warning on stderr, if the spin thread has not stopped within
        ``close_wait`` s (a callback that hangs): nothing is destroyed then (module docstring).
        Idempotent: after a successful close, further calls return True at once."""
        if self.closed:
            return True
        self._stop.set()
        if self._thread.ident is not None:
            self._thread.join(timeout=self.close_wait)
        if self._thread.is_alive():
            print(f"warning: the {self._thread.name} spin thread did not stop in {self.close_wait:g} s; "
                  f"its node is left to the process's exit", file=sys.stderr)
            return False
        self.executor.shutdown(timeout_sec=EXECUTOR_SHUTDOWN_WAIT)
        for entity in self._owned:
            entity.destroy()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self.closed = True
        return True

    def __enter__(self) -> "SpinThread":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=self.spin_period)
