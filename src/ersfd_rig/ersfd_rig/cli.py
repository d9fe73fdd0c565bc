"""The ``ersfd-rig`` console script.

Every subcommand lives in its own module under :mod:`ersfd_rig.commands` and exposes

``register(subparsers)``
    adds its ``argparse`` parser and sets ``func`` (a callable taking the parsed
    namespace and returning an exit code or a JSON-able result).

This module only discovers those modules and runs the chosen one. Errors are printed to
stderr (one line, no traceback) with a non-zero exit code; ``--json`` output goes to stdout.
"""
from __future__ import annotations

import argparse
import faulthandler
import gc
import importlib
import os
import pkgutil
import sys

from ersfd_rig import __version__, commands
from ersfd_rig.commands.common import CommandError, emit, use_rig_dds_settings


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ersfd-rig",
        description="Virtual test rig: aeroengine rotor on an elastic ring squeeze film damper (ERSFD).",
    )
    parser.add_argument("--version", action="version", version=f"ersfd-rig {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_") or info.name in commands.HELPERS:
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    if not faulthandler.is_enabled() and sys.__stderr__ is not None:
        # a crash in a C extension (DDS, numba) prints every thread's Python stack; to the process's
        # own stderr, as sys.stderr may be a stand-in without a file descriptor (in-process callers)
        faulthandler.enable(file=sys.__stderr__)
    use_rig_dds_settings()
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        result = args.func(args)
    except CommandError as exc:
        print(f"ersfd-rig {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except ValueError as exc:  # ParameterError and other bad input: a clear line, no traceback
        print(f"ersfd-rig {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ersfd-rig {args.command}: interrupted", file=sys.stderr)
        return 130
    if isinstance(result, int):
        return result
    if result is not None:
        try:
            emit(result, as_json=getattr(args, "json", False))
            sys.stdout.flush()
        except BrokenPipeError:  # e.g. `ersfd-rig curve --json | head`: the reader left, not an error
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return int(getattr(result, "exit_code", 0))   # a partial result (e.g. a node died) prints, then fails


def entry_point() -> None:
    """The console script (and ``python -m ersfd_rig.cli``): :func:`main`, then the exit.

    Before the interpreter's exit, every object alive is frozen out of the garbage collector
    (``gc.freeze``): its last collections would traverse all that the imports created (numpy,
    scipy, numba's type registry, rclpy), which at a short run's end cost more than the run. What
    reference counting frees is still finalized; objects in reference cycles are left to the
    process's end uncollected, which is safe because every command has closed its files and
    nodes when :func:`main` returns. In-process callers use :func:`main`, which freezes nothing."""
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    entry_point()
