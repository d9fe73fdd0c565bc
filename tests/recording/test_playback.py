"""Replay timing without ROS: a simulated clock checks the schedule exactly."""
import pytest

from ersfd_rig.recording import RawMessage, RecordingError
from ersfd_rig.recording.playback import PlaybackOptionError, check_options, play_messages

LOG_TIMES = [1_000_000_000 + t for t in (0, 10_000_000, 15_000_000, 80_000_000, 80_000_000, 200_000_000)]


class FakeClock:
    def __init__(self):
        self.t = 5_000_000_000

    def now(self):
        return self.t

    def sleep(self, seconds):
        self.t += int(round(seconds * 1e9))


def _messages():
    return [RawMessage("/a", "std_msgs/msg/String", t, t, bytes([i])) for i, t in enumerate(LOG_TIMES)]


def _play(**kwargs):
    clock, published, ticks = FakeClock(), [], []
    stats = play_messages(_messages, lambda m: published.append((clock.now(), m.data[0])),
                          clock=lambda ns: ticks.append((clock.now(), ns)), now=clock.now,
                          sleep=clock.sleep, **kwargs)
    return clock, stats, published, ticks


@pytest.mark.parametrize("rate", [0.5, 1.0, 4.0])
def test_messages_go_out_at_recorded_offsets_over_rate(rate):
    _, stats, published, ticks = _play(rate=rate, clock_period=0.01)
    start = published[0][0]
    assert [i for _, i in published] == list(range(len(LOG_TIMES)))
    assert [t - start for t, _ in published] == [int((lt - LOG_TIMES[0]) / rate) for lt in LOG_TIMES]
    assert stats.published == len(LOG_TIMES)
    # The clock runs at the bag time: bag_start + elapsed wall time * rate, every 10 ms.
    for wall, bag_ns in ticks:
        assert bag_ns == LOG_TIMES[0] + int((wall - start) * rate)
    assert all(b - a == 10_000_000 for (a, _), (b, _) in zip(ticks, ticks[1:]))


def test_start_offset_skips_the_beginning():
    _, _, published, _ = _play(start_offset=0.012)
    assert [i for _, i in published] == [2, 3, 4, 5]
    start_wall = published[0][0] - 3_000_000  # message 2 is 3 ms after the offset point
    assert [t - start_wall for t, _ in published] == [lt - LOG_TIMES[0] - 12_000_000 for lt in LOG_TIMES[2:]]


def test_loop_restarts_until_stopped():
    clock, published = FakeClock(), []
    stop_after = 3 * len(LOG_TIMES) + 2
    stats = play_messages(_messages, lambda m: published.append(m.data[0]), loop=True,
                          should_stop=lambda: len(published) >= stop_after, now=clock.now, sleep=clock.sleep)
    assert published == (list(range(len(LOG_TIMES))) * 4)[:stop_after]
    assert stats.loops == 3


@pytest.mark.parametrize("kwargs, option, allowed", [
    (dict(rate=-2.0), "rate", "> 0"), (dict(rate=float("nan")), "rate", "> 0"),
    (dict(start_offset=-0.5), "start_offset", ">= 0 s"), (dict(clock_hz=0.0), "clock_hz", "> 0 Hz")])
def test_check_options_names_the_option_its_value_and_the_allowed_range(kwargs, option, allowed):
    with pytest.raises(PlaybackOptionError) as caught:
        check_options(**kwargs)
    assert (caught.value.option, caught.value.allowed) == (option, allowed)
    assert str(caught.value).startswith(f"{option} = ") and str(caught.value).endswith(f"must be {allowed}")


def test_check_options_accepts_the_edges_of_its_ranges():
    check_options(rate=1e-9, start_offset=0.0, clock_hz=None)
    check_options(clock_hz=1e-3)


def test_bad_rate_and_offsets_are_rejected():
    with pytest.raises(RecordingError, match="rate = 0"):
        _play(rate=0)
    with pytest.raises(RecordingError, match="start_offset = -1"):
        _play(start_offset=-1)
    with pytest.raises(RecordingError, match="skips every message"):
        _play(start_offset=10.0)


def test_a_late_wake_up_delays_only_its_message_and_is_reported():
    """A sleep that overshoots by 7 ms once: that message goes out 7 ms late, the next ones on
    their own deadlines again (absolute, not relative to the late one), and max_lateness says 7 ms."""
    clock, published = FakeClock(), []
    overshoot = {3: 7_000_000}   # the 4th message's wait oversleeps by 7 ms

    def sleep(seconds):
        clock.sleep(seconds)
        clock.t += overshoot.pop(len(published), 0) if seconds > 0 else 0

    stats = play_messages(_messages, lambda m: published.append(clock.now()), now=clock.now, sleep=sleep)
    offsets = [t - published[0] for t in published]
    on_time = [lt - LOG_TIMES[0] for lt in LOG_TIMES]
    assert offsets[3] == on_time[3] + 7_000_000
    assert offsets[:3] == on_time[:3] and offsets[5:] == on_time[5:]
    assert offsets[4] == offsets[3]   # recorded at the same time as the late one: sent at once after it
    assert stats.max_lateness == pytest.approx(7e-3, abs=1e-9)


def test_on_schedule_the_lateness_is_zero():
    _, stats, _, _ = _play(rate=2.0, clock_period=0.01)
    assert stats.max_lateness == 0.0
