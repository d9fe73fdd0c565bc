"""The test session's isolation (tests/conftest.py): a claimed ROS domain, child processes seen,
changed files named."""
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

CONFTEST = Path(__file__).resolve().parent / "conftest.py"


@pytest.fixture
def session(request):
    """The root conftest module as pytest loaded it (not a second import, which would claim another domain)."""
    return request.config.pluginmanager.get_plugin(str(CONFTEST))


def other_process_can_lock(lock: Path) -> bool:
    """Whether a separate process gets the exclusive lock on ``lock`` (as claim_domain takes it)."""
    probe = ("import fcntl, os, sys; fd = os.open(sys.argv[1], os.O_RDWR)\n"
             "try: fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
             "except BlockingIOError: sys.exit(3)")
    code = subprocess.run([sys.executable, "-c", probe, str(lock)], timeout=30).returncode
    assert code in (0, 3), code
    return code == 0


def test_another_process_cannot_claim_this_sessions_domain(session):
    if not session._held_locks:
        pytest.skip("ROS_DOMAIN_ID was set by the caller; this session claimed no domain")
    assert not other_process_can_lock(session.DOMAIN_LOCKS / f"{os.environ['ROS_DOMAIN_ID']}.lock")


def test_a_domain_is_claimed_once_and_freed_with_its_holder(session, tmp_path, monkeypatch):
    monkeypatch.setattr(session, "DOMAIN_LOCKS", tmp_path)
    held = len(session._held_locks)
    try:
        assert session.claim_domain(7)
        assert not session.claim_domain(7)                 # not twice, not even by its holder
        assert not other_process_can_lock(tmp_path / "7.lock")
        assert session.claim_domain(8)
    finally:
        for fd in session._held_locks[held:]:
            os.close(fd)                                   # what the holder's exit does
        del session._held_locks[held:]
    assert other_process_can_lock(tmp_path / "7.lock")


def test_live_children_are_listed_and_reaped_or_zombie_ones_are_not(session):
    before = {pid for pid, _ in session._live_children(os.getpid())}
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        # Popen (vfork) may return before the kernel has set the new program's arguments, and
        # /proc shows an empty command line until then.
        deadline = time.monotonic() + 10
        while not (found := dict(session._live_children(os.getpid()))).get(child.pid) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert child.pid in found and "time.sleep(60)" in found[child.pid]
        child.kill()
        deadline = time.monotonic() + 10
        while child.pid in dict(session._live_children(os.getpid())) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert child.pid not in dict(session._live_children(os.getpid()))   # a zombie until waited for
    finally:
        child.kill()
        child.wait(timeout=10)
    assert {pid for pid, _ in session._live_children(os.getpid())} == before


def test_files_changed_during_the_session_are_named(session, tmp_path, monkeypatch):
    monkeypatch.setattr(session, "REPO", tmp_path)
    monkeypatch.setattr(session, "WATCHED", ((tmp_path / "src", "*.py"),))
    (tmp_path / "src").mkdir()
    old = tmp_path / "src" / "old.py"
    old.write_text("")
    os.utime(old, (session._session_start - 60, session._session_start - 60))
    (tmp_path / "src" / "new.py").write_text("")
    (tmp_path / "src" / "new.txt").write_text("")
    assert session.changed_since_session_start() == ["src/new.py"]
