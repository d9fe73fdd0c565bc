"""A long hold: the session's waveform and force history stay bounded and still span the whole
run, and the contact statistics count every sample (against a direct count over all of them)."""
import tracemalloc

import numpy as np
import pytest

from ersfd_rig.analysis.run_history import History
from ersfd_rig.analysis.samples import CONTACT_STATE_LABELS, ForceSample, ProbeBlockData
from ersfd_rig.analysis.session import RunUpSession

FS, BLOCK, RATE = 1000.0, 100, 250.0   # Hz, samples per block, history Hz (stride 4)
NAMES = ("a_x", "a_y")


def _block(seq: int) -> ProbeBlockData:
    t = (seq * BLOCK + np.arange(BLOCK)) / FS
    omega = np.full(BLOCK, 50.0)
    phi = omega * t
    x = np.array([1e-5 * np.cos(phi), 1e-5 * np.sin(phi)])
    return ProbeBlockData(t0=float(t[0]), sample_rate=FS, sequence=seq, channel_names=NAMES, station_names=("a", "a"),
                          axial_positions=np.array([0.1, 0.1]), orientations=np.array([0.0, np.pi / 2]),
                          displacements=x, shaft_angles=phi, shaft_speeds=omega, keyphasor_angle=0.0)


def _force(k: int, rng) -> ForceSample:
    rub = bool(rng.random() < 0.05)
    return ForceSample(t=k * 0.02, support_force_x=(0.0,) * 3, support_force_y=(0.0,) * 3, damper_force_radial=0.0,
                       damper_force_tangential=0.0, eccentricity=0.0, eccentricity_ratio=float(rng.random()),
                       whirl_rate=0.0, contact_state=int(rng.integers(0, 3)), rub=rub,
                       rub_force=float(rng.random()) * rub, contact_event_count=0)


def test_history_is_bounded_spans_the_run_and_keeps_a_regular_grid():
    session = RunUpSession(NAMES, history_rate=RATE, history_samples=1000, force_samples=500)
    blocks = 400                          # 40 s: 10 000 history samples at 250 Hz before bounding
    for seq in range(blocks):
        session.feed_block(_block(seq))
    t, w, x = session.history.waveforms()
    assert t.size <= 1000 and session.history.waveform_stride == 16   # 10 000 -> halved 4 times
    step = 4 * session.history.waveform_stride / FS
    assert t[0] == 0.0 and t[-1] >= blocks * BLOCK / FS - step       # still the whole run
    np.testing.assert_allclose(np.diff(t), step, rtol=1e-9)         # one grid, no seams
    assert x.shape == (2, t.size) and np.all(w == 50.0)


def test_one_kept_sample_per_block_gives_the_whole_grid():
    session = RunUpSession(NAMES, history_rate=FS / BLOCK)      # one sample per block
    for seq in range(768):
        session.feed_block(_block(seq))
    t, _, _ = session.history.waveforms()
    np.testing.assert_allclose(t, np.arange(768) * BLOCK / FS, rtol=0, atol=1e-12)


def test_halving_in_place_keeps_every_other_sample_of_one_grid():
    """Against the plain decimation of everything fed, for uneven chunk lengths that straddle each
    halving (the first new sample at an odd and at an even place)."""
    rng = np.random.default_rng(7)
    history, seen = History(max_samples=10_000), 0
    while seen < 300_000:                          # raw samples in blocks of uneven length
        n = int(rng.integers(1, 6000))
        i = np.arange(seen, seen + n)
        t = i[i % history.waveform_stride == 0].astype(float)   # what the session keeps of them
        seen += n
        history.keep_waveforms(t, -t, np.array([t, 2 * t]))
    t, w, x = history.waveforms()
    expected = np.arange(0, seen, history.waveform_stride, dtype=float)
    np.testing.assert_array_equal(t, expected)
    np.testing.assert_array_equal(w, -expected)
    np.testing.assert_array_equal(x, [expected, 2 * expected])
    assert history.samples <= 10_000 and history.waveform_stride == 32


def test_the_history_allocates_its_bound_once():
    """Its memory is taken with the first block: later blocks and halvings allocate no more than
    a block's own arrays (a halving through a joined copy would allocate the history's size)."""
    history = History(max_samples=2 ** 16)
    t = np.arange(1000, dtype=float)
    history.keep_waveforms(t, t, np.array([t] * 6))
    tracemalloc.start()
    try:
        for seq in range(1, 2000):                 # 2 million samples: five halvings
            t = np.arange(seq * 1000, (seq + 1) * 1000, dtype=float)[::history.waveform_stride]
            history.keep_waveforms(t, t, np.array([t] * 6))
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert history.waveform_stride == 32
    assert peak < 0.1 * 8 * 8 * 2 ** 16, peak      # the history itself: 8 rows of 2^16 float64


def test_contacts_count_every_sample_while_the_list_is_bounded():
    rng = np.random.default_rng(4)
    forces = [_force(k, rng) for k in range(5000)]
    session = RunUpSession(NAMES, force_samples=500)
    for f in forces:
        session.feed_forces(f)
    kept = session.history.forces
    assert len(kept) <= 500 and kept[0] is forces[0]
    assert [f.t for f in kept] == pytest.approx([f.t for f in forces[::session.history.force_stride]])
    c = session.contacts()
    rub = np.array([f.rub for f in forces])
    states = np.array([f.contact_state for f in forces])
    assert c.samples == 5000 and c.rub_samples == int(rub.sum())
    assert c.events == int(np.sum(rub[1:] & ~rub[:-1]) + rub[0])                       # rising edges
    assert c.first_event_time == forces[int(np.argmax(rub))].t
    assert c.max_eccentricity_ratio == max(f.eccentricity_ratio for f in forces)
    assert c.max_rub_force == max(f.rub_force for f in forces)
    for code in range(3):
        assert c.state_fractions[CONTACT_STATE_LABELS[code]] == pytest.approx(np.mean(states == code), abs=1e-12)


def test_bounds_must_be_sample_counts():
    with pytest.raises(ValueError, match="history_samples: must be an integer >= 2 samples, got 1"):
        RunUpSession(NAMES, history_samples=1)


class _ForceViews:
    """Records the force calls a session makes to its views."""

    def __init__(self):
        self.calls = []

    def start(self, session): pass

    def force_block(self, session, samples, events):
        self.calls.append((list(samples), list(events)))


def test_a_force_block_reaches_the_views_in_one_call_with_every_rub_onset():
    """Blocks of uneven length, a rub spanning their boundaries: the views get one call per block,
    the samples in order, flagged where a rub begins (a direct count of rising edges)."""
    rng = np.random.default_rng(11)
    forces = [_force(k, rng) for k in range(3000)]
    views = _ForceViews()
    session = RunUpSession(NAMES, views=views)
    edges = np.cumsum(rng.integers(1, 120, size=60))
    blocks = np.split(np.arange(len(forces)), edges[edges < len(forces)])
    for index in blocks:
        session.feed_force_block([forces[i] for i in index])
    session.feed_force_block([])                                    # an empty block: no call
    assert len(views.calls) == len(blocks)
    got = [s for samples, _ in views.calls for s in samples]
    assert all(a is b for a, b in zip(got, forces)) and len(got) == len(forces)
    rub = np.array([f.rub for f in forces])
    onsets = rub & ~np.concatenate(([False], rub[:-1]))
    np.testing.assert_array_equal([e for _, events in views.calls for e in events], onsets)
    assert session.contacts().events == int(onsets.sum())
