"""numba kernels of :mod:`ersfd_rig.physics.integrator`: the rig's right-hand side and a
Dormand-Prince 5(4) stepper with Shampine's dense output, error control and a stiffness cap.

Layouts (float64 vectors, one row per rig):

- state ``y``: ``[q, q']`` (8) and, for the dynamic ring, its centre (x_r, y_r) (10: ``RP_NSTATE``,
  the Runge-Kutta states); a ring with mass also carries its velocity and the time of it
  (``Y_WX, Y_WY, Y_TW``: not integrated, set after each accepted step, :mod:`ring`); arrays are
  ``N_ALLOC`` long, the rest unused; the right-hand side writes the ring's velocity at the
  evaluation to ``dy[Y_WX], dy[Y_WY]`` (a ring with mass only);
- rig vector ``rp`` (``RP_*``): M^-1, K (linear supports), C, G (4x4 each, row major), l2,
  z_i, k_i, c_i, delta, phase (the static unbalance |U_s|, arg U_s), support model,
  damper-station effective mass, three bearing rows, the state length and the couple unbalance
  |U_c|, arg U_c (:mod:`ersfd_rig.physics.unbalance`); the film vector ``fp`` (:attr:`ersfd_rig.physics.oil_film.FilmModel.vector`) is a
  separate argument (slicing it out of rp on every call costs more than the film itself).
- speed profile ``pr`` (``PR_*``): anchor time t_a [s], speed w_a [rad/s], angle phi_a [rad],
  signed acceleration [rad/s^2], time the target is reached t_r [s] (inf: never), target
  [rad/s]. Segment 0 ramps (before t_r), segment 1 holds the target.
- stepper state ``st`` (``ST_*``): t, proposed step h, segment, start time / size / segment of
  the last accepted step, whether it is stored, accepted and rejected step counts.
"""
from __future__ import annotations

import math

import numpy as np
from numba import prange

from ersfd_rig.physics.kernel_cache import kernel
from ersfd_rig.physics.oil_film import FP_C_S, FP_MODE, FP_RING_MASS, FP_VD, MODE_DYNAMIC, film_xy
from ersfd_rig.physics.ring import ring_xy
from ersfd_rig.physics.rolling_bearing import BP_CAGE, BP_SIZE, support_force

N_STATE = 8        # the rotor's [q, q']
N_MAX = 10         # with the dynamic ring's centre (x_r, y_r)
Y_WX, Y_WY, Y_TW = 10, 11, 12   # a ring with mass: its velocity [m/s] carried from time t_n [s] (NaN: none yet)
N_ALLOC = 13       # state arrays' length: the integrated states and the carried ring velocity
RP_MINV, RP_K, RP_C, RP_G = 0, 16, 32, 48
RP_L2 = 64
RP_Z = 65          # 3 support positions z_i [m]
RP_KS = 68         # 3 support stiffnesses k_i [N/m]
RP_CS = 71         # 3 support dampings c_i [N s/m]
RP_DELTA, RP_PHASE, RP_SUPMODEL, RP_MEFF = 74, 75, 76, 77
RP_BEAR = 78
RP_NSTATE = RP_BEAR + 3 * BP_SIZE   # state length: N_STATE, or N_MAX with the dynamic ring
RP_COUPLE, RP_COUPLE_PHASE = RP_NSTATE + 1, RP_NSTATE + 2   # couple unbalance |U_c| [kg m^2], arg [rad]
RP_SIZE = RP_NSTATE + 3
SUP_LINEAR, SUP_ROLLING = 0, 1

OF_FX, OF_FY, OF_FR, OF_FT, OF_EPS, OF_E, OF_WHIRL, OF_RUB, OF_XD, OF_YD, OF_VD = range(11)
OF_SIZE = 11       # film columns of a sample
WHIRL_E2_MIN = 1e-30  # m^2: below e = 1e-15 m the whirl rate is reported as 0 (no direction)

PR_TA, PR_WA, PR_PHIA, PR_ACC, PR_TR, PR_TARGET = range(6)
PR_SIZE = 6

ST_T, ST_H, ST_SEG, ST_TOLD, ST_HOLD, ST_SEGOLD, ST_HAVEOLD, ST_NACC, ST_NREJ = range(9)
ST_SIZE = 9

