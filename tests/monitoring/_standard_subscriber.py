"""A monitoring client that knows only common_interfaces (no ersfd_msgs, no ersfd_rig): subscribes
to the rig's standard-type topics until SIGINT, takes what the middleware still holds for it
(the rig has stopped by then: a spin that finds no message means none is left), then prints
what it saw as one JSON object. Prints ``ready`` on stderr once subscribed.

    python _standard_subscriber.py          # on the ROS_DOMAIN_ID of the environment
"""
import json
import signal
import sys
import threading

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE)
FORCES = ("support1", "support2", "support3", "damper_film")


def main() -> int:
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    node = rclpy.create_node("standard_subscriber")
    seen = {"forces": {f: [] for f in FORCES}, "order_tracking": [], "diagnostics": {}}
    taken = [0]

    def on_wrench(name, msg):
        seen["forces"][name].append([msg.header.frame_id, msg.wrench.force.x, msg.wrench.force.y])
        taken[0] += 1

    def on_order(msg):
        seen["order_tracking"].append(dict(zip(msg.name, msg.position)))
        taken[0] += 1

    def on_diagnostics(msg):
        for s in msg.status:
            seen["diagnostics"].setdefault(s.name, []).append(
                {"level": s.level[0] if isinstance(s.level, bytes) else int(s.level), "message": s.message,
                 **{kv.key: kv.value for kv in s.values}})
        taken[0] += 1

    for f in FORCES:
        node.create_subscription(WrenchStamped, f"forces/{f}", lambda m, f=f: on_wrench(f, m), QOS)
    node.create_subscription(JointState, "order_tracking", on_order, QOS)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, QOS)
    print("ready", file=sys.stderr, flush=True)
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
    before = None
    while before != taken[0]:   # what is queued is ready at once: one empty spin ends the drain
        before = taken[0]
        rclpy.spin_once(node, timeout_sec=0.05)
    seen["ersfd_modules"] = sorted(m for m in sys.modules if m.startswith("ersfd"))
    json.dump(seen, sys.stdout)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
