"""The branch a slow run-up or run-down follows through the steady orbits, and its jumps.

A slow ramp stays on the nearest stable orbit of the previous speed; where that orbit's branch
folds away it jumps to the nearest remaining one (the jump phenomenon of the nonlinear damper).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.steady_state.circular_film import squeezed_clearance
from ersfd_rig.physics.steady_state.results import (AmplitudeFrequencyCurve, Jump, SpeedSolution, SteadyOrbit,
                                                    TrackedBranch)

def tracked_candidates(orbits: Sequence[SteadyOrbit]) -> list[float]:
    """The damper radii e [m] a slow ramp can stay on at one speed: the stable orbits', else all."""
    return [o.e for o in orbits if o.stable is not False] or [o.e for o in orbits]


def branch_jumps(direction: str, omegas: Sequence[float], candidates: Sequence[Sequence[float]],
                 tracked: Sequence[float], w1: float) -> tuple:
    """The jumps of a tracked branch, in the order the ramp meets them (``direction``).

    ``omegas`` [rad/s] the speeds where the branch is defined, ascending; ``candidates`` the
    :func:`tracked_candidates` at each; ``tracked`` [m] the e the branch follows there. A jump is
    recorded when the previous speed's candidate nearest to the tracked e is not the one tracked
    there (the tracked branch folded away).
    """
    order = range(len(omegas)) if direction == "run_up" else range(len(omegas) - 1, -1, -1)
    jumps, prev_i = [], None
    for i in order:
        if prev_i is not None:
            prev, now = tracked[prev_i], tracked[i]
            if min(candidates[prev_i], key=lambda v: abs(v - now)) != prev:
                jumps.append(Jump(direction, float(omegas[prev_i]), float(omegas[i]), prev, now, w1))
        prev_i = i
    return tuple(jumps)


def track(direction: str, solutions: Sequence[SpeedSolution], w1: float) -> TrackedBranch:
    """Follow the orbit a slow ramp stays on: the nearest stable orbit, jumping when its branch ends
    (:func:`branch_jumps`)."""
    order = range(len(solutions)) if direction == "run_up" else range(len(solutions) - 1, -1, -1)
    candidates = [tracked_candidates(s.orbits) for s in solutions]
    e_track = np.full(len(solutions), np.nan)
    prev = None
    for i in order:
        cand = candidates[i]
        if not cand:
            continue
        prev = e_track[i] = min(cand) if prev is None else min(cand, key=lambda v: abs(v - prev))
    defined = [i for i in range(len(solutions)) if candidates[i]]
    jumps = branch_jumps(direction, [solutions[i].omega for i in defined], [candidates[i] for i in defined],
                         [float(e_track[i]) for i in defined], w1)
    return TrackedBranch(direction, np.nan_to_num(e_track, nan=0.0), jumps)


def make_curve(method: str, rotor: RotorModel, solutions: Sequence[SpeedSolution], w1: float,
               modal: dict | None = None) -> AmplitudeFrequencyCurve:
    """The curve of ``solutions`` (ascending speeds) with both tracked branches; ``w1`` [rad/s]."""
    return AmplitudeFrequencyCurve(method=method, w1=w1, clearance=rotor.params.damper.clearance,
                                   squeezed_clearance=squeezed_clearance(rotor),
                                   solutions=tuple(solutions), run_up=track("run_up", solutions, w1),
                                   run_down=track("run_down", solutions, w1), modal=modal)
