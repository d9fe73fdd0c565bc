"""A rig host: many rigs' nodes in one process, the simulators stepped as one batch.

Importing numpy, scipy, numba and rclpy costs a node process about 2 s of CPU and tens of MB, so a
fleet of rigs as one process per node would spend minutes starting. A host runs one node per rig
and kind in one process (one executor, one DDS participant: rclpy's nodes in one context share
it), each under its rig's namespace (``/<rig>/simulator``, ``/<rig>/analysis``): every rig keeps
its own topics, parameters, services (``inject_fault``), back-pressure window and diagnostics,
exactly as when its node runs alone, so every tool that talks to one rig talks to a hosted one.
One node per rig rather than one node with namespaced publishers, because then a hosted rig is
the standalone node itself, not a second implementation of it.

The host spins its nodes with rclpy's EventsExecutor: the default executors rebuild the wait set
of every entity of every node in Python on each wake-up, so a host's executor cost would grow as
N^2 (N rigs' messages, each waking a rebuild over N rigs' entities); events cost per message.
For the same reason a hosted analysis node's subscriptions never sleep to coalesce a burst (that
sleep would hold every rig of the host).

The simulators (:class:`~ersfd_rig.nodes.simulator.Simulator` with ``hosted=True``) are stepped
together by :class:`SimulatorHost`: one :class:`~ersfd_rig.physics.integrator.BatchSimulation`
(the batch kernel run serially, one adaptive step per rig), one worker thread, lock-step blocks.
Per turn: wait for every rig's required consumers (each rig's
:class:`~ersfd_rig.pacing.back_pressure.ConsumerWindow`: zero loss per rig), apply each rig's due
faults, integrate one block of all rigs (each with its own speed command), publish each rig's
block on its node. Lock-step means:

- one block length for all (the rigs must share ``sample_rate``, ``block_duration``, ``start``
  and ``rtol``; else ValueError naming the parameter and both values); the host's blocks grow
  with the pace as a standalone simulator's do (``block_wall_period``, :class:`BlockSizer`), and
  end where any rig's next fault changes it;
- one pace: the smallest positive ``real_time_factor`` of the rigs (0 for all: as fast as the
  batch and the consumers go); the slowest consumer of any rig holds back all rigs;
- one simulated time: every rig publishes its own clock (``/<rig>/clock``, as a standalone rig
  does), and after every block all of them show the same time;
- a rig that diverges is dropped from the batch (its node reports STATUS_DIVERGED as a standalone
  one would); the others go on unchanged.

Run as ``python -m ersfd_rig.nodes.rig_host --node simulator --rigs rig0,rig1 --ros-args
--params-file FILE`` (a parameters file whose keys are the nodes' full names, ``/rig0/simulator``,
or ``/**`` for all); ``--node`` is ``simulator``, ``analysis`` or ``ramp_controller`` (the last two run one node
per rig, without batching).
"""
from __future__ import annotations

import argparse
import threading
import traceback

import numba
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.utilities import remove_ros_args

from ersfd_msgs.msg import RigState
from ersfd_rig.pacing.simulator_pacing import RealTimePace
from ersfd_rig.physics.integrator import BatchSimulation, rig_chunk
from ersfd_rig.recording import rig_namespace
from ersfd_rig.ros.node_process import run_nodes

SHUTDOWN_POLL = 0.1
"""s (wall): how often the host's executor looks for SIGINT/SIGTERM (rclpy's EventsExecutor has no
guard condition to be woken by)."""
NODE_KINDS = ("simulator", "analysis", "ramp_controller")


class RigSlot:
    """One rig of a :class:`BatchSimulation`, seen as the node's ``sim``: its time, speed and
    parameter changes (``row`` moves when rigs before it are dropped)."""

    def __init__(self, batch: BatchSimulation, row: int):
        self.batch, self.row = batch, row

    @property
    def time(self) -> float:
        return self.batch.time

    @property
    def speed(self) -> tuple[float, float, float]:
        """(omega [rad/s], alpha [rad/s^2], phi [rad]) at :attr:`time`."""
        return self.batch.speed_of(self.row)

    def change_parameters(self, params) -> None:
        """Rig ``row`` goes on with ``params`` (a fault; :meth:`BatchSimulation.change_rig`)."""
        self.batch.change_rig(self.row, params)


