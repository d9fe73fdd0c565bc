"""The twin's rig file: the start rig (``--config`` / ``--set``) with the fitted values, complete.

``DIR/twin.yaml`` is a whole rig file (every section and key, as ``paper_table1.yaml``), so
``ersfd-rig run-up --config DIR/twin.yaml`` runs the fitted machine; a header comment names the
recordings and the fitted values with their 95 % intervals. With several recordings the machine
is shared and the unbalance is the first recording's; ``twin_N.yaml`` holds recording N's
(N >= 1: its unbalance, e.g. with a balancing trial mass), so each run can be replayed.
"""
from __future__ import annotations

from pathlib import Path

import yaml

from ersfd_rig.physics.parameters import load_parameters


def twin_parameters(result, recording: int = 0):
    """The fitted rig of recording ``recording`` (validated RigParameters)."""
    return load_parameters(result.problem.base, result.overrides(recording))


def _header(result, recording: int) -> str:
    lines = ["# A digital twin fitted by `ersfd-rig identify` (bounded least squares on the measured 1X).",
             "# recordings: " + ", ".join(str(m.source) for m in result.problem.measured),
             f"# this file: recording {recording}'s machine; unfitted keys are the start rig's.",
             "# fitted values [unit] (95 % interval):"]
    for name, p in result.intervals().items():
        if "@" in name and not name.endswith(f"@{recording}"):
            continue
        lo, hi = p["ci95"]
        lines.append(f"#   {name} = {p['value']:.6g} {p['unit']} ({lo:.6g} .. {hi:.6g})")
    return "\n".join(lines) + "\n"


def write_twin(result, out_dir) -> list[Path]:
    """Write ``twin.yaml`` (and ``twin_N.yaml`` per further recording) into ``out_dir``; the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for r in range(len(result.problem.measured)):
        params = twin_parameters(result, r)
        path = out_dir / ("twin.yaml" if r == 0 else f"twin_{r}.yaml")
        path.write_text(_header(result, r) + yaml.safe_dump(params.to_dict(), sort_keys=False))
        load_parameters(path)   # the file must load as it is
        paths.append(path)
    return paths
