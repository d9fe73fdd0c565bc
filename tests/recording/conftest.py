"""Recording tests: a private ROS domain on loopback (tests/conftest.py usually sets it first),
the working tree importable, and helpers to run the CLI (in a child process where the test is
about the process: exit code, stderr; in this process where it is about the command's output)
and ROS helper processes."""
import contextlib
import io
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "src" / "ersfd_rig"
HERE = Path(__file__).resolve().parent

os.environ.setdefault("ROS_DOMAIN_ID", str(random.SystemRandom().randint(1, 101)))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))


def child_env(extra=None) -> dict:
    """Environment for child processes: same ROS domain, working tree first on PYTHONPATH."""
    env = {**os.environ, **(extra or {})}
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(SRC), str(HERE), env.get("PYTHONPATH", "")) if p)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def run_cli(*args, timeout=60) -> subprocess.CompletedProcess:
    """``python -m ersfd_rig.cli ARGS`` in a child process."""
    return subprocess.run([sys.executable, "-m", "ersfd_rig.cli", *map(str, args)], env=child_env(),
                          capture_output=True, text=True, timeout=timeout)


def run_cli_here(*args) -> subprocess.CompletedProcess:
    """``ersfd-rig ARGS`` through ``cli.main`` in this process, its stdout and stderr captured:
    the same parser and command as the console script without a child's interpreter start and
    imports, for tests of what a command outputs."""
    from ersfd_rig import cli
    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return subprocess.CompletedProcess(["ersfd-rig", *argv], code, out.getvalue(), err.getvalue())


def start(*args, env=None, **kwargs) -> subprocess.Popen:
    """Start a Python child process (``-m module`` or a script); ``env`` adds variables."""
    return subprocess.Popen([sys.executable, *map(str, args)], env=child_env(env), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def cli_here():
    return run_cli_here