def _common(nodes, name: str, value_of):
    """The one value of setting ``name`` across the hosted simulators, else ValueError."""
    values = {value_of(n) for n in nodes}
    if len(values) > 1:
        raise ValueError(f"parameter {name} must be equal for all rigs of a host; got {sorted(map(str, values))}")
    return values.pop()


class SimulatorHost:
    """Steps the hosted simulators' rigs as one batch in one worker thread (module docstring)."""

    def __init__(self, nodes: list):
        if not nodes:
            raise ValueError("a simulator host needs at least one rig")
        self.nodes = list(nodes)
        self.sample_rate = _common(nodes, "sample_rate", lambda n: n.sample_rate)
        _common(nodes, "block_duration", lambda n: n.block_duration)
        start = _common(nodes, "start", lambda n: n.start_settings[0])
        rtol = _common(nodes, "rtol", lambda n: n.start_settings[2])
        self.stations = _common(nodes, "probes (stations)", lambda n: tuple(n.probe_model.stations))
        self.batch = BatchSimulation([n.params for n in nodes], start=start, rtol=rtol,
                                     omega0=[n.start_settings[1] for n in nodes])
        self.active = list(nodes)       # rigs still stepped, in the batch's row order
        for row, node in enumerate(nodes):
            node.sim = RigSlot(self.batch, row)
        self.sizer = nodes[0].block_sizer
        self.stop = threading.Event()
        for node in nodes:
            node._stop = self.stop        # a node's close() stops the host's loop
        self.turns = 0
        self._worker = threading.Thread(target=self._loop, name="simulator-host", daemon=True)

    def start(self) -> None:
        self._worker.start()

    def close(self) -> None:
        self.stop.set()
        if self._worker.is_alive():
            self._worker.join(timeout=5.0)

    @property
    def real_time_factor(self) -> float:
        """The pace of the lock-stepped rigs: the smallest positive factor asked (0: unbounded)."""
        asked = [n.real_time_factor for n in self.nodes if n.real_time_factor > 0]
        return min(asked) if asked else 0.0

    def _loop(self) -> None:
        try:
            self._integrate()
        except Exception as exc:  # a bug, not a rig state: every rig reports it and stays inspectable
            failure = (RigState.STATUS_ERROR, f"{type(exc).__name__}: {exc}")
            self.nodes[0].get_logger().error(f"simulator host stopped:\n{traceback.format_exc()}")
            while not self.stop.wait(0.5) and self.nodes[0].context.ok():
                for node in self.nodes:
                    node._publish_state(*failure)

    def _integrate(self) -> None:
        # the batch serially in this thread: the host shares the cores with the analysis host, and
        # numba's OpenMP workers spin between parallel chunks (4x the CPU of a serial run at N = 4)
        numba.set_num_threads(1)
        pace = RealTimePace(self.batch.time)
        while not self.stop.is_set() and self.active:
            for node in self.active:
                if not node._wait_for_consumers():
                    return
            if any(n._pace_reset.is_set() for n in self.nodes):
                for n in self.nodes:
                    n._pace_reset.clear()
                pace.restart(self.batch.time)
            samples = self._next_block()
            commands = [n._command for n in self.active]
            chunk, failed = self.batch.advance_tolerant(samples / self.sample_rate, [c[0] for c in commands],
                                                        [c[1] for c in commands], self.sample_rate, self.stations)
            if not self.nodes[0].context.ok():
                return
            for row, node in enumerate(self.active):
                if row not in failed:
                    node._publish_block(rig_chunk(chunk, row))
            if failed:
                self._drop(failed)
            self.turns += 1
            rtf = self.real_time_factor
            if rtf > 0:
                delay = pace.delay(self.batch.time, rtf)
                for node in self.active:
                    node._health["lag"] = pace.lag
                if delay > 0:
                    self.stop.wait(delay)
            self.sizer.turn_ended(samples / self.sample_rate)

    def _next_block(self) -> int:
        """Apply every rig's due faults; the samples of the next block (ending at the earliest
        next fault change of any rig, as a standalone simulator's block does at its own)."""
        t = self.batch.time
        for node in self.active:
            node._apply_faults()

        def next_change():
            dues = [n.faults.next_change(t, n.sim.speed[0], *n._command) for n in self.active]
            dues = [d for d in dues if d is not None]
            return min(dues) if dues else None
        return self.sizer.samples(self.real_time_factor, t, next_change)

    def _drop(self, failed: dict) -> None:
        """Take the diverged rigs out of the batch; their nodes report it, the others go on."""
        for row, exc in failed.items():
            node = self.active[row]
            node._diverged = str(exc)
            node.get_logger().error(f"integration diverged; probes stopped: {exc}")
            node._publish_state(RigState.STATUS_DIVERGED, node._diverged)
        self.batch.drop(list(failed))
        self.active = [n for row, n in enumerate(self.active) if row not in failed]
        for row, node in enumerate(self.active):
            node.sim.row = row


