"""Process management for the rig's node set, like ``ros2 launch`` without the launch package.

Each node runs as its own process, in the caller's environment (its ``ROS_DOMAIN_ID`` and
discovery range are used as they are), with stdout and stderr going to ``<log_dir>/<node>.log``:
forked from the caller, which imports the node's module once for all of them
(:mod:`.forked_process`), or where forking is not safe (or :data:`FORK_ENV` is ``0``) started as
``python -m ersfd_rig.nodes.<module> --ros-args --params-file ...``. Shutdown is what a
terminal's Ctrl-C does to ``ros2 launch``: SIGINT to every node, a grace period, then SIGTERM
and finally SIGKILL for a node that still hangs; the recorders stop last, once the other nodes
have exited, so that they take everything those published.

    nodes = rig_nodes(rig_file=None, overrides=[], simulator={"real_time_factor": 20.0})
    with NodeSet(nodes, log_dir) as running:
        ...   # running.check() raises NodeFailed if a node died, with its log's tail

``rig_nodes(..., namespace="rig_a")`` puts the node set in ``/rig_a`` (``-r __ns:=/rig_a``) with
its simulated clock on ``/rig_a/clock`` (``-r /clock:=/rig_a/clock``, see
:mod:`ersfd_rig.recording.rig_namespace`); one NodeSet may hold several rigs' nodes, each known
by its qualified name (``rig_a/simulator``, logging to ``rig_a.simulator.log``).
"""
from __future__ import annotations

import copy
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ersfd_rig.recording import rig_namespace

from .forked_process import ForkedProcess, fork_is_safe
from .parent_process import PARENT_ENV
from .shm_segments import remove_dead_segments

PACKAGE_ROOT = Path(__file__).resolve().parents[2]   # the directory holding ersfd_rig/
SHUTDOWN_GRACE = 10.0   # s, from SIGINT to SIGTERM
DDS_TRANSPORTS = "UDPv4"
"""Fast DDS builtin transports of the rig's processes (``FASTDDS_BUILTIN_TRANSPORTS``): UDP, no
shared memory. Fast DDS 2.14's shared-memory transport does not survive a peer killed mid-run:
after a SIGKILLed node, a survivor can die with SIGSEGV while destroying its node
(``SharedMemChannelResource::release`` under ``rcl_node_fini`` locking a mutex in a port segment
already unmapped). Over UDP a dead peer is only silence.

Under ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` this variable is not read: rmw_fastrtps_cpp
(8.4) then replaces the builtin transports by its own, shared memory and UDPv4. There
:data:`DDS_LOCALHOST_PROFILES` keeps the data off shared memory instead."""
DDS_PROFILES = PACKAGE_ROOT / "config" / "fastdds_profiles.xml"
"""Fast DDS XML profiles of the rig's processes (``FASTRTPS_DEFAULT_PROFILES_FILE``): reliable
writers send heartbeats every 0.1 s, so a datagram lost in a burst of probe blocks is repaired
before a recorder that stops soon after has gone (the file says why)."""
DDS_LOCALHOST_PROFILES = PACKAGE_ROOT / "config" / "fastdds_profiles_localhost.xml"
""":data:`DDS_PROFILES` for localhost discovery: the same writer profile, and a participant
profile whose default unicast locator is UDPv4 127.0.0.1, so no participant announces (or opens
another's) shared-memory port, which rmw's transports under localhost discovery would otherwise
carry all data through (the file says why)."""
KILL_GRACE = 3.0        # s, from SIGTERM to SIGKILL
FORK_ENV = "ERSFD_RIG_FORK"
"""Environment variable: ``0`` starts every node process as a new interpreter (``python -m
ersfd_rig.nodes.<module>``) instead of forking it from the command (:mod:`.forked_process`), for
a profiler or a debugger that follows exec'd processes."""


class NodeFailed(RuntimeError):
    """A node process exited (or never came up); the message holds the tail of its log,
    ``node`` its name and ``exit_code`` its return code (negative: the signal that killed it)."""

    def __init__(self, message: str, node: str = "", exit_code: int | None = None):
        super().__init__(message)
        self.node = node
        self.exit_code = exit_code


