"""The numba Dormand-Prince 5(4) stepper's state for N rigs, driven between sample times.

:class:`Stepper` holds the kernels' arrays (one row per rig: rig vector, film vector, speed
command, state, step statistics) and applies each rig's speed command at a chunk boundary
(:class:`SpeedProfile`: the kernels' ``PR_*`` layout of a ramp to a target speed); :meth:`Stepper.run`
integrates every rig to the sample times and returns the samples, raising :class:`DivergenceError`
where a rig's integration fails. :mod:`integrator` builds it from the rig parameters and turns
its samples into :class:`~ersfd_rig.physics.integrator.Chunk` s.
"""
from __future__ import annotations

import math

import numpy as np

from ersfd_rig.physics import _integrator_kernels as kn
from ersfd_rig.physics.oil_film import FP_RING_MASS

_REASONS = {kn.NONFINITE: "the state became non-finite",
            kn.UNDERFLOW: "the step size underflowed (the equations became too stiff or singular)",
            kn.RUNAWAY: f"the damper eccentricity exceeded {kn.RUNAWAY_PLAY:g} times the squeezed clearance c_s",
            kn.TOO_MANY_STEPS: "too many steps for the chunk (the solution is too stiff or oscillating)",
            kn.BAD_SAMPLE: "internal error: a sample time before the stored step"}


class DivergenceError(RuntimeError):
    """The integration failed: ``time`` [s] where, ``reason`` why."""

    def __init__(self, time: float, reason: str, rig: int | None = None):
        self.time, self.reason, self.rig = float(time), reason, rig
        where = f"rig {rig}: " if rig is not None else ""
        super().__init__(f"{where}integration diverged at t = {time:.6g} s: {reason}")


class SpeedProfile:
    """The speed command in the kernels' ``PR_*`` layout, anchored at (t, omega, phi)."""

    @staticmethod
    def make(t: float, omega: float, phi: float, target: float, accel: float) -> np.ndarray:
        pr = np.zeros(kn.PR_SIZE)
        pr[kn.PR_TA], pr[kn.PR_WA], pr[kn.PR_PHIA], pr[kn.PR_TARGET] = t, omega, phi, target
        if accel == 0.0:
            pr[kn.PR_ACC], pr[kn.PR_TR], pr[kn.PR_TARGET] = 0.0, math.inf, omega
        elif target == omega:
            pr[kn.PR_ACC], pr[kn.PR_TR] = 0.0, t
        else:
            pr[kn.PR_ACC] = math.copysign(accel, target - omega)
            pr[kn.PR_TR] = t + abs(target - omega) / accel
        return pr

    @staticmethod
    def at(pr: np.ndarray, t: float) -> tuple[float, float, float]:
        return kn.profile(pr, t, 0 if t < pr[kn.PR_TR] else 1)


