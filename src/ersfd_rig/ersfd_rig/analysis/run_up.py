"""Run-up analysis: probe blocks in, amplitude-frequency (Bode) curve and critical speeds out.

The ROS-free core of the analysis node (``ersfd_rig.nodes.analysis``); the offline analysis of a
recording feeds the same class from MCAP, so live and offline results agree by construction.

Per block (all channels on one time base, sample k at ``t0 + k / sample_rate``):

1. The 1X and 2X vectors of every channel are order-tracked per shaft revolution with the
   streaming :class:`~ersfd_rig.analysis.order_tracking.OrderTracker` (demodulation by
   ``exp(-i k phi)`` with the keyphasor angle phi, averaged over whole revolutions; model.md,
   "1X extraction").
2. Completed revolutions are accumulated on a speed grid of ``speed_resolution`` (rad/s): the
   curve point of a grid cell is the mean speed and the mean complex vector of the revolutions
   whose mean speed falls in it. A ramp in either direction, a dwell (many revolutions at one
   speed) and a run that turns back all give one point per cell, ascending in speed.
3. On request (:meth:`RunUpAnalyzer.result`) the critical speeds of every channel's 1X curve
   are found with API 684 half-power amplification factors and separation margins against the
   operating speed range (:func:`~ersfd_rig.analysis.curve_features.find_critical_speeds`).
4. :meth:`RunUpAnalyzer.take_update` gives only the grid cells changed since it was last called:
   the analysis node publishes those at once, and the whole curve (step 3) less often.

A gap in the block ``sequence`` counts the missing blocks as lost and restarts the tracker, so
no revolution is integrated across missing samples.

Units: speeds rad/s, amplitudes m (zero-to-peak, as the ``ProbeCurve`` message), phase lags rad
in [0, 2 pi) (Bently convention, see ``order_tracking``), times s.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ersfd_rig.physics.units import TWO_PI

from ._validate import finite_array, positive
from .curve_features import BodeCurve, CriticalSpeed, find_critical_speeds
from .order_tracking import OrderTracker

ORDERS = (1, 2)
DEFAULT_SPEED_RESOLUTION = 0.1  # rad/s, grid cell of the accumulated curve
DEFAULT_MIN_PROMINENCE = 0.1    # critical-speed peak prominence, fraction of the largest amplitude


def _lag_rad(vectors: np.ndarray) -> np.ndarray:
    """Phase lag -arg(C) in [0, 2 pi) rad of complex vectors C."""
    lag = np.mod(-np.angle(vectors), TWO_PI)
    return np.where(lag >= TWO_PI, 0.0, lag)


@dataclass(frozen=True)
class ChannelCurve:
    """1X/2X amplitude (m, 0-peak) and phase lag (rad) of one channel at the result's speeds."""

    name: str
    amplitude_1x: np.ndarray
    phase_1x: np.ndarray
    amplitude_2x: np.ndarray
    phase_2x: np.ndarray

    def to_dict(self) -> dict:
        return {"name": self.name, "amplitude_1x_m": self.amplitude_1x.tolist(),
                "phase_1x_rad": self.phase_1x.tolist(), "amplitude_2x_m": self.amplitude_2x.tolist(),
                "phase_2x_rad": self.phase_2x.tolist()}


@dataclass(frozen=True)
class ChannelPeak:
    """Largest 1X response of a channel: the highest critical speed peak, else the largest point.

    ``speed`` rad/s, ``amplitude`` m (0-peak), ``amplification_factor`` (None: no resolvable
    critical speed on this channel).
    """

    name: str
    speed: float
    amplitude: float
    amplification_factor: float | None

    def to_dict(self) -> dict:
        return {"name": self.name, "speed_rad_s": self.speed, "amplitude_0pk_m": self.amplitude,
                "amplitude_pp_m": 2.0 * self.amplitude, "amplification_factor": self.amplification_factor}


