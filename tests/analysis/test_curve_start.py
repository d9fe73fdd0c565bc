"""Where a run's curve starts: at the stamp of the first PHASE_RAMP set-point, whatever the order
in which set-points and probe blocks arrive (live node, replay and offline analysis agree)."""
import numpy as np
import pytest
from ersfd_msgs.msg import SpeedSetpoint

from ersfd_rig.analysis import samples
from ersfd_rig.analysis.samples import ProbeBlockData, SetpointSample
from ersfd_rig.analysis.session import RunUpSession

FS = 2000.0            # Hz
BLOCK = 40             # samples per block (20 ms)
T_RAMP = 3.0           # s, stamp of the RAMP set-point
CHANNELS = ("damper_x", "damper_y")


def blocks():
    """Spin-up 0 -> 60 rad/s in 2 s, hold to T_RAMP, ramp to 110 rad/s at 10 rad/s^2; a resonance-like
    1X response whose amplitude depends on speed only, seen by a 45/135 deg probe pair."""
    n = int(9.0 * FS)
    t = np.arange(n) / FS
    omega = np.where(t < 2.0, 30.0 * t, np.where(t < T_RAMP, 60.0, np.minimum(60.0 + 10.0 * (t - T_RAMP), 110.0)))
    phi = np.concatenate(([0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / FS)))
    s = 1e-5 / (1.0 - (omega / 85.0) ** 2 + 0.1j * omega / 85.0)       # m, complex whirl amplitude
    theta = np.radians([45.0, 135.0])
    x = np.real(s[None, :] * np.exp(1j * (phi[None, :] - theta[:, None])))
    out = []
    for k, i in enumerate(range(0, n, BLOCK)):
        sl = slice(i, i + BLOCK)
        out.append(ProbeBlockData(t0=float(t[i]), sample_rate=FS, sequence=k, channel_names=CHANNELS,
                                  station_names=("damper", "damper"), axial_positions=np.array([1.28, 1.28]),
                                  orientations=theta, displacements=x[:, sl], shaft_angles=phi[sl],
                                  shaft_speeds=omega[sl], keyphasor_angle=0.0))
    return out


def ramp_setpoint():
    return SetpointSample(t=T_RAMP, speed=110.0, acceleration=10.0, phase=samples.PHASE_RAMP)


def curve_of(session):
    r = session.result()
    return r.speeds, np.array([c.amplitude_1x for c in r.channels]), r.blocks_received


def reference():
    """A fresh session fed only the blocks stamped at or after the ramp's start."""
    ref = RunUpSession(CHANNELS)
    for b in blocks():
        if b.t0 >= T_RAMP:
            ref.feed_block(b)
    return curve_of(ref)


@pytest.mark.parametrize("arrives_after", [0, 1, 30, 200])
def test_curve_starts_at_the_ramp_stamp_however_late_the_set_point_arrives(arrives_after):
    """The set-point reaches the session ``arrives_after`` blocks after its stamp (0: before them)."""
    all_blocks = blocks()
    first_ramp_block = next(i for i, b in enumerate(all_blocks) if b.t0 >= T_RAMP)
    session = RunUpSession(CHANNELS)
    spin_up = samples.SETPOINT_PHASES.index("spin_up")
    session.feed_setpoint(SetpointSample(t=0.0, speed=60.0, acceleration=30.0, phase=spin_up))
    for i, b in enumerate(all_blocks):
        if i == first_ramp_block + arrives_after:
            session.feed_setpoint(ramp_setpoint())
        session.feed_block(b)
    speeds, amps, received = curve_of(session)
    ref_speeds, ref_amps, ref_received = reference()
    assert session.curve_start == session.curve_data_start == T_RAMP   # every block from the stamp held
    assert speeds.min() >= 60.0 - 0.1             # nothing of the spin-up below the start speed
    assert received == ref_received == len(all_blocks) - first_ramp_block
    np.testing.assert_array_equal(speeds, ref_speeds)
    np.testing.assert_array_equal(amps, ref_amps)


