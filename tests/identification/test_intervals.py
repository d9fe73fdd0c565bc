"""The 95 % intervals mean what they say: 20 noisy repeats of one machine (one batched
integration, a probe-noise seed each) cover the truth in 85-100 % of them for every key."""
import twin_recordings as tr
from ersfd_rig.identification.fit import fit
from ersfd_rig.identification.problem import FitProblem
from ersfd_rig.physics.parameters import load_parameters

REPEATS = 20
TRUTH = {"unbalance.delta": 5.0e-3, "unbalance.phase": 1.2, "supports.zeta1": 0.03}


def test_the_intervals_cover_the_truth_at_their_rate():
    rig = tr.machine(TRUTH)
    runs = tr.run_up([rig] * REPEATS, band=(112.0, 133.0), rate=10.0, seeds=list(range(100, 100 + REPEATS)))
    # the spread of the optimum does not depend on where the search began: start at the truth
    start = load_parameters(None, TRUTH).to_dict()
    covered = {k: 0 for k in TRUTH}
    for signals in runs:
        values = fit(FitProblem(start, list(TRUTH), [tr.measured(rig, signals)]), starts=1).intervals()
        for key, p in values.items():
            lo, hi = p["ci95"]
            covered[key] += lo <= TRUTH[key] <= hi
    for key, n in covered.items():
        assert 0.85 * REPEATS <= n <= REPEATS, (key, covered)