@dataclass(frozen=True)
class RunUpResult:
    """The measured amplitude-frequency curve of a run and what was found on it."""

    speeds: np.ndarray                      # (n,) rad/s, ascending
    channels: tuple[ChannelCurve, ...]
    critical_speeds: tuple[CriticalSpeed, ...]  # all channels, lowest speed first
    peaks: tuple[ChannelPeak, ...]          # one per channel (empty curve: none)
    operating_range: tuple[float, float] | None  # rad/s, for the separation margins
    revolutions: int                        # completed revolutions accumulated
    blocks_received: int
    blocks_lost: int                        # from gaps in the block sequence
    samples_received: int                   # per channel
    t_end: float | None                     # s, time of the last sample fed (None: nothing fed)

    def channel(self, name: str) -> ChannelCurve:
        for ch in self.channels:
            if ch.name == name:
                return ch
        raise ValueError(f"channel: {name!r} is not one of {[c.name for c in self.channels]}")

    def critical_speeds_of(self, name: str) -> list[CriticalSpeed]:
        return [c for c in self.critical_speeds if c.channel == name]

    def to_dict(self) -> dict:
        return {
            "speeds_rad_s": self.speeds.tolist(),
            "channels": [c.to_dict() for c in self.channels],
            "critical_speeds": [c.to_dict() for c in self.critical_speeds],
            "peaks": [p.to_dict() for p in self.peaks],
            "operating_range_rad_s": None if self.operating_range is None else list(self.operating_range),
            "revolutions": self.revolutions,
            "blocks_received": self.blocks_received,
            "blocks_lost": self.blocks_lost,
            "samples_received": self.samples_received,
            "t_end_s": self.t_end,
        }


@dataclass(frozen=True)
class CurveUpdate:
    """The grid cells of the curve that changed since the previous update (:meth:`RunUpAnalyzer.take_update`).

    ``sequence`` counts the updates of this curve from 0 (0: a new curve, drop what you hold);
    ``cells`` are grid indices (cell i covers [i, i + 1) * speed_resolution rad/s), ascending;
    ``speeds`` rad/s and ``channels`` as :meth:`RunUpAnalyzer.curve` gives them for those cells;
    ``counts`` revolutions per cell; ``revolutions`` in the whole curve; ``t_end`` s, newest sample.
    """

    sequence: int
    speed_resolution: float
    cells: np.ndarray
    speeds: np.ndarray
    counts: np.ndarray
    channels: tuple[ChannelCurve, ...]
    revolutions: int
    t_end: float | None