@dataclass
class NodeSpec:
    """A node to launch: ROS node name, module under ersfd_rig.nodes, ROS parameters, and the
    rig's namespace ("" = none; checked by :func:`~ersfd_rig.recording.rig_namespace.check_namespace`)."""

    name: str
    module: str
    parameters: dict = field(default_factory=dict)
    namespace: str = ""

    def __post_init__(self):
        self.namespace = rig_namespace.check_namespace(self.namespace)

    @property
    def qualified_name(self) -> str:
        """``rig_a/simulator``, or ``simulator`` without a namespace."""
        return rig_namespace.status_name(self.namespace, self.name)

    @property
    def parameter_key(self) -> str:
        """The params file's key of this node: its fully qualified name in a namespace
        (``/rig_a/simulator``), else its name."""
        return rig_namespace.topic(self.namespace, self.name) if self.namespace else self.name

    @property
    def records(self) -> bool:
        """Whether this node records (recorders stop last: :meth:`NodeSet.stop`)."""
        return self.module == "recorder"

    def parameters_document(self) -> dict:
        """The ``--params-file`` content."""
        return {self.parameter_key: {"ros__parameters": self.parameters}}

    @property
    def module_name(self) -> str:
        """The node's module, whose ``main(argv)`` runs it."""
        return f"ersfd_rig.nodes.{self.module}"

    @property
    def preload(self) -> tuple[str, ...]:
        """The modules a forked node shares with its parent: its own."""
        return (self.module_name,)

    def arguments(self, params_path: Path) -> list[str]:
        """The node's command-line arguments (after ``python -m MODULE``)."""
        return ["--ros-args", "-r", f"__node:={self.name}", *rig_namespace.ros_arguments(self.namespace),
                "--params-file", str(params_path)]

    def command(self, params_path: Path) -> list[str]:
        """The command that runs the node in an interpreter of its own."""
        return [sys.executable, "-m", self.module_name, *self.arguments(params_path)]


@dataclass
class HostSpec:
    """Several rigs' nodes of one kind in one process (:mod:`ersfd_rig.nodes.rig_host`): node
    ``/<rig>/<kind>`` for each rig namespace of ``rigs`` (namespace -> that rig's parameters, over
    the shared ``parameters``). ``name`` names the process and its log."""

    name: str
    kind: str
    rigs: dict
    parameters: dict = field(default_factory=dict)

    @property
    def qualified_name(self) -> str:
        """The process's name (its nodes are ``/<rig>/<kind>``)."""
        return self.name

    @property
    def records(self) -> bool:
        """Whether this process records (recorders stop last: :meth:`NodeSet.stop`)."""
        return self.kind == "recorder"

    def parameters_document(self) -> dict:
        # copies: rcl's parameter-file parser refuses the YAML aliases shared values would become
        return {f"/{rig}/{self.kind}": {"ros__parameters": copy.deepcopy({**self.parameters, **own})}
                for rig, own in self.rigs.items()}

    module_name = "ersfd_rig.nodes.rig_host"

    @property
    def preload(self) -> tuple[str, ...]:
        """The modules a forked host shares with its parent: the host's and its nodes' (which
        the host imports only once it runs)."""
        return self.module_name, f"ersfd_rig.nodes.{self.kind}"

    def arguments(self, params_path: Path) -> list[str]:
        """The host's command-line arguments (after ``python -m MODULE``)."""
        return ["--node", self.kind, "--rigs", ",".join(self.rigs), "--ros-args", "--params-file", str(params_path)]

    def command(self, params_path: Path) -> list[str]:
        """The command that runs the host in an interpreter of its own."""
        return [sys.executable, "-m", self.module_name, *self.arguments(params_path)]


