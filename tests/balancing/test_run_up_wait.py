"""The balancing client's wait for a run-up's last blocks (nodes.balancing_client.ramp_reached).

Truth: a synthetic speed history. The client's probe subscriber lags at full pace, so the first
blocks it takes for a run-up can be the previous run's last ones, at that run's end speed; then
the approach down to the start speed, the settle, and the ramp. Only the ramp's own blocks may
end the wait: with the previous run's blocks counted, the wait ended while the ramp was at
136 rad/s and the run's curve stopped there (a balance speed of 185 rad/s then lay outside it)."""
import numpy as np

from ersfd_rig.nodes.balancing_client import ramp_reached, ramp_start

START, END = 62.0, 194.0     # rad/s, a --run-up session's span
FS, N = 10_000.0, 200        # Hz, samples per block


def _blocks(speeds):
    """Blocks of N samples following the speed history ``speeds`` [rad/s] (one value per block,
    linear within it from the previous one)."""
    out, last = [], speeds[0]
    for seq, w in enumerate(speeds):
        omega = np.linspace(last, w, N)
        out.append((seq * N / FS, FS, seq, np.zeros((6, N)), np.zeros(N), omega))
        last = w
    return out


def test_the_previous_runs_end_does_not_end_the_wait_and_the_ramp_to_the_end_does():
    stale = [END] * 3                                  # the previous run's last blocks
    approach = list(np.linspace(END, START, 20)) + [START] * 10
    ramp_part = list(np.linspace(START, 136.0, 41)[1:])   # its first block begins at START
    blocks = _blocks(stale + approach + ramp_part)
    assert any(b[5][-1] >= END for b in blocks[:3])    # the stale blocks are at the end speed
    assert ramp_start(blocks, START) == len(stale) + len(approach)   # the ramp's first block
    assert not ramp_reached(blocks, START, END)
    rest = _blocks(stale + approach + ramp_part + list(np.linspace(136.0, END, 20)))
    assert ramp_reached(rest, START, END)


def test_nothing_of_this_run_in_yet_is_not_reached():
    assert ramp_start(_blocks([END] * 5), START) == -1
    assert not ramp_reached(_blocks([END] * 5), START, END)
    assert not ramp_reached([], START, END)