OK, NONFINITE, UNDERFLOW, RUNAWAY, TOO_MANY_STEPS, BAD_SAMPLE = 0, 1, 2, 3, 4, 5
RUNAWAY_PLAY = 50.0   # divergence: damper eccentricity beyond this many squeezed clearances c_s
STABILITY = 2.5       # step cap: h <= STABILITY / (d_r/m + sqrt(k_r/m)) (DP5 real-axis limit ~3.3)
H_MIN_REL = 1e-13

# Dormand-Prince 5(4) tableau with Shampine's dense output (as in scipy's RK45)
_C2, _C3, _C4, _C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])


@kernel(error_model="numpy")
def profile(pr, t, seg):
    """(omega [rad/s], alpha [rad/s^2], phi [rad]) at time t [s] in segment seg (0 ramp, 1 hold)."""
    if seg == 0:
        tau = t - pr[PR_TA]
        acc = pr[PR_ACC]
        return pr[PR_WA] + acc * tau, acc, pr[PR_PHIA] + pr[PR_WA] * tau + 0.5 * acc * tau * tau
    tr = pr[PR_TR] - pr[PR_TA]
    phir = pr[PR_PHIA] + pr[PR_WA] * tr + 0.5 * pr[PR_ACC] * tr * tr
    return pr[PR_TARGET], 0.0, phir + pr[PR_TARGET] * (t - pr[PR_TR])


@kernel(error_model="numpy")
def _rolling(rp, i, phi, ux, uy, vx, vy):
    """Rolling-element support i's reaction (fx, fy) [N] at station motion u [m], v [m/s]."""
    b = rp[RP_BEAR + i * BP_SIZE: RP_BEAR + (i + 1) * BP_SIZE]
    fx, fy, wx, wy, it = support_force(b, b[BP_CAGE] * phi, ux, uy, vx, vy)
    return fx, fy


@kernel(error_model="numpy")
def _row(rp, r, w, y, linear):
    """Row r of (C + omega G) q' (+ K q for linear supports)."""
    s = 0.0
    for c in range(4):
        s += (rp[RP_C + 4 * r + c] + w * rp[RP_G + 4 * r + c]) * y[4 + c]
        if linear:
            s += rp[RP_K + 4 * r + c] * y[c]
    return s


# inlined at numba IR level: with v_d in its return LLVM does not inline it into rhs by itself,
# and every right-hand side call pays the call (bench_integrator.py --ring measures the kernel)
@kernel(error_model="numpy", inline="always")
def damper(rp, fp, t, y):
    """The damper at state y, time t [s]: (fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub, wx, wy, v_d).

    The film of :func:`oil_film.film_xy`, or with the dynamic ring :func:`ring.ring_xy` (then
    (wx, wy) [m/s] is the ring's velocity, and d_r carries the ring's relaxation rate as
    ``d_r + m_d rate``, so the step cap sees both; a ring with mass steps its carried velocity
    to t). v_d [m/s]: the inner film's seepage velocity, positive outflow (the given
    ``FP_VD``, or the holes' flow of :mod:`seepage` with ``damper.seepage = holes``)."""
    l2 = rp[RP_L2]
    xd, yd, vxd, vyd = y[0] + l2 * y[3], y[1] - l2 * y[2], y[4] + l2 * y[7], y[5] - l2 * y[6]
    if fp[FP_MODE] == MODE_DYNAMIC:
        if fp[FP_RING_MASS] > 0.0:
            wxn, wyn, dt = y[Y_WX], y[Y_WY], t - y[Y_TW]
        else:
            wxn, wyn, dt = 0.0, 0.0, math.nan
        fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub, wx, wy, rate, vd = ring_xy(
            fp, xd, yd, vxd, vyd, y[8], y[9], wxn, wyn, dt)
        return fx, fy, fr, ft, eps, state, contact, d_r + rp[RP_MEFF] * rate, k_r, rub, wx, wy, vd
    fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub = film_xy(fp, xd, yd, vxd, vyd)
    return fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub, 0.0, 0.0, fp[FP_VD]


