"""Tach-referenced order tracking of proximity-probe signals (the ADRE / System 1 way).

Method (docs model.md, "1X extraction"): each displacement channel x(t) is demodulated by
exp(-i k phi) using the unwrapped shaft angle phi from the keyphasor/tachometer, and the
product is averaged over whole revolutions, integrating over phi (trapezoid rule in phi with
the revolution boundaries interpolated between samples), so a varying speed does not weight
the fast or the slow part of a revolution differently:

    C_k(m) = (1/pi) * integral_{2 pi m}^{2 pi (m+1)} x(phi) exp(-i k phi) dphi      [m]

Revolution m spans phi in [2 pi m, 2 pi (m+1)); phi = 0 (mod 2 pi) is the keyphasor event.

Vector and phase convention (Bently Nevada / ADRE):
    x_k(phi) = Re(C_k exp(i k phi)) = |C_k| cos(k phi - theta_k),   C_k = |C_k| exp(-i theta_k)
``theta_k`` (``phase_lag_deg``, in [0, 360)) is the phase lag: the angle, in degrees of the
k-th order, from the keyphasor event to the next positive peak of the k-X filtered signal.
For 1X that is the shaft rotation angle from the keyphasor to the peak; the lag grows with
time after the keyphasor, i.e. on a polar plot it is measured against rotation. The 0-peak
amplitude is |C_k|, the peak-to-peak amplitude 2 |C_k| (what machinery monitors display).

Forward/backward components of a probe pair and probe-to-machine rotation: ``orbit.py``.

A block's checks, demodulation and integrals run in numba kernels (``_order_tracking_kernels``),
which repeat the numpy reference (``_NumpyOrderTracker``) operation by operation.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from ersfd_rig.physics.units import TWO_PI

from . import _order_tracking_kernels as _kernels
from ._validate import finite_array, monotonic, positive, same_length
from .curve_features import BodeCurve

_NO_SAMPLE = np.zeros(0)  # the kernel's previous sample when there is none


def _is_c_float64(a) -> bool:
    return type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous


@dataclass(frozen=True)
class OrderTrackResult:
    """Completed revolutions of an order track.

    Attributes:
        orders: the tracked orders k (1 = 1X, 2 = 2X, ...).
        channel_names: one name per displacement channel.
        revolution: (n_rev,) keyphasor count m; revolution m spans phi in [2 pi m, 2 pi (m+1)).
        t_mid: (n_rev,) time halfway between the revolution's start and end, s.
        omega_mean: (n_rev,) time-averaged shaft speed over the revolution, rad/s.
        vectors: (n_rev, n_channels, n_orders) complex amplitude C_k, m (module docstring).
        samples: (n_rev,) number of samples inside the revolution.
    """

    orders: tuple[int, ...]
    channel_names: tuple[str, ...]
    revolution: np.ndarray
    t_mid: np.ndarray
    omega_mean: np.ndarray
    vectors: np.ndarray
    samples: np.ndarray

    def __len__(self) -> int:
        return int(self.revolution.size)

    @property
    def amplitude_0pk(self) -> np.ndarray:
        """(n_rev, n_channels, n_orders) 0-peak amplitude |C_k|, m."""
        return np.abs(self.vectors)

    @property
    def amplitude_pp(self) -> np.ndarray:
        """(n_rev, n_channels, n_orders) peak-to-peak amplitude 2 |C_k|, m."""
        return 2.0 * np.abs(self.vectors)

    @property
    def phase_lag_deg(self) -> np.ndarray:
        """(n_rev, n_channels, n_orders) Bently phase lag theta_k in [0, 360), deg."""
        return phase_lag_deg(self.vectors)

    @classmethod
    def empty(cls, orders: Sequence[int], channel_names: Sequence[str]) -> "OrderTrackResult":
        return cls(
            orders=tuple(orders),
            channel_names=tuple(channel_names),
            revolution=np.zeros(0, dtype=np.int64),
            t_mid=np.zeros(0),
            omega_mean=np.zeros(0),
            vectors=np.zeros((0, len(channel_names), len(orders)), dtype=complex),
            samples=np.zeros(0, dtype=np.int64),
        )

    @classmethod
    def concatenate(cls, parts: Sequence["OrderTrackResult"]) -> "OrderTrackResult":
        """Join results of successive ``OrderTracker.update`` calls (same orders, channels)."""
        if not parts:
            raise ValueError("parts: need at least one OrderTrackResult to concatenate")
        first = parts[0]
        for p in parts[1:]:
            if p.orders != first.orders or p.channel_names != first.channel_names:
                raise ValueError("parts: all results must have the same orders and channel_names")
        return cls(
            orders=first.orders,
            channel_names=first.channel_names,
            revolution=np.concatenate([p.revolution for p in parts]),
            t_mid=np.concatenate([p.t_mid for p in parts]),
            omega_mean=np.concatenate([p.omega_mean for p in parts]),
            vectors=np.concatenate([p.vectors for p in parts]),
            samples=np.concatenate([p.samples for p in parts]),
        )

    def compensated(self, runout: np.ndarray) -> "OrderTrackResult":
        """Subtract a slow-roll runout vector (n_channels, n_orders), m, from every revolution."""
        runout = finite_array("runout", runout, ndim=2, dtype=complex)
        if runout.shape != self.vectors.shape[1:]:
            raise ValueError(
                f"runout: shape {runout.shape} must be (n_channels, n_orders) = "
                f"{self.vectors.shape[1:]}"
            )
        return replace(self, vectors=self.vectors - runout[None])

    def bode(self, channel: int | str, order: int = 1) -> BodeCurve:
        """The Bode curve (speed, 0-peak amplitude, phase lag) of one channel and order."""
        c = self._channel_index(channel)
        if order not in self.orders:
            raise ValueError(f"order: {order!r} was not tracked; tracked orders are {self.orders}")
        k = self.orders.index(order)
        return BodeCurve(
            speeds=self.omega_mean,
            amplitude=self.amplitude_0pk[:, c, k],
            phase_deg=self.phase_lag_deg[:, c, k],
            channel=f"{self.channel_names[c]} {order}X",
        )

    def to_dict(self) -> dict:
        """JSON-ready dict: vectors as amplitude_0pk (m) and phase_lag_deg lists."""
        return {
            "orders": list(self.orders),
            "channel_names": list(self.channel_names),
            "revolution": self.revolution.tolist(),
            "t_mid_s": self.t_mid.tolist(),
            "omega_mean_rad_s": self.omega_mean.tolist(),
            "amplitude_0pk_m": self.amplitude_0pk.tolist(),
            "phase_lag_deg": self.phase_lag_deg.tolist(),
            "samples": self.samples.tolist(),
        }

    def _channel_index(self, channel: int | str) -> int:
        if isinstance(channel, str):
            if channel not in self.channel_names:
                raise ValueError(f"channel: {channel!r} is not one of {self.channel_names}")
            return self.channel_names.index(channel)
        if not 0 <= int(channel) < len(self.channel_names):
            raise ValueError(
                f"channel: index {channel!r} out of range 0..{len(self.channel_names) - 1}"
            )
        return int(channel)


def phase_lag_deg(vectors: np.ndarray) -> np.ndarray:
    """Bently phase lag theta = -arg(C) in [0, 360), deg, of complex vectors C."""
    lag = np.mod(-np.angle(vectors, deg=True), 360.0)
    return np.where(lag >= 360.0, lag - 360.0, lag)  # mod can round up to exactly 360


def _revolution_integrals(y, y_b, d, seg, f, carried):
    """Trapezoid integrals of sampled ``y`` between consecutive revolution boundaries.

    y: (..., N) samples; y_b: (..., M) values at the M boundaries; d: (N-1,) widths of the
    sample intervals in the integration variable; seg: (M,) interval holding each boundary;
    f: (M,) fraction of that interval before the boundary; carried: (...) integral of the
    still open piece before the first boundary. Returns (..., M+1): the M pieces closed by
    each boundary, then the open piece after the last boundary.
    """
    pieces = 0.5 * (y[..., :-1] + y[..., 1:]) * d
    cum = np.zeros(y.shape, dtype=pieces.dtype)
    np.cumsum(pieces, axis=-1, out=cum[..., 1:])
    width = d[seg]
    before = 0.5 * (y[..., seg] + y_b) * (f * width)  # sample seg -> boundary
    after = 0.5 * (y_b + y[..., seg + 1]) * ((1.0 - f) * width)  # boundary -> sample seg+1
    carried = np.asarray(carried, dtype=pieces.dtype)
    head = np.concatenate((carried[..., None], after), axis=-1)
    tail = np.concatenate((before, np.zeros_like(carried)[..., None]), axis=-1)
    first = np.concatenate(([0], seg + 1))
    last = np.concatenate((seg, [y.shape[-1] - 1]))
    return head + cum[..., last] - cum[..., first] + tail


class OrderTracker:
    """Streaming order tracker: feed blocks of any length, get the revolutions they complete.

    A revolution may span any number of blocks; the open revolution's partial integrals and
    the last sample are kept between calls. Feeding the whole record at once
    (``track_orders``) gives the same revolutions to rounding error.
    """

    def __init__(
        self,
        n_channels: int,
        orders: Sequence[int] = (1, 2),
        channel_names: Sequence[str] | None = None,
    ):
        if int(n_channels) != n_channels or n_channels < 1:
            raise ValueError(f"n_channels: must be an integer >= 1, got {n_channels!r}")
        self.n_channels = int(n_channels)
        orders = tuple(orders)
        if not orders or any(int(k) != k or k < 1 for k in orders) or len(set(orders)) != len(orders):
            raise ValueError(f"orders: must be distinct integers >= 1, got {orders!r}")
        self.orders = tuple(int(k) for k in orders)
        if channel_names is None:
            channel_names = [f"ch{i}" for i in range(self.n_channels)]
        if len(channel_names) != self.n_channels:
            raise ValueError(
                f"channel_names: {len(channel_names)} names for {self.n_channels} channels"
            )
        self.channel_names = tuple(str(n) for n in channel_names)
        self._k = np.asarray(self.orders, dtype=float)
        self._last = None  # (t, phi, omega, x(n_channels,)) of the last sample seen
        self._next_m = 0  # index of the next boundary to find: 2 pi next_m > last phi
        self._open = None  # index m of the open revolution, or None before the first boundary
        self._acc_x = np.zeros((self.n_channels, len(self.orders)), dtype=complex)
        self._acc_w = 0.0
        self._acc_n = 0
        self._t_open = 0.0

    def update(self, t, phi, omega, channels) -> OrderTrackResult:
        """Process one block and return the revolutions it completes.

        Args:
            t: (n,) sample times, s, strictly increasing (also across blocks).
            phi: (n,) unwrapped shaft angle from the keyphasor, rad, non-decreasing.
            omega: (n,) shaft speed, rad/s.
            channels: (n_channels, n) displacements, m.
        """
        t, phi, omega, x = self._checked(t, phi, omega, channels)
        if t.size == 0:
            return OrderTrackResult.empty(self.orders, self.channel_names)
        last = self._last
        if last is None:
            self._start(phi[0], t[0])
        else:
            lt, lphi, _, _ = last
            if not t[0] > lt:
                raise ValueError(f"t: block starts at {t[0]!r} s, not after the last sample {lt!r} s")
            if phi[0] < lphi:
                raise ValueError(
                    f"phi: block starts at {phi[0]!r} rad, behind the last sample {lphi!r} rad"
                )
        self._last = (t[-1], phi[-1], omega[-1], x[:, -1].copy())
        if last is None and t.size < 2:
            return OrderTrackResult.empty(self.orders, self.channel_names)
        return self._step(t, phi, omega, x, last)

    def _checked(self, t, phi, omega, channels):
        """The block as C-contiguous float64 arrays (t, phi, omega, x); raises as :meth:`_checked_fully`.

        A block that is already such arrays of matching shapes has its values checked by a kernel;
        anything else, or a block that fails, goes through the full checks.
        """
        if (_is_c_float64(t) and _is_c_float64(phi) and _is_c_float64(omega) and _is_c_float64(channels)
                and t.ndim == phi.ndim == omega.ndim == 1 and phi.size == omega.size == t.size
                and channels.shape == (self.n_channels, t.size)
                and _kernels.block_is_valid(t, phi, omega, channels)):
            return t, phi, omega, channels
        return tuple(np.ascontiguousarray(a) for a in self._checked_fully(t, phi, omega, channels))

    def _checked_fully(self, t, phi, omega, channels):
        """Every check of the block's arguments, raising ValueError naming the argument."""
        t = finite_array("t", t, ndim=1)
        phi = finite_array("phi", phi, ndim=1)
        omega = finite_array("omega", omega, ndim=1)
        x = finite_array("channels", channels, ndim=2)
        if x.shape[0] != self.n_channels:
            raise ValueError(
                f"channels: has {x.shape[0]} rows, the tracker was built for {self.n_channels}"
            )
        same_length("t", t.size, phi=phi, omega=omega, channels=x)
        monotonic("t", t, strict=True)
        monotonic("phi", phi, strict=False)
        return t, phi, omega, x

    def _step(self, t, phi, omega, x, last) -> OrderTrackResult:
        """The revolutions a block from :meth:`_checked` completes (``last``: the sample before it, or None)."""
        joined = last is not None
        lt, lphi, lw, lx = last if joined else (0.0, 0.0, 0.0, _NO_SAMPLE)
        (ok, revolution, t_mid, omega_mean, vectors, samples, acc_x, acc_w, acc_n, closed,
         t_closed) = _kernels.track_block(t, phi, omega, x, lt, lphi, lw, lx, joined, self._k, self._next_m,
                                          self._open is not None, self._t_open, self._acc_x, self._acc_w,
                                          self._acc_n)
        if not ok:
            return self._numpy_step(t, phi, omega, x, last)   # raises the error with its message
        self._acc_x, self._acc_w, self._acc_n = acc_x, acc_w, acc_n
        if closed >= self._next_m:
            self._open, self._t_open, self._next_m = closed, t_closed, closed + 1
        return OrderTrackResult(self.orders, self.channel_names, revolution, t_mid, omega_mean, vectors, samples)

    def _numpy_step(self, t, phi, omega, x, last) -> OrderTrackResult:
        """:meth:`_step` in numpy: the reference the kernel follows operation by operation."""
        off = 0
        if last is not None:
            lt, lphi, lw, lx = last
            t = np.concatenate(([lt], t))
            phi = np.concatenate(([lphi], phi))
            omega = np.concatenate(([lw], omega))
            x = np.concatenate((lx[:, None], x), axis=1)
            off = 1
        return self._process(t, phi, omega, x, off)

    def _start(self, phi0: float, t0: float) -> None:
        m = int(np.ceil(phi0 / TWO_PI))
        while TWO_PI * (m - 1) >= phi0:
            m -= 1
        while TWO_PI * m < phi0:
            m += 1
        if TWO_PI * m == phi0:  # the record starts exactly on a keyphasor event
            self._open, self._t_open, self._next_m = m, t0, m + 1
        else:
            self._next_m = m

    def _last_boundary(self, phi_end: float) -> int:
        m = int(np.floor(phi_end / TWO_PI))
        while TWO_PI * (m + 1) <= phi_end:
            m += 1
        while TWO_PI * m > phi_end:
            m -= 1
        return m

    def _process(self, t, phi, omega, x, off) -> OrderTrackResult:
        m_hi = self._last_boundary(phi[-1])
        ms = np.arange(self._next_m, m_hi + 1)
        b = TWO_PI * ms
        r = np.searchsorted(phi, b, side="left")  # phi[r-1] < b <= phi[r]
        seg = r - 1
        same = seg[1:] == seg[:-1]
        if same.any():
            j = int(np.argmax(same))
            raise ValueError(
                f"phi: advances past two keyphasor events ({b[j]:.6g} and {b[j + 1]:.6g} rad) "
                f"between two samples (t = {t[seg[j]]!r} s); sample faster than the shaft turns"
            )
        dphi = phi[1:] - phi[:-1]
        dt = t[1:] - t[:-1]
        f = (b - phi[seg]) / dphi[seg]
        t_b = t[seg] + f * dt[seg]

        k = self._k[:, None]
        demod = np.exp(-1j * k * phi[None, :])  # (K, N)
        x_b = x[:, seg] + f * (x[:, seg + 1] - x[:, seg])  # (C, M)
        demod_b = np.exp(-1j * k * b[None, :])  # (K, M)
        int_x = _revolution_integrals(
            x[:, None, :] * demod[None], x_b[:, None, :] * demod_b[None], dphi, seg, f, self._acc_x
        )  # (C, K, M+1)
        w_b = omega[seg] + f * (omega[seg + 1] - omega[seg])
        int_w = _revolution_integrals(omega, w_b, dt, seg, f, self._acc_w)  # (M+1,)
        edges = np.concatenate(([off], r, [t.size]))
        counts = edges[1:] - edges[:-1]
        counts[0] += self._acc_n

        t_start = np.concatenate(([self._t_open], t_b[:-1]))
        keep = slice(0 if self._open is not None else 1, ms.size)
        result = OrderTrackResult(
            orders=self.orders,
            channel_names=self.channel_names,
            revolution=(ms - 1)[keep].astype(np.int64),
            t_mid=(0.5 * (t_start + t_b))[keep],
            omega_mean=(int_w[:-1] / (t_b - t_start))[keep],
            vectors=(int_x[..., :-1] / np.pi).transpose(2, 0, 1)[keep],
            samples=counts[:-1][keep].astype(np.int64),
        )
        self._acc_x = int_x[..., -1]
        self._acc_w = float(int_w[-1])
        self._acc_n = int(counts[-1])
        if ms.size:
            self._open, self._t_open, self._next_m = int(ms[-1]), float(t_b[-1]), int(ms[-1]) + 1
        return result