def rig_nodes(rig_file: str | None, overrides: list[str], damper_type: str = "", *, simulator: dict | None = None,
              ramp_controller: dict | None = None, analysis: dict | None = None,
              recorder: dict | None = None, bridge: dict | None = None, namespace: str = "") -> list[NodeSpec]:
    """The node set of a run-up: simulator, ramp_controller, analysis (and recorder, Foxglove
    bridge if given).

    ``rig_file``/``overrides``/``damper_type`` go to every node that loads the rig; the dicts add
    node parameters; ``namespace`` is the rig's (all its nodes'). The ramp controller runs on sim time (/clock from the simulator); the
    recorder stamps log times with the wall clock, as ``ros2 bag record`` does by default (a
    replay at rate 1 then runs at the pace of the original run, and it takes no /clock callbacks).
    """
    rig = {"rig_file": str(rig_file or ""), "rig_overrides": list(overrides) or [""], "damper_type": damper_type}
    sim_time = {"use_sim_time": True}
    ns = rig_namespace.check_namespace(namespace)
    specs = [NodeSpec("simulator", "simulator", {**rig, **(simulator or {})}, ns),
             NodeSpec("ramp_controller", "ramp_controller", {**sim_time, **(ramp_controller or {})}, ns),
             NodeSpec("analysis", "analysis", {**rig, **(analysis or {})}, ns)]
    if recorder is not None:
        specs.append(NodeSpec("recorder", "recorder", dict(recorder), ns))
    if bridge is not None:
        specs.append(NodeSpec("foxglove_bridge", "foxglove_bridge", dict(bridge), ns))
    return specs


def localhost_discovery(env) -> bool:
    """Whether ROS 2 (Jazzy's rcl) limits discovery to this machine in the environment ``env``:
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, or the deprecated ``ROS_LOCALHOST_ONLY=1``,
    which rcl reads as that range."""
    return (env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
            or env.get("ROS_LOCALHOST_ONLY") == "1")


def dds_environment(env) -> dict:
    """The Fast DDS settings of a rig process started in the environment ``env``: the transports
    (:data:`DDS_TRANSPORTS`) and the XML profiles file (:data:`DDS_LOCALHOST_PROFILES` under
    localhost discovery, :data:`DDS_PROFILES` otherwise), each unless ``env`` already sets it."""
    profiles = DDS_LOCALHOST_PROFILES if localhost_discovery(env) else DDS_PROFILES
    chosen = {"FASTDDS_BUILTIN_TRANSPORTS": DDS_TRANSPORTS, "FASTRTPS_DEFAULT_PROFILES_FILE": str(profiles)}
    return {name: env.get(name, value) for name, value in chosen.items()}


def use_dds_environment(environ=os.environ) -> None:
    """Put :func:`dds_environment` into this process's own environment, before its first ROS
    node: a command or test process talking to the rig's nodes then uses the transports and
    profiles they use (a participant with shared-memory ports beside them would draw their data
    onto those ports again)."""
    environ.update(dds_environment(environ))


