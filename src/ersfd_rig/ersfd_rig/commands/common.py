"""Helpers shared by the subcommands: errors, JSON output, rig-parameter options."""
from __future__ import annotations

import argparse
import json
import math
import sys
from contextlib import contextmanager
from typing import Any, Callable, Iterator

from ersfd_rig.commands.progress import Progress


class CommandError(Exception):
    """A user-facing failure of a subcommand: printed as one line on stderr."""

    def __init__(self, message: str, exit_code: int = 1):
        super().__init__(message)
        self.exit_code = exit_code


def use_rig_dds_settings() -> None:
    """This command process takes the Fast DDS settings of the rig's node processes
    (:func:`ersfd_rig.ros.launcher.dds_environment`), before any command creates its first ROS
    node: a participant of its own with shared-memory ports would draw the nodes' data onto them."""
    from ersfd_rig.ros.launcher import use_dds_environment
    use_dds_environment()


def _jsonable(value: Any) -> Any:
    """Turn numpy scalars/arrays, dataclass-like ``to_dict`` objects and non-finite floats into JSON."""
    if hasattr(value, "to_dict"):
        return _jsonable(value.to_dict())
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "tolist"):  # numpy array or scalar
        return _jsonable(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf; null means "not defined"
    return value


def emit(result: Any, as_json: bool) -> None:
    """Print a command's result: JSON when asked, else its ``format_text()`` or ``str``."""
    if as_json:
        json.dump(_jsonable(result), sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    elif hasattr(result, "format_text"):
        print(result.format_text())
    else:
        print(result)


def namespace_arg(text: str) -> str:
    """``--namespace``: a ROS namespace (``rig_a``, ``/fleet/rig_a``), without its leading '/'."""
    # lazy: the recording package loads mcap and numpy (commands' --help stays fast)
    from ersfd_rig.recording.rig_namespace import check_namespace

    try:
        return check_namespace(text, "--namespace")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_namespace_option(parser, what: str) -> None:
    """``--namespace NAME``: the rig's ROS namespace; ``what`` says what it does for the command."""
    parser.add_argument("--namespace", type=namespace_arg, default=None, metavar="NAME", help=what)


def add_split_options(parser) -> None:
    """``--max-bag-size B`` and ``--max-bag-duration S``: split the recording, as ``ros2 bag record``."""
    parser.add_argument("--max-bag-size", type=int, default=0, metavar="B",
                        help="split the recording into files of about B bytes (each closed once it has reached B), "
                             "as ros2 bag record --max-bag-size (default 0: one file)")
    parser.add_argument("--max-bag-duration", type=float, default=0.0, metavar="S",
                        help="split the recording into files of S s of its log time (the wall clock, as ros2 bag "
                             "record): at real-time factor R a file holds about R*S simulated s (default 0: one file)")


def split_parameters(max_bag_size: int, max_bag_duration: float) -> dict:
    """The recorder's split parameters (rosbag2's ``max_bagfile_size``, B, and
    ``max_bagfile_duration``, s) of the options; CommandError naming a bad value."""
    if max_bag_size < 0:
        raise CommandError(f"--max-bag-size = {max_bag_size} B; must be >= 0 (0 = no split)", exit_code=2)
    if not 0.0 <= max_bag_duration < float("inf"):
        raise CommandError(f"--max-bag-duration = {max_bag_duration:g} s; must be finite and >= 0 (0 = no split)",
                           exit_code=2)
    return {"max_bagfile_size": int(max_bag_size), "max_bagfile_duration": float(max_bag_duration)}


def add_json_flag(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print the result as JSON on stdout")


def add_rig_options(parser) -> None:
    """``--config FILE`` and repeatable ``--set key=value`` (dotted keys of the rig YAML)."""
    parser.add_argument("--config", metavar="FILE", default=None,
                        help="rig parameter file (YAML); default: the paper's Table 1 rig")
    parser.add_argument("--set", metavar="KEY=VALUE", action="append", default=[], dest="overrides",
                        help="override one parameter, e.g. --set damper.clearance=2.5e-4 (repeatable)")


def load_rig(args):
    """Load the rig parameters named by ``--config``/``--set`` (raises ParameterError on bad input)."""
    from ersfd_rig.physics.parameters import load_parameters, parse_overrides   # lazy: physics loads numba

    return load_parameters(args.config, parse_overrides(args.overrides))


@contextmanager
def progress_bar(label: str, quiet: bool = False) -> Iterator[Callable[[float, float], None]]:
    """A ``progress(done, total)`` callback that draws a terminal :class:`Progress` bar (none when
    ``quiet`` or stderr is not a terminal), ended when the ``with`` block is left."""
    bars: list[Progress] = []

    def progress(done: float, total: float) -> None:
        if not bars:
            bars.append(Progress(label, total, quiet=quiet))
        bars[0].set(done)

    try:
        yield progress
    finally:
        for bar in bars:
            bar.close()
