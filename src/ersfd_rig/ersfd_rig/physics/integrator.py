"""Time integration of the rotor-ERSFD rig (eq. 15 with the film of eq. 10-12 and the supports).

Model
-----
State ``y = [q, q']`` with ``q = [x, y, theta_x, theta_y]`` (m, m, rad, rad)::

    M q'' + (C + omega G) q' + K q + T_d^T F_film(T_d q, T_d q') = f_u(phi, omega, alpha)

M, K, C, G and the station maps come from :class:`ersfd_rig.physics.rotor.RotorModel`; the film
(:mod:`oil_film`) acts at the damper station z = l2; with ``supports.model = rolling_element``
the term ``K q`` is replaced by the three supports' reactions of :mod:`rolling_bearing` (the
support damping c_i stays in C). Unbalance with the angular-acceleration term (model.md):
``F_x = delta (w^2 cos a + alpha sin a)``, ``F_y = delta (w^2 sin a - alpha cos a)``,
``a = phi + unbalance.phase``; with plane masses delta and phase are the static unbalance's
|U_s|, arg U_s and a couple unbalance U_c adds the moments (:mod:`ersfd_rig.physics.unbalance`).

Speed profile
-------------
Each :meth:`Simulation.advance` is a command: omega ramps at ``acceleration`` [rad/s^2] toward
``target_speed`` [rad/s] and then holds it; ``phi = integral omega dt`` in closed form. The
integrator lands a step exactly on the instant the target is reached (alpha jumps there).
``acceleration = 0`` holds the present speed.

Numerics
--------
Dormand-Prince 5(4) (numba, :mod:`_integrator_kernels`) with local extrapolation, Shampine's
quartic dense output for the samples, error control on ``atol_i + rtol |y_i|`` with
``atol = rtol * scale`` (scale: the squeezed clearance c_s for x, y, c_s / l2 for the tilts, times
omega_0 = sqrt(K11/m) for the rates), and a stiffness cap (model.md Numerics): each step is at
most ``2.5 / (d_r/m_d + sqrt(k_r/m_d))`` with d_r, k_r the film's local radial squeeze damping
and radial stiffness (rub included) at the step's start and m_d the rotor's effective mass at
the damper station (about 9 kg for Table 1), inside DP5's stability region as e/c -> 1.

A non-finite state, a step-size underflow, a damper eccentricity beyond 50 squeezed clearances c_s or
too many steps raise :class:`DivergenceError` with the time and the reason; nothing returns NaN.
A rub (e beyond c_s) is not an error: it is reported by the ``contact`` samples and counted
as contact events.

Chunks
------
The stepper's state (time, state, FSAL derivative, proposed step, the last step's dense-output
polynomial) is carried between chunks, and steps are never cut at chunk ends: a chunk ends after
the step that covers its last sample and the next chunk resumes there. So consecutive chunks
with the same command reproduce one long run exactly (identical steps; sample times come from an
integer sample counter while the sample rate stays the same). A new command at a chunk boundary
recomputes the state exactly at the boundary (one RK step from the start of the step that
overshot it) and continues from there.

Start state
-----------
``start="rest"`` (default): q = q' = 0, the static equilibrium (the rig has no gravity load).
``start="orbit"``: the steady synchronous orbit of the linearised rig at the start speed (the
film replaced by its centred damping ``pi mu R L^3 / (2 c^3)``, rolling bearings by their
equivalent k_i), which is the exact steady state when the film is off; it shortens the start
transient otherwise. Or an explicit ``(q, q_dot)`` pair.
"""
from __future__ import annotations

import cmath
import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ersfd_rig.physics import _integrator_kernels as kn
from ersfd_rig.physics.oil_film import FilmModel
from ersfd_rig.physics.parameters import ParameterError, RigParameters
from ersfd_rig.physics.rolling_bearing import RollingBearingSupports
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.stepper import DivergenceError, SpeedProfile, Stepper  # noqa: F401 (DivergenceError is public here too)