class _NumpyOrderTracker(OrderTracker):
    """An :class:`OrderTracker` computed in numpy alone: the reference its kernels follow (tests and
    ``bench/bench_analysis.py`` compare against it). Same state, checks and error messages."""

    _checked = OrderTracker._checked_fully
    _step = OrderTracker._numpy_step


def compile_kernels() -> None:
    """Compile (or load from numba's cache) the order-tracking kernels now, on a tiny record.

    They compile on first use otherwise (seconds on a fresh machine, far less from numba's cache:
    README, Benchmarks). The analysis node calls this before it subscribes, so its first probe
    blocks do not queue behind the compiler.
    """
    t = np.arange(64) / 1000.0
    tracker = OrderTracker(1)
    tracker.update(t, 100.0 * t, np.full(t.size, 100.0), np.zeros((1, t.size)))
    tracker.update(t + 0.064, 100.0 * (t + 0.064), np.full(t.size, 100.0), np.zeros((1, t.size)))


def track_orders(
    t, phi, omega, channels, orders: Sequence[int] = (1, 2), channel_names: Sequence[str] | None = None
) -> OrderTrackResult:
    """Batch order tracking of a whole record (arguments as ``OrderTracker.update``)."""
    channels = finite_array("channels", channels, ndim=2)
    tracker = OrderTracker(channels.shape[0], orders=orders, channel_names=channel_names)
    return tracker.update(t, phi, omega, channels)


def slow_roll_runout(result: OrderTrackResult, slow_roll_speed: float, tolerance: float = 0.1) -> np.ndarray:
    """Slow-roll runout vectors (n_channels, n_orders), m, complex.

    The mean of the tracked vectors over the revolutions whose mean speed lies within
    ``tolerance`` (relative) of ``slow_roll_speed`` (rad/s): at slow roll the dynamic response
    is negligible and what the probes see is mechanical/electrical runout. Subtract it with
    ``result.compensated(runout)``, as field practice does for the 1X (and nX) vectors.
    """
    speed = positive("slow_roll_speed", slow_roll_speed, "rad/s")
    tol = positive("tolerance", tolerance)
    sel = np.abs(result.omega_mean - speed) <= tol * speed
    if not sel.any():
        span = (
            f"{result.omega_mean.min():.6g}..{result.omega_mean.max():.6g} rad/s"
            if len(result) else "no revolutions"
        )
        raise ValueError(
            f"slow_roll_speed: no revolution within {100 * tol:g} % of {speed:.6g} rad/s "
            f"(tracked speeds: {span})"
        )
    return result.vectors[sel].mean(axis=0)
