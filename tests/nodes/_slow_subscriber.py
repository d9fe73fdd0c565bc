"""A slow monitoring tool: subscribes ``probes`` (reliable, keep_last 10) and takes TAKE_S s per block.

Usage: python _slow_subscriber.py SECONDS OUT.json TAKE_S; prints "ready" once subscribed, creates
OUT.json.first when it has taken its first block, and listens
until its stdin closes (the test closes it once the rig's nodes have stopped) or SECONDS of wall
time pass (a guard against a hung test). It then takes what is still in its queue, until nothing
has come for IDLE, and writes the sequences it received to OUT.json.
"""
import json
import sys
import threading
import time

import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from ersfd_msgs.msg import ProbeBlock

SECONDS, OUT, TAKE_S = float(sys.argv[1]), sys.argv[2], float(sys.argv[3])
IDLE = 20 * TAKE_S   # s without a block once told to stop: twice the time its queue of 10 takes
rclpy.init()
node = rclpy.create_node("slow_monitor")
sequences = []
told_to_stop = threading.Event()


def on_block(msg):
    if not sequences:
        open(OUT + ".first", "w").close()
    sequences.append(int(msg.sequence))
    time.sleep(TAKE_S)


def wait_for_stdin_to_close():
    sys.stdin.read()
    told_to_stop.set()


node.create_subscription(ProbeBlock, "probes", on_block,
                         QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE))
threading.Thread(target=wait_for_stdin_to_close, daemon=True).start()
print("ready", flush=True)
end = time.monotonic() + SECONDS
while time.monotonic() < end and not told_to_stop.is_set():
    rclpy.spin_once(node, timeout_sec=0.1)
last_block = time.monotonic()
while time.monotonic() - last_block < IDLE:
    taken = len(sequences)
    rclpy.spin_once(node, timeout_sec=0.1)
    if len(sequences) > taken:
        last_block = time.monotonic()
with open(OUT, "w") as f:
    json.dump({"sequences": sequences}, f)
node.destroy_node()
rclpy.shutdown()
