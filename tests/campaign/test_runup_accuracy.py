"""The studies' cheaper run-up numerics (campaign.variant RUNUP_RTOL, SAMPLES_PER_REVOLUTION)
against a tight reference of the same rig: integrator rtol 1e-9 and 80 samples per revolution
into the same 1X tracker. The run-up peak (journal and disk, 0-pk) must agree within 1e-3
relative, the accuracy the study settings were chosen for (every paper-study variant was
surveyed: worst 8e-4). The variants here are the cheap and the hard ends of that survey: the
smallest and largest fig. 5c unbalance at Table 1, the smallest fig. 5b unbalance (tolerance
set by the absolute part, the orbit is ~1 um) and fig. 5d's smallest clearance (the stiffest film).
"""
import numpy as np
import pytest

from ersfd_rig.campaign import variant
from ersfd_rig.physics import linear
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel

PEAK_TOLERANCE = 1e-3
REFERENCE_RTOL, REFERENCE_SAMPLES = 1e-9, 80
CASES = {"delta 2e-3": {"unbalance.delta": 2.0e-3}, "delta 5e-3": {"unbalance.delta": 5.0e-3},
         "U 2e-4": {"unbalance.delta": 3.86e-5}, "c 3.5e-5": {"damper.clearance": 3.5e-5}}


def _ramp(overrides, index):
    params = load_parameters().replace(**overrides)
    w1 = linear.first_critical_speed(RotorModel.from_parameters(params))
    # fig. 5c's half range (24.6 s of ramp at Table 1) keeps the reference cheap; the peak is inside it
    return (index, params, 0.9 * w1, 1.1 * w1, variant.DEFAULT_RAMP_RATE_PER_W1_SQ * w1 * w1, w1)


def _peaks(items, **numerics):
    revs, failed, fs = variant.run_ups(items, **numerics)
    assert not failed
    return np.array([[revs[i][:, 3].max(), revs[i][:, 4].max()] for i, *_ in items]), fs


def test_study_run_up_peaks_match_a_tight_reference_within_1e_3():
    items = [_ramp(ov, i) for i, ov in enumerate(CASES.values())]
    study, fs = _peaks(items)
    reference, fs_ref = _peaks(items, rtol=REFERENCE_RTOL, samples_per_revolution=REFERENCE_SAMPLES)
    assert fs_ref == pytest.approx(fs * REFERENCE_SAMPLES / variant.SAMPLES_PER_REVOLUTION, rel=0.05)
    error = np.abs(study / reference - 1.0)
    assert error.max() <= PEAK_TOLERANCE, dict(zip(CASES, error.round(6).tolist()))
    # and the study numerics are genuinely coarser: a tolerance that admits anything would not
    # show the 1X tracker's trapezoid error at all
    assert error.max() > 1e-6
