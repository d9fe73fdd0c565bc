"""The known degeneracies are found from the Jacobian's singular values, not as confident numbers.

Each fit starts at the machine's own values (what is tested is the answer at the optimum) with a
small evaluation budget, on one noisy run-up at 2 rad/s^2.
"""
import numpy as np

import twin_recordings as tr
from ersfd_rig.identification.fit import fit
from ersfd_rig.identification.problem import FitProblem
from ersfd_rig.physics.parameters import load_parameters

MACHINE = {"unbalance.delta": 2.5e-3, "damper.viscosity": 8.0e-3, "damper.clearance": 2.7e-4}


def _identify(keys, seed):
    rig = tr.machine(MACHINE)
    m = tr.measured(rig, tr.run_up([rig], seeds=[seed])[0])
    start = load_parameters(None, MACHINE).to_dict()
    return fit(FitProblem(start, keys, [m]), starts=1, max_evaluations=4).identifiability()


def test_viscosity_and_clearance_only_as_mu_over_c_cubed():
    ident = _identify(["damper.viscosity", "damper.clearance"], seed=11)
    assert set(ident["poorly_determined"]) == {"damper.viscosity", "damper.clearance"}
    [poor] = ident["combinations"]
    mu, c = poor["vector"]
    assert 2.0 < mu / c < 4.5          # along d log mu = 3 d log c the film's damping stays
    [fixed] = ident["determined"]
    mu, c = fixed["vector"]
    assert -4.5 < c / mu < -2.0        # what the data fix: log mu - 3 log c


def test_the_three_support_stiffnesses_are_not_separated_by_the_first_mode():
    ident = _identify(["supports.stiffness.0", "supports.stiffness.1", "supports.stiffness.2"], seed=12)
    assert ident["collinearity_index"] > 100.0
    assert len([k for k in ident["poorly_determined"] if k.startswith("supports.stiffness")]) >= 2


def test_masses_stiffnesses_viscosity_and_unbalance_scale_together():
    keys = ["rotor.mass", "rotor.inertia_diametral", "rotor.inertia_polar", "supports.stiffness.0",
            "supports.stiffness.1", "supports.stiffness.2", "damper.viscosity", "unbalance.delta"]
    ident = _identify(keys, seed=13)
    assert ident["collinearity_index"] > 100.0
    poor = np.array([c["vector"] for c in ident["combinations"]])
    basis, _ = np.linalg.qr((poor / np.linalg.norm(poor, axis=1)[:, None]).T)
    scaling = np.ones(len(keys)) / np.sqrt(len(keys))      # every log coordinate up together
    assert np.linalg.norm(basis.T @ scaling) > 0.99        # lies in the poorly determined directions
