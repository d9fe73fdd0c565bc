"""Amplitude-frequency curves of the unbalance response (paper eq. 29-40, model.md).

One module per solver, the shared pieces in their own:

- :mod:`.harmonic_balance`: every steady circular synchronous orbit, exact for circular orbits,
  with its stability (:func:`harmonic_balance`, :func:`harmonic_balance_curve`);
- :mod:`.ring_balance`: the same with the dynamic ring, with and without its seepage holes
  (:func:`ring_harmonic_balance`);
- :mod:`.averaging`: the paper's single-mode averaging, corrected (:func:`single_mode_averaging`,
  :func:`single_mode_curve`);
- shared: :mod:`.circular_film` (the film on a circular orbit, the clearances), :mod:`.roots`
  (every root of the scalar amplitude equation), :mod:`.rotating_frame` (the fixed point and the
  Jacobian that give each orbit's stability), :mod:`.results` (orbits, solutions, curves) and
  :mod:`.tracking` (the branch a slow ramp follows and its jumps).

Contact: a root with e >= c_s sits in the rub region, where the film force function supplies the
contact (rub) force; nothing here returns NaN.
"""
from ersfd_rig.physics.steady_state.averaging import (ModalModel, first_forward_mode, ring_single_mode_averaging,
                                                      single_mode_averaging, single_mode_curve)
from ersfd_rig.physics.steady_state.circular_film import FilmForceFunction, default_film, squeezed_clearance
from ersfd_rig.physics.steady_state.harmonic_balance import harmonic_balance, harmonic_balance_curve
from ersfd_rig.physics.steady_state.results import (AmplitudeFrequencyCurve, Jump, SpeedSolution, SteadyOrbit,
                                                    TrackedBranch)
from ersfd_rig.physics.steady_state.ring_balance import ring_harmonic_balance
from ersfd_rig.physics.steady_state.roots import amplitude_roots, residual_roots
from ersfd_rig.physics.steady_state.rotating_frame import (jacobian, lab_rhs, orbit_state, ring_orbit_state,
                                                           ring_rotating_rhs, rotating_eigenvalues, rotating_jacobian,
                                                           rotating_rhs)
from ersfd_rig.physics.steady_state.tracking import branch_jumps, tracked_candidates

__all__ = [
    "AmplitudeFrequencyCurve", "FilmForceFunction", "Jump", "ModalModel", "SpeedSolution", "SteadyOrbit",
    "TrackedBranch", "amplitude_roots", "branch_jumps", "default_film", "first_forward_mode", "harmonic_balance",
    "harmonic_balance_curve", "jacobian", "lab_rhs", "orbit_state", "residual_roots", "ring_harmonic_balance",
    "ring_orbit_state", "ring_rotating_rhs", "ring_single_mode_averaging", "rotating_eigenvalues",
    "rotating_jacobian", "rotating_rhs", "single_mode_averaging", "single_mode_curve", "squeezed_clearance",
    "tracked_candidates",
]
