"""A small rclpy harness for tests: one context, nodes spun in a background thread, and
waits on real messages and futures that fail with a clear message after a timeout.

    def test_x(ros):                       # fixture from tests/conftest.py
        node = ros.node('talker')
        collector = ros.collect('chatter', String)
        node.create_publisher(String, 'chatter', 10).publish(String(data='hi'))
        [msg] = collector.wait(count=1, timeout=5.0)
"""
import threading
import time

try:
    import rclpy
    from rclpy.executors import MultiThreadedExecutor
except ImportError as exc:  # pragma: no cover - environment problem, not a test result
    raise ImportError(f'{exc}; run the tests with `make test` or after `source scripts/env.sh`') from exc


class RosHarness:
    """rclpy context + MultiThreadedExecutor spinning in a daemon thread until close()."""

    def __init__(self, threads=4):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.executor = MultiThreadedExecutor(num_threads=threads, context=self.context)
        self._nodes = []
        self._owned = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name='ros-harness', daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set() and self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except rclpy.executors.ExternalShutdownException:
                return

    def node(self, name, **kwargs):
        """Create a node in the harness context, spun by the harness executor."""
        node = rclpy.create_node(name, context=self.context, **kwargs)
        self._nodes.append(node)
        self.executor.add_node(node)
        return node

    def own(self, entity):
        """Destroy ``entity`` (a publisher, an action client or server: anything with
        ``destroy()``) at close(), once the executor has stopped, before the nodes; returns it.
        Destroying it while the executor spins races the executor's wait, which may hold it:
        rclpy raises InvalidHandle in the spinning thread, or crashes (ros2/rclpy#255)."""
        self._owned.append(entity)
        return entity

    def collect(self, topic, msg_type, qos=10, node=None):
        """Subscribe to topic; returns a Collector whose .messages fills as messages arrive."""
        node = node or self.node(f'collector_{len(self._nodes)}')
        collector = Collector()
        collector.subscription = node.create_subscription(msg_type, topic, collector.add, qos)
        return collector

    def wait_for_messages(self, topic, msg_type, count=1, timeout=10.0, qos=10, predicate=None):
        """Block until count messages (matching predicate, if given) arrive on topic."""
        return self.collect(topic, msg_type, qos).wait(count, timeout, predicate, topic)

    def wait_future(self, future, timeout=10.0, what='future'):
        """Block until an rclpy Future is done; return its result."""
        wait_until(future.done, timeout, what)
        return future.result()

    def close(self):
        """Shut the executor down before the interpreter exits (avoids std::terminate)."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=2.0)
        for entity in self._owned:
            entity.destroy()
        for node in self._nodes:
            node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)


class Collector:
    """Thread-safe list of received messages with a blocking wait."""

    def __init__(self):
        self.messages = []
        self.subscription = None
        self._cond = threading.Condition()

    def add(self, msg):
        with self._cond:
            self.messages.append(msg)
            self._cond.notify_all()

    def wait(self, count=1, timeout=10.0, predicate=None, what='messages'):
        """Return the first count messages that satisfy predicate; AssertionError on timeout."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                hits = [m for m in self.messages if predicate is None or predicate(m)]
                if len(hits) >= count:
                    return hits[:count]
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise AssertionError(f'timed out after {timeout} s waiting for {count} message(s) on '
                                         f'{what}; got {len(hits)} matching of {len(self.messages)}')
                self._cond.wait(remaining)


def wait_until(condition, timeout=10.0, what='condition', poll=0.01):
    """Poll condition() until true; AssertionError naming `what` after timeout seconds."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out after {timeout} s waiting for {what}')
        time.sleep(poll)


def analysis_status(msg):
    """The analysis node's values (str -> str) in a DiagnosticArray, else None."""
    for status in msg.status:
        if status.name == "analysis":
            return {kv.key: kv.value for kv in status.values}
    return None


class CpuBurner:
    """A child process spinning on one core for at most ``seconds`` (a user's other job beside the
    rig); ``with CpuBurner(60): ...`` stops it on exit."""

    def __init__(self, seconds: float):
        import subprocess
        import sys

        self.process = subprocess.Popen(
            [sys.executable, "-c", f"import time\nend = time.monotonic() + {float(seconds)!r}\n"
                                   "while time.monotonic() < end:\n    pass\n"])

    def __enter__(self) -> "CpuBurner":
        return self

    def __exit__(self, *exc) -> None:
        self.process.kill()
        self.process.wait(timeout=10)