def test_a_repeated_ramp_set_point_does_not_restart_the_curve():
    session = RunUpSession(CHANNELS)
    for i, b in enumerate(blocks()):
        if i % 50 == 0 and b.t0 >= T_RAMP:
            session.feed_setpoint(ramp_setpoint())   # e.g. a re-sent or latched copy
        session.feed_block(b)
    assert session.curve_start == T_RAMP
    np.testing.assert_array_equal(curve_of(session)[1], reference()[1])


def test_without_set_points_the_curve_holds_every_block():
    session = RunUpSession(CHANNELS)
    for b in blocks():
        session.feed_block(b)
    assert session.curve_start is None
    assert curve_of(session)[2] == len(blocks())
    assert curve_of(session)[0].min() < 10.0       # the spin-up is in the curve


def test_phase_codes_match_the_message():
    assert samples.SETPOINT_PHASES == ("hold", "spin_up", "ramp", "dwell")
    assert [SpeedSetpoint.PHASE_HOLD, SpeedSetpoint.PHASE_SPIN_UP, SpeedSetpoint.PHASE_RAMP,
            SpeedSetpoint.PHASE_DWELL] == [0, 1, 2, 3]
    assert samples.PHASE_RAMP == SpeedSetpoint.PHASE_RAMP


def _write_recording(path, setpoints):
    """blocks() and ``setpoints`` (SetpointSample) as an MCAP recording, logged at their stamps."""
    from ersfd_msgs.msg import ProbeBlock
    from rclpy.serialization import serialize_message

    from ersfd_rig.recording import BagWriter, DefinitionSource, TopicMetadata
    from ersfd_rig.ros.message_fields import time_msg

    writer, source = BagWriter(path), DefinitionSource()
    for topic, type_name in (("/probes", "ersfd_msgs/msg/ProbeBlock"), ("/speed_setpoint", "ersfd_msgs/msg/SpeedSetpoint")):
        writer.create_topic(TopicMetadata(name=topic, type=type_name, serialization_format="cdr"),
                            source.definition(type_name))
    messages = []
    for b in blocks():
        msg = ProbeBlock(sequence=b.sequence, sample_rate=b.sample_rate, samples_per_channel=b.n,
                         station_names=list(b.station_names), channel_names=list(b.channel_names),
                         axial_positions=b.axial_positions.tolist(), orientations=b.orientations.tolist(),
                         sensitivities=[7874.0] * 2, gap_voltages=[-10.0] * 2,
                         displacements=b.displacements.ravel().tolist(), shaft_angles=b.shaft_angles.tolist(),
                         shaft_speeds=b.shaft_speeds.tolist(), keyphasor_angle=0.0)
        messages.append((b.t0, "/probes", msg))
    for s in setpoints:
        messages.append((s.t, "/speed_setpoint", SpeedSetpoint(speed=s.speed, acceleration=s.acceleration,
                                                               phase=s.phase)))
    for t, topic, msg in sorted(messages, key=lambda m: m[0]):
        ns = round(t * 1e9)
        msg.header.stamp = time_msg(ns)
        writer.write(topic, serialize_message(msg), ns, ns)
    writer.close()


def test_analyze_until_ignores_set_points_stamped_after_it(tmp_path):
    """``until`` reproduces the curve the node had then: a later spin-up and RAMP (a second step of a
    bench run) must not restart it."""
    from ersfd_rig.analysis.offline import analyze_recording

    spin_up = samples.SETPOINT_PHASES.index("spin_up")
    until = 5.0
    _write_recording(tmp_path / "run.mcap", [
        SetpointSample(t=0.0, speed=60.0, acceleration=30.0, phase=spin_up), ramp_setpoint(),
        SetpointSample(t=6.0, speed=60.0, acceleration=30.0, phase=spin_up),
        SetpointSample(t=6.5, speed=110.0, acceleration=10.0, phase=samples.PHASE_RAMP)])
    result = analyze_recording(tmp_path / "run.mcap", rrd=False, theory=False, until=until).result
    ref = RunUpSession(CHANNELS)
    for b in blocks():
        if b.t0 >= T_RAMP and b.t0 + (b.n - 1) / b.sample_rate <= until:
            ref.feed_block(b)
    assert result.blocks_received == ref.result().blocks_received > 0
    # stamps round to ns in the recording, so equal to rounding only
    np.testing.assert_allclose(result.speeds, ref.result().speeds, rtol=1e-12)
    np.testing.assert_allclose([c.amplitude_1x for c in result.channels],
                               [c.amplitude_1x for c in ref.result().channels], rtol=1e-9)