def node_class(kind: str):
    """The node class of ``kind`` (one of :data:`NODE_KINDS`), imported on demand."""
    if kind == "simulator":
        from ersfd_rig.nodes.simulator import Simulator
        return Simulator
    if kind == "analysis":
        from ersfd_rig.nodes.analysis import Analysis
        return Analysis
    if kind == "ramp_controller":
        from ersfd_rig.nodes.ramp_controller import RampController
        return RampController
    raise ValueError(f"--node {kind!r}; allowed: {', '.join(NODE_KINDS)}")


def build_nodes(kind: str, rigs: list[str]) -> list:
    """One node of ``kind`` per rig namespace of ``rigs`` (its topics and ``/clock`` under the
    namespace, as the launcher puts a standalone node: ``rig_namespace.ros_arguments``); for
    simulators, stepped by a started :class:`SimulatorHost` (whose ``close`` runs with the first
    node's)."""
    cls = node_class(kind)
    extra = {"analysis": {"hosted": True}, "simulator": {"hosted": True}}.get(kind, {})
    nodes = [cls(namespace=rig, cli_args=["--ros-args", *rig_namespace.ros_arguments(rig)], **extra) for rig in rigs]
    if kind != "simulator":
        return nodes
    host = SimulatorHost(nodes)
    first_close = nodes[0].close

    def close_host_then_node():
        host.close()
        first_close()
    nodes[0].close = close_host_then_node   # closed last (reverse order): the loop stops first
    nodes[0].host = host
    host.start()
    return nodes


def parse_rigs(text: str) -> list[str]:
    """Rig namespaces from ``a,b,site/c`` (each a valid ROS namespace, nested ones too:
    :func:`~ersfd_rig.recording.rig_namespace.check_namespace`), else ValueError."""
    rigs = [r.strip() for r in text.split(",") if r.strip()]
    try:
        rigs = [rig_namespace.check_namespace(r, "--rigs") for r in rigs]
    except ValueError as exc:
        raise ValueError(f"--rigs {text!r}: {exc}") from None
    if not rigs or "" in rigs or len(set(rigs)) != len(rigs):
        raise ValueError(f"--rigs {text!r}: give distinct rig namespaces, separated by commas")
    return rigs


def main(args=None) -> int:
    import sys
    argv = remove_ros_args(sys.argv if args is None else args)[1:]
    parser = argparse.ArgumentParser(prog="rig_host", description=__doc__.splitlines()[0])
    parser.add_argument("--node", required=True, choices=NODE_KINDS)
    parser.add_argument("--rigs", required=True, help="rig namespaces, comma-separated")
    opts = parser.parse_args(argv)
    rigs = parse_rigs(opts.rigs)
    return run_nodes(lambda: build_nodes(opts.node, rigs), args, executor_factory=EventsExecutor,
                     name=f"rig_host {opts.node}", poll=SHUTDOWN_POLL)


if __name__ == "__main__":
    raise SystemExit(main())
