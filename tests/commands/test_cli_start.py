"""The CLI's start: building the parser registers every command without loading the heavy
libraries (numpy, scipy, numba, rclpy, rerun, matplotlib, dask): ``--help`` and a bad option's
error stay fast, and ``run-up`` pays only for what it runs (docs/design.md, Imports)."""
import pkgutil
import subprocess
import sys

from ersfd_rig import commands

HEAVY = ("numpy", "scipy", "numba", "rclpy", "rerun", "matplotlib", "dask", "ersfd_msgs", "pyarrow")


def _run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_building_the_parser_loads_no_heavy_library():
    loaded = _run("import sys\nfrom ersfd_rig import cli\ncli.build_parser()\n"
                  f"print(sorted({{k.split('.')[0] for k in sys.modules}} & set({HEAVY!r})))")
    assert loaded == "[]"


def test_the_parser_has_every_command_module():
    # independent of cli.py's discovery: one subcommand per command module on disk
    modules = [m.name for m in pkgutil.iter_modules(commands.__path__)
               if not m.name.startswith("_") and m.name not in commands.HELPERS]
    shown = _run("from ersfd_rig import cli\np = cli.build_parser()\n"
                 "sub = next(a for a in p._actions if a.dest == 'command')\n"
                 "print(' '.join(sorted(sub.choices)))").split()
    assert len(shown) == len(modules) and {"run-up", "identify", "curve", "analyze"} <= set(shown)


def test_identify_help_shows_the_fit_default():
    from ersfd_rig.identification.fit import DEFAULT_STARTS   # the solver's own default

    out = subprocess.run([sys.executable, "-m", "ersfd_rig.cli", "identify", "--help"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert f"(default {DEFAULT_STARTS};" in " ".join(out.stdout.split())
