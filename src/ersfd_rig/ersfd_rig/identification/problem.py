"""The fit's problem: the weighted residual of a parameter point and its Jacobians.

**Residual.** For every recording r, channel j and measured speed k the complex misfit
``(C_model - C_measured) / A_rj`` as its real and imaginary parts, with ``A_rj`` the channel's
largest measured 1X amplitude: each channel counts alike whatever its station's amplitude, and
amplitude and phase are fitted together (a phase error at the peak weighs as much as the same
distance in amplitude). The model is :mod:`model_response` on each recording's own ramp.

**Jacobians.** A forward difference of step :data:`FD_STEP` in the fit's coordinates while
iterating, a central one at the optimum (for the statistics); all the points' rigs (one per
coordinate and recording) are integrated in one batch, and one model solve per rig and
recording is what the counts say. A parameter point whose rig is invalid (out of the schema's
range, J_p > 2 J_d, ...) or whose run-up diverges gets the constant residual :data:`PENALTY`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ersfd_rig.identification.model_response import MODEL_RTOL, ModelError, model_responses
from ersfd_rig.identification.parameter_space import ParameterSpace
from ersfd_rig.physics.parameters import ParameterError, load_parameters

FD_STEP = 1e-3               # forward-difference step in the fit's coordinates (log: 0.1 %; phase: 1 mrad)
PENALTY = 1e3                # residual of a parameter set whose rig is invalid or whose run-up diverges


class FitError(RuntimeError):
    """The fit cannot run (no effect of a key, every start failed, ...)."""


@dataclass
class FitProblem:
    """Everything a start needs (plain data: it pickles to Dask workers).

    ``base``: the start rig as a plain dict (``--config`` / ``--set``); ``keys``: the ``--fit``
    keys; ``measured``: one :class:`~ersfd_rig.identification.measured_response.MeasuredResponse`
    per recording; ``rtol``: the model's integrator tolerance.
    """

    base: dict
    keys: list
    measured: list
    rtol: float = MODEL_RTOL
    solves: int = field(default=0, compare=False)

    @property
    def space(self) -> ParameterSpace:
        return ParameterSpace(self.base, self.keys, len(self.measured))

    def weights(self) -> list[np.ndarray]:
        return [1.0 / m.peak_amplitudes for m in self.measured]

    def channel_index(self) -> np.ndarray:
        """Channel label (recording, channel) index of every residual entry."""
        labels, k = [], 0
        for m in self.measured:
            for _ in m.channels:
                labels.append(np.full(2 * m.speeds.size, k))
                k += 1
        return np.concatenate(labels)

    def responses(self, xs: Sequence[np.ndarray]) -> list[list[np.ndarray] | None]:
        """The model's 1X of every recording at each point of ``xs`` (None: invalid rig or
        diverged run-up), all in one batch where possible."""
        space = self.space
        cases, owners, out = [], [], [None] * len(xs)
        for i, x in enumerate(xs):
            try:
                rigs = [load_parameters(self.base, space.overrides(x, r)) for r in range(len(self.measured))]
            except ParameterError:
                continue
            owners.append(i)
            cases.extend(zip(rigs, self.measured))
        if not owners:
            return out
        self.solves += len(cases)
        try:
            flat = model_responses(cases, rtol=self.rtol)
        except ModelError:
            if len(owners) == 1:
                return out
            for i in owners:   # find the point that diverged: one at a time
                out[i] = self.responses([xs[i]])[0]
            return out
        n = len(self.measured)
        for k, i in enumerate(owners):
            out[i] = flat[k * n:(k + 1) * n]
        return out

    def residual_of(self, response: list[np.ndarray] | None) -> np.ndarray:
        size = sum(2 * m.response.size for m in self.measured)
        if response is None:
            return np.full(size, PENALTY)
        parts = []
        for m, c, w in zip(self.measured, response, self.weights()):
            d = (c - m.response) * w[:, None]
            parts.append(np.concatenate([d.real, d.imag], axis=1).ravel())
        return np.concatenate(parts)

    def residual_and_jacobian(self, x: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual at ``x`` and its forward-difference Jacobian; a step onto an invalid rig (e.g.
        J_p > 2 J_d past a thin disk's J_p = 2 J_d) is taken backwards instead."""
        steps = np.array(steps, float)
        eye = np.eye(x.size)
        responses = self.responses([x] + [x + steps[i] * eye[i] for i in range(x.size)])
        if responses[0] is not None:
            invalid = [i for i in range(x.size) if responses[i + 1] is None]
            if invalid:
                steps[invalid] *= -1.0
                for i, r in zip(invalid, self.responses([x + steps[i] * eye[i] for i in invalid])):
                    responses[i + 1] = r
        res = [self.residual_of(r) for r in responses]
        jac = np.column_stack([(res[i + 1] - res[0]) / steps[i] for i in range(x.size)])
        return res[0], jac

    def central_jacobian(self, x: np.ndarray, step: float = FD_STEP) -> tuple[np.ndarray, np.ndarray]:
        """Residual at ``x`` and its central-difference Jacobian (second order: the forward
        difference's first-order error, ~1 % of a column near a sharp resonance, would hide an
        exact degeneracy), one-sided where a point is an invalid rig; for the statistics."""
        eye = np.eye(x.size)
        points = [x] + [x + step * eye[i] for i in range(x.size)] + [x - step * eye[i] for i in range(x.size)]
        responses = self.responses(points)
        res = [None if r is None else self.residual_of(r) for r in responses]
        if res[0] is None:
            raise FitError("the model cannot run at the fitted values")
        n = x.size
        cols = []
        for i in range(n):
            up, down = res[1 + i], res[1 + n + i]
            if up is not None and down is not None:
                cols.append((up - down) / (2 * step))
            elif up is not None:
                cols.append((up - res[0]) / step)
            elif down is not None:
                cols.append((res[0] - down) / step)
            else:
                raise FitError(f"--fit {self.space.names[i]}: no valid rig either side of the fitted value")
        return res[0], np.column_stack(cols)


def forward_steps(x: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Forward steps, backward where a forward one would leave the bounds."""
    return np.where(x + FD_STEP <= upper, FD_STEP, -FD_STEP)


def forward_steps(x: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Forward-difference steps at ``x``, backward where a forward one would leave the bounds."""
    return np.where(x + FD_STEP <= upper, FD_STEP, -FD_STEP)
