"""Two rigs, ``a`` and ``b``, in one ROS graph (this session's domain), each node set launched in
its namespace by the launcher and each with its recorder: a short run-up on both at once.

Each rig has its own unbalance (b carries a quarter of a's), so each client's curve can be told
apart: its 1X amplitude at the end speed must match the harmonic balance of its own rig (the
physics library, no node involved) and not the other's. Each recording holds only its rig's
topics; /diagnostics carries every rig's statuses, each named for its rig, with its own
hardware_id."""
import threading

import numpy as np
import pytest

from diagnostic_msgs.msg import DiagnosticArray
from ersfd_rig.nodes.run_up_client import RunUpClient
from ersfd_rig.physics import load_parameters, steady_state
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.recording import BagReader
from ersfd_rig.ros.launcher import NodeSet, rig_nodes
from ersfd_rig.ros.qos_profiles import STATE_QOS
from ros_harness import RosHarness, wait_until

W_START, W_END, RATE = 80.0, 96.0, 4.0   # rad/s, rad/s^2: 4 s simulated, well below w1 = 122.9 rad/s
DELTA = {"a": 3.5e-3, "b": 0.875e-3}     # kg m: each rig's unbalance
AMPLITUDE_TOLERANCE = 0.08               # relative: a 4 rad/s^2 ramp far below w1 is near the steady state


def rig_set(ns, tmp_path):
    overrides = [f"unbalance.delta={DELTA[ns]}"]
    return rig_nodes(None, overrides, namespace=ns,
                     simulator={"real_time_factor": 20.0, "block_wall_period": 0.02,
                                "required_consumers": ["analysis", "recorder"]},
                     analysis={"theory_points": 0},
                     recorder={"output": str(tmp_path / f"rec_{ns}")})


def steady_amplitude(ns, speed):
    """Harmonic-balance damper orbit radius [m] of rig ``ns`` at ``speed`` [rad/s]."""
    rotor = RotorModel.from_parameters(load_parameters(None, {"unbalance.delta": DELTA[ns]}))
    return float(steady_state.harmonic_balance_curve(rotor, [speed], stability=False).run_up.e[0])


EVERY_STATUS = {f"{ns}/{node}" for ns in DELTA for node in ("analysis", "simulator", "damper")}


def _status_names(diagnostics) -> set:
    return {status.name for msg in list(diagnostics.messages) for status in msg.status}


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("namespaces")
    nodes = NodeSet(rig_set("a", tmp) + rig_set("b", tmp), tmp / "logs")
    clients, results = {}, {}
    harness = RosHarness()
    diagnostics = harness.collect("/diagnostics", DiagnosticArray, STATE_QOS)
    nodes.start()
    try:
        for ns in DELTA:
            clients[ns] = RunUpClient(f"client_{ns}", namespace=ns)
        for client in clients.values():
            client.wait_until_ready(timeout=90.0, recorder=True, check=nodes.check)
        # /diagnostics is volatile: a status published before this collector matched its node's
        # writer never reaches it, and a run at full pace is over within a few 1 s status periods
        wait_until(lambda: nodes.check() or _status_names(diagnostics) >= EVERY_STATUS, 60.0,
                   "a status of every rig's nodes on /diagnostics")

        def run(ns):
            client = clients[ns]
            if client.run_up(W_START, W_END, RATE, record=True, check=nodes.check):
                client.wait_for(client.is_task_complete, 60.0, f"rig {ns}'s result", nodes.check)
                client.wait_until_caught_up("recorder", "analysis", 30.0, nodes.check)
                results[ns] = client.get_result()

        threads = [threading.Thread(target=run, args=(ns,)) for ns in DELTA]
        for t in threads:
            t.start()
        for t in threads:
            t.join(120.0)
        nodes.check()
        yield results, clients, diagnostics, tmp
    finally:
        for client in clients.values():
            client.close()
        nodes.stop()
        harness.close()


def test_each_client_gets_its_own_rigs_curve(fleet):
    results, clients, _, _ = fleet
    assert set(results) == set(DELTA), "a run-up did not finish"
    for ns, result in results.items():
        assert result.success, result.message
        [x] = [c for c in result.curve.channels if c.channel_name == "damper_x"]
        measured = float(np.mean(x.amplitude_1x[-3:]))
        own = steady_amplitude(ns, float(np.mean(result.curve.speeds[-3:])))
        assert measured == pytest.approx(own, rel=AMPLITUDE_TOLERANCE), ns
        assert clients[ns].diagnostics.get("blocks_lost") == "0"


def test_each_recording_holds_only_its_own_rigs_topics(fleet):
    _, _, _, tmp = fleet
    for ns in DELTA:
        reader = BagReader(tmp / f"rec_{ns}")
        names = sorted(reader.topics)
        assert names and all(n.startswith(f"/{ns}/") for n in names), names
        assert f"/{ns}/probes" in names and f"/{ns}/clock" in names
        assert reader.topics[f"/{ns}/probes"].message_count > 0


def test_diagnostics_name_each_rig_with_its_own_hardware_id(fleet):
    _, _, diagnostics, _ = fleet
    seen = {}
    for msg in list(diagnostics.messages):
        for status in msg.status:
            seen.setdefault(status.name, set()).add(status.hardware_id)
    for ns in DELTA:
        for node in ("analysis", "simulator", "damper"):
            assert seen.get(f"{ns}/{node}") == {f"ersfd_rig/{ns}"}, (ns, node, sorted(seen))
    assert not any(name in seen for name in ("analysis", "simulator", "damper"))
