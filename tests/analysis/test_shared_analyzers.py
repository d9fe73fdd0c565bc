"""The session's direction analyzers reuse the run's order tracking and still equal independent analyzers.

Blocks of a run that turns around four times, dwells, and loses blocks (sequence gaps) go through a
RunUpSession; the reference is plain RunUpAnalyzers, one fed every block and one per direction fed
that direction's blocks (direction from the sign of the speed change, a dwell keeps the last one).
Curves, counts and critical speeds must be equal bit for bit, and the direction analyzers must have
tracked only the few blocks after each restart themselves.
"""
import numpy as np
import pytest

from ersfd_rig.analysis.order_tracking import OrderTracker
from ersfd_rig.analysis.run_up import RunUpAnalyzer
from ersfd_rig.analysis.samples import ProbeBlockData
from ersfd_rig.analysis.session import RunUpSession
from ersfd_rig.analysis.shared_analyzers import FollowingAnalyzer, LeadAnalyzer, same_state

FS, BLOCK = 2000.0, 40          # Hz, samples per block (20 ms)
NAMES = ("a_x", "a_y", "b_x", "b_y")


def _blocks(lost=(37, 38, 301, 555)):
    """Speed 60 -> 90 -> 70 -> 95, a dwell at 95, then down to 65 and up to 75 rad/s; two X/Y pairs."""
    knots_t = [0.0, 3.0, 5.0, 7.5, 8.5, 11.5, 12.5]
    knots_w = [60.0, 90.0, 70.0, 95.0, 95.0, 65.0, 75.0]
    t = np.arange(int(knots_t[-1] * FS)) / FS
    omega = np.interp(t, knots_t, knots_w)
    phi = 0.3 + np.concatenate(([0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / FS)))
    rng = np.random.default_rng(7)
    amp = 1e-4 / np.sqrt((1 - (omega / 80.0) ** 2) ** 2 + (0.1 * omega / 80.0) ** 2)
    lag = np.arctan2(0.1 * omega / 80.0, 1 - (omega / 80.0) ** 2)
    x = np.array([amp * np.cos(phi - lag - th) + 5e-6 * np.cos(2 * phi - th) for th in (0.0, 1.5, 0.2, 1.7)])
    x += 1e-6 * rng.standard_normal(x.shape)
    blocks = []
    for seq, start in enumerate(range(0, t.size, BLOCK)):
        if seq in lost:
            continue
        sl = slice(start, start + BLOCK)
        blocks.append(ProbeBlockData(
            t0=float(t[start]), sample_rate=FS, sequence=seq, channel_names=NAMES,
            station_names=("a", "a", "b", "b"), axial_positions=np.array([0.1, 0.1, 0.2, 0.2]),
            orientations=np.array([0.0, 1.5, 0.2, 1.7]), displacements=x[:, sl], shaft_angles=phi[sl],
            shaft_speeds=omega[sl], keyphasor_angle=0.0))
    return blocks


def _feed(analyzer: RunUpAnalyzer, block: ProbeBlockData) -> None:
    analyzer.feed(block.t0, block.sample_rate, block.displacements, block.shaft_angles, block.shaft_speeds,
                  block.sequence)


def _reference(blocks):
    run = RunUpAnalyzer(NAMES, (50.0, 100.0))
    directional = {d: RunUpAnalyzer(NAMES, (50.0, 100.0)) for d in ("run_up", "run_down")}
    direction = "run_up"
    for b in blocks:
        _feed(run, b)
        change = b.shaft_speeds[-1] - b.shaft_speeds[0]
        if abs(change) > 1e-9 * b.shaft_speeds[-1]:
            direction = "run_up" if change > 0 else "run_down"
        _feed(directional[direction], b)
    return run, directional


def _assert_identical(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        assert a[key] == b[key], key    # floats compared exactly


def test_direction_analyzers_equal_independent_ones_bit_for_bit():
    blocks = _blocks()
    session = RunUpSession(NAMES, (50.0, 100.0))
    for b in blocks:
        session.feed_block(b)
    run, directional = _reference(blocks)
    _assert_identical(session.result().to_dict(), run.result().to_dict())
    results = session.direction_results()
    assert set(results) == {"run_up", "run_down"}
    for direction, ref in directional.items():
        _assert_identical(results[direction].to_dict(), ref.result().to_dict())
        assert results[direction].revolutions > 50
    # three turn-arounds into each direction and the gaps restart the followers; each restart costs a few
    # blocks of own tracking, everything else came from the run's tracker
    alone = sum(a.blocks_tracked_alone for a in session.directional.values())
    assert 0 < alone < 0.05 * len(blocks)


def test_same_state_tells_trackers_apart():
    b = _blocks()[:2]
    one, two = OrderTracker(4), OrderTracker(4)
    assert same_state(one, two)
    one.update(b[0].times, b[0].shaft_angles, b[0].shaft_speeds, b[0].displacements)
    assert not same_state(one, two)
    two.update(b[0].times, b[0].shaft_angles, b[0].shaft_speeds, b[0].displacements)
    assert same_state(one, two)


def test_a_follower_fed_out_of_step_with_its_lead_fails_loudly():
    blocks = _blocks(lost=())
    lead = LeadAnalyzer(NAMES)
    follower = FollowingAnalyzer(lead)
    for b in blocks[:10]:
        _feed(lead, b)
        _feed(follower, b)
    assert follower.blocks_tracked_alone < 10     # it does follow
    with pytest.raises(RuntimeError, match="feed the lead first"):
        _feed(follower, blocks[10])               # no sequence gap, but the lead never tracked it