@kernel(error_model="numpy")
def rhs(rp, fp, pr, seg, t, y, dy):
    """dy/dt of the rig's state y = [q, q'] (+ the ring's centre) at time t [s]; returns the
    damper's (d_r, k_r).

    ``M q'' + (C + omega G) q' + K q + T_d^T F_film (+ bearings) = f_unbalance`` (eq. 15, model.md).
    """
    w, acc, phi = profile(pr, t, seg)
    a = phi + rp[RP_PHASE]
    dl = rp[RP_DELTA]
    linear = rp[RP_SUPMODEL] == SUP_LINEAR
    g0 = dl * (w * w * math.cos(a) + acc * math.sin(a)) - _row(rp, 0, w, y, linear)
    g1 = dl * (w * w * math.sin(a) - acc * math.cos(a)) - _row(rp, 1, w, y, linear)
    g2 = -_row(rp, 2, w, y, linear)
    g3 = -_row(rp, 3, w, y, linear)
    uc = rp[RP_COUPLE]
    if uc != 0.0:   # the plane masses' moments: M_thx = -C_y, M_thy = C_x
        b = phi + rp[RP_COUPLE_PHASE]
        g2 -= uc * (w * w * math.sin(b) - acc * math.cos(b))
        g3 += uc * (w * w * math.cos(b) + acc * math.sin(b))
    if not linear:
        for i in range(3):
            z = rp[RP_Z + i]
            fx, fy = _rolling(rp, i, phi, y[0] + z * y[3], y[1] - z * y[2], y[4] + z * y[7], y[5] - z * y[6])
            g0 -= fx
            g1 -= fy
            g2 += z * fy
            g3 -= z * fx
    l2 = rp[RP_L2]
    fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub, wx, wy, _ = damper(rp, fp, t, y)
    if rp[RP_NSTATE] > N_STATE:
        dy[8], dy[9] = wx, wy
        if fp[FP_RING_MASS] > 0.0:
            dy[Y_WX], dy[Y_WY] = wx, wy
    g0 -= fx
    g1 -= fy
    g2 += l2 * fy
    g3 -= l2 * fx
    for r in range(4):
        dy[r] = y[4 + r]
        dy[4 + r] = (rp[RP_MINV + 4 * r] * g0 + rp[RP_MINV + 4 * r + 1] * g1
                     + rp[RP_MINV + 4 * r + 2] * g2 + rp[RP_MINV + 4 * r + 3] * g3)
    return d_r, k_r


@kernel(error_model="numpy")
def _step(rp, fp, pr, seg, t, y, f, h, K, ynew):
    """One DP5 step of size h from (t, y) with f = y'(t): fills the stages K (7, 8) and ynew;
    returns the film's (d_r, k_r) at the new point (from the FSAL stage)."""
    n = int(rp[RP_NSTATE])
    tmp = np.empty(N_ALLOC)
    if fp[FP_RING_MASS] > 0.0:   # the carried ring velocity is the step's start value in every stage
        for i in range(N_MAX, N_ALLOC):
            tmp[i] = ynew[i] = y[i]
    for i in range(n):
        K[0, i] = f[i]
        tmp[i] = y[i] + h * _A21 * f[i]
    rhs(rp, fp, pr, seg, t + _C2 * h, tmp, K[1])
    for i in range(n):
        tmp[i] = y[i] + h * (_A31 * K[0, i] + _A32 * K[1, i])
    rhs(rp, fp, pr, seg, t + _C3 * h, tmp, K[2])
    for i in range(n):
        tmp[i] = y[i] + h * (_A41 * K[0, i] + _A42 * K[1, i] + _A43 * K[2, i])
    rhs(rp, fp, pr, seg, t + _C4 * h, tmp, K[3])
    for i in range(n):
        tmp[i] = y[i] + h * (_A51 * K[0, i] + _A52 * K[1, i] + _A53 * K[2, i] + _A54 * K[3, i])
    rhs(rp, fp, pr, seg, t + _C5 * h, tmp, K[4])
    for i in range(n):
        tmp[i] = y[i] + h * (_A61 * K[0, i] + _A62 * K[1, i] + _A63 * K[2, i] + _A64 * K[3, i]
                             + _A65 * K[4, i])
    rhs(rp, fp, pr, seg, t + h, tmp, K[5])
    for i in range(n):
        ynew[i] = y[i] + h * (_B1 * K[0, i] + _B3 * K[2, i] + _B4 * K[3, i] + _B5 * K[4, i]
                              + _B6 * K[5, i])
    return rhs(rp, fp, pr, seg, t + h, ynew, K[6])


@kernel(error_model="numpy")
def _error(K, y, ynew, h, rtol, atol, n):
    s = 0.0
    for i in range(n):
        e = 0.0
        for j in range(7):
            e += _E[j] * K[j, i]
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        s += (h * e / sc) ** 2
    return math.sqrt(s / n)


@kernel(error_model="numpy")
def _cap(rp, d_r, k_r, max_step):
    m = rp[RP_MEFF]
    rate = d_r / m + math.sqrt(k_r / m)
    if rate > 0.0:
        return min(max_step, STABILITY / rate)
    return max_step