class Stepper:
    """The numba stepper's arrays for N rigs (one row each) and their last speed commands."""

    def __init__(self, rps, fps, scales, ys, t0, omega0, phi0, rtol, max_step):
        n = len(rps)
        self.rp = np.ascontiguousarray(rps, dtype=float)
        self.fp = np.ascontiguousarray(fps, dtype=float)
        self.atol = np.ascontiguousarray(rtol * np.asarray(scales, dtype=float))
        self.rtol, self.max_step = float(rtol), float(max_step)
        self.pr = np.stack([SpeedProfile.make(t0, w, ph, w, 0.0) for w, ph in zip(omega0, phi0)])
        self.y = np.ascontiguousarray(ys, dtype=float)
        self.f = np.zeros((n, kn.N_ALLOC))
        self.yold = np.zeros((n, kn.N_ALLOC))
        self.Q = np.zeros((n, kn.N_MAX, 4))
        self.st = np.zeros((n, kn.ST_SIZE))
        self.commands: list = [None] * n
        for r in range(n):
            self._restart(r, float(t0))

    def _restart(self, r: int, t: float) -> None:
        st = self.st[r]
        seg = 0 if t < self.pr[r, kn.PR_TR] else 1
        st[kn.ST_T], st[kn.ST_SEG], st[kn.ST_HAVEOLD] = t, seg, 0.0
        d_r, k_r = kn.rhs(self.rp[r], self.fp[r], self.pr[r], seg, t, self.y[r], self.f[r])
        if self.fp[r, FP_RING_MASS] > 0.0:   # the ring's velocity, carried from t on
            self.y[r, kn.Y_WX], self.y[r, kn.Y_WY] = self.f[r, kn.Y_WX], self.f[r, kn.Y_WY]
            self.y[r, kn.Y_TW] = t
        if st[kn.ST_H] <= 0.0:
            st[kn.ST_H] = min(1e-4, kn._cap(self.rp[r], d_r, k_r, self.max_step))

    def command(self, r: int, t: float, target: float, accel: float) -> None:
        """Apply rig r's speed command at time t (a chunk boundary); a repeated command continues."""
        if self.commands[r] == (target, accel):
            return
        st = self.st[r]
        if st[kn.ST_T] > t:  # the last step overshot the boundary: recompute the state exactly at t
            kn.restep(self.rp[r], self.fp[r], self.pr[r], st, self.yold[r], t, self.y[r])
        w, _, phi = SpeedProfile.at(self.pr[r], t)
        self.pr[r] = SpeedProfile.make(t, w, phi, target, accel)
        self._restart(r, t)
        self.commands[r] = (target, accel)

    def state_at(self, r: int, t: float) -> np.ndarray:
        """(N_MAX,) state at time t, where t is the last sample time (dense output of the last step)."""
        st = self.st[r]
        if st[kn.ST_HAVEOLD] == 0.0 or t >= st[kn.ST_T]:
            return self.y[r, :kn.N_MAX].copy()
        out = np.zeros(kn.N_MAX)
        kn._dense(self.yold[r], self.Q[r], st[kn.ST_HOLD], (t - st[kn.ST_TOLD]) / st[kn.ST_HOLD], out,
                  int(self.rp[r, kn.RP_NSTATE]))
        return out

    def drop(self, rows) -> None:
        """Remove the rigs ``rows`` (indices) from every array: the others go on unchanged."""
        keep = np.setdiff1d(np.arange(self.rp.shape[0]), np.asarray(list(rows), dtype=int))
        for name in ("rp", "fp", "atol", "pr", "y", "f", "yold", "Q", "st"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[keep]))
        self.commands = [self.commands[r] for r in keep]

    def run(self, ts: np.ndarray, max_steps: int, raise_divergence: bool = True) -> dict:
        """Integrate every rig to the sample times ``ts`` [s]. A rig that fails raises
        :class:`DivergenceError`, or with ``raise_divergence=False`` is reported in ``out["failed"]``
        ({row: DivergenceError}; its rows of the output are not valid, the other rigs' are)."""
        n_rig, n = self.rp.shape[0], ts.size
        out = dict(Y=np.zeros((n_rig, n, kn.N_MAX)), P=np.empty((n_rig, n, 3)),
                   S=np.empty((n_rig, n, 6)), F=np.empty((n_rig, n, kn.OF_SIZE)),
                   state=np.empty((n_rig, n), dtype=np.int64), contact=np.empty((n_rig, n), dtype=np.bool_))
        acc0, rej0 = self.st[:, kn.ST_NACC].copy(), self.st[:, kn.ST_NREJ].copy()
        status = np.zeros(n_rig, dtype=np.int64)
        if n_rig == 1:
            status[0] = kn.run(self.rp[0], self.fp[0], self.pr[0], self.st[0], self.y[0], self.f[0], self.yold[0],
                               self.Q[0], ts, self.rtol, self.atol[0], self.max_step, max_steps,
                               out["Y"][0], out["P"][0], out["S"][0], out["F"][0], out["state"][0],
                               out["contact"][0])
        else:
            kn.run_batch(self.rp, self.fp, self.pr, self.st, self.y, self.f, self.yold, self.Q, ts, self.rtol,
                         self.atol, self.max_step, max_steps, out["Y"], out["P"], out["S"], out["F"],
                         out["state"], out["contact"], status)
        failed = {r: DivergenceError(self.st[r, kn.ST_T], _REASONS[int(status[r])], r if n_rig > 1 else None)
                  for r in range(n_rig) if status[r] != kn.OK}
        if failed and raise_divergence:
            raise next(iter(failed.values()))
        out["failed"] = failed
        out["steps"] = (self.st[:, kn.ST_NACC] - acc0).astype(np.int64)
        out["rejected"] = (self.st[:, kn.ST_NREJ] - rej0).astype(np.int64)
        return out
