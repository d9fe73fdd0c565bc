"""A node process run by ``ros.node_process.run`` and SIGINT or SIGTERM: the callback under way
finishes (no KeyboardInterrupt inside it), the node's close() runs while the context is still
up (so it can still take and publish, as the recorder's drain does), and the process exits 0.
With rclpy's own handlers the context was already shut down by then, from another thread."""
import signal
import subprocess
import sys
import textwrap

import pytest

from ersfd_rig.ros.launcher import child_environment

NODE = textwrap.dedent("""
    import time
    import rclpy.node
    from ersfd_rig.ros.node_process import run

    class Busy(rclpy.node.Node):
        def __init__(self):
            super().__init__("busy")
            self.create_timer(0.05, self._work)

        def _work(self):
            print("in callback", flush=True)
            time.sleep(1.0)                  # the signal comes here
            print("callback done", flush=True)

        def close(self):
            print(f"close: context ok {self.context.ok()}", flush=True)

    raise SystemExit(run(Busy))
""")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_lets_the_callback_finish_and_closes_the_node_with_its_context_up(signum):
    proc = subprocess.Popen([sys.executable, "-c", NODE], env=child_environment(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "in callback"
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 0, err
    assert out.splitlines()[:2] == ["callback done", "close: context ok True"], out
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
