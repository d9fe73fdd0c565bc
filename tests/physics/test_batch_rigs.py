"""A batch of rigs whose members change, fail or leave (the rig host's use of BatchSimulation).

Truth: each rig stepped alone (:class:`Simulation`, the same chunks): rigs of a batch are
independent (own adaptive step, common output grid), so every sample must agree to rounding.
"""
import numpy as np
import pytest

from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics.parameters import ParameterError, load_parameters

FS = 5000.0      # Hz
CHUNK = 0.02     # s
W0 = 120.0       # rad/s
RTOL = 1e-6      # the comparison: samples agree to 1e-9 of the orbit's size (rounding only)


def _rigs():
    base = load_parameters()
    return [base, base.replace(**{"unbalance.delta": 2 * base.unbalance.delta}),
            base.replace(**{"damper.clearance": 1.2 * base.damper.clearance})]


def _alone(params, chunks, change=None):
    sim = ig.Simulation(params, start="orbit", omega0=W0, rtol=RTOL)
    out = []
    for k in range(chunks):
        if change is not None and k == change[0]:
            sim.change_parameters(change[1])
        out.append(sim.advance(CHUNK, W0 + 5, 10.0, FS, stations=("damper",)).stations)
    return np.concatenate(out)


def _close(a, b):
    scale = np.abs(b).max()
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * scale)


def test_dropped_rig_leaves_the_others_unchanged():
    rigs = _rigs()
    batch = ig.BatchSimulation(rigs, start="orbit", omega0=W0, rtol=RTOL)
    kept = {0: [], 2: []}
    for k in range(4):
        if k == 2:
            batch.drop([1])
        chunk = batch.advance(CHUNK, W0 + 5, 10.0, FS)
        rows = (0, 1, 2) if k < 2 else (0, None, 1)
        for rig, row in zip((0, 1, 2), rows):
            if rig in kept:
                kept[rig].append(chunk.stations[row])
    for rig in kept:
        _close(np.concatenate(kept[rig]), _alone(rigs[rig], 4))


def test_changed_rig_matches_the_rig_changed_alone():
    rigs = _rigs()
    faulted = rigs[1].replace(**{"unbalance.delta": 5 * rigs[1].unbalance.delta})
    batch = ig.BatchSimulation(rigs, start="orbit", omega0=W0, rtol=RTOL)
    got = []
    for k in range(4):
        if k == 2:
            batch.change_rig(1, faulted)
        got.append(batch.advance(CHUNK, W0 + 5, 10.0, FS).stations)
    got = np.concatenate(got, axis=1)
    _close(got[1], _alone(rigs[1], 4, change=(2, faulted)))
    for r in (0, 2):
        _close(got[r], _alone(rigs[r], 4))
    assert batch.rigs[1] is faulted


def test_a_diverging_rig_is_reported_and_the_others_run_on():
    rigs = _rigs()
    # no film, no contact stiffness, a huge unbalance: the journal runs away (as in test_integrator)
    rigs[1] = rigs[1].replace(**{"unbalance.delta": 10.0, "damper.viscosity": 0.0, "damper.contact_stiffness": 1.0})
    batch = ig.BatchSimulation(rigs, start="rest", omega0=W0, rtol=RTOL)
    chunk, failed = batch.advance_tolerant(0.2, W0, 0.0, FS)
    assert list(failed) == [1] and failed[1].rig == 1 and "diverged" in str(failed[1])
    with pytest.raises(ig.DivergenceError):
        ig.BatchSimulation(rigs, start="rest", omega0=W0, rtol=RTOL).advance(0.2, W0, 0.0, FS)
    for r in (0, 2):
        sim = ig.Simulation(rigs[r], start="rest", omega0=W0, rtol=RTOL)
        _close(chunk.stations[r], sim.advance(0.2, W0, 0.0, FS, stations=("damper",)).stations)
    batch.drop([1])
    assert len(batch.rigs) == 2 and np.isfinite(batch.advance(CHUNK, W0, 0.0, FS).stations).all()


def test_dropping_every_rig_is_refused():
    batch = ig.BatchSimulation(_rigs()[:1], start="rest")
    with pytest.raises(ParameterError, match="every rig"):
        batch.drop([0])
