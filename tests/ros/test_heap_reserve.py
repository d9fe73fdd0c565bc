"""ros.heap_reserve: the heap a node takes at start stays resident and carries the probe blocks
in flight without the RSS growing (the kernel's count of resident pages, /proc/self/statm, is the
truth); pacing.back_pressure.window_bytes against the CDR size of real ProbeBlocks."""
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from ersfd_msgs.msg import ProbeBlock
from ersfd_rig.pacing.back_pressure import window_bytes
from ersfd_rig.ros import heap_reserve
from ersfd_rig.ros.message_fields import float_array

MIB = 1 << 20
BLOCK = 640_000     # B: a 1 s block of 6 channels at 10 kHz with shaft angle and speed
WINDOW = 50         # blocks in flight, at most

# each case in a process of its own: keep_heap changes the process's allocator for good
CHURN = textwrap.dedent(f"""
    import collections, json, os, random, sys
    from ersfd_rig.ros.heap_reserve import keep_heap
    page = os.sysconf('SC_PAGE_SIZE')
    def rss():
        with open('/proc/self/statm') as statm:
            return int(statm.read().split()[1]) * page
    reserve = int(sys.argv[1])
    before = rss()
    kept = keep_heap(reserve)
    after_reserve = rss()
    rng = random.Random(1)
    queue, small, peak = collections.deque(), [], 0
    for cycle in range(60):   # the window fills (a consumer's hiccup) and drains, small messages between
        for _ in range(len(queue), rng.randrange({WINDOW} // 2, {WINDOW} + 1)):
            queue.append(b'\x01' * {BLOCK})   # written, so resident (bytes(n) would be calloc'ed)
            small.extend(b'\x01' * rng.randrange(64, 4096) for _ in range(rng.randrange(0, 8)))
            peak = max(peak, rss())
        while len(queue) > rng.randrange(0, {WINDOW} // 4 + 1):
            queue.popleft()
            del small[:rng.randrange(0, len(small) + 1)]
    queue.clear()
    print(json.dumps(dict(kept=kept, before=before, after_reserve=after_reserve, peak=peak, end=rss())))
""")


