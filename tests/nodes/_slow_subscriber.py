"""A slow monitoring tool: subscribes ``probes`` (reliable, keep_last 10) and takes 50 ms per block.

Usage: python _slow_subscriber.py SECONDS OUT.json; prints "ready" once subscribed, then writes the
sequences it received to OUT.json after SECONDS of wall time.
"""
import json
import sys
import time

import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from ersfd_msgs.msg import ProbeBlock

SECONDS, OUT = float(sys.argv[1]), sys.argv[2]
rclpy.init()
node = rclpy.create_node("slow_monitor")
sequences = []


def on_block(msg):
    sequences.append(int(msg.sequence))
    time.sleep(0.05)


node.create_subscription(ProbeBlock, "probes", on_block,
                         QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE))
print("ready", flush=True)
end = time.monotonic() + SECONDS
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
with open(OUT, "w") as f:
    json.dump({"sequences": sequences}, f)
node.destroy_node()
rclpy.shutdown()