@kernel(error_model="numpy")
def _dense(yold, Q, h, theta, out, n):
    """Shampine's quartic dense output of the first n states of the stored step at fraction theta."""
    p1 = theta
    p2 = p1 * theta
    p3 = p2 * theta
    p4 = p3 * theta
    for i in range(n):
        out[i] = yold[i] + h * (Q[i, 0] * p1 + Q[i, 1] * p2 + Q[i, 2] * p3 + Q[i, 3] * p4)


@kernel(error_model="numpy")
def _sample(rp, fp, pr, t, y, k, oY, oP, oS, oF, oState, oContact):
    """Write sample k at time t of state y: y, (phi, omega, alpha), support forces and the film's
    (fx, fy, fr, ft, eps, e [m], whirl rate [rad/s], rub force [N], x_d, y_d [m], v_d [m/s]) (``OF_*``)."""
    seg = 0 if t < pr[PR_TR] else 1
    w, acc, phi = profile(pr, t, seg)
    for i in range(int(rp[RP_NSTATE])):
        oY[k, i] = y[i]
    oP[k, 0], oP[k, 1], oP[k, 2] = phi, w, acc
    for i in range(3):
        z = rp[RP_Z + i]
        ux, uy, vx, vy = y[0] + z * y[3], y[1] - z * y[2], y[4] + z * y[7], y[5] - z * y[6]
        if rp[RP_SUPMODEL] == SUP_LINEAR:
            fx, fy = rp[RP_KS + i] * ux, rp[RP_KS + i] * uy
        else:
            fx, fy = _rolling(rp, i, phi, ux, uy, vx, vy)
        oS[k, 2 * i] = fx + rp[RP_CS + i] * vx
        oS[k, 2 * i + 1] = fy + rp[RP_CS + i] * vy
    l2 = rp[RP_L2]
    xd, yd, vxd, vyd = y[0] + l2 * y[3], y[1] - l2 * y[2], y[4] + l2 * y[7], y[5] - l2 * y[6]
    fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub, wx, wy, vd = damper(rp, fp, t, y)
    e2 = xd * xd + yd * yd
    whirl = (xd * vyd - yd * vxd) / e2 if e2 > WHIRL_E2_MIN else 0.0
    oF[k, OF_FX], oF[k, OF_FY], oF[k, OF_FR], oF[k, OF_FT], oF[k, OF_EPS] = fx, fy, fr, ft, eps
    oF[k, OF_E], oF[k, OF_WHIRL], oF[k, OF_RUB] = math.sqrt(e2), whirl, rub
    oF[k, OF_XD], oF[k, OF_YD], oF[k, OF_VD] = xd, yd, vd
    oState[k] = state
    oContact[k] = contact


@kernel(error_model="numpy")
def _carried(yold, ys):
    """A dense-output state inside the stored step takes the ring velocity carried at its start
    (yold, ys: ``N_ALLOC`` long)."""
    for i in range(N_MAX, N_ALLOC):
        ys[i] = yold[i]


@kernel(error_model="numpy")
def _store_dense(K, Q, n):
    for i in range(n):
        for c in range(4):
            s = 0.0
            for j in range(7):
                s += K[j, i] * _P[j, c]
            Q[i, c] = s


