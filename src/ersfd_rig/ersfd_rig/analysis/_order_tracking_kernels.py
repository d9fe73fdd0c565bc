"""numba kernels of :class:`ersfd_rig.analysis.order_tracking.OrderTracker`: one block's input check
and its demodulation and revolution integrals.

:func:`track_block` does the floating-point operations of the numpy reference
(``OrderTracker._numpy_step`` with ``_revolution_integrals``) one by one in the same order, so both
give the same numbers bit for bit where numba and numpy call the same libm ``sin``/``cos``. Where
numpy multiplies a complex array by a real one it casts the real one to complex (imaginary part 0)
and does a full complex product; :func:`_times_real` and :func:`_real_times` do the same, so even
the signs of zeros agree. Division by pi is numpy's complex division (Smith's method) by pi + 0i.

Layouts: a block is ``t, phi, omega`` (n,) and ``x`` (n_channels, n), C-contiguous float64; the
tracker's previous sample ``last_*`` precedes it when ``joined``; ``acc_x`` (n_channels, n_orders)
complex, ``acc_w`` (rad) and ``acc_n`` are the open revolution's integrals and sample count.
"""
from __future__ import annotations

import math

import numpy as np

from ersfd_rig.physics.kernel_cache import kernel
from ersfd_rig.physics.units import TWO_PI

INV_PI = 1.0 / (np.pi + 0.0 * (0.0 / np.pi))   # numpy's scale factor for a complex division by pi + 0i


@kernel(error_model="numpy")
def block_is_valid(t, phi, omega, x):
    """True if every value is finite, ``t`` strictly increasing and ``phi`` non-decreasing (the
    value checks of ``OrderTracker.update``; the shapes are checked by the caller)."""
    n = t.size
    for j in range(n):
        if not (math.isfinite(t[j]) and math.isfinite(phi[j]) and math.isfinite(omega[j])):
            return False
    for c in range(x.shape[0]):
        for j in range(n):
            if not math.isfinite(x[c, j]):
                return False
    for j in range(n - 1):
        if not t[j + 1] - t[j] > 0.0 or phi[j + 1] - phi[j] < 0.0:
            return False
    return True


@kernel(error_model="numpy")
def _times_real(re, im, r):
    """(re + i im) * (r + 0i), as numpy's complex product computes it."""
    return re * r - im * 0.0, re * 0.0 + im * r


@kernel(error_model="numpy")
def _real_times(r, re, im):
    """(r + 0i) * (re + i im), as numpy's complex product computes it."""
    return r * re - 0.0 * im, r * im + 0.0 * re


@kernel(error_model="numpy")
def last_boundary(phi_end):
    """Index m of the last keyphasor event 2 pi m at or before ``phi_end`` (rad)."""
    m = int(math.floor(phi_end / TWO_PI))
    while TWO_PI * (m + 1) <= phi_end:
        m += 1
    while TWO_PI * m > phi_end:
        m -= 1
    return m


@kernel(error_model="numpy")
def _joined(block, last, joined):
    """The block's rows (samples along the last axis) with the previous sample in front if ``joined``."""
    off = 1 if joined else 0
    rows, n = block.shape
    out = np.empty((rows, n + off))
    for i in range(rows):
        if joined:
            out[i, 0] = last[i]
        for j in range(n):
            out[i, off + j] = block[i, j]
    return out


@kernel(error_model="numpy")
def _joined_1d(block, last, joined):
    """``block`` (n,) with ``last`` in front if ``joined``."""
    off = 1 if joined else 0
    out = np.empty(block.size + off)
    if joined:
        out[0] = last
    for j in range(block.size):
        out[off + j] = block[j]
    return out


@kernel(error_model="numpy")
def _integrals(cum, seg, before, after, carried, out):
    """Trapezoid integrals between consecutive boundaries from the cumulative sum ``cum`` (N,)
    of the sample pieces: ``out`` (M+1,) gets the M pieces closed by the boundaries in sample
    intervals ``seg`` (M,), then the open piece; ``before``/``after`` (M,): the partial pieces
    from the sample before each boundary to it and from it to the sample after; ``carried``: the
    open piece before the block. As ``head + cum[last] - cum[first] + tail`` of the reference."""
    m = seg.size
    last_sample = cum.size - 1
    for i in range(m + 1):
        head = carried if i == 0 else after[i - 1]
        last = seg[i] if i < m else last_sample
        first = 0 if i == 0 else seg[i - 1] + 1
        tail = before[i] if i < m else 0.0
        out[i] = head + cum[last] - cum[first] + tail


