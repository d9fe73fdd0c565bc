"""ForkedProcess: a node module's main() in a forked child, with the part of Popen the launcher
uses; fork_is_safe: refused while another thread or a DDS participant runs.

The child's view is checked from what it writes to its log (its own truth: /proc, os.getsid),
not from the parent's bookkeeping."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from ersfd_rig.ros import forked_process
from ersfd_rig.ros.forked_process import ForkedProcess, fork_is_safe

pytestmark = pytest.mark.skipif(not forked_process.FORK_AVAILABLE, reason="fork mode is Linux only")

CHILD = textwrap.dedent("""
    import json, os, signal, sys, time

    def main(args):
        mode = args[1]
        if mode == "report":
            print(json.dumps({"args": args, "env": os.environ.get("FORK_TEST"), "pid": os.getpid(),
                              "sid": os.getsid(0), "fds": sorted(int(f) for f in os.listdir("/proc/self/fd")),
                              "stdin": os.read(0, 10).decode(), "comm": open("/proc/self/comm").read().strip()}))
            print("to stderr", file=sys.stderr)
            return 3
        if mode == "wait":
            open(args[2], "w").close()
            signal.signal(signal.SIGINT, lambda *_: sys.exit(0))
            while True:
                time.sleep(0.01)
        if mode == "raise":
            raise RuntimeError("a bug in the node")
        if mode == "exit":
            sys.exit(int(args[2]))
""")


@pytest.fixture
def child_module(tmp_path, monkeypatch):
    (tmp_path / "forked_child_module.py").write_text(CHILD)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "forked_child_module"
    sys.modules.pop("forked_child_module", None)


def start(module, tmp_path, *argv, env=None, name=""):
    log = open(tmp_path / "child.log", "wb")
    try:
        return ForkedProcess(module, list(argv), env or {"FORK_TEST": "yes"}, log.fileno(), name=name)
    finally:
        log.close()   # the child has its own copy


def test_child_runs_main_with_its_arguments_environment_name_log_and_session(child_module, tmp_path):
    extra = os.open(tmp_path / "inherited", os.O_CREAT | os.O_WRONLY)   # a descriptor the child must not keep
    os.set_inheritable(extra, True)
    try:
        proc = start(child_module, tmp_path, "report", name="rig_a/ramp_controller")
    finally:
        os.close(extra)
    assert proc.wait(20.0) == 3 and proc.returncode == 3 and proc.poll() == 3
    out, err = (tmp_path / "child.log").read_text().splitlines()
    seen = json.loads(out)
    assert seen["args"] == [child_module, "report"]
    assert seen["env"] == "yes" and "FORK_TEST" not in os.environ   # the environment is the child's alone
    assert seen["pid"] == proc.pid != os.getpid()
    assert seen["sid"] == proc.pid                      # a session of its own, as start_new_session=True
    assert set(seen["fds"]) <= {0, 1, 2, 3}             # 3: the directory listing /proc/self/fd itself
    assert seen["stdin"] == ""                          # /dev/null
    assert err == "to stderr"
    assert seen["comm"] == "rig_a/ramp_cont"                # its node's name, the kernel's 15 bytes of it


def test_signal_wait_and_timeout(child_module, tmp_path):
    up = tmp_path / "up"
    proc = start(child_module, tmp_path, "wait", str(up))
    deadline = time.monotonic() + 20.0
    while not up.exists():
        assert time.monotonic() < deadline, "the child did not start"
        time.sleep(0.01)
    assert proc.poll() is None
    t0 = time.monotonic()
    with pytest.raises(subprocess.TimeoutExpired):
        proc.wait(0.2)
    assert time.monotonic() - t0 >= 0.2
    proc.send_signal(signal.SIGINT)
    assert proc.wait(10.0) == 0
    proc.send_signal(signal.SIGINT)   # after the exit: nothing, as Popen


def test_killed_child_reports_the_signal(child_module, tmp_path):
    up = tmp_path / "up"
    proc = start(child_module, tmp_path, "wait", str(up))
    while not up.exists():
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    assert proc.wait(10.0) == -signal.SIGKILL


@pytest.mark.parametrize("mode, code, text", [("raise", 1, "RuntimeError: a bug in the node"), ("exit", 7, "")])
def test_exceptions_and_exit_codes(child_module, tmp_path, mode, code, text):
    proc = start(child_module, tmp_path, mode, "7")
    assert proc.wait(20.0) == code
    assert text in (tmp_path / "child.log").read_text()


def test_the_parents_unflushed_output_is_not_written_again_by_the_child(child_module, tmp_path):
    out = tmp_path / "parent.out"
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        from ersfd_rig.ros.forked_process import ForkedProcess
        print("parent line", end="")      # buffered: stdout is a file
        log = open({str(tmp_path / 'child.log')!r}, "wb")
        ForkedProcess("forked_child_module", ["exit", "0"], {{}}, log.fileno()).wait(20.0)
    """)
    with open(out, "wb") as stdout:
        subprocess.run([sys.executable, "-c", script], stdout=stdout, check=True, env=os.environ, timeout=60)
    assert out.read_text() == "parent line"
    assert (tmp_path / "child.log").read_text() == ""


def test_fork_is_refused_while_another_thread_runs():
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert not fork_is_safe()
    finally:
        stop.set()
        thread.join()


def test_fork_is_refused_once_a_dds_participant_exists():
    script = textwrap.dedent("""
        from ersfd_rig.ros.forked_process import fork_is_safe
        import numpy, rclpy
        before = fork_is_safe()
        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node("fork_probe", context=context)
        print(before, fork_is_safe())
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.split() == ["True", "False"], out.stderr


def test_the_environment_variable_chooses_fork_or_exec_and_a_bad_value_is_named():
    from ersfd_rig.ros.launcher import FORK_ENV, fork_from_environment

    assert fork_from_environment({}) is True and fork_from_environment({FORK_ENV: "1"}) is True
    assert fork_from_environment({FORK_ENV: "0"}) is False
    with pytest.raises(ValueError, match=r"environment variable ERSFD_RIG_FORK = 'yes'; allowed: 1 .* or 0 "):
        fork_from_environment({FORK_ENV: "yes"})
