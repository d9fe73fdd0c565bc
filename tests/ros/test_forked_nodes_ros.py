"""The rig's real nodes forked from a command-like process (NodeSet's default) and, with
ERSFD_RIG_FORK=0, started as interpreters of their own: both run a short run-up to its result and
exit cleanly.

Each case runs in a fresh interpreter, as a command does (the test process itself spins rclpy
threads, where NodeSet must not fork). How a node process was made is read from the kernel:
a forked child runs its parent's command line, an exec'd one its own ``-m ersfd_rig.nodes.*``."""
import json
import math
import os
import subprocess
import sys
import textwrap

import pytest

from ersfd_rig.nodes.ramp_controller import COVERAGE_SLACK
from ersfd_rig.ros import forked_process

START, END, RATE = 120.0, 121.0, 2.0   # rad/s, rad/s, rad/s^2: the run-up of SCRIPT
REVOLUTION = 2 * math.pi / END        # s: one revolution near the ramp's end
LAST_SPEED_MIN = END - RATE * (COVERAGE_SLACK + 1.5 * REVOLUTION)
"""rad/s: the lowest the curve's last point may be and still cover the ramp. The result's curve may
end COVERAGE_SLACK before the ramp's end (the ramp controller's contract); its last point is the
last complete revolution in it, which ends up to one revolution earlier, and carries the mean speed
over that revolution, half a revolution earlier still: 121 - 2 x (0.05 + 1.5 x 0.0519) = 120.74.
(A bound of 120.9, which left out the slack and the revolution, failed once in CI at 120.88.)"""

SCRIPT = textwrap.dedent("""
    import json, os, sys
    from ersfd_rig.ros.launcher import NodeSet, rig_nodes
    from ersfd_rig.nodes.run_up_client import RunUpClient

    # max pace, held back by the analysis node (its required consumer), as run-up runs it
    nodes = NodeSet(rig_nodes(None, [], simulator={"real_time_factor": 0.0, "required_consumers": ["analysis"]},
                              analysis={"theory_points": 0}),
                    sys.argv[1])
    nodes.start()
    client = None
    try:
        client = RunUpClient("forked_nodes_test")
        client.wait_until_ready(timeout=90.0, check=nodes.check)
        # read once the nodes are up: an exec'd process shows no command line while exec sets it up
        cmdlines = {p.name: open(f"/proc/{p.popen.pid}/cmdline", "rb").read().split(b"\\0")[:-1]
                    for p in nodes.processes}
        own = open("/proc/self/cmdline", "rb").read().split(b"\\0")[:-1]
        names = {p.name: open(f"/proc/{p.popen.pid}/comm").read().strip() for p in nodes.processes}
        assert client.run_up(%r, %r, %r, check=nodes.check)
        client.wait_for(client.is_task_complete, 120.0, "the run-up result", nodes.check)
        result = client.get_result()
    finally:
        if client is not None:
            client.close()
        codes = nodes.stop()
    print(json.dumps({"forked": nodes.forked, "codes": codes, "success": result.success,
                      "speeds": [min(result.curve.speeds), max(result.curve.speeds)], "n": len(result.curve.speeds), "msg": result.message,
                      "own_cmdline": [c.decode() for c in own], "names": names,
                      "cmdlines": {k: [c.decode() for c in v] for k, v in cmdlines.items()}}))
""" % (START, END, RATE))


@pytest.mark.parametrize("fork", ["1", "0"])
def test_nodes_forked_or_exec_run_a_run_up_and_exit_cleanly(tmp_path, fork):
    if fork == "1" and not forked_process.FORK_AVAILABLE:
        pytest.skip("fork mode is Linux only")
    env = {**os.environ, "ERSFD_RIG_FORK": fork}
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "logs")], capture_output=True, text=True,
                         env=env, timeout=240)
    assert out.returncode == 0, out.stderr[-3000:]
    seen = json.loads(out.stdout.splitlines()[-1])
    assert seen["forked"] is (fork == "1")
    assert seen["codes"] == {"simulator": 0, "ramp_controller": 0, "analysis": 0}
    assert seen["success"] and seen["speeds"][0] <= 120.5 and seen["speeds"][1] >= LAST_SPEED_MIN, seen
    for name, cmdline in seen["cmdlines"].items():
        if fork == "1":
            assert cmdline == seen["own_cmdline"], name
            assert seen["names"][name] == name[:15]   # ps and top tell them apart by their process names
        else:
            assert cmdline[1:3] == ["-m", f"ersfd_rig.nodes.{name}"], cmdline
    for log in (tmp_path / "logs").glob("*.log"):   # a clean shutdown: no traceback, no crash report
        text = log.read_text()
        assert "Traceback" not in text and "Fatal Python error" not in text, (log.name, text[-2000:])
