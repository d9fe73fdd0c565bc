"""The processes of a fleet's rigs: one node set per rig, each under its namespace, in one
:class:`~ersfd_rig.ros.launcher.NodeSet`.

:func:`fleet_node_set` is the one place the fleet command learns how rigs become processes: it
returns an object with ``start()``, ``check()`` (raises NodeFailed) and ``stop()`` (exit codes
by name), so a layout that hosts many rigs in one process can take its place with the same three
calls. Here each rig runs its simulator (at :data:`STARTUP_PACE` until the command sets the fleet's) and analysis node (and recorder with ``record``); the
fleet command sends the set-points itself, so no ramp controller is started. ``analysis`` is
not imported here (the ros layer stays below it): the caller names the recording's parameter key. With ``foxglove``
one bridge without a namespace serves every rig's topics and /diagnostics.

Each rig's parameters at t = 0 (spreads, overrides, wear at 0) are written to
``<run_dir>/rigs/NAME.yaml``, the rig file its nodes load, so the run can be rebuilt from it.
"""
from __future__ import annotations

from pathlib import Path

import yaml

from .launcher import NodeSet, NodeSpec, rig_nodes

STARTUP_PACE = 1.0
"""simulated s per wall s of a rig until the fleet command takes it over and sets its pace: a rig
that comes up before the command hears it stays near the start of its timeline (at rest) rather
than running ahead at the fleet's pace unplayed."""
BLOCK_WALL_PERIOD = 0.02
"""s (wall) a probe block spans at the rig's pace (the run-up's choice: few, longer blocks when fast)."""


def rig_file(run_dir: Path, timeline) -> Path:
    """Writes the rig's parameters at t = 0 to ``<run_dir>/rigs/NAME.yaml``; returns the path."""
    path = Path(run_dir) / "rigs" / f"{timeline.name.replace('/', '.')}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(timeline.params.to_dict(), sort_keys=False), encoding="utf-8")
    return path


def rig_specs(timeline, run_dir: Path, record: str | None) -> list[NodeSpec]:
    """The nodes of one rig of the fleet, in its namespace (module docstring); ``record``: the
    recording's custom_data key of the rig's parameters (None: no recorder)."""
    path = rig_file(run_dir, timeline)
    recorder = None
    if record is not None:
        recorder = {"output": str(Path(run_dir) / "recordings" / timeline.name.replace("/", ".")),
                    "custom_data": [f"{record}={yaml.safe_dump(timeline.params.to_dict(), sort_keys=False)}"]}
    specs = rig_nodes(str(path), [], simulator={
        "real_time_factor": STARTUP_PACE, "block_wall_period": BLOCK_WALL_PERIOD,
        "required_consumers": ["analysis"] + (["recorder"] if record is not None else [])},
        recorder=recorder, namespace=timeline.name)
    return [s for s in specs if s.name != "ramp_controller"]


def fleet_node_set(timelines, run_dir: Path, record: str | None = None,
                   foxglove: int | None = None) -> NodeSet:
    """The node set (not started) of the rigs of ``timelines``, logs in ``<run_dir>/logs``;
    ``record``: as :func:`rig_specs`'s."""
    specs = [s for t in timelines for s in rig_specs(t, run_dir, record)]
    if foxglove is not None:
        specs.append(NodeSpec("foxglove_bridge", "foxglove_bridge", {"port": int(foxglove)}))
    return NodeSet(specs, Path(run_dir) / "logs")