MAX_SAMPLE_RATE = 50_000.0
"""Highest output rate [Hz]."""
MAX_CHUNK_SAMPLES = 20_000_000
MAX_STEPS_PER_SECOND = 50_000_000  # guard per simulated second of a chunk (plus a floor), above a stiff rub's
DEFAULT_RTOL = 1e-7
DEFAULT_MAX_STEP = 0.01            # s

@dataclass(frozen=True)
class Chunk:
    """Samples of one :meth:`Simulation.advance` (or a batch: a leading rig axis on every array).

    ``t`` (n,) [s]; ``q`` (n, 4) [m, m, rad, rad]; ``q_dot`` (n, 4) [m/s, rad/s]; ``ring`` (n, 2)
    [m] the dynamic ring's centre (x_r, y_r) (0 for the other ring models); ``journal`` (n, 2) [m]
    the damper station's displacement (x_d, y_d) the film sees; ``phi`` [rad],
    ``omega`` [rad/s], ``alpha`` [rad/s^2] (n,); ``stations`` (n, len(station_z), 2) [m]
    displacements at the requested axial positions ``station_z`` [m]; ``support_force``
    (n, 3, 2) [N] the reaction of supports 1, 2, 3 (k_i u + c_i u' or the bearing model's,
    the load the rotor puts on them); film (eq. 10-12): ``film_fx, film_fy, film_fr, film_ft``
    [N], ``film_eps`` = e / c_s [-] (over the squeezed clearance, :mod:`oil_film`),
    ``film_e`` the damper-station eccentricity e [m], ``film_whirl`` its whirl rate phidot
    [rad/s] (0 at e < 1e-15 m), ``film_rub_force`` [N] the contact part of F_r while it rubs,
    ``film_vd`` [m/s] the inner film's seepage velocity v_d, positive outflow (``damper.seepage_velocity``,
    or the holes' flow with ``damper.seepage = holes``), ``film_state`` (int codes of
    :mod:`ring_states`), ``contact`` (bool, the rub);
    ``contact_events``: rub onsets among the samples; ``steps``/``rejected``: integrator steps.
    """

    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    ring: np.ndarray
    journal: np.ndarray
    phi: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    station_z: tuple
    stations: np.ndarray
    support_force: np.ndarray
    film_fx: np.ndarray
    film_fy: np.ndarray
    film_fr: np.ndarray
    film_ft: np.ndarray
    film_eps: np.ndarray
    film_e: np.ndarray
    film_whirl: np.ndarray
    film_rub_force: np.ndarray
    film_vd: np.ndarray
    film_state: np.ndarray
    contact: np.ndarray
    contact_events: np.ndarray | int
    steps: np.ndarray | int
    rejected: np.ndarray | int


def station_displacement(q: np.ndarray, z: float) -> np.ndarray:
    """(..., 2) displacement [m] at axial position z [m]: ``(x + z theta_y, y - z theta_x)``."""
    return np.stack([q[..., 0] + z * q[..., 3], q[..., 1] - z * q[..., 2]], axis=-1)


def station_displacements(q: np.ndarray, station_z) -> np.ndarray:
    """(..., len(station_z), 2) displacements [m] at the axial positions ``station_z`` [m]: the
    :func:`station_displacement` of every station at once."""
    z = np.asarray(station_z, dtype=float)
    out = np.empty(q.shape[:-1] + (z.size, 2))
    np.multiply(q[..., 3:4], z, out=out[..., 0])
    out[..., 0] += q[..., 0:1]
    np.multiply(q[..., 2:3], -z, out=out[..., 1])
    out[..., 1] += q[..., 1:2]
    return out


def _check(name: str, value, lo: float, hi: float, unit: str, lo_open: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is not a number; allowed: "
                             f"{'(' if lo_open else '['}{lo:g}, {hi:g}] {unit}") from None
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo):
        raise ParameterError(f"{name} = {value!r} {unit} is out of range; allowed: "
                             f"{'(' if lo_open else '['}{lo:g}, {hi:g}] {unit}")
    return v