class RunUpAnalyzer:
    """Streaming run-up analysis of proximity-probe blocks (module docstring).

    Args:
        channel_names: one name per displacement channel, in block order.
        operating_range: (N_min, N_max) rad/s for API 684 separation margins, or None.
        speed_resolution: grid cell of the accumulated curve, rad/s (> 0).
        min_prominence: peak prominence for critical-speed detection, fraction of the
            largest amplitude (see ``find_critical_speeds``).
    """

    def __init__(self, channel_names: Sequence[str], operating_range: tuple[float, float] | None = None,
                 speed_resolution: float = DEFAULT_SPEED_RESOLUTION, min_prominence: float = DEFAULT_MIN_PROMINENCE):
        self.channel_names = tuple(str(n) for n in channel_names)
        if not self.channel_names or len(set(self.channel_names)) != len(self.channel_names):
            raise ValueError(f"channel_names: need unique names, got {list(self.channel_names)}")
        self.operating_range = None if operating_range is None else tuple(float(v) for v in operating_range)
        self.speed_resolution = positive("speed_resolution", speed_resolution, "rad/s")
        if not 0.0 < min_prominence < 1.0:
            raise ValueError(f"min_prominence: must be in (0, 1), got {min_prominence!r}")
        self.min_prominence = float(min_prominence)
        self.reset()

    def reset(self) -> None:
        """Forget everything fed so far (a new run starts)."""
        self._tracker = self._new_tracker()
        self._cells: dict[int, list] = {}   # cell -> [count, sum omega, sum vectors (n_ch, n_orders)]
        self._changed: set[int] = set()     # cells changed since the last take_update()
        self._updates = 0                   # updates taken since reset
        self.first_sequence: int | None = None   # sequence of the first block fed since reset
        self.last_sequence: int | None = None
        self._last_vectors: np.ndarray | None = None
        self._last_omega: float | None = None
        self.revolutions = 0
        self.blocks_received = 0
        self.blocks_lost = 0
        self.blocks_paused = 0                   # blocks without a shaft-angle reference (pause)
        self.samples_received = 0
        self.t_end: float | None = None

    def _new_tracker(self) -> OrderTracker:
        return OrderTracker(len(self.channel_names), orders=ORDERS, channel_names=self.channel_names)

    def feed(self, t0: float, sample_rate: float, displacements, shaft_angles, shaft_speeds,
             sequence: int | None = None) -> int:
        """Add one block; return the number of revolutions it completed.

        Args:
            t0: time of sample 0, s. sample_rate: Hz (> 0).
            displacements: (n_channels, n) m. shaft_angles: (n,) unwrapped phi, rad.
            shaft_speeds: (n,) omega, rad/s. sequence: block counter (+1 per block), optional.
        """
        fs = positive("sample_rate", sample_rate, "Hz")
        x = finite_array("displacements", displacements, ndim=2)
        if x.shape[0] != len(self.channel_names):
            raise ValueError(f"displacements: has {x.shape[0]} channels, the analyzer was built for "
                             f"{len(self.channel_names)} ({', '.join(self.channel_names)})")
        n = x.shape[1]
        self._follow_sequence(sequence)
        t = float(t0) + np.arange(n) / fs
        done = self._tracker.update(t, shaft_angles, shaft_speeds, x)
        self.blocks_received += 1
        self.samples_received += n
        if n:
            self.t_end = float(t[-1])
        if len(done):
            self._accumulate(done.omega_mean, done.vectors)
        return len(done)

    def _follow_sequence(self, sequence: int | None) -> None:
        if sequence is None:
            return
        sequence = int(sequence)
        if self.last_sequence is None:
            self.first_sequence = sequence
        elif sequence != self.last_sequence + 1:
            if sequence > self.last_sequence:
                self.blocks_lost += sequence - self.last_sequence - 1
            self._tracker = self._new_tracker()  # never integrate a revolution across a gap
        self.last_sequence = sequence

    def pause(self, t0: float, sample_rate: float, n: int, sequence: int | None = None) -> None:
        """A block of ``n`` samples from ``t0`` s at ``sample_rate`` Hz that the order tracking
        cannot use (no shaft-angle reference: the keyphasor is lost). It is counted as received,
        not lost; no revolution spans it (the tracker restarts), so the curve pauses."""
        fs = positive("sample_rate", sample_rate, "Hz")
        self._follow_sequence(sequence)
        self._tracker = self._new_tracker()
        self.blocks_received += 1
        self.samples_received += int(n)
        self.blocks_paused += 1
        if n:
            self.t_end = float(t0) + (int(n) - 1) / fs

    def _accumulate(self, omega: np.ndarray, vectors: np.ndarray) -> None:
        cells = np.floor(omega / self.speed_resolution).astype(np.int64)
        self._changed.update(cells.tolist())
        for cell, w, v in zip(cells.tolist(), omega, vectors):
            acc = self._cells.get(cell)
            if acc is None:
                self._cells[cell] = [1, float(w), v.copy()]
            else:
                acc[0] += 1
                acc[1] += float(w)
                acc[2] += v
        self.revolutions += int(omega.size)
        self._last_vectors = vectors[-1]
        self._last_omega = float(omega[-1])

    def latest_1x(self) -> np.ndarray | None:
        """(n_channels,) 1X amplitude, m 0-peak, of the last completed revolution (None: none yet)."""
        return None if self._last_vectors is None else np.abs(self._last_vectors[:, 0])

    def latest_revolution(self) -> tuple[float, np.ndarray] | None:
        """(mean speed rad/s, complex vectors (n_channels, orders) m 0-peak) of the last completed
        revolution (None: none yet); vectors[:, 0] is 1X, [:, 1] 2X."""
        return None if self._last_vectors is None else (self._last_omega, self._last_vectors)

    def curve(self) -> tuple[np.ndarray, tuple[ChannelCurve, ...]]:
        """(speeds rad/s ascending, per-channel curves) accumulated so far."""
        speeds, _, channels = self._points(sorted(self._cells))
        return speeds, channels

    def take_update(self) -> CurveUpdate | None:
        """The cells changed since the last call (or since reset), or None if none did."""
        if not self._changed:
            return None
        keys = sorted(self._changed)
        self._changed.clear()
        speeds, counts, channels = self._points(keys)
        update = CurveUpdate(sequence=self._updates, speed_resolution=self.speed_resolution,
                             cells=np.array(keys, dtype=np.int64), speeds=speeds, counts=counts,
                             channels=channels, revolutions=self.revolutions, t_end=self.t_end)
        self._updates += 1
        return update

    def cell_keys(self) -> list[int]:
        """Grid indices of the cells holding revolutions, ascending (cell i: [i, i + 1) * speed_resolution)."""
        return sorted(self._cells)

    def mean_speeds(self, keys: list[int]) -> np.ndarray:
        """Mean speed [rad/s] of the revolutions in each of the cells ``keys`` (as :meth:`curve`)."""
        return self._counts_and_speeds(keys)[1]

    def _counts_and_speeds(self, keys: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """(revolution counts, mean speeds rad/s) of grid cells ``keys``."""
        counts = np.array([self._cells[k][0] for k in keys], dtype=np.int64)
        return counts, np.array([self._cells[k][1] for k in keys]) / counts

    def curve_cells(self, keys: list[int]) -> tuple[np.ndarray, tuple[ChannelCurve, ...]]:
        """(speeds rad/s, per-channel curves) of the cells ``keys`` only: :meth:`curve`'s values
        there, without the cost of the whole curve."""
        speeds, _, channels = self._points(keys)
        return speeds, channels

    def _points(self, keys: list[int]) -> tuple[np.ndarray, np.ndarray, tuple[ChannelCurve, ...]]:
        """(mean speeds rad/s, revolution counts, per-channel curves) of grid cells ``keys``."""
        if not keys:
            empty = np.zeros(0)
            return (empty, np.zeros(0, dtype=np.int64),
                    tuple(ChannelCurve(n, empty, empty, empty, empty) for n in self.channel_names))
        counts, speeds = self._counts_and_speeds(keys)
        vectors = np.array([self._cells[k][2] for k in keys]) / counts[:, None, None]  # (n, C, K)
        amplitude, lag = np.abs(vectors), _lag_rad(vectors)   # every channel and order at once
        channels = tuple(
            ChannelCurve(name, amplitude[:, c, 0], lag[:, c, 0], amplitude[:, c, 1], lag[:, c, 1])
            for c, name in enumerate(self.channel_names))
        return speeds, counts, channels

    def result(self) -> RunUpResult:
        """The curve so far with its critical speeds, peaks and block counts."""
        speeds, channels = self.curve()
        return curve_result(speeds, channels, self.operating_range, self.min_prominence,
                            revolutions=self.revolutions, blocks_received=self.blocks_received,
                            blocks_lost=self.blocks_lost, samples_received=self.samples_received, t_end=self.t_end)


def curve_result(speeds: np.ndarray, channels: Sequence[ChannelCurve],
                 operating_range: tuple[float, float] | None = None, min_prominence: float = DEFAULT_MIN_PROMINENCE,
                 *, revolutions: int = 0, blocks_received: int = 0, blocks_lost: int = 0,
                 samples_received: int = 0, t_end: float | None = None) -> RunUpResult:
    """The :class:`RunUpResult` of a curve: every channel's 1X critical speeds (API 684, against
    ``operating_range`` rad/s, peaks of ``min_prominence``) and its peak; counts as given.

    ``speeds`` (n,) rad/s ascending and ``channels`` as :meth:`RunUpAnalyzer.curve` gives them;
    the analyzer's own result and a curve rebuilt elsewhere (the live node's, from its message:
    ``ersfd-rig run-up``) both come from here, so they agree when ``min_prominence`` is the node's.
    """
    speeds = np.asarray(speeds, dtype=float)
    channels = tuple(channels)
    for ch in channels:
        if ch.amplitude_1x.shape != speeds.shape:
            raise ValueError(f"channels: {ch.name} has {ch.amplitude_1x.size} points, speeds has {speeds.size}")
    criticals: list[CriticalSpeed] = []
    peaks = []
    for ch in channels:
        peak, found = channel_peak(speeds, ch.amplitude_1x, ch.phase_1x, ch.name, operating_range, min_prominence)
        criticals += found
        if peak is not None:
            peaks.append(peak)
    criticals.sort(key=lambda c: (c.speed, c.channel))
    return RunUpResult(speeds=speeds, channels=channels, critical_speeds=tuple(criticals), peaks=tuple(peaks),
                       operating_range=operating_range, revolutions=revolutions, blocks_received=blocks_received,
                       blocks_lost=blocks_lost, samples_received=samples_received, t_end=t_end)


def channel_peak(speeds: np.ndarray, amplitude: np.ndarray, phase: np.ndarray, name: str,
                 operating_range: tuple[float, float] | None = None,
                 min_prominence: float = DEFAULT_MIN_PROMINENCE) -> tuple[ChannelPeak | None, list[CriticalSpeed]]:
    """The peak rule of a 1X curve, measured or theory: (its :class:`ChannelPeak`, its critical speeds).

    ``speeds`` (n,) rad/s ascending, ``amplitude`` (n,) m 0-peak, ``phase`` (n,) rad lag. The
    critical speeds are :func:`find_critical_speeds`'s (API 684, against ``operating_range``
    rad/s; none on fewer than 3 points); the peak is the highest of them, else the largest point
    (no amplification factor), else None on an empty curve.
    """
    speeds = np.asarray(speeds, dtype=float)
    found = []
    if speeds.size >= 3:
        found = find_critical_speeds(BodeCurve(speeds, amplitude, np.degrees(phase), name), operating_range,
                                     min_prominence)
    if found:
        top = max(found, key=lambda c: c.peak_amplitude)
        return ChannelPeak(name, top.speed, top.peak_amplitude, top.amplification_factor), found
    if speeds.size:
        i = int(np.argmax(amplitude))
        return ChannelPeak(name, float(speeds[i]), float(amplitude[i]), None), found
    return None, found
