"""Squeeze-film force of the ERSFD and of a plain SFD (paper eq. 1-12, model.md corrections).

Short-bearing pi-film
---------------------
Each film is a short-bearing (eq. 6: zero pressure at both ends, p_1 = p_2 = 0), half-Sommerfeld
(pi) film: with ``h = c + e cos(theta)`` (theta from the thickest point), the short-bearing
Reynolds equation (eq. 1, 4) gives ``p = (6 mu / h^3) (z^2 - L^2/4) (e phidot sin(theta)
+ e_dot cos(theta) + v_d)`` and the pressure is integrated over the half ``theta in [pi, 2 pi]``
that the journal squeezes (eq. 7 with theta_1 = pi, theta_2 = 2 pi). With ``A = mu R L^3``
[N s m^2] that yields eq. 10-11 with model.md's corrected seepage terms::

    F_r = A [ 2 e^2 |phidot| / g^2 + pi e_dot (c^2 + 2 e^2) / (2 g^2.5) - 1.5 pi v_d e c / g^2.5 ]
    F_t = A [ pi e phidot / (2 g^1.5) + s (2 e e_dot / g^2 - 2 v_d c / g^2) ],   g = c^2 - e^2

- ``phidot = (x_d y_d' - y_d x_d') / e^2`` [rad/s] is the journal's whirl (precession) rate, the
  "omega" of eq. 10-11 (a damper journal does not spin); ``e_dot`` [m/s] its radial rate.
- Positive F_r is restoring, positive F_t opposes forward whirl; eq. 12 maps them to
  ``F_x = F_r x/e - F_t y/e``, ``F_y = F_r y/e + F_t x/e``. (F_x, F_y) is the film's reaction,
  taken on the LEFT-hand side of eq. 15: the film pushes the journal with ``-(F_x, F_y)``.
- Backward whirl (phidot < 0) mirrors the positive-pressure zone to [0, pi]: ``s = sign(phidot)``
  (s = +1 at phidot = 0), the whirl term of F_r uses |phidot| and the e_dot and v_d terms of F_t
  flip sign (model.md).
- ``v_d`` [m/s] is the oil velocity through the ring's seepage holes, positive = outflow, which
  lowers the film pressure (it enters the Reynolds equation like a growing film, eq. 1-2).
- e = 0: the direction of e is taken as +x, so ``e_dot = x_d'`` and ``e phidot = y_d'``: the
  film is then the linear damper ``pi A / (2 c^3)`` (the e -> 0 limit), with no division by zero.
  All rates are handled as ``v_t = e phidot`` (bounded), never as phidot itself.

Guard near e = c
----------------
The film is evaluated at ``e_f = min(e, eps_max c)`` (whirl rate kept: ``v_t`` is scaled by
e_f / e) and beyond ``e = c`` a stiff radial rub force ``k_contact (e - c)`` is added to F_r and
flagged as contact. Nothing divides by ``c^2 - e^2`` with e > eps_max c, so the model never
returns NaN or inf for finite input.

Damper types and ring states (eq. 1-9)
--------------------------------------
Geometry from ``damper.clearance`` c (the journal's radial play), ``damper.boss_height`` h00
(eq. 8-9): the inner film's clearance is ``c_in = c - h00`` (eq. 1 and 9 with delta_0 = 1: the
journal to the tips of the ring's inner bosses), the outer film's clearance is ``c_out = h00``
(eq. 8-9), so ``c_in + c_out = c``: with both boss rows touching the journal has taken up its
whole play c, exactly where the single-film models rub.

``damper.type = sfd``: the plain damper, one pi-film of clearance c, no ring, no seepage (v_d is
ignored); its reported state is 0 (there is no ring).

``damper.type = ersfd`` with ``damper.ring_state``:

- ``dynamic``: the ring as its own body between the inner and outer films with elastic boss
  contacts (:mod:`ersfd_rig.physics.ring`; its kernel needs the ring's position, so
  :func:`film_force` does not evaluate it). ``squeezed_clearance`` is c (the journal's whole play).
- ``reduced`` (default, the paper's numerics): e1 = e2 = e3 = e, one pi-film of clearance c with
  the seepage term. Its state is reported from e against the boss geometry: e <= c_in
  SUSPENSION (the journal has not taken up the inner-boss gap), c_in < e <= c INNER_BOSSES (it
  bears on the inner bosses, the ring moving with it), e > c BOTH_BOSSES (ring pressed onto the
  casing as well: the rub).
- ``suspension``: the ring floats between the inner film (clearance c_in) and the outer film
  (clearance c_out), which squeeze in series through the massless ring. Assumptions (stated, as
  the paper's own reduction does): the ring centre lies on the line from the casing centre to
  the journal centre and shares the journal's whirl rate; the journal's motion splits as
  ``e_in = lam e``, ``e_out = (1 - lam) e`` with the same split of e_dot and v_t; ``lam`` in
  [0, 1] solves the massless ring's force balance ``|F_in| = |F_out|`` (bisection, 48 halvings).
  The force on the journal is the inner film's. Each film has its own guard: beyond its
  clearance a boss row bottoms with stiffness k_contact. Seepage acts in both films with the
  same sign, as printed in eq. 1 and 2.
- ``auto``: the series model of ``suspension``, reporting the state the split produces:
  SUSPENSION (no boss row touching), INNER_BOSSES (e_in > c_in), OUTER_BOSSES (e_out > c_out),
  BOTH_BOSSES (both: e > c, the rub). If c <= h00 the ring has no free play at all (Fig. 5d's
  end: "clearance less than the boss height"): the model is the film between the bosses,
  clearance c, reported BOTH_BOSSES (as ``both_bosses``).
- ``inner_bosses`` (forced): the inner bosses carry the ring with the journal, only the outer
  film squeezes: one pi-film of clearance c_out seeing the journal's e; rub beyond c_out.
- ``outer_bosses`` (forced): the casing holds the ring centred, only the inner film squeezes:
  one pi-film of clearance c_in; rub beyond c_in (the journal meets the inner bosses).
- ``both_bosses`` (forced, eq. 4-5): the ring is clamped; only the inner film between the
  bosses squeezes (clearance c, eq. 4), the outer film has constant thickness (eq. 5) and puts
  no force on the journal. Same formula as ``reduced``, state always BOTH_BOSSES.

Fig. 5d walks the state by lowering c from 3.5e-4 m to 0.35e-4 m at h00 = 0.5e-4 m: c_in goes
from 3.0e-4 m to zero and below, where ``auto`` turns into the clamped ring.

Names: ``damper.clearance`` is always the paper's c (eq. 8-9); the clearance the journal's film
squeezes in a configuration is :attr:`FilmModel.squeezed_clearance` c_s (c for sfd, reduced,
both_bosses and the series films, whose clearances add up to c; c_out for inner_bosses; c_in for
outer_bosses). ``eps = e / c_s`` everywhere (kernel, messages, theory, figures). ``contact`` is
the rub: for a single film ``eps > 1``; for the series films both boss rows bottomed (which
implies e > c); ``rub_force`` [N] is the contact part of F_r on the journal while it rubs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ersfd_rig.physics.boss_contact import boss_stiffness
from ersfd_rig.physics.kernel_cache import kernel
from ersfd_rig.physics.parameters import DamperParameters, ParameterError
from ersfd_rig.physics.ring_states import BOTH_BOSSES, INNER_BOSSES, OUTER_BOSSES, SUSPENSION, contact_state
from ersfd_rig.physics.seepage import hole_coefficients
# --- film parameter vector used by the numba kernels (one row per rig) ----------------------
FP_MODE, FP_A, FP_C_S, FP_C_IN, FP_C_OUT, FP_VD, FP_EPS_MAX, FP_K, FP_STATE, FP_K_BOSS, FP_H00 = range(11)
FP_P_MEAN, FP_HOLE_A, FP_HOLE_B, FP_HOLE_BETA = range(11, 15)   # the ring's holes (:mod:`seepage`)
FP_RING_MASS = 15      # the dynamic ring's mass m_r [kg] (0: massless, :mod:`ring`)
FP_SIZE = 16
MODE_SINGLE, MODE_SERIES, MODE_DYNAMIC = 0, 1, 2
STATE_FROM_E = -1      # FP_STATE: classify from e against c_in and c (reduced ERSFD)
STATE_FROM_SPLIT = -2  # FP_STATE: from the series split (auto)
STATE_FROM_RING = -3   # FP_STATE: from the ring's own position (dynamic, :mod:`ring`)
_BISECTIONS = 48


@kernel(error_model="numpy")
def film_rt(a, c, e, edot, vt, vd, eps_max, k_contact):
    """One pi-film: (F_r, F_t, d_r, k_r, F_rub) [N, N, N s/m, N/m, N] at eccentricity e [m] (eq. 10-11).

    ``a = mu R L^3`` [N s m^2], ``c`` clearance [m], ``edot`` radial rate [m/s], ``vt = e phidot``
    tangential (whirl) velocity [m/s], ``vd`` seepage velocity [m/s] (positive = outflow).
    The film is evaluated at ``min(e, eps_max c)``; beyond c a rub ``k_contact (e - c)`` adds to
    F_r (``F_rub``, 0 inside c). ``d_r`` and ``k_r`` are the local radial squeeze damping and
    radial stiffness (film plus rub), used to cap the integrator's step.
    """
    ef = min(e, eps_max * c)
    if e > 0.0 and ef < e:
        vt = vt * (ef / e)
    s = 1.0 if vt >= 0.0 else -1.0
    g = c * c - ef * ef
    ig1 = 1.0 / g
    ig2 = ig1 * ig1
    ig15 = ig1 / math.sqrt(g)
    ig25 = ig2 * ig15 * g
    d_r = 0.5 * a * math.pi * (c * c + 2.0 * ef * ef) * ig25
    fr = a * (2.0 * ef * abs(vt) * ig2 - 1.5 * math.pi * vd * ef * c * ig25) + d_r * edot
    ft = a * (0.5 * math.pi * vt * ig15 + s * (2.0 * ef * edot - 2.0 * vd * c) * ig2)
    k_r = 0.0
    if e < eps_max * c:
        k_r = a * (4.0 * abs(vt) * (c * c + ef * ef) * ig2 * ig1
                   + math.pi * abs(edot) * ef * (2.0 * g + 2.5 * (c * c + 2.0 * ef * ef)) * ig25 * ig1)
    rub = 0.0
    if e > c:
        rub = k_contact * (e - c)
        fr += rub
        k_r += k_contact
    return fr, ft, d_r, k_r, rub


@kernel(error_model="numpy")
def mean_pressure(kp, c, e, eps_max):
    """The pi-film's circumferential mean pressure at mid-length (z = 0) per unit velocities, for
    forward whirl: (p_edot, p_vt, p_vd) [Pa s/m] with ``p_mean = p_edot e_dot + s p_vt v_t + p_vd v_d``
    (s the whirl sign, as in :func:`film_rt`; the pressure is zero over the cavitated half).

    From the short-bearing pressure of eq. 4 at z = 0, ``p = -(3 mu L^2 / 2) (v_t sin(theta)
    + e_dot cos(theta) + v_d) / h^3``, averaged over 2 pi with the integrals over [pi, 2 pi] of
    sin / h^3 = -2 c / g^2, cos / h^3 = -3 pi c e / (2 g^2.5) and 1 / h^3 = pi (2 c^2 + e^2) /
    (2 g^2.5) (g = c^2 - e^2); ``kp = 3 mu L^2 / (4 pi)`` [Pa s m]. Evaluated at ``min(e, eps_max
    c)`` with v_t scaled like :func:`film_rt`'s.
    """
    ef = min(e, eps_max * c)
    g = c * c - ef * ef
    ig2 = 1.0 / (g * g)
    ig25 = ig2 / math.sqrt(g)
    p_vt = kp * 2.0 * c * ig2
    if e > 0.0 and ef < e:
        p_vt *= ef / e
    return kp * 1.5 * math.pi * c * ef * ig25, p_vt, -kp * 0.5 * math.pi * (2.0 * c * c + ef * ef) * ig25


@kernel(error_model="numpy")
def _series_rt(fp, e, edot, vt):
    """Inner and outer films in series through the massless ring (see module docstring).

    Returns (F_r, F_t, d_r, k_r, F_rub, lam) of the chain as seen by the journal.
    """
    a, cin, cout = fp[FP_A], fp[FP_C_IN], fp[FP_C_OUT]
    vd, em, k = fp[FP_VD], fp[FP_EPS_MAX], fp[FP_K]
    lo, hi = 0.0, 1.0
    fr_i, ft_i, d_i, k_i, rub_i = film_rt(a, cin, 0.0, 0.0, 0.0, vd, em, k)
    fr_o, ft_o, d_o, k_o, rub_o = film_rt(a, cout, e, edot, vt, vd, em, k)
    g_lo = math.hypot(fr_i, ft_i) - math.hypot(fr_o, ft_o)
    fr_i, ft_i, d_i, k_i, rub_i = film_rt(a, cin, e, edot, vt, vd, em, k)
    fr_o, ft_o, d_o, k_o, rub_o = film_rt(a, cout, 0.0, 0.0, 0.0, vd, em, k)
    g_hi = math.hypot(fr_i, ft_i) - math.hypot(fr_o, ft_o)
    if g_lo * g_hi > 0.0:  # no balance inside [0, 1]: the endpoint closest to it
        lam = 0.0 if abs(g_lo) < abs(g_hi) else 1.0
    else:
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            fr_i, ft_i, d_i, k_i, rub_i = film_rt(a, cin, mid * e, mid * edot, mid * vt, vd, em, k)
            fr_o, ft_o, d_o, k_o, rub_o = film_rt(a, cout, (1.0 - mid) * e, (1.0 - mid) * edot,
                                           (1.0 - mid) * vt, vd, em, k)
            g_mid = math.hypot(fr_i, ft_i) - math.hypot(fr_o, ft_o)
            if (g_mid <= 0.0) == (g_lo <= 0.0):
                lo, g_lo = mid, g_mid
            else:
                hi = mid
        lam = 0.5 * (lo + hi)
    m = 1.0 - lam
    fr_i, ft_i, d_i, k_i, rub_i = film_rt(a, cin, lam * e, lam * edot, lam * vt, vd, em, k)
    fr_o, ft_o, d_o, k_o, rub_o = film_rt(a, cout, m * e, m * edot, m * vt, vd, em, k)
    d_r = d_i * d_o / (d_i + d_o)
    k_r = k_i * k_o / (k_i + k_o) if k_i + k_o > 0.0 else 0.0
    return fr_i, ft_i, d_r, k_r, rub_i, lam


@kernel(error_model="numpy")
def film_xy(fp, xd, yd, vxd, vyd):
    """The film at the damper station: (fx, fy, fr, ft, eps, state, contact, d_r, k_r, rub).

    ``fp``: film parameter vector (:attr:`FilmModel.vector`); ``xd, yd`` [m], ``vxd, vyd`` [m/s]
    the damper-station displacement and velocity. fx, fy [N] enter the left-hand side (eq. 12);
    ``eps = e / c_s``; ``rub`` [N] the contact part of F_r while ``contact``, else 0.
    """
    e = math.sqrt(xd * xd + yd * yd)
    if e > 0.0:
        ux, uy = xd / e, yd / e
    else:
        ux, uy = 1.0, 0.0
    edot = ux * vxd + uy * vyd
    vt = ux * vyd - uy * vxd
    c_s = fp[FP_C_S]
    state = int(fp[FP_STATE])
    if fp[FP_MODE] == MODE_SINGLE:
        fr, ft, d_r, k_r, rub = film_rt(fp[FP_A], c_s, e, edot, vt, fp[FP_VD], fp[FP_EPS_MAX], fp[FP_K])
        contact = e > c_s
        if state == STATE_FROM_E:
            if e > c_s:
                state = BOTH_BOSSES
            elif e > fp[FP_C_IN]:
                state = INNER_BOSSES
            else:
                state = SUSPENSION
    else:
        fr, ft, d_r, k_r, rub, lam = _series_rt(fp, e, edot, vt)
        inner = lam * e > fp[FP_C_IN]
        outer = (1.0 - lam) * e > fp[FP_C_OUT]
        contact = inner and outer
        if not contact:
            rub = 0.0
        if state == STATE_FROM_SPLIT:
            state = contact_state(inner, outer)
    fx = fr * ux - ft * uy
    fy = fr * uy + ft * ux
    return fx, fy, fr, ft, e / c_s, state, contact, d_r, k_r, rub


@kernel(error_model="numpy")
def _film_many(fp, xd, yd, vxd, vyd, out, state, contact):
    for i in range(xd.size):
        fx, fy, fr, ft, eps, st, ct, d_r, k_r, rub = film_xy(fp, xd[i], yd[i], vxd[i], vyd[i])
        out[0, i], out[1, i], out[2, i], out[3, i], out[4, i], out[5, i] = fx, fy, fr, ft, eps, rub
        state[i] = st
        contact[i] = ct


class FilmForce(NamedTuple):
    """Film force samples (arrays, or 0-d arrays for scalar input)."""

    fx: np.ndarray       # [N] film reaction on the left-hand side, x (eq. 12)
    fy: np.ndarray       # [N] film reaction on the left-hand side, y (eq. 12)
    fr: np.ndarray       # [N] radial force, positive restoring (eq. 10), incl. rub
    ft: np.ndarray       # [N] tangential force, positive opposing forward whirl (eq. 11)
    eps: np.ndarray      # [-] e / c_s, over the squeezed clearance (FilmModel.squeezed_clearance)
    state: np.ndarray    # int: SUSPENSION, INNER_BOSSES, OUTER_BOSSES, BOTH_BOSSES (ring_states)
    contact: np.ndarray  # bool: rub (e beyond c_s)
    rub_force: np.ndarray  # [N] the contact part of fr while contact, else 0


@dataclass(frozen=True)
class FilmModel:
    """Everything the film force needs (SI units), derived from :class:`DamperParameters`.

    ``a = mu R L^3`` [N s m^2]; ``squeezed_clearance`` c_s [m]: the clearance of the film the
    journal squeezes in this configuration (the single film's; c for the series films), the
    journal's radial play (rub beyond it) and the reference of ``eps = e / c_s``; ``inner_clearance``
    c_in = c - h00 and ``outer_clearance`` c_out = h00 [m] (eq. 8-9, c = ``damper.clearance``);
    ``seepage_velocity`` v_d [m/s] (0 for an SFD); ``series``: the two ring films in series
    (suspension/auto; dynamic: the centred films are in series too); ``state``: the forced state
    code, or STATE_FROM_E / STATE_FROM_SPLIT / STATE_FROM_RING; dynamic ring only (:mod:`ring`):
    ``boss_stiffness`` k_b [N/m] of a boss row (:func:`boss_contact.boss_stiffness`), ``boss_height`` h00
    [m] (the films between the bosses are h00 thicker than the boss gaps c_in, c_out); with
    ``damper.seepage = holes`` (:mod:`seepage`): ``pressure_scale`` kp = 3 mu L^2 / (4 pi) [Pa s m]
    of :func:`mean_pressure`, the hole law's ``hole_viscous`` a_h [Pa s/m] and ``hole_orifice`` b_h
    [kg/m^3], and ``hole_area_ratio`` beta [-] (all 0: v_d given); ``ring_mass`` m_r = rho_r 2 pi R
    h01 L [kg] (0: the massless ring).
    """

    damper_type: str
    ring_state: str
    a: float
    squeezed_clearance: float
    inner_clearance: float
    outer_clearance: float
    seepage_velocity: float
    eps_max: float
    contact_stiffness: float
    series: bool
    state: int
    boss_stiffness: float = 0.0
    boss_height: float = 0.0
    pressure_scale: float = 0.0
    hole_viscous: float = 0.0
    hole_orifice: float = 0.0
    hole_area_ratio: float = 0.0
    ring_mass: float = 0.0

    @classmethod
    def from_parameters(cls, damper: DamperParameters) -> "FilmModel":
        """Build the film of ``damper.type`` / ``damper.ring_state`` (see the module docstring)."""
        d = damper
        c, h00 = d.clearance, d.boss_height
        a = d.viscosity * d.radius * d.length ** 3
        c_in, c_out = c - h00, min(h00, c)
        common = dict(damper_type=d.type, ring_state=d.ring_state, a=a, eps_max=d.eps_max,
                      contact_stiffness=d.contact_stiffness)
        if d.type == "sfd":
            return cls(**common, squeezed_clearance=c, inner_clearance=c, outer_clearance=0.0,
                       seepage_velocity=0.0, series=False, state=SUSPENSION)
        vd = d.seepage_velocity
        if d.seepage == "holes":
            if d.ring_state != "dynamic":
                raise ParameterError(
                    f"parameter damper.seepage = 'holes' needs damper.ring_state = 'dynamic' (two films with "
                    f"their own pressures), not {d.ring_state!r}; allowed: damper.seepage = 'given' for it")
            vd = 0.0
        common.update(inner_clearance=max(c_in, 0.0), outer_clearance=c_out, seepage_velocity=vd)
        rs = d.ring_state
        if rs in ("suspension", "auto") and c_in <= 0.0:
            if rs == "suspension":
                raise ParameterError(
                    f"parameter damper.ring_state = 'suspension' needs a free inner film: damper.clearance "
                    f"= {c:g} m must exceed damper.boss_height = {h00:g} m (c_in = c - h00 > 0, eq. 9)")
            rs = "both_bosses"  # auto with no free play: the clamped ring
        if rs == "dynamic":
            return cls._dynamic(d, common)
        if rs == "reduced":
            return cls(**common, squeezed_clearance=c, series=False, state=STATE_FROM_E)
        if rs in ("suspension", "auto"):
            return cls(**common, squeezed_clearance=c, series=True,
                       state=SUSPENSION if rs == "suspension" else STATE_FROM_SPLIT)
        if rs == "inner_bosses":
            return cls(**common, squeezed_clearance=c_out, series=False, state=INNER_BOSSES)
        if rs == "outer_bosses":
            if c_in <= 0.0:
                raise ParameterError(
                    f"parameter damper.ring_state = 'outer_bosses' needs a free inner film: damper.clearance "
                    f"= {c:g} m must exceed damper.boss_height = {h00:g} m (c_in = c - h00 > 0, eq. 9)")
            return cls(**common, squeezed_clearance=c_in, series=False, state=OUTER_BOSSES)
        return cls(**common, squeezed_clearance=c, series=False, state=BOTH_BOSSES)

    @classmethod
    def _dynamic(cls, d: DamperParameters, common: dict) -> "FilmModel":
        c, h00 = d.clearance, d.boss_height
        if not (0.0 < h00 < c) or d.viscosity <= 0.0:
            raise ParameterError(
                f"parameter damper.ring_state = 'dynamic' needs two films: damper.boss_height = {h00:g} m must lie "
                f"in (0, damper.clearance = {c:g} m) (c_out = h00 > 0, c_in = c - h00 > 0, eq. 8-9) and "
                f"damper.viscosity = {d.viscosity:g} Pa s must be > 0 (the massless ring's balance)")
        if d.ring_thickness <= 0.0:
            raise ParameterError(f"parameter damper.ring_thickness = {d.ring_thickness:g} m must be > 0 for "
                                 "damper.ring_state = 'dynamic' (the ring's bending stiffness between bosses)")
        k_b = boss_stiffness(d.radius, d.length, d.ring_thickness, d.ring_modulus, d.boss_count)
        holes = {}
        if d.seepage == "holes":
            a_h, b_h, beta = hole_coefficients(d.viscosity, d.ring_thickness, d.radius, d.length, d.hole_count,
                                               d.hole_diameter, d.oil_density, d.discharge_coefficient)
            holes = dict(pressure_scale=3.0 * d.viscosity * d.length ** 2 / (4.0 * math.pi), hole_viscous=a_h,
                         hole_orifice=b_h, hole_area_ratio=beta)
        mass = d.ring_density * 2.0 * math.pi * d.radius * d.ring_thickness * d.length
        return cls(**common, squeezed_clearance=c, series=True, state=STATE_FROM_RING, boss_stiffness=k_b,
                   boss_height=h00, ring_mass=mass, **holes)

    @property
    def dynamic(self) -> bool:
        """True for the ring as its own body (:mod:`ring`)."""
        return self.state == STATE_FROM_RING

    @property
    def vector(self) -> np.ndarray:
        """The float64 parameter vector the numba kernels take (layout ``FP_*``)."""
        v = np.zeros(FP_SIZE)
        v[FP_MODE] = MODE_DYNAMIC if self.dynamic else MODE_SERIES if self.series else MODE_SINGLE
        v[FP_A], v[FP_C_S] = self.a, self.squeezed_clearance
        v[FP_C_IN], v[FP_C_OUT] = self.inner_clearance, self.outer_clearance
        v[FP_VD], v[FP_EPS_MAX], v[FP_K] = self.seepage_velocity, self.eps_max, self.contact_stiffness
        v[FP_STATE], v[FP_K_BOSS], v[FP_H00] = self.state, self.boss_stiffness, self.boss_height
        v[FP_P_MEAN], v[FP_HOLE_A] = self.pressure_scale, self.hole_viscous
        v[FP_HOLE_B], v[FP_HOLE_BETA] = self.hole_orifice, self.hole_area_ratio
        v[FP_RING_MASS] = self.ring_mass
        return v

    @property
    def centred_damping(self) -> float:
        """Film damping at e = 0 [N s/m]: ``pi A / (2 c_s^3)`` (series films: in series, the dynamic
        ring's films with their clearances between the bosses)."""
        if self.series:
            d_in = math.pi * self.a / (2.0 * (self.inner_clearance + self.boss_height) ** 3)
            d_out = math.pi * self.a / (2.0 * (self.outer_clearance + self.boss_height) ** 3)
            return d_in * d_out / (d_in + d_out)
        return math.pi * self.a / (2.0 * self.squeezed_clearance ** 3)


def _as_float_array(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"film input {name} = {value!r} is not finite; allowed: finite numbers [m or m/s]")
    return arr


def film_force(model: FilmModel, xd, yd, vxd, vyd) -> FilmForce:
    """Film force at damper-station displacement (xd, yd) [m] and velocity (vxd, vyd) [m/s].

    Arrays or scalars, broadcast together (many rigs or samples at once); returns
    :class:`FilmForce` arrays of the broadcast shape. Not for the dynamic ring (its force needs
    the ring's position: :mod:`ersfd_rig.physics.ring`).
    """
    if model.dynamic:
        raise ParameterError("film_force: damper.ring_state = 'dynamic' has no film force of the journal alone; "
                             "use ersfd_rig.physics.ring (the ring's position is a state of its own)")
    arrays = np.broadcast_arrays(*(_as_float_array(n, v) for n, v in
                                   (("xd", xd), ("yd", yd), ("vxd", vxd), ("vyd", vyd))))
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(a).ravel() for a in arrays]
    n = flat[0].size
    out = np.empty((6, n))
    state = np.empty(n, dtype=np.int64)
    contact = np.empty(n, dtype=np.bool_)
    _film_many(model.vector, *flat, out, state, contact)
    fx, fy, fr, ft, eps, rub = (o.reshape(shape) for o in out)
    return FilmForce(fx, fy, fr, ft, eps, state.reshape(shape), contact.reshape(shape), rub)


def radial_tangential(model: FilmModel, e, e_dot, whirl_rate) -> tuple[np.ndarray, np.ndarray]:
    """(F_r, F_t) [N] at eccentricity e [m], radial rate e_dot [m/s], whirl rate phidot [rad/s].

    Eq. 10-11 with model.md's corrections and this model's ring state, rub included; the same
    kernel as :func:`film_force` (the journal placed on the +x axis).
    """
    e = _as_float_array("e", e)
    if np.any(e < 0.0):
        raise ParameterError(f"film input e = {e!r} must be >= 0 m")
    e, e_dot, w = np.broadcast_arrays(e, _as_float_array("e_dot", e_dot),
                                      _as_float_array("whirl_rate", whirl_rate))
    f = film_force(model, e, 0.0 * e, e_dot, e * w)
    return f.fr, f.ft