def _churn(reserve):
    done = subprocess.run([sys.executable, '-c', CHURN, str(reserve)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.skipif(heap_reserve.glibc() is None, reason="glibc only")
def test_the_reserve_is_resident_and_carries_the_window_without_growing():
    reserve = 3 * WINDOW * BLOCK   # the recorder's (commands.run_up.RECORDER_HEAP_WINDOWS)
    r = _churn(reserve)
    assert r['kept'] is True
    assert r['after_reserve'] - r['before'] >= 0.98 * reserve          # touched: resident
    assert r['peak'] - r['after_reserve'] <= 0.02 * reserve            # the blocks reuse it
    assert r['end'] >= r['after_reserve'] - 0.02 * reserve             # never trimmed


@pytest.mark.skipif(heap_reserve.glibc() is None, reason="glibc only")
def test_without_a_reserve_the_blocks_raise_the_rss():
    """The control: with glibc's defaults the same churn raises the RSS past the bound the
    reserve keeps it within (how far depends on what the heap held before)."""
    r = _churn(0)
    assert r['kept'] is False
    assert r['peak'] - r['after_reserve'] > 0.02 * 3 * WINDOW * BLOCK


def test_bad_and_zero_reserves():
    with pytest.raises(ValueError, match=r"heap_reserve = -1 B; must be >= 0"):
        heap_reserve.keep_heap(-1)
    assert heap_reserve.keep_heap(0) is False

    class NotGlibc:   # musl, macOS: no gnu_get_libc_version, and nothing is changed
        def mallopt(self, *args):
            raise AssertionError("mallopt called on a C library that is not glibc")

    assert heap_reserve.glibc(NotGlibc()) is None
    assert heap_reserve.keep_heap(64 * MIB, libc=NotGlibc()) is False


@pytest.mark.parametrize("samples, channels", [(10_000, 6), (200, 6), (5_000, 2)])
def test_window_bytes_is_the_serialized_size_of_the_blocks(samples, channels):
    rng = np.random.default_rng(0)
    names = [f"ch{i}" for i in range(channels)]
    msg = ProbeBlock(sequence=7, sample_rate=10_000.0, samples_per_channel=samples, station_names=names,
                     channel_names=names, axial_positions=[0.1] * channels, orientations=[0.0] * channels,
                     sensitivities=[7870.0] * channels, gap_voltages=[-10.0] * channels,
                     displacements=float_array(rng.normal(size=samples * channels)),
                     shaft_angles=float_array(rng.uniform(0, 6.28, samples)),
                     shaft_speeds=float_array(np.full(samples, 170.0)))
    cdr = len(serialize_message(msg))
    assert 0 <= WINDOW * cdr - window_bytes(WINDOW, samples, channels) <= WINDOW * 1000   # a few hundred B each


HELD = 2 ** 19 * 8 * 8   # B: the analysis session's recent blocks at most (RECENT_SAMPLES of 6 + 2 rows)


@pytest.mark.parametrize("factor, simulator, held", [(0.0, 96_000_000, HELD), (10.0, 9_600_000, HELD),
                                                     (20.0, 19_200_000, HELD), (1.0, 960_000, 6_400_000),
                                                     (500.0, 96_000_000, HELD)])
def test_run_up_reserves_windows_of_the_longest_blocks_at_its_factor(factor, simulator, held):
    """Table 1 (6 probe channels, 10 kHz): a block spans 20 ms of wall time, so at R x it holds
    R x 200 samples (at least 200, at most 20,000 from 100x on and at max); 50 blocks of
    (6 + 2) x 8 B per sample, 1.5 windows for the simulator and 3 for the analysis node and the
    recorder. The analysis node also holds the recent blocks for a curve restart: 500 blocks,
    at most 2^19 samples (at 1x, 500 blocks of 200 samples: 100,000)."""
    from ersfd_rig.commands.run_up import heap_reserves
    from ersfd_rig.physics.parameters import load_parameters

    window = simulator / 1.5
    assert heap_reserves(load_parameters(None, []), factor) == {
        "simulator": simulator, "analysis": 3 * window + held, "recorder": 2 * simulator}


@pytest.mark.parametrize("factor, simulator", [(0.0, 3_840_000), (5.0, 1_920_000)])
def test_run_up_sizes_the_reserves_from_the_simulator_parameters_it_passes(factor, simulator):
    """20 kHz, 10 ms blocks (200 samples), at most 20 of them, a window of 10 blocks: at max
    pace 4000 samples of (6 + 2) x 8 B, 10 of them; at 5x a block spans 20 ms of wall time,
    0.1 s simulated, 2000 samples. The analysis node's recent blocks: 2^19 samples (500 blocks
    hold more)."""
    from ersfd_rig.commands.run_up import heap_reserves
    from ersfd_rig.physics.parameters import load_parameters

    given = {"sample_rate": 20_000.0, "block_duration": 0.01, "max_block_factor": 20, "window_blocks": 10}
    assert heap_reserves(load_parameters(None, []), factor, given) == {
        "simulator": simulator, "analysis": 2 * simulator + HELD, "recorder": 2 * simulator}


def test_run_up_sizes_fixed_blocks_when_the_blocks_do_not_grow():
    """block_wall_period 0: every block is one block_duration (200 samples) even at max pace; 50
    of them of (6 + 2) x 8 B; the analysis node's 500 recent blocks of 200 samples."""
    from ersfd_rig.commands.run_up import heap_reserves
    from ersfd_rig.physics.parameters import load_parameters

    assert heap_reserves(load_parameters(None, []), 0.0, {"block_wall_period": 0.0}) == {
        "simulator": 960_000, "analysis": 1_920_000 + 6_400_000, "recorder": 1_920_000}
