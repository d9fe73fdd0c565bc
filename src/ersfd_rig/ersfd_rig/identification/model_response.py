"""The model's 1X response at a recording's stations and speeds, on the recording's own ramp.

Choice: the **time-domain model** (the batched integrator, :class:`ersfd_rig.physics.integrator.
BatchSimulation`, as ``campaign.variant`` uses it), not the harmonic-balance steady state plus
a lag correction. The integrator ramps the model at the recording's ramp rate alpha, so the
ramp's transient lag (the later, lower peak of a fast ramp) is in the model exactly, at any
rate, and the model follows the branch the ramp follows through the squeeze film's jumps as the
machine does. It is also the cheaper of the two here: one run-up through the first critical
costs a few hundredths of a second and the fit's Jacobian integrates all its rigs (one per
coordinate, per recording) in one batch, where the harmonic balance at some 300 measured
speeds costs about 0.2 s per rig.

Per rig and recording:

1. The ramp starts, after a dwell of ten revolutions from the rig's steady linearised orbit
   (``start="orbit"``), where the
   recorded ramp began (``Ramp.origin``, a rig ramps out of a dwell at its start speed) when
   the first analysed speed is among the ramp's first revolutions, else one revolution's worth
   of speed before it, and runs at ``|alpha|`` one revolution beyond the last;
2. each probe channel reads the projection of its station's displacement on its direction (the
   recording's station map: z [m], direction [rad]), sampled at :data:`SAMPLES_PER_REVOLUTION`
   per revolution of the top speed;
3. the 1X vector at each measured speed omega_k is the rig's order-tracking definition
   (``analysis.order_tracking``) on the model's signal, ``C = (1/pi) int x exp(-i phi) dphi``
   over the one revolution centred where the model's ramp passes omega_k (the measured cell
   is the mean of the revolutions whose mean speed fell in it: the same to second order in the
   cell width). The running integral in phi is the trapezoid rule, closed at the window's ends
   by a trapezoid to the interpolated integrand, as the tracker closes a revolution. Where a
   window sits matters: the probe's signal also holds the conjugate term ``conj(C) exp(-2i phi)
   / 2``, and over a window on which C changes (a ramp) it leaves ``~ dC exp(-2i phi_c)``, phi_c
   the window's centre (0.5 % of the peak at 2 rad/s^2 on Table 1). The tracker's revolutions
   start at the keyphasor (phi = 0 mod 2 pi), so there ``exp(-2i phi_c) = 1``; the model's start
   angle is chosen so that its windows sit likewise (:func:`_aligned_phase`; the start angle
   does not change C, which is referred to the model's own keyphasor).

Accuracy: at :data:`MODEL_RTOL` and :data:`SAMPLES_PER_REVOLUTION` the model's 1X is within 3e-4
of the peak of a tight machine (rtol 1e-9, the tracker at 1 kHz) at 2 rad/s^2 and 1e-3 at
30 rad/s^2, and within 1e-4 of the ROS rig's own sample recording at its peak
(tests/identification/test_model_response.py): well below the 2 % and 5 % the fits are asked
for, and at or below a 1 um probe noise.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ersfd_rig.physics.units import TWO_PI

MODEL_RTOL = 1e-6                 # integrator tolerance of the model's run-up
SAMPLES_PER_REVOLUTION = 32       # at the top speed of the batch
MAX_STEP = 0.01                   # s, the integrator's largest step
DWELL_REVOLUTIONS = 10.0          # the model holds its start speed this long before the ramp: the first
                                  # window reaches half a revolution back, and the start orbit's transient
                                  # (a linearised orbit) falls to ~1e-4 of the peak


class ModelError(RuntimeError):
    """The model's run-up failed (diverged) for a parameter set."""


def _lead(measured) -> float:
    """Speed [rad/s] of one revolution of the recording's ramp at its start."""
    r = measured.ramp
    return abs(r.alpha) * TWO_PI / max(min(r.w_start, r.w_end), 1.0)


def _plan(measured):
    """(w0, w_target [rad/s], |alpha| [rad/s^2], duration [s]) of the model's ramp."""
    r = measured.ramp
    lead = _lead(measured)
    sign = 1.0 if r.alpha > 0 else -1.0
    w0, target = r.w_start - sign * lead, r.w_end + sign * 2.0 * lead
    if r.origin is not None and sign * (r.w_start - r.origin) <= 2.0 * lead:
        w0 = r.origin     # the band starts at the recorded ramp's first whole revolutions: start there
    return w0, target, abs(r.alpha), abs(target - w0) / abs(r.alpha)


def _channel_signals(stations: np.ndarray, index: np.ndarray, orientations: np.ndarray) -> np.ndarray:
    """(n_ch, n) probe readings [m] from station displacements (n, n_st, 2)."""
    ux, uy = stations[:, index, 0].T, stations[:, index, 1].T
    return ux * np.cos(orientations)[:, None] + uy * np.sin(orientations)[:, None]


