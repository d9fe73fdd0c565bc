"""Two rigs in one simulator process and their analysis in one more, over real DDS.

Each hosted rig publishes under its namespace exactly what the rig stepped alone gives: the truth
is the rig integrated offline (``Simulation``, the same 20 ms blocks at the held start speed) with
its probe model (same seed, so the same noise), compared per block sequence to 1e-9 of the signal
(the batched and the single-rig kernels take identical steps; only rounding differs). The two rigs
differ (rig b has twice the unbalance, and probe noise), so a crossed namespace would show.
"""
import numpy as np

from ersfd_msgs.msg import ProbeBlock
from ersfd_rig.physics.integrator import DEFAULT_RTOL, Simulation
from ersfd_rig.physics.parameters import load_parameters, parse_overrides
from ersfd_rig.physics.probes import ProbeModel
from ersfd_rig.ros.launcher import HostSpec, NodeSet
from ersfd_rig.ros.qos_profiles import PROBE_QOS, STATE_QOS
from rosgraph_msgs.msg import Clock
from ros_harness import wait_until

W0 = 100.0           # rad/s, held (no set-point): the start speed
BLOCKS = 30          # blocks each rig must deliver
RIGS = {"rig_a": {}, "rig_b": {"rig_overrides": ["unbalance.delta=7.0e-3", "probes.0.noise=2.0e-7"]}}


def _truth(overrides: list[str], blocks: int) -> list[np.ndarray]:
    params = load_parameters(None, parse_overrides(overrides))
    probes = ProbeModel(params, 0)
    sim = Simulation(params, start="orbit", omega0=W0, rtol=DEFAULT_RTOL)
    out = []
    for _ in range(blocks):
        chunk = sim.advance(0.02, W0, 0.0, 10_000.0, stations=probes.stations)
        out.append(probes.readings(chunk.stations, chunk.phi))
    return out


def test_hosted_rigs_publish_what_each_rig_alone_gives(ros, tmp_path):
    node = ros.node("rig_host_check")
    got = {rig: ros.collect(f"/{rig}/probes", ProbeBlock, qos=PROBE_QOS, node=node) for rig in RIGS}
    clocks = {rig: ros.collect(f"/{rig}/clock", Clock, qos=STATE_QOS, node=node) for rig in RIGS}
    simulators = HostSpec("simulators", "simulator", {r: dict(p) for r, p in RIGS.items()},
                          {"initial_speed": W0, "real_time_factor": 2.0, "required_consumers": ["analysis"]})
    analyses = HostSpec("analyses", "analysis", {r: dict(p) for r, p in RIGS.items()}, {"theory_points": 0})
    with NodeSet([simulators, analyses], tmp_path / "logs") as nodes:
        def delivered():
            nodes.check()
            return (all(len(c.messages) >= BLOCKS for c in got.values())
                    and all(c.messages for c in clocks.values()))
        wait_until(delivered, 120.0, f"{BLOCKS} probe blocks and a /<rig>/clock of each rig", poll=0.2)
        nodes.check()
    for rig, overrides in RIGS.items():
        messages = list(got[rig].messages)
        sequences = [m.sequence for m in messages]
        assert sequences == list(range(sequences[0], sequences[0] + len(sequences))), rig   # no gap
        truth = _truth(overrides.get("rig_overrides", []), sequences[BLOCKS - 1] + 1)
        for m in messages[:BLOCKS]:
            x = np.asarray(m.displacements).reshape(len(m.channel_names), m.samples_per_channel)
            want = truth[m.sequence]
            np.testing.assert_allclose(x, want, rtol=0, atol=1e-9 * np.abs(want).max(), err_msg=f"{rig} {m.sequence}")
    a, b = (np.asarray(list(got[r].messages)[BLOCKS - 1].displacements) for r in RIGS)
    assert np.abs(b).max() > 1.5 * np.abs(a).max()   # rig b's unbalance, not rig a's
