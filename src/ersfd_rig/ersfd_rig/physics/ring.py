"""The elastic ring as its own body (``damper.ring_state = dynamic``): two films, boss contacts.

Beyond the paper's reduction (e1 = e2 = e3), the ring is a body between two short-bearing
pi-films (eq. 1-5, 10-12; each evaluated by :func:`oil_film.film_rt`, the one film kernel):

- the inner film between the journal (the bearing's outer race) and the ring, eccentricity e3 =
  |u_j - u_r|; its bosses touch the race at e3 = c_in = c - h00 (eq. 1 and 9 with delta_0 = 1:
  the gap to the tips of the inner bosses);
- the outer film between the ring and the housing, eccentricity e2 = |u_r|; its bosses touch
  the housing at e2 = c_out = h00 (eq. 2, 8-9), so that c_in + c_out = c = ``damper.clearance``,
  the journal's play (both rows bearing: the rub of the single-film models).

The oil fills the space between the bosses, so each film's thickness is that of eq. 1-2 with
delta_0 = 0 (``h = c_f + e cos theta`` with c_f = gap + h00: c_in + h00 = c inner, 2 h00 outer),
and a boss contact begins while the film is still open (at e3 / c_f = 1 - h00 / c = 0.83 for
Table 1), as a run's state sequence needs; the film's own guard and rub (``contact_stiffness``)
act only where the ring's surface itself would meet the race or housing.

The ring is held against rotation by its pin (eq. 8-9 text) and translates: u_r = (x_r, y_r).
Neither film surface spins, so each film's "omega" of eq. 10-11 is the precession rate of its own
relative eccentricity vector (model.md).

Massless, quasi-static ring
---------------------------
The ring's mass (``2 pi R h01 L`` times a steel density, 0.07 kg for Table 1) against its films'
squeeze damping (``pi mu R L^3 / (2 c_out^3)`` = 7.6e4 N s/m) gives a time constant of about
1 us, far below every rotor time scale, so the ring is taken massless: its velocity w = u_r'
makes the two film forces balance exactly, ``F_in(u_j - u_r, v_j - w) = F_out(u_r, w)``.

Each pi-film force is affine in its velocities at a given position: in its radial/tangential
frame ``F = f0_s + D_s (e_dot, v_t)`` with s = sign(v_t) (backward whirl mirrors the film,
model.md: ``F_s(e_dot, v_t) = diag(1, -1) F_+(e_dot, -v_t)``). f0 and D come from three
evaluations of the film kernel (velocities (0, 0), (1, 0), (0, 1) m/s, all forward; the boss
contact is a position force and joins f0), so the
balance is a 2x2 linear solve ``(B_in + B_out) w = g_in - g_out + B_in v_j`` (B = R D R^T, g the
velocity-free forces in x, y), repeated with the other whirl sign of a film until the signs
agree (at most four tries; D is positive definite, so B_in + B_out is invertible). The state
grows by (x_r, y_r) only.

Ring with mass (``damper.ring_density`` > 0)
--------------------------------------------
The ring of mass m_r = rho_r 2 pi R h01 L obeys ``m_r w' = F_in - F_out = r - B w`` (r = g_in -
g_out + B_in v_j, B = B_in + B_out as above, affine in w for fixed whirl signs). Its time constant
m_r / |B| (1 us for steel at Table 1) is far below the integrator's steps, so w is not an explicit
state: it is carried from the last accepted step (w_n at t_n, state slots ``Y_WX, Y_WY, Y_TW``
of :mod:`_integrator_kernels`) and every evaluation at time t takes the linearly implicit (backward)
Euler step from there, ``m_r (w - w_n) / dt = r - B w`` with dt = t - t_n, i.e. ``(m_r I + dt B) w
= m_r w_n + dt r`` (the same 2x2 solve). It is L-stable (the fast mode is damped at any dt); as
m_r -> 0 it is the massless balance, and for m_r / |B| << dt it keeps the slow manifold's lag
``w = w* - (m_r B^-1) dw*/dt`` to first order; the ring's position stays a Runge-Kutta state, and
the scheme is first order: on a whirl at omega its lag estimate is a backward difference over
the step, off by about ``omega h / 2`` of the lag ``omega tau`` (tau = m_r / |B|), i.e. ~1e-5 of
the ring's orbit at Table 1 with a steel ring (tau ~ 1 us), where the inertia itself is below
1e-4. Where tau is not small (thin oil) tests/physics/test_ring_mass.py checks it against Radau
on the full ODE and its steady orbit against the harmonic balance's (whose inertia term is
exact). A run starts on the massless balance.

Boss contacts
-------------
Unilateral elastic contacts of the two boss rows, radial force ``k_b (e3 - c_in)`` while
e3 > c_in and ``k_b (e2 - c_out)`` while e2 > c_out (:mod:`boss_contact`: k_b, the ring's bending
between bosses).

States (:mod:`ring_states`): SUSPENSION (no row bearing), INNER_BOSSES (e3 > c_in),
OUTER_BOSSES (e2 > c_out), BOTH_BOSSES (both). ``eps = e / c`` of the journal (its play),
``contact`` (the rub flag) is BOTH_BOSSES: the journal has taken up its play c, and ``rub`` the
radial contact force on the journal then (inner bosses plus any ring-surface rub).
"""
from __future__ import annotations