def _running_integral(phi: np.ndarray, z: np.ndarray, cum: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``int_{phi[0]}^{at} z dphi`` (n_ch, len(at)): the trapezoid rule up to the sample before
    ``at``, then a trapezoid to ``at`` with z interpolated there (the tracker's boundary rule;
    interpolating the running integral itself is an order less accurate)."""
    forward = phi[-1] >= phi[0]
    p = phi if forward else -phi
    a = at if forward else -at
    i = np.clip(np.searchsorted(p, a, side="right") - 1, 0, phi.size - 2)
    s = (at - phi[i]) / (phi[i + 1] - phi[i])
    zb = z[:, i] + s * (z[:, i + 1] - z[:, i])
    return cum[:, i] + (at - phi[i]) * 0.5 * (z[:, i] + zb)


def one_x(t, phi, omega_start, alpha, x, speeds, t0: float | None = None) -> np.ndarray:
    """(n_ch, len(speeds)) 1X vectors [m] of signals ``x`` (n_ch, n) at shaft angles ``phi`` (n,)
    [rad, increasing], one revolution centred where the ramp ``omega_start + alpha (t - t0)``
    (``t0`` [s] the ramp's start, default ``t[0]``) reaches each of ``speeds`` [rad/s] (module
    docstring, step 3)."""
    z = x * np.exp(-1j * phi)[None, :]
    dphi = np.diff(phi)
    cum = np.concatenate([np.zeros((x.shape[0], 1), complex),
                          np.cumsum(0.5 * (z[:, 1:] + z[:, :-1]) * dphi[None, :], axis=1)], axis=1)
    tk = (t[0] if t0 is None else t0) + (np.asarray(speeds, float) - omega_start) / alpha
    phik = np.interp(tk, t, phi)
    return (_running_integral(phi, z, cum, phik + math.pi) - _running_integral(phi, z, cum, phik - math.pi)) / math.pi


def _aligned_phase(w0: float, alpha: float, dwell: float, speeds) -> float:
    """The start angle phi0 [rad] that puts the model's windows where the tracker's revolutions
    sit (module docstring, step 3): 2 phi = 0 (mod 2 pi) at the window centres, for the ramp
    that dwells ``dwell`` [s] at ``w0`` [rad/s] and then ramps at ``alpha`` [rad/s^2]."""
    tau = (np.asarray(speeds, float) - w0) / alpha
    phi = w0 * dwell + w0 * tau + 0.5 * alpha * tau * tau
    return float(-0.5 * np.angle(np.mean(np.exp(2j * phi))))


def model_responses(cases: Sequence[tuple], rtol: float = MODEL_RTOL,
                    samples_per_revolution: float = SAMPLES_PER_REVOLUTION) -> list[np.ndarray]:
    """The model's 1X of each case ``(RigParameters, MeasuredResponse)``, all integrated in one
    batch: a list of (n_channels, n_speeds) complex arrays [m, 0-pk], in case order.
    Raises :class:`ModelError` when a rig's run-up diverges."""
    from ersfd_rig.physics.integrator import BatchSimulation, DivergenceError

    plans = [_plan(m) for _, m in cases]
    top = max(max(p[0], p[1]) for p in plans)
    fs = 10.0 * math.ceil(samples_per_revolution * top / TWO_PI / 10.0)
    z_all = sorted({float(z) for _, m in cases for z in m.axial_positions})
    dwell = round(DWELL_REVOLUTIONS * TWO_PI / min(min(p[0], p[1]) for p in plans) * fs) / fs
    duration = max(p[3] for p in plans)
    w0 = [p[0] for p in plans]
    phi0 = [_aligned_phase(p[0], math.copysign(p[2], m.ramp.alpha), dwell, m.speeds) for p, (_, m) in zip(plans, cases)]
    try:
        sim = BatchSimulation([p for p, _ in cases], start="orbit", omega0=w0, phi0=phi0, rtol=rtol,
                              max_step=MAX_STEP)
        held = sim.advance(dwell, w0, 0.0, fs, stations=z_all)
        ramp = sim.advance(duration, [p[1] for p in plans], [p[2] for p in plans], fs, stations=z_all)
    except DivergenceError as exc:
        raise ModelError(f"the model's run-up diverged at t = {exc.time:.4g} s: {exc.reason}") from None
    t = np.concatenate([held.t, ramp.t])
    t_ramp = float(held.t[-1])
    out = []
    for r, ((_, m), plan) in enumerate(zip(cases, plans)):
        index = np.array([z_all.index(float(z)) for z in m.axial_positions])
        stations = np.concatenate([held.stations[r], ramp.stations[r]])
        x = _channel_signals(stations, index, m.orientations)
        phi = np.concatenate([held.phi[r], ramp.phi[r]])
        n = int(np.searchsorted(t, t_ramp + plan[3] + 0.5 / fs))
        alpha = math.copysign(plan[2], m.ramp.alpha)
        out.append(one_x(t[:n] - t_ramp, phi[:n], plan[0], alpha, x[:, :n], m.speeds, t0=0.0))
    return out