def rig_vector(params: RigParameters) -> tuple[np.ndarray, RotorModel, FilmModel]:
    """The numba rig vector (layout ``RP_*`` of :mod:`_integrator_kernels`) of one rig, with
    the models it came from (the film's own vector is ``film.vector``)."""
    rotor = RotorModel.from_parameters(params)
    film = FilmModel.from_parameters(params.damper)
    rp = np.zeros(kn.RP_SIZE)
    Minv = np.linalg.inv(rotor.M)
    rp[kn.RP_MINV:kn.RP_MINV + 16] = Minv.ravel()
    rp[kn.RP_K:kn.RP_K + 16] = rotor.K.ravel()
    rp[kn.RP_C:kn.RP_C + 16] = rotor.C.ravel()
    rp[kn.RP_G:kn.RP_G + 16] = rotor.G.ravel()
    rp[kn.RP_L2] = rotor.damper_z
    rp[kn.RP_Z:kn.RP_Z + 3] = rotor.support_z
    rp[kn.RP_KS:kn.RP_KS + 3] = rotor.support_stiffness
    rp[kn.RP_CS:kn.RP_CS + 3] = rotor.support_damping
    u = rotor.unbalance
    rp[kn.RP_DELTA], rp[kn.RP_PHASE] = abs(u.static), cmath.phase(u.static)
    rp[kn.RP_COUPLE], rp[kn.RP_COUPLE_PHASE] = abs(u.couple), cmath.phase(u.couple)
    Td = rotor.damper_matrix
    rp[kn.RP_MEFF] = 1.0 / float(Td[0] @ Minv @ Td[0])
    rp[kn.RP_NSTATE] = kn.N_MAX if film.dynamic else kn.N_STATE
    if params.supports.model == "rolling_element":
        rp[kn.RP_SUPMODEL] = kn.SUP_ROLLING
        bearings = RollingBearingSupports.from_parameters(params.bearing, rotor.support_stiffness)
        rp[kn.RP_BEAR:kn.RP_BEAR + bearings.matrix.size] = bearings.matrix.ravel()
    return rp, rotor, film


def tolerance_scale(rotor: RotorModel, film: FilmModel) -> np.ndarray:
    """(10,) state scales: c_s [m] for x, y, c_s / l2 [rad] for tilts, times omega_0 for the rates,
    and c_out [m] for the dynamic ring's centre (unused by the other models)."""
    c, l2 = film.squeezed_clearance, rotor.damper_z
    w0 = math.sqrt(rotor.K[0, 0] / rotor.M[0, 0])
    pos = np.array([c, c, c / l2, c / l2])
    ring = np.full(kn.N_MAX - kn.N_STATE, film.outer_clearance if film.dynamic else c)
    return np.concatenate([pos, pos * w0, ring])


def ring_split(film: FilmModel) -> float:
    """The dynamic ring's share of the journal's small motion [-]: centred films in series carry
    one force, ``d_in (v_j - w) = d_out w``, so ``u_r = u_j d_in / (d_in + d_out)`` (d = pi A / (2 c^3),
    c the films' clearances between the bosses, c_in + h00 and c_out + h00)."""
    h00 = film.boss_height
    d_in, d_out = (1.0 / (film.inner_clearance + h00) ** 3, 1.0 / (film.outer_clearance + h00) ** 3)
    return d_in / (d_in + d_out)


