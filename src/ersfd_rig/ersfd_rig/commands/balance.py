"""``ersfd-rig balance``: influence-coefficient balancing.

``balance solve FILE.yaml`` solves field data (a physical rig's reference and trial runs, or
its influence coefficients): see :mod:`ersfd_rig.analysis.balancing.field_data` for the schema.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import yaml

from ersfd_rig.commands.common import CommandError, add_json_flag

SOLVE_EPILOG = """\
The file (YAML; 1X vectors and masses as amplitude@phase_deg, e.g. "170@112"):
  method: least_squares | min_max
  keep_trial: false            # true: each trial mass stayed on for the later trial runs
  initial: ["170@112", "53@78"]           # 1X per measurement point (probe x speed)
  trials: [{mass: "1.15@0", response: ["235@94", "58@68"]}, ...]   # one per plane, in order
  influence: [["78.26@58", "18.26@140"], ...]  # instead of trials: rows points, columns planes
  max_mass: [3.4, 3.4]         # per-plane mass limits (both methods)
  weights: [1, 1]              # per-point weights (both methods)
  slow_roll: ["2@30", ...]     # slow-roll 1X per point, subtracted from every run
  split: [{plane: 1, hole_angles_deg: [0, 30, ...], weights: [0.5, 1.0]}]
  iso: {grade: 2.5, rotor_mass: 643, speed_rpm: 1767, unbalance_per_mass: 250}

The solver is convention-free: it uses consistent complex arithmetic, so the corrections come
out in whatever sense the phases and trial angles were given (the usual field convention: phase
lag from the keyphasor, mass angles against rotation, or both with rotation). Corrections are
relative to the initial rotor with the trial masses removed, in the trial masses' unit, angles
in [0, 360). The rig's own vectors (balance run) use one sense for both: phases and mass angles
in the rotor-fixed frame of unbalance.phase, counted in the direction of rotation from the
keyphasor mark.
"""


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "balance", help="influence-coefficient balancing: solve field data, or balance the rig",
        description="Influence-coefficient balancing: least squares or min-max corrections from a "
                    "reference run and trial runs.")
    sub = parser.add_subparsers(dest="balance_command", metavar="SUBCOMMAND")
    solve = sub.add_parser(
        "solve", help="corrections from field data (a YAML file of 1X vectors)",
        description="Corrections from a physical rig's 1X vectors: reference run, one trial run per "
                    "correction plane (or the influence coefficients), least squares or min-max.",
        epilog=SOLVE_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    solve.add_argument("file", metavar="FILE.yaml", help="the balancing problem (schema below)")
    add_json_flag(solve)
    solve.set_defaults(func=run_solve)
    parser.set_defaults(func=lambda args: _missing(parser))


def _missing(parser) -> int:
    parser.print_help()
    return 2


def run_solve(args):
    from ersfd_rig.analysis.balancing.field_data import problem_from_mapping

    path = Path(args.file)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise CommandError(f"cannot read {path}: {exc.strerror}", exit_code=2) from None
    except yaml.YAMLError as exc:
        raise CommandError(f"{path} is not valid YAML: {exc}", exit_code=2) from None
    try:
        return problem_from_mapping(data).solve()
    except ValueError as exc:
        raise CommandError(f"{path}: {exc}", exit_code=2) from None
