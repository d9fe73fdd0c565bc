"""ForceSampler against a direct computation over the whole, uncut stream: the samples it keeps
are every stride-th sample of the stream (whatever the block lengths), with the signs of forces
on the shaft, and its rub-event count is the number of rising edges of the contact flag up to each
sample (exact integers and copies: tolerance 0)."""
from types import SimpleNamespace

import numpy as np
import pytest

from ersfd_rig.pacing.force_sampling import ForceSampler

N = 1000


def _stream(rng):
    """An integrator-like stream of N samples, every field distinct, the contact flag in bursts."""
    contact = np.repeat(rng.random(N // 10) < 0.4, 10)
    contact[3] = True   # a one-sample contact: an event the force grid itself never samples
    return dict(t=np.arange(N) * 1e-4, support_force=rng.normal(size=(N, 3, 2)), film_fr=rng.normal(size=N),
                film_ft=rng.normal(size=N), film_fx=rng.normal(size=N), film_fy=rng.normal(size=N),
                film_e=rng.random(N), film_eps=rng.random(N), film_whirl=rng.normal(size=N),
                journal=rng.normal(size=(N, 2)), ring=rng.normal(size=(N, 2)),
                film_state=rng.integers(0, 3, N), contact=contact, film_rub_force=rng.random(N),
                film_vd=rng.normal(size=N))


@pytest.mark.parametrize("stride", [1, 7, 200])
def test_samples_every_stride_th_sample_across_any_blocks(stride):
    rng = np.random.default_rng(stride)
    stream = _stream(rng)
    cuts = np.sort(rng.choice(np.arange(1, N), size=40, replace=False))
    sampler = ForceSampler()
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, N]):
        sampler.add(SimpleNamespace(**{k: v[a:b] for k, v in stream.items()}), stride)
    got = sampler.take()

    k = np.arange(0, N, stride)
    c = stream["contact"]
    edges = np.cumsum(c & ~np.r_[False, c[:-1]])
    np.testing.assert_array_equal(got["t"], stream["t"][k])
    np.testing.assert_array_equal(got["support"], -stream["support_force"][k])
    np.testing.assert_array_equal(got["fx"], -stream["film_fx"][k])
    np.testing.assert_array_equal(got["fr"], stream["film_fr"][k])
    np.testing.assert_array_equal(got["rub"], c[k])
    np.testing.assert_array_equal(got["events"], edges[k])
    assert sampler.contact_events == edges[-1] and sampler.last_contact == bool(c[-1])
    assert sampler.parts == []
