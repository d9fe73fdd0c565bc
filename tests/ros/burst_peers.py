"""The two sides of tests/ros/test_reliable_repair.py, each run as its own process:

    python burst_peers.py publish SECONDS TAIL READERS  # bursts of probe-sized blocks, a timestamped event
                                                # every 25; prints the number of events sent
    python burst_peers.py receive               # takes both until the publisher's end; prints the
                                                # events' delays [s] as JSON
    python burst_peers.py load                  # another reader of the bursts only (its socket
                                                # fills too), until the test ends it

The event topic has the rig's EVENT_QOS (reliable, transient local), the blocks PROBE_QOS.
"""
import json
import sys
import time

import rclpy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String, UInt8MultiArray

from ersfd_rig.ros.qos_profiles import EVENT_QOS, PROBE_QOS

BLOCK_BYTES = 480_000      # a rig's probe block at 10 kHz x 6 channels, as it goes over the wire
BURST = 5                  # blocks per burst
BURST_PERIOD = 0.02        # s between bursts
EVENT_EVERY = 25           # blocks between two events
DISCOVERY = 15.0           # s at most the publisher waits for its readers
END = "end"                # the publisher's last event: the readers' cue to stop


def publish(node, seconds: float, tail: float, readers: int) -> None:
    blocks = node.create_publisher(UInt8MultiArray, "burst_blocks", PROBE_QOS)
    events = node.create_publisher(String, "burst_events", EVENT_QOS)
    deadline = time.monotonic() + DISCOVERY
    while blocks.get_subscription_count() < readers or events.get_subscription_count() < 1:
        if time.monotonic() > deadline:
            raise SystemExit(f"readers not matched within {DISCOVERY} s")
        time.sleep(0.05)
    payload, blocks_sent, events_sent = UInt8MultiArray(data=bytes(BLOCK_BYTES)), 0, 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for _ in range(BURST):
            blocks.publish(payload)
            blocks_sent += 1
            if blocks_sent % EVENT_EVERY == 0:
                events.publish(String(data=repr(time.time())))
                events_sent += 1
        time.sleep(BURST_PERIOD)
    time.sleep(tail)   # the last events' repairs, if any, come within it
    events.publish(String(data=END))
    events.wait_for_all_acked()
    print(events_sent, flush=True)


def receive(node, events: bool) -> None:
    delays, done = [], []

    def on_event(msg):
        if msg.data == END:
            done.append(True)
        else:
            delays.append(time.time() - float(msg.data))

    node.create_subscription(UInt8MultiArray, "burst_blocks", lambda m: time.sleep(0.002), PROBE_QOS)
    if events:
        node.create_subscription(String, "burst_events", on_event, EVENT_QOS)
    while not done:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(delays), flush=True)


def main() -> None:
    role = sys.argv[1]
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)   # SIGTERM ends a load reader
    node = rclpy.create_node(f"burst_{role}")
    if role == "publish":
        publish(node, float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]))
    else:
        receive(node, events=role == "receive")
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
