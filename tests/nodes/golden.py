"""A run-up's output directory against a stored golden one: same schema, same figures.

The golden (``golden_run_up/``: result.json, report/summary.json, report/report.md) was written by
``ersfd-rig run-up --from 112 --to 134 --rate 1 --real-time-factor 10`` (noise seed 0), then normalized by :func:`normalize` (times and paths replaced by
placeholders, numbers to 10 digits). Regenerate only for an intended change of the output, and say so in the commit::

    python tests/nodes/golden.py RUN_DIR    # RUN_DIR: recordings/run_up_<UTC time>

A run-up over ROS is not bit-for-bit repeatable even for one seed: where the curve starts and
ends depends on when the ramp controller's set-points reach the simulator (sim time advances in
/clock steps of 0.1 s), and the spin-up before the goal on how fast the nodes came up. Two runs
of the same command measured 1.8e-3 rad/s apart in critical speed, 1.3e-5 relative in amplitude,
9e-5 in AF, up to 8e-3 percentage points in the measured-vs-theory errors (a difference of two
close numbers: 1e-4 relative in the measured amplitude, the noise at the peak not being the same
samples); the counts of blocks, revolutions and force samples move with how long the spin-up
before the goal took and with the wall-clock pace (tens of percent on a loaded machine). So:

- keys, list lengths (outside the curve), strings, booleans and None are compared exactly;
- the counts and the spans that depend on that timing (:data:`TIMING`) against a floor,
  :data:`TIMING_FLOOR` of the golden's: the ramp itself is in every run, whatever the spin-up
  before it took, so less means lost samples, revolutions or force samples. There is no
  ceiling: the spin-up lasts as long as the nodes take to come up, which a loaded machine
  stretches. Block counts (:data:`BLOCK_COUNTS`) follow the wall-clock pace (a block lasts about
  20 ms of wall time), so they need only be positive. The curve's point count and speed range
  are set by the ramp, not by timing: they are compared to two points and to
  :data:`RANGE_TOLERANCE`. And within the new run the counts must agree with
  each other (:func:`check_counts`): every block and sample published was received, and the
  recording holds every probe block from sequence 0;
- speeds to 0.02 rad/s (0.2 rpm, Omega_1 2e-4), the measured-vs-theory errors to 0.05
  percentage points, every other number to 1e-3 relative: about ten times the run-to-run spread, and below what a changed rule (another peak, another theory
  branch or grid, another summary field) would move;
- the measured curve by interpolating the golden one onto the new speeds: 1X amplitude within
  5e-3 of the peak, phase within 0.05 rad (the interpolation error between the two grids is 1e-3
  and 0.01 rad); the node's theory curve (a fixed grid) to 1e-9 relative;
- report.md line by line: the words equal, each number within two units of its last printed
  digit, and on the lines naming timing-dependent counts (:data:`TIMING_LINES`) the numbers
  not compared.
"""
from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).resolve().parent / "golden_run_up"
FILES = ("result.json", "report/summary.json", "report/report.md")
TIMES = {"wall_time", "real_time_factor", "pace"}   # pace: the factor achieved, whom the simulator waited for
PATHS = {"output_dir", "recording_paths", "views_path", "report_path", "source", "rrd"}
TIMING = {"blocks_published", "blocks_received", "samples_published", "samples_received", "samples",
          "revolutions", "stamp_s", "points", "speed_range_rad_s", "wall_time", "real_time_factor",
          "probe_blocks", "last_sequence", "newer_curves"}
SPEED_KEYS = {"speed", "speed_rad_s", "theory_speed", "measured_speed", "theory_speed_rad_s",
              "half_power_speeds", "w1", "w1_rad_s"}
RPM_KEYS = {"speed_rpm", "w1_rpm"}
OMEGA_KEYS = {"omega_1", "theory_omega_1"}
ERROR_KEYS = {"speed_error_percent", "amplitude_error_percent"}
BLOCK_COUNTS = {"blocks_published", "blocks_received", "probe_blocks", "last_sequence"}
TIMING_FLOOR = 0.7
"""A timing-dependent count or span is at least this share of the golden's (whose ramp is about
three quarters of its simulated time)."""
RANGE_TOLERANCE = 0.2
"""rad/s: the measured speed range's ends against the golden's: where the curve starts depends
on which /clock step (0.1 s of simulated time, 0.1 rad/s at 1 rad/s^2) the RAMP set-point meets."""
TIMING_LINES = ("- recording:", "- measured speeds:", "- revolutions analysed:", "- contact:")
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _placeholder(key: str, value):
    if value is None:
        return None
    if key in TIMES:
        return "<time>"
    return ["<path>"] * len(value) if isinstance(value, list) else "<path>"


