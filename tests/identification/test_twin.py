"""The twin: its rig file loads as a complete rig, and a run-up of it (the batched integrator,
off ROS) reproduces the recording's 1X curve within 2 % at the peak."""
import numpy as np
import pytest

import twin_recordings as tr
from ersfd_rig.identification.fit import fit
from ersfd_rig.identification.problem import FitProblem
from ersfd_rig.identification.twin import write_twin
from ersfd_rig.physics.parameters import load_parameters


def test_a_run_up_of_the_twin_reproduces_the_recording(tmp_path, table1):
    truth = {"unbalance.delta": 4.5e-3, "unbalance.phase": 2.0, "supports.zeta1": 0.028}
    rig = tr.machine(truth)
    measured = tr.measured(rig, tr.run_up([rig], rate=5.0, seeds=[21])[0])
    result = fit(FitProblem(table1, list(truth), [measured]), starts=1)
    [path] = write_twin(result, tmp_path)
    assert path.name == "twin.yaml" and path.read_text().startswith("# A digital twin")
    twin = load_parameters(path)
    assert twin.unbalance.delta == pytest.approx(result.intervals()["unbalance.delta"]["value"])
    assert twin.rotor == load_parameters().rotor          # unfitted keys: the start rig's
    quiet = load_parameters(path, {f"probes.{i}.noise": 0.0 for i in range(len(twin.probes))})
    replay = tr.measured(quiet, tr.run_up([quiet], rate=5.0)[0])
    np.testing.assert_allclose(replay.peak_amplitudes / measured.peak_amplitudes, 1.0, atol=0.02)
    at = np.argmax(np.abs(measured.response[0]))
    assert abs(replay.speeds[np.argmax(np.abs(replay.response[0]))] - measured.speeds[at]) < 0.5
