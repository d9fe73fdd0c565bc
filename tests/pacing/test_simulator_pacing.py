"""The simulator's pacing without ROS or real time: a stepped clock checks each rule exactly
against its closed form (block counts, due blocks, waits and factors)."""
import math

import pytest

from ersfd_rig.pacing.simulator_pacing import (AchievedRate, BlockSizer, Cadence, RealTimePace,
                                               samples_per_block)


class SteppedClock:
    """Wall time that moves only when the test says so (s)."""

    def __init__(self, t: float = 100.0):
        self.t = t

    def __call__(self) -> float:
        return self.t


@pytest.mark.parametrize("rate, duration, expected", [(10_000.0, 0.02, 200), (2_000.0, 0.001, 2), (100.0, 0.5, 50)])
def test_samples_per_block_is_the_whole_product(rate, duration, expected):
    assert samples_per_block(rate, duration) == expected


@pytest.mark.parametrize("rate, duration", [(10_000.0, 0.00015), (1_000.0, 0.001), (300.0, 0.0105)])
def test_samples_per_block_names_both_parameters_when_not_whole_or_too_few(rate, duration):
    with pytest.raises(ValueError, match=r"sample_rate = .* Hz and block_duration = .* s"):
        samples_per_block(rate, duration)


def test_a_cadence_marks_the_first_block_ending_at_or_after_each_period():
    """Blocks of 20 ms, a period of 0.1 s: blocks 0, 5, 10, ... (end times k * 0.02 s, k = 1, 2, ...,
    accumulated in floats, so rounding must not skip one)."""
    clock = SteppedClock()
    cadence = Cadence(0.1, tolerance=0.5 / 10_000, clock=clock)
    t, due = 0.0, []
    for k in range(50):
        t += 0.02
        if cadence.due(t):
            due.append(k)
    assert due == list(range(0, 50, 5))


def test_a_cadence_shorter_than_a_block_marks_every_block():
    cadence = Cadence(0.0, tolerance=1e-5, clock=SteppedClock())
    assert all(cadence.due(0.02 * k) for k in range(1, 20))


def test_a_slow_run_still_reports_every_max_wall_seconds():
    """Period 10 s simulated, but 0.3 s wall per block and max_wall 1 s: every fourth block (the
    first whose wall time since the last report is >= 1 s)."""
    clock = SteppedClock()
    cadence = Cadence(10.0, tolerance=1e-5, max_wall=1.0, clock=clock)
    due = []
    for k in range(13):
        if cadence.due(0.02 * (k + 1)):
            due.append(k)
        clock.t += 0.3
    assert due == [0, 4, 8, 12]


def _sizer(clock, wall_period=0.02, max_factor=50):
    return BlockSizer(block_samples=200, block_duration=0.02, max_factor=max_factor, wall_period=wall_period,
                      clock=clock)


def _run_turns(sizer, clock, pace: float, turns: int = 40) -> None:
    """Turns of one block each, every one at ``pace`` simulated s per wall s."""
    for _ in range(turns):
        simulated = sizer.samples(0.0, 0.0, lambda: None) / 10_000.0
        clock.t += simulated / pace
        sizer.turn_ended(simulated)


def test_blocks_grow_with_the_pace_in_whole_block_durations():
    """At a steady 20.5x, a block of 0.02 s wall spans 0.41 s simulated: 20 whole block_durations."""
    clock = SteppedClock()
    sizer = _sizer(clock)
    assert sizer.samples(0.0, 0.0, lambda: None) == 200   # no turn yet: one block_duration
    _run_turns(sizer, clock, pace=20.5)
    assert sizer.pace == pytest.approx(20.5, rel=1e-9)
    assert sizer.samples(0.0, 0.0, lambda: None) == 200 * 20


def test_blocks_follow_the_asked_factor_and_stop_at_the_longest():
    clock = SteppedClock()
    sizer = _sizer(clock)
    _run_turns(sizer, clock, pace=200.0)
    assert sizer.samples(10.5, 0.0, lambda: None) == 200 * 10    # at most the factor asked: 10.5x
    assert sizer.samples(0.0, 0.0, lambda: None) == 200 * 50     # no bound: 200 * 0.02 / 0.02 -> 50 at most


