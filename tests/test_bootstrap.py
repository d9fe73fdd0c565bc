"""scripts/bootstrap.sh: a rerun with nothing changed does no work, and missing build tools
fail early with a message that names them (checked in a throw-away venv/workspace location)."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
BOOTSTRAP = REPO / 'scripts' / 'bootstrap.sh'
# what bootstrap.sh needs besides the tools under test
BASE_TOOLS = ['bash', 'env', 'dirname', 'cat', 'sha256sum', 'cut', 'sed', 'grep', 'find', 'sort',
              'head', 'tail', 'mkdir', 'printf', 'rm']


def run_bootstrap(env=None):
    start = time.monotonic()
    proc = subprocess.run(['bash', str(BOOTSTRAP)], env=env, capture_output=True, text=True, timeout=900)
    return proc, time.monotonic() - start


def test_second_run_does_no_reinstall_and_no_rebuild():
    first, _ = run_bootstrap()
    assert first.returncode == 0, first.stdout + first.stderr
    second, seconds = run_bootstrap()
    assert second.returncode == 0, second.stdout + second.stderr
    assert 'python packages up to date' in second.stdout
    assert 'ros2_ws up to date' in second.stdout
    for work in ('installing', 'building', 'creating venv', 'cleaning'):
        assert work not in second.stdout, second.stdout
    assert seconds < 15.0


def _path_with(tmp_path, tools):
    """A PATH holding only links to the named tools (those that exist on this machine)."""
    bin_dir = tmp_path / 'bin'
    bin_dir.mkdir()
    for tool in tools:
        real = subprocess.run(['bash', '-c', f'command -v {tool}'], capture_output=True, text=True).stdout.strip()
        if real.startswith('/'):
            (bin_dir / tool).symlink_to(real)
    # the interpreter a fresh venv would be made from
    (bin_dir / 'python3.11').symlink_to(os.path.realpath(sys.executable))
    return str(bin_dir)


@pytest.mark.parametrize('missing, message', [
    (['cmake'], 'cmake'),
    (['cc', 'gcc'], 'a C compiler'),
])
def test_missing_tool_fails_clearly_before_touching_anything(tmp_path, missing, message):
    tools = [t for t in BASE_TOOLS + ['cmake', 'cc', 'gcc', 'c++', 'g++'] if t not in missing]
    venv = tmp_path / 'venv'
    env = {'PATH': _path_with(tmp_path, tools), 'HOME': str(tmp_path),
           'ERSFD_VENV': str(venv), 'ERSFD_WS': str(tmp_path / 'ws')}
    proc, _ = run_bootstrap(env)
    assert proc.returncode != 0
    assert 'missing prerequisites' in proc.stderr
    listed = [line for line in proc.stderr.splitlines() if line.strip().startswith('- ')]
    assert len(listed) == 1 and message in listed[0], proc.stderr
    assert 'how to fix' in proc.stderr
    assert not venv.exists()


def test_env_puts_the_ersfd_rig_command_on_path():
    """README: after `source scripts/env.sh`, `ersfd-rig` runs this working tree's CLI."""
    script = f'source {REPO / "scripts" / "env.sh"} && command -v ersfd-rig && ersfd-rig --version'
    proc = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    where, version = proc.stdout.split()[0], proc.stdout.split()[-1]
    assert Path(where).resolve() == (REPO / 'bin' / 'ersfd-rig').resolve()
    assert version == subprocess.run([sys.executable, '-c', 'import ersfd_rig; print(ersfd_rig.__version__)'],
                                     capture_output=True, text=True, cwd=REPO / 'src' / 'ersfd_rig').stdout.strip()
