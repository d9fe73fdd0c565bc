"""A hosted analysis node serves its rig's probes before its theory curve is solved, and a run's
curve has the theory from its first RAMP set-point on, over real DDS.

The rig's simulator host is up first (waiting until its required consumer, the analysis, takes
blocks); then the analysis host starts with a theory curve of :data:`POINTS` speeds, a solve of
seconds. Truths: the order of what the node publishes (a probe block taken, on ``probe_progress``,
while every curve so far has no theory: the node did not wait for the solve), and the grid the
node was asked for (the theory that comes with the RAMP set-point has exactly those speeds at every
probe station). A node that solves at start publishes its first curve with the theory and takes
no block before it, so the first assertion fails for it."""
import numpy as np

from ersfd_msgs.msg import AmplitudeFrequencyCurve, ConsumerProgress, SpeedSetpoint
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.ros.launcher import HostSpec, NodeSet
from ersfd_rig.ros.qos_profiles import LATCHED_QOS, PROGRESS_SUBSCRIPTION_QOS, SETPOINT_QOS
from ros_harness import wait_until

RIG = "rig_t"
W0 = 100.0                   # rad/s, held: the start speed
POINTS = 4000                # speeds of the theory: seconds to solve, against a block taken within ~0.1 s
LO, HI = 60.0, 190.0         # rad/s, the theory's grid


def test_hosted_analysis_takes_probes_before_its_theory_and_has_it_when_the_run_starts(ros, tmp_path):
    node = ros.node("hosted_theory_check")
    curves = ros.collect(f"/{RIG}/amplitude_frequency_curve", AmplitudeFrequencyCurve, qos=LATCHED_QOS, node=node)
    progress = ros.collect(f"/{RIG}/probe_progress", ConsumerProgress, qos=PROGRESS_SUBSCRIPTION_QOS, node=node)
    theory_before_block = []

    def on_progress(msg):   # the curves heard when the node first reports a block taken
        if msg.consumer == "analysis" and msg.next_sequence > 0 and not theory_before_block:
            theory_before_block.append([len(m.theory) for m in curves.messages])
    node.create_subscription(ConsumerProgress, f"/{RIG}/probe_progress", on_progress, PROGRESS_SUBSCRIPTION_QOS)
    simulator = HostSpec("simulators", "simulator", {RIG: {}},
                         {"initial_speed": W0, "real_time_factor": 1.0, "required_consumers": ["analysis"]})
    analysis = HostSpec("analyses", "analysis", {RIG: {}},
                        {"theory_points": POINTS, "theory_speed_min": LO, "theory_speed_max": HI})
    with NodeSet([simulator], tmp_path / "sim_logs") as sims:
        def held():
            sims.check()
            return "waiting for the required consumers" in sims.process("simulators").log_tail()
        wait_until(held, 60.0, "the simulator host waiting for its analysis", poll=0.05)
        with NodeSet([analysis], tmp_path / "analysis_logs") as analyses:
            def block_taken():
                analyses.check()
                return bool(theory_before_block)
            wait_until(block_taken, 60.0, "the analysis node's first probe block taken", poll=0.02)
            lengths = theory_before_block[0]
            assert not any(lengths), f"theory lengths of the curves before the first block: {lengths}"
            wait_until(lambda: bool(curves.messages), 30.0, "the node's first curve")
            assert not curves.messages[0].theory, "the first curve comes before the theory is solved"
            setpoints = node.create_publisher(SpeedSetpoint, f"/{RIG}/speed_setpoint", SETPOINT_QOS)
            wait_until(lambda: setpoints.get_subscription_count() > 0, 30.0, "the set-point subscribers")
            count = len(curves.messages)
            setpoints.publish(SpeedSetpoint(speed=W0 + 5.0, acceleration=1.0, phase=SpeedSetpoint.PHASE_RAMP))
            wait_until(lambda: analyses.check() or any(m.theory for m in curves.messages[count:]), 60.0,
                       "a curve with the theory after the RAMP set-point", poll=0.05)
            with_theory = next(m for m in curves.messages[count:] if m.theory)
            log = analyses.process("analyses").log_tail()
    assert [t.station_name for t in with_theory.theory] == [p.name for p in load_parameters().probes]
    for t in with_theory.theory:
        np.testing.assert_allclose(np.unique(np.asarray(t.speeds)), np.linspace(LO, HI, POINTS), rtol=1e-12,
                                   err_msg=f"{t.station_name}\n{log}")
    assert progress.messages