@kernel(error_model="numpy")
def run(rp, fp, pr, st, y, f, yold, Q, ts, rtol, atol, max_step, max_steps,
        oY, oP, oS, oF, oState, oContact):
    """Step one rig until every sample time ts (ascending, > the previous call's) is served.

    Mutates the stepper state st, y, f (= y' at st[ST_T]) and the stored last step (yold, Q).
    Returns a status code (OK or the failure) and leaves st[ST_T] at the failure time.
    """
    n = ts.size
    m = int(rp[RP_NSTATE])
    k = 0
    t, h, seg = st[ST_T], st[ST_H], int(st[ST_SEG])
    while k < n and ts[k] <= t:
        if st[ST_HAVEOLD] == 0.0 or ts[k] < st[ST_TOLD]:
            return BAD_SAMPLE
        ys = np.zeros(N_ALLOC)
        _dense(yold, Q, st[ST_HOLD], (ts[k] - st[ST_TOLD]) / st[ST_HOLD], ys, m)
        _carried(yold, ys)
        _sample(rp, fp, pr, ts[k], ys, k, oY, oP, oS, oF, oState, oContact)
        k += 1
    K = np.zeros((7, N_ALLOC))
    ynew = np.zeros(N_ALLOC)
    ys = np.zeros(N_ALLOC)
    l2 = rp[RP_L2]
    massive = fp[FP_RING_MASS] > 0.0
    d_r = k_r = 0.0
    if k < n:
        r0 = damper(rp, fp, t, y)
        d_r, k_r = r0[7], r0[8]
    steps = 0
    status = OK
    while k < n:
        cap = _cap(rp, d_r, k_r, max_step)
        h = min(h, cap)
        landing = False
        if seg == 0 and t + h >= pr[PR_TR]:
            h = pr[PR_TR] - t
            landing = True
        if h <= H_MIN_REL * max(1.0, abs(t)):
            status = UNDERFLOW
            break
        steps += 1
        if steps > max_steps:
            status = TOO_MANY_STEPS
            break
        d_new, k_new = _step(rp, fp, pr, seg, t, y, f, h, K, ynew)
        err = _error(K, y, ynew, h, rtol, atol, m)
        if not (err <= 1.0):  # also catches NaN
            if not math.isfinite(err):
                err = 1e10
            h = h * max(0.2, 0.9 * err ** -0.2)
            st[ST_NREJ] += 1
            continue
        finite = True
        for i in range(m):
            if not math.isfinite(ynew[i]):
                finite = False
        if not finite:
            status = NONFINITE
            break
        _store_dense(K, Q, m)
        for i in range(N_ALLOC):
            yold[i] = y[i]
        for i in range(m):
            y[i] = ynew[i]
            f[i] = K[6, i]
        if massive:   # carry the ring's velocity at the step's end (its FSAL evaluation)
            y[Y_WX], y[Y_WY], y[Y_TW] = K[6, Y_WX], K[6, Y_WY], t + h
        st[ST_TOLD], st[ST_HOLD], st[ST_SEGOLD], st[ST_HAVEOLD] = t, h, seg, 1.0
        st[ST_NACC] += 1
        t = t + h
        if landing:
            t = pr[PR_TR]
            seg = 1
            if massive:
                y[Y_TW] = t
            d_new, k_new = rhs(rp, fp, pr, seg, t, y, f)
        d_r, k_r = d_new, k_new
        e = math.hypot(y[0] + l2 * y[3], y[1] - l2 * y[2])
        if e > RUNAWAY_PLAY * fp[FP_C_S]:
            status = RUNAWAY
            break
        while k < n and ts[k] <= t:
            _dense(yold, Q, st[ST_HOLD], (ts[k] - st[ST_TOLD]) / st[ST_HOLD], ys, m)
            _carried(yold, ys)
            _sample(rp, fp, pr, ts[k], ys, k, oY, oP, oS, oF, oState, oContact)
            k += 1
        fac = 10.0 if err == 0.0 else min(10.0, max(0.2, 0.9 * err ** -0.2))
        h = h * fac
    st[ST_T], st[ST_H], st[ST_SEG] = t, h, seg
    return status


@kernel(error_model="numpy")
def restep(rp, fp, pr, st, yold, t_to, y):
    """Recompute the state at t_to inside the stored last step exactly (one RK step from its
    start, under the segment it was taken in). Writes y; returns nothing."""
    t0 = st[ST_TOLD]
    h = t_to - t0
    if h <= 0.0:
        for i in range(N_ALLOC):
            y[i] = yold[i]
        return
    f = np.zeros(N_ALLOC)
    seg = int(st[ST_SEGOLD])
    rhs(rp, fp, pr, seg, t0, yold, f)
    K = np.zeros((7, N_ALLOC))
    _step(rp, fp, pr, seg, t0, yold, f, h, K, y)
    if fp[FP_RING_MASS] > 0.0:
        y[Y_WX], y[Y_WY], y[Y_TW] = K[6, Y_WX], K[6, Y_WY], t_to


@kernel(parallel=True, error_model="numpy")
def run_batch(rp, fp, pr, st, y, f, yold, Q, ts, rtol, atol, max_step, max_steps,
              oY, oP, oS, oF, oState, oContact, status):
    """:func:`run` for N rigs at once (rows of every array), in parallel."""
    for r in prange(rp.shape[0]):
        status[r] = run(rp[r], fp[r], pr[r], st[r], y[r], f[r], yold[r], Q[r], ts, rtol, atol[r], max_step,
                        max_steps, oY[r], oP[r], oS[r], oF[r], oState[r], oContact[r])