import dataclasses
import math

from ersfd_rig.physics.kernel_cache import kernel
from ersfd_rig.physics.oil_film import (FP_A, FP_C_IN, FP_C_OUT, FP_C_S, FP_EPS_MAX, FP_H00, FP_HOLE_A,
                                        FP_HOLE_B, FP_HOLE_BETA, FP_K, FP_K_BOSS, FP_P_MEAN, FP_RING_MASS, FP_VD,
                                        film_rt, mean_pressure)
from ersfd_rig.physics.ring_states import BOTH_BOSSES, contact_state
from ersfd_rig.physics.seepage import hole_velocity

_SIGN_TRIES = 4


@kernel(error_model="numpy")
def _affine(a, c, e, vd, em, k, gap, kb):
    """One film of clearance c at eccentricity e, with its boss row (gap [m], stiffness kb [N/m]),
    as ``F = f0 + D (e_dot, v_t)`` for forward whirl (s = +1).

    Returns (fr0, ft0, drr, drt, dtr, dtt, k_r, contact force): from the kernel at velocities
    (0, 0), (1, 0) and (0, 1) m/s (F is affine in them for a fixed whirl sign)."""
    fr0, ft0, d0, k_r, rub = film_rt(a, c, e, 0.0, 0.0, vd, em, k)
    fr1, ft1, d1, k1, r1 = film_rt(a, c, e, 1.0, 0.0, vd, em, k)
    fr2, ft2, d2, k2, r2 = film_rt(a, c, e, 0.0, 1.0, vd, em, k)
    if e > gap:
        boss = kb * (e - gap)
        rub += boss
        k_r += kb
        return fr0 + boss, ft0, fr1 - fr0, fr2 - fr0, ft1 - ft0, ft2 - ft0, k_r, rub
    return fr0, ft0, fr1 - fr0, fr2 - fr0, ft1 - ft0, ft2 - ft0, k_r, rub


@kernel(error_model="numpy")
def _frame(px, py):
    """Radial unit vector of (px, py) (+x at the centre) and the length."""
    e = math.sqrt(px * px + py * py)
    if e > 0.0:
        return px / e, py / e, e
    return 1.0, 0.0, 0.0


@kernel(error_model="numpy")
def _xy(ux, uy, fr0, ft0, drr, drt, dtr, dtt, s):
    """(g_x, g_y, B_xx, B_xy, B_yx, B_yy): the film's force ``g + B v`` in x, y for whirl sign s."""
    tx, ty = -uy, ux
    ft0 = s * ft0
    drt, dtr = s * drt, s * dtr
    gx = fr0 * ux + ft0 * tx
    gy = fr0 * uy + ft0 * ty
    # B = [u t] D [u t]^T
    bxx = ux * (drr * ux + drt * tx) + tx * (dtr * ux + dtt * tx)
    bxy = ux * (drr * uy + drt * ty) + tx * (dtr * uy + dtt * ty)
    byx = uy * (drr * ux + drt * tx) + ty * (dtr * ux + dtt * tx)
    byy = uy * (drr * uy + drt * ty) + ty * (dtr * uy + dtt * ty)
    return gx, gy, bxx, bxy, byx, byy


