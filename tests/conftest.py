"""Session set-up shared by every test folder.

- Tests import the working tree: src/ersfd_rig goes first on sys.path.
- Every test session gets its own ROS 2 domain on loopback only, chosen before anything
  imports rclpy, so two runs on one machine never hear each other: the session holds a lock
  file on the domain it picked (another session skips it even before either has a DDS
  participant up) and the domain's discovery port must be free. CI may fix the domain by
  setting ROS_DOMAIN_ID itself. The session and its node processes take the rig's Fast DDS
  settings (ersfd_rig.ros.launcher.dds_environment): UDP on loopback, no shared-memory port.
- Every test module starts with no child process of the session alive: a node process that
  outlived the test that started it would talk on the domain to the next one (fails loudly).
  The session is the child subreaper of its process tree, so a node whose command died (its
  parent) is still the session's descendant and still counted.
- A failed test's report says which source, message or built-interface files changed since the
  session started: node processes started after such a change run other code than the test's
  own process imported.
- The `ros` fixture (see tests/ros/ros_harness.py) starts an rclpy context and waits on real
  messages with timeouts.
"""
import ctypes
import fcntl
import os
import random
import socket
import sys
import tempfile
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / 'src' / 'ersfd_rig'))
sys.path.insert(1, str(REPO / 'tests' / 'ros'))

# Fast DDS/RTPS default ports: participant 0 of domain d takes metatraffic unicast UDP
# port 7400 + 250 d + 10. Domains above 101 would collide with Linux ephemeral ports.
_RTPS_PORT_BASE, _RTPS_DOMAIN_GAIN, _RTPS_UNICAST_OFFSET = 7400, 250, 10
DOMAIN_ID_RANGE = range(1, 102)
DOMAIN_LOCKS = Path(tempfile.gettempdir()) / 'ersfd_rig_test_domains'
_held_locks = []   # open lock files: each lock lasts as long as this process


def claim_domain(domain_id):
    """Take this process's exclusive lock on the domain's lock file; False if another process holds it."""
    DOMAIN_LOCKS.mkdir(exist_ok=True)
    fd = os.open(DOMAIN_LOCKS / f'{domain_id}.lock', os.O_CREAT | os.O_RDWR, 0o666)   # not inherited
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return False
    _held_locks.append(fd)
    return True


def _domain_looks_free(domain_id):
    """True if no local DDS participant holds the first unicast discovery port of the domain."""
    port = _RTPS_PORT_BASE + _RTPS_DOMAIN_GAIN * domain_id + _RTPS_UNICAST_OFFSET
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        try:
            sock.bind(('127.0.0.1', port))
        except OSError:
            return False
    return True


def pick_domain_id(rng=random.SystemRandom()):
    """A random ROS domain id in 1..101, claimed (claim_domain) and with its discovery port free."""
    candidates = list(DOMAIN_ID_RANGE)
    rng.shuffle(candidates)
    for domain_id in candidates:
        if _domain_looks_free(domain_id) and claim_domain(domain_id):
            return domain_id
    raise RuntimeError(f'no free ROS domain in {DOMAIN_ID_RANGE.start}..{DOMAIN_ID_RANGE.stop - 1} '
                       f'(locks in {DOMAIN_LOCKS}); set ROS_DOMAIN_ID to choose one')


if 'ROS_DOMAIN_ID' not in os.environ:
    os.environ['ROS_DOMAIN_ID'] = str(pick_domain_id())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# the test session's own ROS nodes use the Fast DDS settings of the rig's processes (no shared-memory
# ports under localhost discovery: ersfd_rig.ros.launcher.DDS_LOCALHOST_PROFILES)
from ersfd_rig.ros.launcher import use_dds_environment  # noqa: E402
use_dds_environment()


PR_SET_CHILD_SUBREAPER = 36   # prctl(2) option, <linux/prctl.h>
if sys.platform.startswith('linux'):
    ctypes.CDLL(None).prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)


def pytest_sessionfinish(session, exitstatus):
    """Remove the shared-memory segments the session's killed participants left in /dev/shm."""
    from ersfd_rig.ros.shm_segments import remove_dead_segments
    remove_dead_segments()


def pytest_report_header(config):
    return (f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} "
            f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}")


from process_tree import live_children as _live_children  # noqa: E402  (tests/ is on sys.path here)

CHILD_EXIT_GRACE = 10.0   # s a child process still shutting down when a module starts may take to exit


@pytest.fixture(autouse=True, scope='module')
def no_child_process_left():
    """Fail a module that starts while a child process of the session (a node) still runs
    CHILD_EXIT_GRACE s after the previous module ended."""
    deadline = time.monotonic() + CHILD_EXIT_GRACE
    while (left := _live_children(os.getpid())) and time.monotonic() < deadline:
        time.sleep(0.1)
    if left:
        pytest.fail(f'{len(left)} child process(es) of the test session still running at the start of this '
                    f'module, on ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}: '
                    + '; '.join(f'{pid}: {cmd[:200]}' for pid, cmd in left), pytrace=False)
    yield


WATCHED = ((REPO / 'src' / 'ersfd_rig' / 'ersfd_rig', '*.py'), (REPO / 'src' / 'ersfd_msgs', '*.msg'),
           (REPO / 'src' / 'ersfd_msgs', '*.action'), (REPO / 'ros2_ws' / 'install' / 'ersfd_msgs', '*.so'))
_session_start = time.time()


def changed_since_session_start():
    """Watched files (rig code, interface definitions, built interface libraries) modified or added
    since this session started, as paths relative to the repository."""
    changed = []
    for root, pattern in WATCHED:
        for path in root.rglob(pattern):
            try:
                if path.stat().st_mtime > _session_start:
                    changed.append(str(path.relative_to(REPO)))
            except OSError:
                pass
    return sorted(changed)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    report = yield
    if report.failed:
        changed = changed_since_session_start()
        if changed:
            report.sections.append(('files changed since the test session started', '\n'.join(changed)))
    return report


@pytest.fixture
def ros():
    """A RosHarness: own rclpy context, background executor, message waits with timeouts."""
    from ros_harness import RosHarness
    harness = RosHarness()
    try:
        yield harness
    finally:
        harness.close()
