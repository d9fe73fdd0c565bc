"""A recording's measured 1X response: the complex 1X vector per probe channel per speed.

The recording goes through the rig's own offline pipeline (:func:`ersfd_rig.analysis.offline.
analyze_recording`: ProbeBlocks -> RunUpSession -> the analysis node's order tracker), so a rig
recording and an imported physical-rig recording (ProbeBlocks with their station map) are read
alike. Per channel and speed cell (0.1 rad/s) the 1X vector is ``C = A exp(-i theta)`` [m, 0-pk]
with A the 0-peak amplitude and theta the phase lag (Bently convention, ``order_tracking``): the
probe reads ``Re(C exp(i phi))``, phi the keyphasor-referenced shaft angle.

The **station map** is the ProbeBlocks' own: each channel's axial position z [m] and measuring
direction [rad from +x towards +y], so a probe at any station of any rig maps onto the model.
The parameters the rig stored in the recording are deliberately not read here (they would be
the answer of a fit).

The **ramp**: the shaft speed omega(t) of the recorded samples inside the speed range, fitted
by a straight line, gives the ramp rate alpha [rad/s^2] and the direction (run_up: alpha > 0;
a speed that departs from the line by more than 2 % of the band is refused: the model ramps
linearly);
the speed where the samples began to change at that rate is where the ramp began (the model
ramps from there, out of the steady orbit, as a rig ramps out of a dwell).
A recording that turns back (up and down) is reduced to the direction with more revolutions.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

DWELL_TOLERANCE = 1e-9   # relative speed change per sample below which the shaft dwells
RATE_TOLERANCE = 0.05     # a sample is on the ramp when its dw/dt is within 5 % of the ramp's rate
LINEARITY = 0.02          # the speed may depart from its fitted line by 2 % of the band ...
LINEARITY_FLOOR = 0.5     # ... or 0.5 rad/s, whichever is larger
MIN_POINTS = 8      # speed cells a fit needs per recording (three complex parameters and margin)


@dataclass(frozen=True)
class Ramp:
    """A recording's speed ramp: ``alpha`` [rad/s^2] (> 0 up, < 0 down), ``w_start`` and
    ``w_end`` [rad/s] the first and last speed of the analysed band, in ramp order; ``origin``
    [rad/s] the speed the recorded ramp began at (at this rate, out of a dwell or a faster
    spin-up), None if unknown."""

    alpha: float
    w_start: float
    w_end: float
    origin: float | None = None

    @property
    def direction(self) -> str:
        return "run_up" if self.alpha > 0 else "run_down"


@dataclass(frozen=True)
class MeasuredResponse:
    """Measured 1X of one recording.

    ``speeds`` (n,) [rad/s] ascending; ``response`` (n_channels, n) complex [m, 0-pk];
    ``channels`` names; ``axial_positions`` (n_channels,) z [m]; ``orientations`` (n_channels,)
    probe directions [rad]; ``ramp`` the recording's :class:`Ramp`; ``source`` the file.
    """

    source: Path
    channels: tuple
    axial_positions: np.ndarray
    orientations: np.ndarray
    speeds: np.ndarray
    response: np.ndarray
    ramp: Ramp

    @property
    def peak_amplitudes(self) -> np.ndarray:
        """(n_channels,) largest measured 1X amplitude [m, 0-pk] of each channel."""
        return np.abs(self.response).max(axis=1)


def _check_range(speed_range) -> tuple[float, float] | None:
    if speed_range is None:
        return None
    lo, hi = (float(v) for v in speed_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError(f"--speed-range = {lo:g} {hi:g} rad/s: need 0 < LO < HI (rad/s)")
    return lo, hi


def _select_channels(names: Sequence[str], wanted: Sequence[str] | None) -> list[int]:
    if not wanted:
        return list(range(len(names)))
    missing = [c for c in wanted if c not in names]
    if missing:
        raise ValueError(f"--channels {missing[0]!r} is not in the recording; its channels: {', '.join(names)}")
    return [list(names).index(c) for c in wanted]


def _ramp(t: np.ndarray, w: np.ndarray, lo: float, hi: float, direction: str) -> Ramp:
    moving = np.abs(np.gradient(w)) > DWELL_TOLERANCE * max(1.0, float(np.abs(w).max()))
    inside = (w >= lo) & (w <= hi) & moving     # a dwell at either end is no part of the ramp
    if inside.sum() < 2:
        raise ValueError(f"the recording has no ramp samples between {lo:g} and {hi:g} rad/s")
    line = np.polyfit(t[inside], w[inside], 1)
    alpha = abs(float(line[0]))
    off = float(np.abs(np.polyval(line, t[inside]) - w[inside]).max())
    if off > max(LINEARITY_FLOOR, LINEARITY * (hi - lo)):
        raise ValueError(f"the recorded speed departs {off:.3g} rad/s from a straight ramp between {lo:g} and "
                         f"{hi:g} rad/s (the model ramps linearly); choose a --speed-range where it is linear")
    rate = np.abs(np.gradient(w, t)) if t.size > 1 else np.zeros(0)
    on_ramp = np.abs(rate - alpha) <= RATE_TOLERANCE * alpha
    if direction == "run_down":
        origin = float(w[on_ramp].max()) if on_ramp.any() else hi
        return Ramp(-alpha, hi, lo, max(origin, hi))
    origin = float(w[on_ramp].min()) if on_ramp.any() else lo
    return Ramp(alpha, lo, hi, min(origin, lo))


def measured_response(path, speed_range=None, channels: Sequence[str] | None = None,
                      namespace: str | None = None) -> MeasuredResponse:
    """The measured 1X response of the recording at ``path`` (module docstring).

    ``speed_range``: (lo, hi) [rad/s], the band to fit (None: all measured speeds);
    ``channels``: channel names to keep (None: all); ``namespace``: the rig of a recording of
    several (None: its only rig; ``analysis.offline.analyze_recording``).
    """
    from ersfd_rig.analysis.offline import analyze_recording

    band = _check_range(speed_range)
    analysis = analyze_recording(path, theory=False, namespace=namespace)
    results = analysis.direction_results or {"run_up": analysis.result}
    direction = max(results, key=lambda d: len(results[d].speeds))
    first = analysis.session.first_block
    t, w, _ = analysis.session.history.waveforms()
    return from_curve(results[direction], t, w, first.axial_positions, first.orientations, Path(path),
                      band, channels, direction)


def from_curve(result, t, omega, axial_positions, orientations, source: Path, band=None,
               channels: Sequence[str] | None = None, direction: str = "run_up") -> MeasuredResponse:
    """A :class:`MeasuredResponse` from a :class:`~ersfd_rig.analysis.run_up.RunUpResult`
    (``result``), the shaft speed ``omega`` [rad/s] at times ``t`` [s], and the station map
    (``axial_positions`` [m], ``orientations`` [rad] per channel of the result)."""
    band = _check_range(band)
    idx = _select_channels([c.name for c in result.channels], channels)
    speeds = np.asarray(result.speeds, float)
    keep = np.ones(speeds.size, bool) if band is None else (speeds >= band[0]) & (speeds <= band[1])
    if keep.sum() < MIN_POINTS:
        where = "all speeds" if band is None else f"{band[0]:g} .. {band[1]:g} rad/s"
        raise ValueError(f"{source}: {int(keep.sum())} measured speeds in {where}; need >= {MIN_POINTS}")
    curves = [result.channels[i] for i in idx]
    response = np.array([c.amplitude_1x[keep] * np.exp(-1j * c.phase_1x[keep]) for c in curves])
    lo, hi = float(speeds[keep][0]), float(speeds[keep][-1])
    return MeasuredResponse(source=Path(source), channels=tuple(c.name for c in curves),
                            axial_positions=np.asarray(axial_positions, float)[idx],
                            orientations=np.asarray(orientations, float)[idx], speeds=speeds[keep],
                            response=response, ramp=_ramp(np.asarray(t, float), np.asarray(omega, float), lo, hi,
                                                          direction))
