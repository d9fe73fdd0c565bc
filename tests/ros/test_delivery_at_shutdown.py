"""node_process.deliver_published: a node's process waits, bounded, for its reliable readers to
acknowledge what it published before it destroys its publishers.

Truth: a reader process stopped with SIGSTOP cannot acknowledge anything. While it is stopped
the wait must give up after its timeout (False, having waited that long); once it runs again
(SIGCONT) the same wait must come back True."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from std_msgs.msg import UInt8MultiArray

from ersfd_rig.ros.launcher import child_environment
from ersfd_rig.ros.node_process import deliver_published
from ersfd_rig.ros.qos_profiles import PROBE_QOS
from ros_harness import wait_until

PEERS = Path(__file__).with_name("burst_peers.py")
TIMEOUT = 0.5       # s given to the wait while the reader is stopped
RESUMED = 10.0      # s given to it once the reader runs again


def test_the_wait_gives_up_on_a_stopped_reader_and_completes_once_it_runs(ros):
    reader = subprocess.Popen([sys.executable, str(PEERS), "load"], env=child_environment())
    try:
        node = ros.node("delivery_check")
        pub = node.create_publisher(UInt8MultiArray, "burst_blocks", PROBE_QOS)
        wait_until(lambda: pub.get_subscription_count() == 1, 30.0, "the reader's subscription")
        pub.publish(UInt8MultiArray(data=bytes(1000)))
        assert deliver_published([node], RESUMED), "a running reader acknowledges"
        os.kill(reader.pid, signal.SIGSTOP)
        for _ in range(3):
            pub.publish(UInt8MultiArray(data=bytes(480_000)))
        t0 = time.monotonic()
        assert not deliver_published([node], TIMEOUT), "a stopped reader cannot have acknowledged"
        assert TIMEOUT <= time.monotonic() - t0 < TIMEOUT + 1.0
        os.kill(reader.pid, signal.SIGCONT)
        assert deliver_published([node], RESUMED), "the resumed reader acknowledges"
    finally:
        os.kill(reader.pid, signal.SIGCONT)
        reader.kill()
        reader.wait()