class CallLog:
    """Records what a session tells its views (the RunUpViews interface), for the test below."""

    def __init__(self):
        self.curve_speeds, self.orbit_speeds, self.spectrum_speeds = [], [], []

    def start(self, session): pass
    def waveforms(self, session, t, omega, x): pass
    def force_block(self, session, samples, events): pass
    def restart(self, session): pass
    def finish(self, session, results): pass

    def curve_points(self, session, direction, speeds, channels, index):
        self.curve_speeds.extend(np.asarray(speeds).tolist())

    def orbit(self, session, snap):
        self.orbit_speeds.append(snap.speed)

    def spectrum(self, session, record):
        self.spectrum_speeds.append(record.speed)


def test_views_never_show_the_marked_spin_up():
    """Points once in a Rerun plot stay there, so the spin-up's speed domain is not sent at all."""
    views = CallLog()
    session = RunUpSession(CHANNELS, views=views, orbit_step=5.0, cascade_speed_step=1.0)
    session.feed_setpoint(SetpointSample(t=0.0, speed=60.0, acceleration=30.0, phase=samples.PHASE_SPIN_UP))
    for i, b in enumerate(blocks()):
        if b.t0 == T_RAMP:
            session.feed_setpoint(ramp_setpoint())
        session.feed_block(b)
    session.finish()
    assert views.curve_speeds and views.orbit_speeds and views.spectrum_speeds   # each view was fed
    assert min(views.curve_speeds) >= 60.0 - 0.1
    assert min(views.orbit_speeds) >= 60.0 - 0.1
    assert min(views.spectrum_speeds) >= 60.0 - 0.1
    assert max(views.spectrum_speeds) >= 105.0       # the cascade follows the ramp to 110 rad/s
    assert sorted(views.curve_speeds) == pytest.approx(session.result().speeds.tolist())


def test_the_restart_feeds_only_the_recent_blocks_it_holds():
    """The blocks kept for a restart are bounded in samples (``recent_samples``): a set-point that
    comes later than they reach starts the curve at its stamp, with the blocks still held (the
    newest ones whose samples fit), says so (``curve_data_start``), and never holds more."""
    all_blocks = blocks()
    first_ramp_block = next(i for i, b in enumerate(all_blocks) if b.t0 >= T_RAMP)
    late, held = 60, 25   # blocks after the first ramp block; blocks the bound holds
    session = RunUpSession(CHANNELS, recent_samples=held * BLOCK)
    for i, b in enumerate(all_blocks):
        if i == first_ramp_block + late:
            session.feed_setpoint(ramp_setpoint())
        session.feed_block(b)
        assert session._recent.samples <= held * BLOCK
    ref = RunUpSession(CHANNELS)
    for b in all_blocks[first_ramp_block + late - held:]:
        ref.feed_block(b)
    speeds, amps, received = curve_of(session)
    ref_speeds, ref_amps, ref_received = curve_of(ref)
    assert session.curve_start == T_RAMP and received == ref_received == len(all_blocks) - first_ramp_block - late + held
    # the curve says where its samples begin: the oldest block held, not the set-point's stamp
    assert session.curve_data_start == all_blocks[first_ramp_block + late - held].t0 > T_RAMP
    np.testing.assert_array_equal(speeds, ref_speeds)
    np.testing.assert_array_equal(amps, ref_amps)


def test_recent_block_bounds_are_checked():
    from ersfd_rig.analysis.buffers import RecentBlocks

    with pytest.raises(ValueError, match="max_samples: must be an integer >= 1, got 0"):
        RecentBlocks(10, 0)
    with pytest.raises(ValueError, match=r"recent_samples: must be an integer >= 2 samples, got 0.5"):
        RunUpSession(CHANNELS, recent_samples=0.5)