def linear_orbit(params: RigParameters, omega: float, phi: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(q, q_dot) on the steady synchronous orbit of the linearised rig at speed omega [rad/s].

    Solves ``(K - w^2 M + i w (C + C_film + w G)) Q = F`` (F = w^2 [U_s, -i U_s, i U_c, U_c], the
    synchronous unbalance of :mod:`ersfd_rig.physics.unbalance`) with the film's centred damping
    C_film at the damper station; ``q = Re(Q e^{i phi})``.
    """
    rotor = RotorModel.from_parameters(params)
    film = FilmModel.from_parameters(params.damper)
    Td = rotor.damper_matrix
    Cf = film.centred_damping * (Td.T @ Td)
    w = float(omega)
    Z = rotor.K - w * w * rotor.M + 1j * w * (rotor.C + Cf + w * rotor.G)
    F = rotor.unbalance.synchronous_amplitude(w)
    Q = np.linalg.solve(Z, F) * np.exp(1j * phi)
    return Q.real.copy(), (1j * w * Q).real.copy()


def _initial_state(params, start, omega0, phi0, film: FilmModel) -> np.ndarray:
    """The (N_ALLOC,) start state: q, q_dot and the dynamic ring's centre (its linear share of the
    damper station's displacement, :func:`ring_split`; centred at rest); no ring velocity carried
    yet (a ring with mass starts on the massless balance)."""
    q, qd = _initial_motion(params, start, omega0, phi0)
    ring = np.zeros(kn.N_MAX - kn.N_STATE)
    if film.dynamic:
        ring = ring_split(film) * station_displacement(q, params.station_z("damper"))
    return np.concatenate([q, qd, ring, [0.0, 0.0, math.nan]])


def _initial_motion(params, start, omega0, phi0):
    if isinstance(start, str):
        if start == "rest":
            return np.zeros(4), np.zeros(4)
        if start == "orbit":
            return linear_orbit(params, omega0, phi0)
        raise ParameterError(f"start = {start!r}; allowed: 'rest', 'orbit' or a (q, q_dot) pair")
    try:
        q, qd = (np.asarray(a, float).reshape(4) for a in start)
    except (TypeError, ValueError):
        raise ParameterError(f"start = {start!r}; allowed: 'rest', 'orbit' or a (q, q_dot) pair of 4 "
                             "numbers each [m, m, rad, rad] and [m/s, m/s, rad/s, rad/s]") from None
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
        raise ParameterError(f"start = {start!r} is not finite")
    return q, qd


_PER_RIG = ("q", "q_dot", "ring", "journal", "phi", "omega", "alpha", "stations", "support_force", "film_fx", "film_fy",
            "film_fr", "film_ft", "film_eps", "film_e", "film_whirl", "film_rub_force", "film_vd", "film_state", "contact")


def _chunk(ts, out, station_z, prev_contact) -> Chunk:
    """The batch :class:`Chunk` of a run's raw output arrays (rig axis first)."""
    Y = out["Y"]
    q, qd = Y[..., :4], Y[..., 4:8]
    stations = station_displacements(q, station_z)
    contact = out["contact"]
    before = np.concatenate([prev_contact[:, None], contact[:, :-1]], axis=1)
    F = out["F"]
    return Chunk(t=ts, q=q, q_dot=qd, ring=Y[..., 8:10], journal=F[..., kn.OF_XD:kn.OF_YD + 1],
                 phi=out["P"][..., 0], omega=out["P"][..., 1], alpha=out["P"][..., 2],
                 station_z=station_z, stations=stations,
                 support_force=out["S"].reshape(out["S"].shape[:-1] + (3, 2)),
                 film_fx=F[..., kn.OF_FX], film_fy=F[..., kn.OF_FY], film_fr=F[..., kn.OF_FR],
                 film_ft=F[..., kn.OF_FT], film_eps=F[..., kn.OF_EPS], film_e=F[..., kn.OF_E],
                 film_whirl=F[..., kn.OF_WHIRL], film_rub_force=F[..., kn.OF_RUB], film_vd=F[..., kn.OF_VD],
                 film_state=out["state"], contact=contact,
                 contact_events=np.sum(contact & ~before, axis=1), steps=out["steps"],
                 rejected=out["rejected"])


def _station_list(params: RigParameters, stations) -> tuple:
    try:
        return tuple(params.station_z(s) for s in stations)
    except (KeyError, TypeError, ValueError):
        raise ParameterError(f"stations = {stations!r}; allowed: axial positions z [m] or station names "
                             "damper, disk, support1, support2, support3") from None


class _Clock:
    """Sample times from an integer counter, so chunks at one rate tile one long grid exactly."""

    def __init__(self, t0: float):
        self.base, self.rate, self.count = float(t0), None, 0

    def times(self, fs: float, n: int) -> np.ndarray:
        if fs != self.rate:
            self.base, self.rate, self.count = self.now, fs, 0
        ts = self.base + np.arange(self.count + 1, self.count + n + 1) / fs
        self.count += n
        return ts

    @property
    def now(self) -> float:
        return self.base if self.rate is None else self.base + self.count / self.rate


def _per_rig(name: str, value, n_rig: int, lo: float, hi: float, unit: str) -> list[float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):   # the node's case, every chunk
        return [_check(name, value, lo, hi, unit)] * n_rig
    arr = np.asarray(value, dtype=float) if np.ndim(value) <= 1 else None
    if arr is None or arr.size not in (1, n_rig):
        raise ParameterError(f"{name} = {value!r} must be a number or {n_rig} numbers [{unit}]")
    return [_check(name, v, lo, hi, unit) for v in np.broadcast_to(arr.ravel(), (n_rig,))]


class BatchSimulation:
    """N rigs stepped together in chunks (parameter studies); each rig has its own adaptive step,
    the output grid is common and the rigs run in parallel.

    ``rigs``: N parameter sets (e.g. ``[base.replace(**{"damper.clearance": c}) for c in cs]``);
    ``start``: ``"rest"``, ``"orbit"`` or a ``(q, q_dot)`` pair for all (module docstring);
    ``omega0`` [rad/s] and ``phi0`` [rad]: the initial speeds and spin angles (a number or N);
    ``t0`` [s]: the start time; ``rtol``: the relative tolerance (absolute: ``rtol`` times the
    state scales of :func:`tolerance_scale`); ``max_step`` [s].
    """

    def __init__(self, rigs: Sequence[RigParameters], *, start="rest", omega0=0.0, phi0=0.0,
                 t0: float = 0.0, rtol: float = DEFAULT_RTOL, max_step: float = DEFAULT_MAX_STEP):
        rigs = list(rigs)
        if not rigs or not all(isinstance(p, RigParameters) for p in rigs):
            raise ParameterError(f"rigs = {rigs!r} must be a non-empty sequence of RigParameters "
                                 "(use load_parameters)")
        n = len(rigs)
        w0 = _per_rig("omega0", omega0, n, 0.0, 1e5, "rad/s")
        ph0 = _per_rig("phi0", phi0, n, -1e12, 1e12, "rad")
        t0 = _check("t0", t0, -1e12, 1e12, "s")
        rtol = _check("rtol", rtol, 1e-13, 1e-2, "")
        max_step = _check("max_step", max_step, 0.0, 1.0, "s", lo_open=True)
        self.rigs = tuple(rigs)
        rps, fps, scales, ys = [], [], [], []
        for p, w, ph in zip(rigs, w0, ph0):
            rp, rotor, film = rig_vector(p)
            rps.append(rp)
            fps.append(film.vector)
            scales.append(tolerance_scale(rotor, film))
            ys.append(_initial_state(p, start, w, ph, film))
        self._stepper = Stepper(rps, fps, scales, ys, t0, w0, ph0, rtol, max_step)
        self._clock = _Clock(t0)
        self._contact = np.zeros(n, dtype=bool)
        self.failed: dict = {}

    @property
    def time(self) -> float:
        """Time of the last sample [s] (t0 before the first chunk)."""
        return self._clock.now

    @property
    def speeds(self) -> np.ndarray:
        """(N, 3) rows (omega [rad/s], alpha [rad/s^2], phi [rad]) at :attr:`time`."""
        return np.array([SpeedProfile.at(pr, self.time) for pr in self._stepper.pr])

    def speed_of(self, r: int) -> tuple[float, float, float]:
        """Rig ``r``'s (omega [rad/s], alpha [rad/s^2], phi [rad]) at :attr:`time` (one row of :attr:`speeds`)."""
        return tuple(float(v) for v in SpeedProfile.at(self._stepper.pr[r], self.time))

    @property
    def states(self) -> np.ndarray:
        """(N, 10) states [q, q_dot, ring centre (0 unless dynamic)] at :attr:`time`."""
        return np.array([self._stepper.state_at(r, self.time) for r in range(len(self.rigs))])

    def change_rig(self, r: int, params: RigParameters) -> None:
        """Go on from :attr:`time` with rig ``r``'s parameters ``params`` and its present state (q,
        q_dot, speed): a fault that changes the rig suddenly (unbalance, clearance, oil viscosity).
        The rotor's structure (mass, inertia, supports) may change too; the state is kept as it is."""
        if not isinstance(params, RigParameters):
            raise ParameterError(f"params = {params!r} must be RigParameters (use load_parameters)")
        st = self._stepper
        t = self.time
        if st.st[r, kn.ST_T] > t:   # the last step overshot the chunk end: the state exactly at t
            kn.restep(st.rp[r], st.fp[r], st.pr[r], st.st[r], st.yold[r], t, st.y[r])
        rp, _, film = rig_vector(params)
        st.rp[r], st.fp[r] = rp, film.vector
        st._restart(r, t)
        self.rigs = self.rigs[:r] + (params,) + self.rigs[r + 1:]

    def drop(self, rows) -> None:
        """Stop stepping the rigs ``rows`` (indices; e.g. those that diverged): the remaining rigs
        keep their order and go on exactly as before."""
        rows = sorted(set(int(r) for r in rows))
        if len(rows) >= len(self.rigs):
            raise ParameterError(f"rows = {rows!r} would drop every rig of {len(self.rigs)}")
        self._stepper.drop(rows)
        keep = [r for r in range(len(self.rigs)) if r not in rows]
        self.rigs = tuple(self.rigs[r] for r in keep)
        self._contact = self._contact[keep]

    def _advance(self, duration, target_speed, acceleration, sample_rate, stations,
                 raise_divergence: bool = True) -> Chunk:
        n_rig = len(self.rigs)
        fs = _check("sample_rate", sample_rate, 0.0, MAX_SAMPLE_RATE, "Hz", lo_open=True)
        targets = _per_rig("target_speed", target_speed, n_rig, 0.0, 1e5, "rad/s")
        accels = _per_rig("acceleration", acceleration, n_rig, 0.0, 1e6, "rad/s^2")
        d = _check("duration", duration, 0.0, 1e6, "s", lo_open=True)
        n = int(round(d * fs))
        if n < 1:
            raise ParameterError(f"duration = {duration!r} s is shorter than one sample period 1/{fs:g} s")
        if n * n_rig > MAX_CHUNK_SAMPLES:
            raise ParameterError(f"duration * sample_rate * rigs = {n * n_rig} samples exceeds "
                                 f"{MAX_CHUNK_SAMPLES} per chunk; advance in shorter chunks")
        station_z = _station_list(self.rigs[0], stations)
        for r, (target, acc) in enumerate(zip(targets, accels)):
            self._stepper.command(r, self.time, target, acc)
        ts = self._clock.times(fs, n)
        max_steps = int(MAX_STEPS_PER_SECOND * n / fs) + 100_000
        out = self._stepper.run(ts, max_steps, raise_divergence)
        chunk = _chunk(ts, out, station_z, self._contact)
        self._contact[:] = chunk.contact[:, -1]
        self.failed = out["failed"]
        return chunk

    def advance(self, duration: float, target_speed, acceleration, sample_rate: float,
                stations: Sequence = ("damper",)) -> Chunk:
        """Run ``duration`` [s] (rounded to whole sample periods) under the speed command.

        omega ramps at ``acceleration`` [rad/s^2] (>= 0; 0 holds the present speed) toward
        ``target_speed`` [rad/s] (each a number or N numbers); samples at ``sample_rate`` [Hz]
        (<= 50 kHz) at times ``time + k / sample_rate``, k = 1..n; ``stations``: axial positions
        [m] or station names for :attr:`Chunk.stations`. Returns a :class:`Chunk` with a leading
        rig axis on every per-rig array.
        """
        return self._advance(duration, target_speed, acceleration, sample_rate, stations)

    def advance_tolerant(self, duration: float, target_speed, acceleration, sample_rate: float,
                         stations: Sequence = ("damper",)) -> tuple[Chunk, dict]:
        """As :meth:`advance`, but a rig that diverges does not stop the others: returns the chunk
        and ``{row: DivergenceError}`` of the rigs that failed (their rows of the chunk are not
        valid; :meth:`drop` them before the next chunk)."""
        chunk = self._advance(duration, target_speed, acceleration, sample_rate, stations, raise_divergence=False)
        return chunk, self.failed


class Simulation(BatchSimulation):
    """One rig stepped in real-time chunks (the simulator node's engine); see :class:`BatchSimulation`."""

    def __init__(self, params: RigParameters, *, start="rest", omega0: float = 0.0, phi0: float = 0.0,
                 t0: float = 0.0, rtol: float = DEFAULT_RTOL, max_step: float = DEFAULT_MAX_STEP):
        if not isinstance(params, RigParameters):
            raise ParameterError(f"params = {params!r} must be RigParameters (use load_parameters)")
        super().__init__([params], start=start, omega0=omega0, phi0=phi0, t0=t0, rtol=rtol,
                         max_step=max_step)
        self.params = params

    def change_parameters(self, params: RigParameters) -> None:
        """Go on from :attr:`time` with the rig ``params`` and the present state (q, q_dot, speed):
        a fault that changes the rig suddenly (unbalance, clearance, oil viscosity). The rotor's
        structure (mass, inertia, supports) may change too; the state is kept as it is."""
        self.change_rig(0, params)
        self.params = params

    @property
    def speed(self) -> tuple[float, float, float]:
        """(omega [rad/s], alpha [rad/s^2], phi [rad]) at :attr:`time`."""
        return tuple(float(v) for v in self.speeds[0])

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q_dot) at :attr:`time`."""
        y = self.states[0]
        return y[:4], y[4:8]

    def advance(self, duration: float, target_speed: float, acceleration: float, sample_rate: float,
                stations: Sequence = ("damper", "disk")) -> Chunk:
        """As :meth:`BatchSimulation.advance`, for the one rig: arrays without the rig axis."""
        return rig_chunk(self._advance(duration, target_speed, acceleration, sample_rate, stations), 0)


def rig_chunk(chunk: Chunk, r: int) -> Chunk:
    """Rig ``r``'s part of a batch :class:`Chunk`: the arrays without the rig axis (views, no copy)."""
    per_rig = {f: getattr(chunk, f)[r] for f in _PER_RIG}
    return dataclasses.replace(chunk, **per_rig, contact_events=int(chunk.contact_events[r]),
                               steps=int(chunk.steps[r]), rejected=int(chunk.rejected[r]))