def test_a_fault_ends_the_block_where_it_would_with_short_blocks():
    """From t = 3.0 s, a fault due at 3.05 s: ceil(0.05 / 0.02) = 3 block_durations."""
    clock = SteppedClock()
    sizer = _sizer(clock)
    _run_turns(sizer, clock, pace=20.5)
    assert sizer.samples(0.0, 3.0, lambda: 3.05) == 200 * 3
    assert sizer.samples(0.0, 3.0, lambda: 3.0) == 200        # due now: still one block


def test_without_a_wall_period_every_block_is_one_block_duration_and_faults_are_not_asked():
    clock = SteppedClock()
    sizer = _sizer(clock, wall_period=0.0)
    _run_turns(sizer, clock, pace=50.0)
    assert sizer.samples(0.0, 0.0, lambda: pytest.fail("next_change asked")) == 200


@pytest.mark.parametrize("wall_period, factor", [(0.02, 0.0), (0.02, 10.5), (0.02, 1.0), (0.0, 0.0), (0.0, 20.0)])
def test_the_longest_block_is_the_longest_the_sizer_makes_at_any_pace(wall_period, factor):
    """``longest(factor)`` against the blocks themselves: the sizer driven at paces from 1x to
    1000x (the loop's own pace, above any factor) never makes a longer one, and makes that one."""
    made = []
    for pace in (1.0, 5.0, 20.5, 100.0, 1000.0):
        clock = SteppedClock()
        sizer = _sizer(clock, wall_period=wall_period)
        _run_turns(sizer, clock, pace=pace)
        made.append(sizer.samples(factor, 0.0, lambda: None))
    assert max(made) == _sizer(SteppedClock(), wall_period=wall_period).longest(factor)


def test_the_pace_estimate_is_an_exponential_average_of_the_turns():
    clock = SteppedClock()
    sizer = _sizer(clock, wall_period=0.0)
    sizer.turn_ended(0.02)                      # the first turn only starts the clock
    assert sizer.pace == 0.0
    clock.t += 0.01
    sizer.turn_ended(0.02)                      # 2x
    clock.t += 0.002
    sizer.turn_ended(0.02)                      # 10x
    assert sizer.pace == pytest.approx(0.8 * 2.0 + 0.2 * 10.0, rel=1e-9)   # float rounding of a wall clock at 100 s


def test_the_pace_waits_for_the_wall_clock_at_the_asked_factor():
    """At 4x, 1 s simulated takes 0.25 s wall: after 0.1 s wall the wait is 0.15 s."""
    clock = SteppedClock()
    pace = RealTimePace(sim_time=2.0, clock=clock)
    clock.t += 0.1
    assert pace.delay(3.0, 4.0) == pytest.approx(0.15, abs=1e-12)
    assert pace.lag == 0.0
    assert pace.delay(3.0, 0.0) == 0.0        # no bound: never waits


def test_a_starved_pace_restarts_instead_of_catching_up():
    """0.5 s wall late at 1x (more than max_lag = 0.1 s): no wait, the lag is reported, and the
    next block is paced from here, not 0.5 s early."""
    clock = SteppedClock()
    pace = RealTimePace(sim_time=0.0, max_lag=0.1, clock=clock)
    clock.t += 1.5
    assert pace.delay(1.0, 1.0) == 0.0 and pace.lag == pytest.approx(0.5, abs=1e-12)
    assert pace.delay(1.2, 1.0) == pytest.approx(0.2, abs=1e-12)


def test_a_small_lag_is_caught_up():
    clock = SteppedClock()
    pace = RealTimePace(sim_time=0.0, max_lag=0.1, clock=clock)
    clock.t += 1.05
    assert pace.delay(1.0, 1.0) == 0.0 and pace.lag == pytest.approx(0.05, abs=1e-12)
    assert pace.delay(1.1, 1.0) == pytest.approx(0.05, abs=1e-12)   # still paced from the start


def test_the_achieved_rate_is_taken_over_the_window():
    """Marks every 0.25 s wall; 5 s simulated per wall second until t = 2 s, then 1 s per second.
    Over a 1 s window the rate is the last second's: marks at 3.0 .. 4.0 s."""
    clock = SteppedClock(0.0)
    rate = AchievedRate(window=1.0, clock=clock)
    assert rate.update(0.0) == 0.0
    sim = 0.0
    for k in range(1, 17):
        clock.t = 0.25 * k
        sim += 5 * 0.25 if clock.t <= 2.0 else 0.25
        achieved = rate.update(sim)
    assert clock.t == 4.0 and achieved == pytest.approx(1.0, rel=1e-12)
    assert math.isfinite(achieved)