@kernel(error_model="numpy")
def ring_xy(fp, xd, yd, vxd, vyd, xr, yr, wx_n=0.0, wy_n=0.0, dt=math.nan):
    """The damper with the ring as its own body at journal (xd, yd) [m], (vxd, vyd) [m/s] and ring
    centre (xr, yr) [m]; a ring with mass (``FP_RING_MASS`` > 0) takes its velocity (wx_n, wy_n)
    [m/s] of dt [s] ago and steps it by the linearly implicit Euler step of the module docstring
    (dt NaN: no velocity carried yet, the massless balance).

    Returns (fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub, wx, wy, ring_rate, v_d): the force
    on the journal's left-hand side [N] (eq. 12) and its radial/tangential parts about the journal's
    eccentricity, eps = e / c, the ring state, the rub flag, the inner film's radial damping and
    stiffness [N s/m, N/m], the rub force [N], the ring's velocity (wx, wy) [m/s] from the massless
    ring's force balance, the ring's relaxation rate [1/s] (for the step cap) and the inner film's
    seepage velocity v_d [m/s] (the given one, or with the holes :mod:`seepage`'s; the outer film's
    is -v_d then).
    """
    a, cin, cout, vd = fp[FP_A], fp[FP_C_IN], fp[FP_C_OUT], fp[FP_VD]
    em, k, kb, h00 = fp[FP_EPS_MAX], fp[FP_K], fp[FP_K_BOSS], fp[FP_H00]
    holes = fp[FP_HOLE_A] > 0.0
    mass = fp[FP_RING_MASS]
    inertia = mass > 0.0 and dt >= 0.0
    dv = dt if inertia else 1.0   # the factor of the film forces in the (implicit) balance
    uix, uiy, e3 = _frame(xd - xr, yd - yr)
    uox, uoy, e2 = _frame(xr, yr)
    fi = _affine(a, cin + h00, e3, vd, em, k, cin, kb)
    fo = _affine(a, cout + h00, e2, vd, em, k, cout, kb)
    hi = ho = (0.0, 0.0, 0.0, 0.0, 0.0)
    if holes:
        hi = _seepage_terms(fp, cin + h00, e3)
        ho = _seepage_terms(fp, cout + h00, e2)
    # whirl-sign guesses: the journal's precession relative to each film's radial direction
    si = 1.0 if uix * vyd - uiy * vxd >= 0.0 else -1.0
    so = 1.0 if uox * vyd - uoy * vxd >= 0.0 else -1.0
    wx = wy = q = 0.0
    gix = giy = bixx = bixy = biyx = biyy = vix = viy = 0.0
    for _ in range(_SIGN_TRIES):
        gix, giy, bixx, bixy, biyx, biyy = _xy(uix, uiy, fi[0], fi[1], fi[2], fi[3], fi[4], fi[5], si)
        gox, goy, boxx, boxy, boyx, boyy = _xy(uox, uoy, fo[0], fo[1], fo[2], fo[3], fo[4], fo[5], so)
        mxx, mxy, myx, myy = bixx + boxx, bixy + boxy, biyx + boyx, biyy + boyy
        rx = gix - gox + bixx * vxd + bixy * vyd
        ry = giy - goy + biyx * vxd + biyy * vyd
        if inertia:   # (m I + dt B) w = m w_n + dt r
            mxx, mxy, myx, myy = mass + dt * mxx, dt * mxy, dt * myx, mass + dt * myy
            rx, ry = mass * wx_n + dt * rx, mass * wy_n + dt * ry
        det = mxx * myy - mxy * myx
        if det == 0.0:
            wx = wy = q = 0.0
            break
        wx = (myy * rx - mxy * ry) / det
        wy = (mxx * ry - myx * rx) / det
        if holes:
            vix, viy, q, wx, wy = _with_holes(fp, uix, uiy, uox, uoy, si, so, hi, ho, mxx, mxy, myx, myy, det,
                                              vxd, vyd, wx, wy, dv)
        si_new = 1.0 if uix * (vyd - wy) - uiy * (vxd - wx) >= 0.0 else -1.0
        so_new = 1.0 if uox * wy - uoy * wx >= 0.0 else -1.0
        if si_new == si and so_new == so:
            break
        si, so = si_new, so_new
    fx = gix + bixx * (vxd - wx) + bixy * (vyd - wy)
    fy = giy + biyx * (vxd - wx) + biyy * (vyd - wy)
    if holes:
        fx += vix * q
        fy += viy * q
    else:
        q = vd
    ujx, ujy, e = _frame(xd, yd)
    fr = fx * ujx + fy * ujy
    ft = fy * ujx - fx * ujy
    inner = e3 > cin
    outer = e2 > cout
    contact = inner and outer
    rub = fi[7] if contact else 0.0
    state = contact_state(inner, outer)
    ring_rate = (fi[6] + fo[6]) / (fi[2] + fo[2]) if fi[2] + fo[2] > 0.0 else 0.0
    return fx, fy, fr, ft, e / fp[FP_C_S], state, contact, fi[2], fi[6], rub, wx, wy, ring_rate, q


