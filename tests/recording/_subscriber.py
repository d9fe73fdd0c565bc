"""Test helper process: collect messages of a topic and /clock, dump JSON.

    python _subscriber.py TOPIC COUNT TIMEOUT_S OUT.json
Stops once the last COUNT messages received carried data[0] = 0, 1, ... COUNT-1 (one whole
pass of a looping player, however late discovery completed) and /clock already flowed before
that pass began, or after TIMEOUT_S. Records (monotonic receive time s, data[0], source time s) for
std_msgs/Float64MultiArray on TOPIC and (monotonic receive time s, clock ns, source time s) for
/clock. The source time is the DDS source timestamp the publisher's middleware stamped when the
player published (system clock): the player's timing, free of when this process got the CPU to
take the message; the receive time is this process's, for its own stop condition.
Prints ``ready`` once subscribed."""
import json
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray


def _source_s(info) -> float:
    """The message's DDS source timestamp (s, system clock) from its rclpy MessageInfo."""
    return info["source_timestamp"] / 1e9


def main():
    topic, count, timeout, out = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
    rclpy.init()
    node = rclpy.create_node("test_subscriber")
    received, clock = [], []
    node.create_subscription(Float64MultiArray, topic,
                             lambda m, info: received.append((time.monotonic(), m.data[0], _source_s(info))), 100)
    # best effort as the player offers (rclcpp's ClockQoS), with a history deep enough that a
    # moment without CPU here loses no tick the middleware delivered
    node.create_subscription(Clock, "/clock",
                             lambda m, info: clock.append((time.monotonic(), m.clock.sec * 10**9 + m.clock.nanosec,
                                                           _source_s(info))),
                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print("ready", flush=True)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)
        if (len(received) >= count and [int(v) for _, v, _ in received[-count:]] == list(range(count))
                and clock and clock[0][0] < received[-count][0]):
            break
    with open(out, "w") as f:
        json.dump({"received": received, "clock": clock}, f)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