def _normalize_json(value, key: str = ""):
    if isinstance(value, dict):
        return {k: (_placeholder(k, v) if k in TIMES | PATHS else _normalize_json(v, k)) for k, v in value.items()}
    if isinstance(value, list):
        return [_normalize_json(v, key) for v in value]
    if isinstance(value, float):
        return float(f"{value:.10g}")   # 10 digits: far inside every tolerance, a third of the size
    return value


def _normalize_text(text: str) -> str:
    return re.sub(r"(- recording: ).*", r"\1<path>", text)


def normalize(run_dir: Path) -> dict[str, str]:
    """file name -> its normalized text, for the files of FILES under ``run_dir``."""
    out = {}
    for name in FILES:
        text = (Path(run_dir) / name).read_text()
        if name.endswith(".json"):
            out[name] = json.dumps(_normalize_json(json.loads(text)), indent=1) + "\n"
        else:
            out[name] = _normalize_text(text)
    return out


def _close(key: str, a: float, b: float) -> bool:
    if key in SPEED_KEYS:
        return abs(a - b) <= 0.02
    if key in RPM_KEYS:
        return abs(a - b) <= 0.2
    if key in OMEGA_KEYS:
        return abs(a - b) <= 2e-4
    if key in ERROR_KEYS:
        return abs(a - b) <= 0.05
    return math.isclose(a, b, rel_tol=1e-3, abs_tol=1e-12)


def _timing_close(key: str, golden, new) -> bool:
    if isinstance(golden, list):
        return isinstance(new, list) and len(new) == len(golden) and all(
            _timing_close(key, g, n) for g, n in zip(golden, new))
    if not isinstance(golden, (int, float)) or isinstance(golden, bool):
        return golden == new   # placeholders ("<time>")
    if type(golden) is not type(new):
        return False
    if key in BLOCK_COUNTS:   # blocks last ~20 ms of wall time: their number follows the pace
        return new > 0
    if key == "points":
        return abs(new - golden) <= 2
    if key == "speed_range_rad_s":
        return abs(new - golden) <= RANGE_TOLERANCE
    return new >= TIMING_FLOOR * golden


def compare_json(golden, new, path: str = "", key: str = "") -> list[str]:
    """Differences of ``new`` from ``golden`` beyond the rules of the module docstring."""
    if key in TIMING:
        return [] if _timing_close(key, golden, new) else [f"{path}: {new!r} (golden {golden!r})"]
    if isinstance(golden, dict) and isinstance(new, dict):
        if golden.keys() != new.keys():
            return [f"{path}: keys {sorted(new)} (golden {sorted(golden)})"]
        return [d for k in golden for d in compare_json(golden[k], new[k], f"{path}.{k}", k)]
    if isinstance(golden, list) and isinstance(new, list):
        if len(golden) != len(new):
            return [f"{path}: {len(new)} items (golden {len(golden)})"]
        return [d for i, (g, n) in enumerate(zip(golden, new)) for d in compare_json(g, n, f"{path}[{i}]", key)]
    numbers = (int, float)
    if isinstance(golden, numbers) and isinstance(new, numbers) and not isinstance(golden, bool) \
            and not isinstance(new, bool):
        if type(golden) is not type(new) or not _close(key, float(golden), float(new)):
            return [f"{path}: {new!r} (golden {golden!r})"]
        return []
    return [] if golden == new and type(golden) is type(new) else [f"{path}: {new!r} (golden {golden!r})"]


