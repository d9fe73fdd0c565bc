"""The processes of a fleet's rigs, in one :class:`~ersfd_rig.ros.launcher.NodeSet`: by default
one simulator host stepping every rig of the part and one analysis host
(:mod:`ersfd_rig.nodes.rig_host`, as :class:`~ersfd_rig.ros.launcher.HostSpec`), else one node
set per rig, each under its namespace.

:func:`fleet_processes` is the one place the fleet command learns how rigs become processes: it
returns a NodeSet (``start()``, ``check()`` raising NodeFailed, ``stop()``, a context manager).
Each rig runs its simulator (at :data:`STARTUP_PACE` until the command sets the fleet's) and
analysis node (and recorder with ``record``); the fleet command sends the set-points itself, so
no ramp controller is started. ``analysis`` is not imported here (the ros layer stays below it):
the caller names the recording's parameter key. With ``foxglove`` one bridge without a
namespace serves every rig's topics and /diagnostics.

Layouts (:data:`LAYOUTS`):

- ``hosts``: two processes for the part's rigs, whatever their number (a node process spends
  about 2 s of CPU importing numpy, scipy, numba and rclpy; 2 x 32 of them would take minutes on
  two cores). Each rig keeps its own node, namespace, parameters, services and diagnostics (a
  hosted node is the standalone node). The simulator host's lock-step needs what the fleet
  gives by construction: every rig gets the same node parameters (``sample_rate``,
  ``block_duration``, ``start``, ``rtol``, the pace), since FLEET.yaml's spreads and overrides
  are rig parameters, not node parameters. One rig parameter can differ and matters to a host:
  the probe stations (one batch samples one set); rigs that differ there run ``per-rig``
  (:func:`host_refusal` says why). The recorders stay one process per rig: a recorder holds its
  rig's MCAP writer and file, and with ``--record`` the cost is one more process per rig (its
  imports are rclpy, numpy and mcap, without numba or scipy: a fraction of a simulator's).
- ``per-rig``: one simulator and one analysis process per rig (the layout before hosts; kept for
  the side-by-side measurement and the fallback).

Both layouts publish probe blocks of :func:`block_wall_period` wall seconds: at fleet scale each
block costs every subscriber a Python wake-up per rig, so the blocks grow with the part's size.

Each rig's parameters at t = 0 (spreads, overrides, wear at 0) are written to
``<run_dir>/rigs/NAME.yaml``, the rig file its nodes load, so the run can be rebuilt from it.
"""
from __future__ import annotations

from pathlib import Path

import yaml

from .launcher import HostSpec, NodeSet, NodeSpec, rig_nodes

STARTUP_PACE = 1.0
"""simulated s per wall s of a rig until the fleet command takes it over and sets its pace: a rig
that comes up before the command hears it stays near the start of its timeline (at rest) rather
than running ahead at the fleet's pace unplayed."""
BLOCK_WALL_PERIOD = 0.02
"""s (wall) a probe block spans at the rig's pace for a small fleet (the run-up's choice: few,
longer blocks when fast)."""
FLEET_BLOCK_RATE = 64.0
"""probe blocks per wall s over all the rigs of a part: the budget at which bench_fleet's 32 rigs
(0.5 s blocks) kept real time in two processes, where 0.1 s blocks cost twice the CPU."""
LAYOUTS = ("hosts", "per-rig")
HOSTED_KINDS = ("simulator", "analysis")
"""The node kinds the ``hosts`` layout puts in one process for all rigs of the part."""


def block_wall_period(rigs: int) -> float:
    """s (wall) one probe block spans for a part of ``rigs`` rigs: :data:`BLOCK_WALL_PERIOD`,
    longer where the part's blocks would exceed :data:`FLEET_BLOCK_RATE` per wall s."""
    return max(BLOCK_WALL_PERIOD, rigs / FLEET_BLOCK_RATE)


def rig_file(run_dir: Path, timeline) -> Path:
    """Writes the rig's parameters at t = 0 to ``<run_dir>/rigs/NAME.yaml``; returns the path."""
    path = Path(run_dir) / "rigs" / f"{timeline.name.replace('/', '.')}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(timeline.params.to_dict(), sort_keys=False), encoding="utf-8")
    return path


def rig_specs(timeline, run_dir: Path, record: str | None, wall_period: float = BLOCK_WALL_PERIOD,
              split: dict | None = None) -> list[NodeSpec]:
    """The nodes of one rig of the fleet, in its namespace (module docstring); ``record``: the
    recording's custom_data key of the rig's parameters (None: no recorder); ``wall_period``: s
    (wall) per probe block; ``split``: the recorder's ``max_bagfile_size`` / ``max_bagfile_duration``."""
    path = rig_file(run_dir, timeline)
    recorder = None
    if record is not None:
        recorder = {"output": str(Path(run_dir) / "recordings" / timeline.name.replace("/", ".")),
                    "custom_data": [f"{record}={yaml.safe_dump(timeline.params.to_dict(), sort_keys=False)}"],
                    **(split or {})}
    specs = rig_nodes(str(path), [], simulator={
        "real_time_factor": STARTUP_PACE, "block_wall_period": float(wall_period),
        "required_consumers": ["analysis"] + (["recorder"] if record is not None else [])},
        recorder=recorder, namespace=timeline.name)
    return [s for s in specs if s.name != "ramp_controller"]


def host_refusal(timelines) -> str | None:
    """Why the rigs of ``timelines`` cannot share a simulator host, or None: their probe
    stations must be one set (the batch samples one; parameter ``probes``)."""
    stations = {tuple(p.station for p in t.params.probes) for t in timelines}
    if len(stations) > 1:
        return (f"parameter probes: the rigs' probe stations differ ({' vs '.join(map(str, sorted(stations)))}); "
                "one simulator host samples one set of stations")
    return None


def hosted(specs: list[NodeSpec]) -> list:
    """The rigs' node specs with those of :data:`HOSTED_KINDS` gathered into one HostSpec per
    kind (``<kind>_host``), each rig with exactly the parameters its own node would get."""
    out = [HostSpec(f"{kind}_host", kind, {s.namespace: s.parameters for s in specs if s.name == kind})
           for kind in HOSTED_KINDS]
    return out + [s for s in specs if s.name not in HOSTED_KINDS]


def fleet_processes(timelines, run_dir: Path, record: str | None = None, foxglove: int | None = None,
                    layout: str = "hosts", split: dict | None = None) -> NodeSet:
    """The processes (not started) of the rigs of ``timelines`` in ``layout`` (:data:`LAYOUTS`),
    logs in ``<run_dir>/logs``; ``record`` and ``split``: as :func:`rig_specs`'s. ValueError for another
    layout, or for ``hosts`` where :func:`host_refusal` refuses (the caller decides)."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout = {layout!r}; allowed: {', '.join(LAYOUTS)}")
    period = block_wall_period(len(timelines))
    specs = [s for t in timelines for s in rig_specs(t, run_dir, record, period, split)]
    if layout == "hosts":
        refusal = host_refusal(timelines)
        if refusal is not None:
            raise ValueError(refusal)
        specs = hosted(specs)
    if foxglove is not None:
        specs.append(NodeSpec("foxglove_bridge", "foxglove_bridge", {"port": int(foxglove)}))
    return NodeSet(specs, Path(run_dir) / "logs")


def fleet_node_set(timelines, run_dir: Path, record: str | None = None,
                   foxglove: int | None = None) -> NodeSet:
    """The ``per-rig`` layout of :func:`fleet_processes`."""
    return fleet_processes(timelines, run_dir, record, foxglove, "per-rig")
