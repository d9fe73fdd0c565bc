"""SpinThread with real rclpy (the session's isolated domain): callbacks are served in its
thread, close() waits for a running callback, is idempotent, and leaves the entities alone
(with a warning) when a callback hangs past its wait, finishing the teardown on a later call."""
import threading
import time

import pytest
import rclpy

from ersfd_rig.ros.spin_thread import SpinThread

TICK = 0.01   # s (wall) timer period of the test nodes


def _counting(spin: SpinThread):
    """A timer on the node that records the thread each callback ran in."""
    threads = []
    spin.node.create_timer(TICK, lambda: threads.append(threading.current_thread().name))
    return threads


def test_callbacks_run_in_the_spin_thread_while_the_caller_waits():
    spin = SpinThread("spin_thread_ticks")
    threads = _counting(spin)
    time.sleep(5 * TICK)
    assert threads == []   # nothing spins before start()
    with spin:
        deadline = time.monotonic() + 10.0
        while len(threads) < 10 and time.monotonic() < deadline:
            time.sleep(TICK)
    assert len(threads) >= 10
    assert set(threads) == {"spin_thread_ticks"}
    assert spin.closed and not spin.running() and not spin.context.ok()


def test_close_waits_for_the_running_callback_then_destroys():
    spin = SpinThread("spin_thread_busy")
    entered, left = threading.Event(), threading.Event()

    def busy():
        if not entered.is_set():
            entered.set()
            time.sleep(0.3)
            left.set()

    spin.node.create_timer(TICK, busy)
    spin.start()
    assert entered.wait(10.0)
    assert spin.close() is True
    assert left.is_set()   # close returned only after the callback had finished
    assert not spin.running() and not spin.context.ok()
    assert spin.close() is True   # a second close is a no-op


def test_close_before_start_and_twice():
    spin = SpinThread("spin_thread_idle", namespace="rig_a")
    assert spin.node.get_namespace() == "/rig_a"
    assert spin.close() is True and spin.close() is True
    assert not spin.context.ok()


def test_a_hanging_callback_leaves_the_node_with_a_warning(capsys):
    spin = SpinThread("spin_thread_hung", close_wait=0.2)
    entered, release = threading.Event(), threading.Event()

    def hang():
        entered.set()
        release.wait(30.0)

    spin.node.create_timer(TICK, hang)
    spin.start()
    assert entered.wait(10.0)
    started = time.monotonic()
    assert spin.close() is False
    waited = time.monotonic() - started
    assert 0.2 <= waited < 5.0   # it waited close_wait, then gave up
    assert "spin_thread_hung spin thread did not stop in 0.2 s" in capsys.readouterr().err
    assert spin.running() and spin.context.ok() and not spin.closed   # nothing destroyed under the callback
    release.set()
    assert spin.close() is True   # once the thread has stopped, a later close finishes
    assert not spin.running() and not spin.context.ok()


def test_owned_entities_are_destroyed_before_the_node():
    spin = SpinThread("spin_thread_owner")
    order = []
    node_destroy = spin.node.destroy_node
    spin.node.destroy_node = lambda: (order.append("node"), node_destroy())[1]

    class Entity:
        def destroy(self):
            order.append("entity")
            assert spin.node.handle is not None   # the node still stands

    assert isinstance(spin.own(Entity()), Entity)
    with spin:
        pass
    assert order == ["entity", "node"]


@pytest.mark.parametrize("option", ["close_wait", "spin_period"])
def test_bad_waits_name_the_option(option):
    with pytest.raises(ValueError, match=rf"{option} = 0 s; must be > 0 s"):
        SpinThread("spin_thread_bad", **{option: 0})


def test_a_failed_node_creation_leaves_no_context_behind(monkeypatch):
    made = []
    real = rclpy.Context

    def context():
        made.append(real())
        return made[-1]

    monkeypatch.setattr(rclpy, "Context", context)
    with pytest.raises(Exception):
        SpinThread("not a valid node name")
    assert len(made) == 1 and not made[0].ok()