def child_environment(base: dict | None = None) -> dict:
    """The caller's environment, with this ersfd_rig first on PYTHONPATH (same code in the nodes)
    and the Fast DDS settings of :func:`dds_environment`."""
    env = dict(os.environ if base is None else base)
    paths = [str(PACKAGE_ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.update(dds_environment(env))
    return env


def fork_from_environment(environ=os.environ) -> bool:
    """Whether :data:`FORK_ENV` lets a NodeSet fork its processes (unset or ``1``: yes; ``0``: no);
    ValueError for any other value."""
    value = environ.get(FORK_ENV, "1")
    if value not in ("0", "1"):
        raise ValueError(f"environment variable {FORK_ENV} = {value!r}; allowed: 1 (fork the node processes "
                         f"from the command where safe) or 0 (a new interpreter per node)")
    return value == "1"


class NodeProcess:
    """One running node process: forked from this process when ``fork`` (the node's module
    imported here first, :mod:`.forked_process`), else a new interpreter (``popen`` either way:
    ``pid``, ``poll``, ``wait``, ``send_signal``, ``returncode``)."""

    def __init__(self, spec: NodeSpec | HostSpec, log_dir: Path, env: dict, fork: bool = False):
        self.spec = spec
        stem = spec.qualified_name.replace("/", ".")
        self.log_path = log_dir / f"{stem}.log"
        params_path = log_dir / f"{stem}.params.yaml"
        params_path.write_text(yaml.safe_dump(spec.parameters_document()))
        self._log = open(self.log_path, "wb")
        env = {**env, PARENT_ENV: str(os.getpid())}
        if fork:
            self.popen = ForkedProcess(spec.module_name, spec.arguments(params_path), env, self._log.fileno(),
                                       spec.preload, name=spec.qualified_name)
        else:
            self.popen = subprocess.Popen(spec.command(params_path), stdout=self._log,
                                          stderr=subprocess.STDOUT, env=env, stdin=subprocess.DEVNULL,
                                          start_new_session=True)

    @property
    def name(self) -> str:
        """The node's qualified name (``rig_a/simulator``; ``simulator`` without a namespace)."""
        return self.spec.qualified_name

    def alive(self) -> bool:
        return self.popen.poll() is None

    def log_tail(self, lines: int = 15) -> str:
        if not self._log.closed:   # also read after stop()
            self._log.flush()
        try:
            text = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join(text[-lines:])

    def signal(self, sig) -> None:
        if self.alive():
            self.popen.send_signal(sig)

    def close_log(self) -> None:
        self._log.close()


class NodeSet:
    """Start the given nodes as processes; stop them all (SIGINT, wait, SIGTERM, SIGKILL; the
    recorders last) on exit.

    With ``fork`` the processes are forked from this one where that is safe
    (:func:`~.forked_process.fork_is_safe`, checked at :meth:`start`), each node's module imported
    here once and shared; else each is a new interpreter. ``fork=None`` (the default) reads
    :data:`FORK_ENV` (fork unless it is ``0``)."""

    def __init__(self, specs: list[NodeSpec | HostSpec], log_dir: str | Path, env: dict | None = None,
                 fork: bool | None = None):
        self.specs = list(specs)
        self.log_dir = Path(log_dir)
        self.env = child_environment(env)
        self.fork = fork_from_environment() if fork is None else bool(fork)
        self.forked = False
        self.processes: list[NodeProcess] = []
        self.exit_codes: dict[str, int] = {}

    def __enter__(self) -> "NodeSet":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.forked = self.fork and fork_is_safe()
        for spec in self.specs:
            self.processes.append(NodeProcess(spec, self.log_dir, self.env, fork=self.forked))

    def process(self, name: str) -> NodeProcess:
        for p in self.processes:
            if p.name == name:
                return p
        raise KeyError(name)

    def check(self) -> None:
        """Raise NodeFailed naming the first node process that has exited, with its log's tail."""
        for p in self.processes:
            if not p.alive():
                code = p.popen.returncode
                how = f"was killed by signal {-code}" if code < 0 else f"exited with code {code}"
                raise NodeFailed(f"node {p.name} {how}; log {p.log_path}:\n{p.log_tail()}", p.name, code)

    def stop(self, grace: float = SHUTDOWN_GRACE) -> dict[str, int]:
        """Stop every node, the recorders last; exit codes by name.

        Each group gets SIGINT, up to ``grace`` s, then SIGTERM, then SIGKILL. The recorders stop
        only once every other node has exited: a node's last messages, and any it is still
        repairing after a lost datagram, reach a recorder that is still listening (each node waits
        for its reliable readers' acknowledgements before it exits, :mod:`.node_process`). A node
        that died by a signal left its shared-memory segment behind: the segments of dead
        participants are removed then (:func:`~.shm_segments.remove_dead_segments`)."""
        recorders = [p for p in self.processes if p.spec.records]
        for group in ([p for p in self.processes if p not in recorders], recorders):
            self._stop_group(group, grace)
        for p in self.processes:
            self.exit_codes[p.name] = p.popen.returncode
            p.close_log()
        if any(code is not None and code < 0 for code in self.exit_codes.values()):
            remove_dead_segments()
        return dict(self.exit_codes)

    def _stop_group(self, group: list[NodeProcess], grace: float) -> None:
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, KILL_GRACE), (signal.SIGKILL, KILL_GRACE)):
            stuck = [p for p in group if p.alive()]
            for p in stuck:
                p.signal(sig)
            if stuck:
                self._wait_all(stuck, wait)

    @staticmethod
    def _wait_all(processes: list[NodeProcess], timeout: float) -> None:
        deadline = time.monotonic() + timeout
        for p in processes:
            try:
                p.popen.wait(max(deadline - time.monotonic(), 0.0))
            except subprocess.TimeoutExpired:
                pass