def simulate_batch(rigs: Sequence[RigParameters], duration: float, target_speed, acceleration,
                   sample_rate: float, *, omega0=0.0, start="rest", stations: Sequence = ("damper",),
                   rtol: float = DEFAULT_RTOL, max_step: float = DEFAULT_MAX_STEP) -> Chunk:
    """One chunk of a fresh :class:`BatchSimulation` from t = 0 (see there)."""
    sim = BatchSimulation(rigs, start=start, omega0=omega0, rtol=rtol, max_step=max_step)
    return sim.advance(duration, target_speed, acceleration, sample_rate, stations)


def run_up(params: RigParameters, w_start: float, w_end: float, alpha: float, sample_rate: float, *,
           start="orbit", stations: Sequence = ("damper", "disk"), rtol: float = DEFAULT_RTOL,
           max_step: float = DEFAULT_MAX_STEP) -> Chunk:
    """A speed ramp from ``w_start`` to ``w_end`` [rad/s] at ``alpha`` > 0 [rad/s^2] (or a coast-down).

    Starts on the linearised steady orbit at w_start (``start="orbit"``) and lasts
    ``|w_end - w_start| / alpha`` seconds, sampled at ``sample_rate`` [Hz].
    """
    a = _check("alpha", alpha, 0.0, 1e6, "rad/s^2", lo_open=True)
    w_end = _check("w_end", w_end, 0.0, 1e5, "rad/s")
    sim = Simulation(params, start=start, omega0=w_start, rtol=rtol, max_step=max_step)
    duration = abs(w_end - sim.speed[0]) / a
    return sim.advance(max(duration, 1.0 / sample_rate), w_end, a, sample_rate, stations)