@kernel(error_model="numpy")
def _seepage_terms(fp, c, e):
    """One film's seepage coefficients for forward whirl: (V_r, V_t) [N s/m] its force per unit v_d
    (from the film kernel, so the v_d terms of eq. 10-11 have one home) and (p_edot, p_vt, p_vd)
    [Pa s/m] its mean mid-length pressure per unit velocities (:func:`oil_film.mean_pressure`)."""
    a, em, k = fp[FP_A], fp[FP_EPS_MAX], fp[FP_K]
    fr0, ft0, d0, k0, r0 = film_rt(a, c, e, 0.0, 0.0, 0.0, em, k)
    fr1, ft1, d1, k1, r1 = film_rt(a, c, e, 0.0, 0.0, 1.0, em, k)
    p_edot, p_vt, p_vd = mean_pressure(fp[FP_P_MEAN], c, e, em)
    return fr1 - fr0, ft1 - ft0, p_edot, p_vt, p_vd


@kernel(error_model="numpy")
def _with_holes(fp, uix, uiy, uox, uoy, si, so, hi, ho, mxx, mxy, myx, myy, det, vxd, vyd, w0x, w0y, dv):
    """The balance with the holes' seepage q = v_d,in = -v_d,out [m/s] (:mod:`seepage`):
    ``(B_in + B_out) w = r0 + (V_in + V_out) q`` (with mass: the implicit step's matrix, and dv = dt
    the factor of the forces) gives w = w0 + w1 q; the pressure difference across the ring is then
    ``A0 + A1 q`` and the hole law fixes q. Returns (V_in,x, V_in,y, q, wx, wy)."""
    # film forces per unit v_d in x, y (the tangential part mirrors with the whirl sign)
    vix, viy = hi[0] * uix - si * hi[1] * uiy, hi[0] * uiy + si * hi[1] * uix
    vox, voy = ho[0] * uox - so * ho[1] * uoy, ho[0] * uoy + so * ho[1] * uox
    sx, sy = dv * (vix + vox), dv * (viy + voy)
    w1x = (myy * sx - mxy * sy) / det
    w1y = (mxx * sy - myx * sx) / det
    # mean pressures per unit relative velocity, in x, y
    pix, piy = hi[2] * uix - si * hi[3] * uiy, hi[2] * uiy + si * hi[3] * uix
    pox, poy = ho[2] * uox - so * ho[3] * uoy, ho[2] * uoy + so * ho[3] * uox
    psx, psy = pix + pox, piy + poy
    a0 = pix * vxd + piy * vyd - (psx * w0x + psy * w0y)
    a1 = hi[4] + ho[4] - (psx * w1x + psy * w1y)
    beta = fp[FP_HOLE_BETA]
    q = beta * hole_velocity(fp[FP_HOLE_A] - a1 * beta, fp[FP_HOLE_B], a0)
    return vix, viy, q, w0x + w1x * q, w0y + w1y * q


def ring_films(model):
    """(inner, outer): the dynamic ring's two films as single :class:`oil_film.FilmModel` s of
    their clearances between the bosses (c_in + h00, c_out + h00), for :func:`oil_film.film_force`
    on circular orbits (the steady state; the boss rows are added there:
    :func:`boss_contact.boss_force`)."""
    single = dict(ring_state="both_bosses", series=False, state=BOTH_BOSSES, boss_stiffness=0.0, boss_height=0.0)
    inner = dataclasses.replace(model, squeezed_clearance=model.inner_clearance + model.boss_height, **single)
    outer = dataclasses.replace(model, squeezed_clearance=model.outer_clearance + model.boss_height, **single)
    return inner, outer