def compare_curve(golden: dict, new: dict) -> list[str]:
    """The measured curve (interpolated) and the node's theory curve of result.json."""
    out = compare_json({k: v for k, v in golden.items() if k not in ("speeds", "channels", "theory")},
                       {k: v for k, v in new.items() if k not in ("speeds", "channels", "theory")}, "curve")
    gs, ns = np.asarray(golden["speeds"]), np.asarray(new["speeds"])
    inside = (ns >= gs[0]) & (ns <= gs[-1])
    if inside.sum() < 0.9 * gs.size:
        out.append(f"curve.speeds: {ns[0]:.2f}..{ns[-1]:.2f} rad/s hardly overlaps {gs[0]:.2f}..{gs[-1]:.2f}")
        return out
    if [c["channel"] for c in golden["channels"]] != [c["channel"] for c in new["channels"]]:
        return out + ["curve.channels: other channel names"]
    for g, n in zip(golden["channels"], new["channels"]):
        amp = np.interp(ns[inside], gs, g["amplitude_1x"])
        worst = np.max(np.abs(amp - np.asarray(n["amplitude_1x"])[inside])) / max(g["amplitude_1x"])
        phase = np.angle(np.exp(1j * (np.interp(ns[inside], gs, g["phase_1x"])
                                      - np.asarray(n["phase_1x"])[inside])))
        if worst > 5e-3 or np.max(np.abs(phase)) > 0.05:
            out.append(f"curve {g['channel']}: 1X differs by {worst:.2e} of the peak, "
                       f"{np.max(np.abs(phase)):.3f} rad")
    if len(golden["theory"]) != len(new["theory"]):
        return out + ["curve.theory: other stations"]
    for g, n in zip(golden["theory"], new["theory"]):
        same = (g["station"], g["method"], g["stable"]) == (n["station"], n["method"], n["stable"]) and all(
            len(g[k]) == len(n[k]) and np.allclose(g[k], n[k], rtol=1e-9, atol=0) for k in ("speeds", "amplitudes"))
        if not same:
            out.append(f"curve.theory {g['station']}: differs")
    return out


def compare_report(golden: str, new: str) -> list[str]:
    out = []
    g_lines, n_lines = golden.splitlines(), new.splitlines()
    if len(g_lines) != len(n_lines):
        return [f"report.md: {len(n_lines)} lines (golden {len(g_lines)})"]
    for i, (g, n) in enumerate(zip(g_lines, n_lines), 1):
        if NUMBER.sub("#", g) != NUMBER.sub("#", n):
            out.append(f"report.md:{i}: {n!r} (golden {g!r})")
        elif not g.startswith(TIMING_LINES):
            for a, b in zip(NUMBER.findall(g), NUMBER.findall(n)):
                digits = len(a.split(".")[1]) if "." in a and "e" not in a else 0
                if abs(float(a) - float(b)) > 2 * 10.0 ** -digits * (1 + 1e-9):
                    out.append(f"report.md:{i}: {b} (golden {a}) in {n!r}")
    return out


def compare_run(run_dir: Path, golden_dir: Path = GOLDEN) -> list[str]:
    """Every difference of the run-up output in ``run_dir`` from the golden one."""
    new = normalize(run_dir)
    old = {name: (golden_dir / name).read_text() for name in FILES}
    out = []
    result_old, result_new = json.loads(old["result.json"]), json.loads(new["result.json"])
    out += compare_curve(result_old.pop("curve"), result_new.pop("curve"))
    out += compare_json(result_old, result_new, "result.json")
    out += compare_json(json.loads(old["report/summary.json"]), json.loads(new["report/summary.json"]),
                        "summary.json")
    out += compare_report(old["report/report.md"], new["report/report.md"])
    return out + check_counts(result_new)


def check_counts(result: dict) -> list[str]:
    """The run's block counts agree with each other: nothing published was lost on the way to the
    analysis node, and the recording holds every probe block from sequence 0 on."""
    blocks, out = result["blocks"], []
    for sent, got in (("blocks_published", "blocks_received"), ("samples_published", "samples_received")):
        if blocks[got] != blocks[sent] or blocks[sent] <= 0:
            out.append(f"result.json.blocks: {got} {blocks[got]} of {sent} {blocks[sent]}")
    recording = blocks.get("recording")
    if recording is not None and recording["last_sequence"] != recording["probe_blocks"] - 1:
        out.append(f"result.json.blocks.recording: {recording['probe_blocks']} probe blocks, last sequence "
                   f"{recording['last_sequence']}")
    return out


if __name__ == "__main__":
    for name, text in normalize(Path(sys.argv[1])).items():
        (GOLDEN / name).parent.mkdir(parents=True, exist_ok=True)
        (GOLDEN / name).write_text(text)
    print(f"golden written to {GOLDEN}")