@kernel(error_model="numpy")
def _cumulative(pieces, cum):
    """cum[0] = 0, cum[j + 1] = pieces[0] + ... + pieces[j] (summed in order, as numpy's cumsum)."""
    cum[0] = 0.0
    if pieces.size:
        cum[1] = pieces[0]
    for j in range(1, pieces.size):
        cum[j + 1] = cum[j] + pieces[j]


@kernel(error_model="numpy")
def track_block(t, phi, omega, x, last_t, last_phi, last_w, last_x, joined, orders, next_m, is_open,
                t_open, acc_x, acc_w, acc_n):
    """Integrate one block (module docstring for the layouts); ``next_m``: index of the next
    keyphasor event to find; ``is_open``: a revolution is open (its start ``t_open``, s, known).

    Returns (ok, revolution, t_mid, omega_mean, vectors, samples, acc_x, acc_w, acc_n, closed,
    t_closed): the revolutions completed (as ``OrderTrackResult``), the open revolution's new
    integrals and sample count, the index of the last keyphasor event passed (next_m - 1: none)
    and its time, s (t_open if none). ``ok`` is False, and the rest not to be used, if the shaft
    passed two events between two samples.
    """
    n_ch = x.shape[0]
    n_ord = orders.size
    T, P, W = _joined_1d(t, last_t, joined), _joined_1d(phi, last_phi, joined), _joined_1d(omega, last_w, joined)
    X = _joined(x, last_x, joined)
    n = T.size
    off = 1 if joined else 0

    # keyphasor events 2 pi m, m = next_m .. m_hi, each in sample interval seg (P[seg] < b <= P[seg + 1])
    m_hi = last_boundary(P[n - 1])
    n_b = max(m_hi - next_m + 1, 0)
    b = np.empty(n_b)
    seg = np.empty(n_b, dtype=np.int64)
    f = np.empty(n_b)
    r = 0
    ok = True
    for i in range(n_b):
        b[i] = TWO_PI * float(next_m + i)
        while P[r] < b[i]:
            r += 1
        seg[i] = r - 1
        if i > 0 and seg[i] == seg[i - 1]:   # two events in one sample interval: the caller raises
            ok = False
            break
        s = seg[i]
        f[i] = (b[i] - P[s]) / (P[s + 1] - P[s])
    if not ok:   # go on without events; the caller uses nothing but ok
        n_b = 0
        b, seg, f = b[:0], seg[:0], f[:0]

    # shaft speed: the time integral of omega per revolution
    t_b = np.empty(n_b)
    before = np.empty(n_b)
    after = np.empty(n_b)
    for i in range(n_b):
        s = seg[i]
        width = T[s + 1] - T[s]
        t_b[i] = T[s] + f[i] * width
        w_b = W[s] + f[i] * (W[s + 1] - W[s])
        before[i] = 0.5 * (W[s] + w_b) * (f[i] * width)
        after[i] = 0.5 * (w_b + W[s + 1]) * ((1.0 - f[i]) * width)
    pieces = np.empty(n - 1)
    for j in range(n - 1):
        pieces[j] = 0.5 * (W[j] + W[j + 1]) * (T[j + 1] - T[j])
    cum = np.empty(n)
    _cumulative(pieces, cum)
    int_w = np.empty(n_b + 1)
    _integrals(cum, seg, before, after, acc_w, int_w)

    # displacements demodulated by exp(-i k phi): the phi integral per revolution
    cos_s = np.empty((n_ord, n))
    sin_s = np.empty((n_ord, n))
    cos_b = np.empty((n_ord, n_b))
    sin_b = np.empty((n_ord, n_b))
    for k in range(n_ord):
        for j in range(n):
            a = -(orders[k] * P[j])
            cos_s[k, j], sin_s[k, j] = math.cos(a), math.sin(a)
        for i in range(n_b):
            a = -(orders[k] * b[i])
            cos_b[k, i], sin_b[k, i] = math.cos(a), math.sin(a)
    dphi = np.empty(n - 1)
    for j in range(n - 1):
        dphi[j] = P[j + 1] - P[j]
    cum_re, cum_im = np.empty(n), np.empty(n)
    bef_re, bef_im, aft_re, aft_im = np.empty(n_b), np.empty(n_b), np.empty(n_b), np.empty(n_b)
    int_re, int_im = np.empty(n_b + 1), np.empty(n_b + 1)
    int_x = np.empty((n_ch, n_ord, n_b + 1), dtype=np.complex128)
    for c in range(n_ch):
        for k in range(n_ord):
            # cumulative trapezoid pieces 0.5 (y[j] + y[j + 1]) dphi[j] of y = x exp(-i k phi)
            cum_re[0] = cum_im[0] = 0.0
            a_re, a_im = _real_times(X[c, 0], cos_s[k, 0], sin_s[k, 0])
            for j in range(n - 1):
                b_re, b_im = _real_times(X[c, j + 1], cos_s[k, j + 1], sin_s[k, j + 1])
                h_re, h_im = _real_times(0.5, a_re + b_re, a_im + b_im)
                p_re, p_im = _times_real(h_re, h_im, dphi[j])
                if j == 0:
                    cum_re[1], cum_im[1] = p_re, p_im
                else:
                    cum_re[j + 1], cum_im[j + 1] = cum_re[j] + p_re, cum_im[j] + p_im
                a_re, a_im = b_re, b_im
            for i in range(n_b):
                s = seg[i]
                width = dphi[s]
                x_b = X[c, s] + f[i] * (X[c, s + 1] - X[c, s])
                yb_re, yb_im = _real_times(x_b, cos_b[k, i], sin_b[k, i])
                ys_re, ys_im = _real_times(X[c, s], cos_s[k, s], sin_s[k, s])
                h_re, h_im = _real_times(0.5, ys_re + yb_re, ys_im + yb_im)
                bef_re[i], bef_im[i] = _times_real(h_re, h_im, f[i] * width)
                ys_re, ys_im = _real_times(X[c, s + 1], cos_s[k, s + 1], sin_s[k, s + 1])
                h_re, h_im = _real_times(0.5, yb_re + ys_re, yb_im + ys_im)
                aft_re[i], aft_im[i] = _times_real(h_re, h_im, (1.0 - f[i]) * width)
            _integrals(cum_re, seg, bef_re, aft_re, acc_x[c, k].real, int_re)
            _integrals(cum_im, seg, bef_im, aft_im, acc_x[c, k].imag, int_im)
            for i in range(n_b + 1):
                int_x[c, k, i] = complex(int_re[i], int_im[i])

    # the completed revolutions; the first closes a partial one unless a revolution was open
    first = 0 if is_open else min(1, n_b)
    n_rev = n_b - first
    revolution = np.empty(n_rev, dtype=np.int64)
    t_mid = np.empty(n_rev)
    omega_mean = np.empty(n_rev)
    vectors = np.empty((n_rev, n_ch, n_ord), dtype=np.complex128)
    samples = np.empty(n_rev, dtype=np.int64)
    count = off
    for i in range(n_b + 1):
        end = seg[i] + 1 if i < n_b else n
        count_i = end - count + (acc_n if i == 0 else 0)
        count = end
        if i == n_b:
            acc_n = count_i
            break
        if i < first:
            continue
        o = i - first
        t_start = t_open if i == 0 else t_b[i - 1]
        revolution[o] = next_m + i - 1
        t_mid[o] = 0.5 * (t_start + t_b[i])
        omega_mean[o] = int_w[i] / (t_b[i] - t_start)
        samples[o] = count_i
        for c in range(n_ch):
            for k in range(n_ord):
                v = int_x[c, k, i]
                vectors[o, c, k] = complex((v.real + v.imag * 0.0) * INV_PI, (v.imag - v.real * 0.0) * INV_PI)
    acc = np.empty((n_ch, n_ord), dtype=np.complex128)
    for c in range(n_ch):
        for k in range(n_ord):
            acc[c, k] = int_x[c, k, n_b]
    t_closed = t_b[n_b - 1] if n_b else t_open
    return ok, revolution, t_mid, omega_mean, vectors, samples, acc, int_w[n_b], acc_n, next_m + n_b - 1, t_closed
