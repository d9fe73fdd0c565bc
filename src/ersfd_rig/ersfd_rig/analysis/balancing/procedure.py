"""The field balancing procedure on a rig that measures 1X vectors: reference run, one trial run
per plane, correction, verification, and the iteration the nonlinear damper asks for.

The rig is anything with ``channel_names`` and ``measure(label, masses, speeds)`` -> one
:class:`~ersfd_rig.analysis.balancing.one_x.SpeedReading` per speed, ``masses`` the plane masses
installed for that run (a tuple of (plane, complex m r [kg m]) beside the rig's own unbalance):
the node set over ROS (:mod:`ersfd_rig.nodes.balancing_client`) or the batched integrator
(:mod:`ersfd_rig.analysis.balancing.simulated_rig`). Measurement points are (speed, channel)
pairs, speeds outer.

Influence coefficients come from the trial runs (trial removed before the next), after the
slow-roll 1X (read at ``slow_roll_speed`` in the reference run) is subtracted. The correction
W minimises the residual R = A + H W (least squares or min-max). The verification run
measures the residual with W installed; the report sets it beside the prediction, and the
linearity error max |V - P| / max |A| says how far the squeeze film is from the linear
influence model. Iteration (the damper makes H depend on the amplitude): Broyden's secant
update through the last two runs, H += ((V_k - V_{k-1}) - H dW) dW^H / (dW^H dW), then the next
increment dW = argmin |V_k + H dW|; it stops when the largest 1X at the balance speeds has
fallen by ``target_reduction`` from the reference run, the residual unbalance meets ``grade``,
a verification did not improve on the one before (the better correction is put back and
verified again, so the last verification run is always of the corrections reported), or after
``max_corrections`` corrections.

Trial mass when none is given (:func:`suggest_trial`): the field's 30 % rule (a trial must change
the 1X by about 30 % in amplitude, or 30 deg in phase, to stand out of the run-to-run scatter;
e.g. Bently Nevada's and Jackson's field-balancing practice), sized through the rig's linear
model (film as its centred damping) at the point of the largest reference 1X, at angle 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ersfd_rig.analysis.balancing import iso21940
from ersfd_rig.analysis.balancing.influence import influence_from_trials
from ersfd_rig.analysis.balancing.notation import angle_deg, format_vector
from ersfd_rig.analysis.balancing.solvers import least_squares, min_max, residual
from ersfd_rig.physics.units import RPM_PER_RAD_S, UM_PER_M

TRIAL_CHANGE = 0.3       # the 30 % rule
G_MM_PER_KG_M = 1e6      # g mm per kg m


@dataclass(frozen=True)
class Run:
    """One run: its ``label``, the plane masses installed (N,) complex [kg m], the 1X per point
    (M,) complex [m] (slow roll subtracted), the readings, and the recording (if any)."""

    label: str
    masses: np.ndarray
    vectors: np.ndarray
    readings: tuple
    recording: str = ""

    @property
    def largest(self) -> float:
        return float(np.max(np.abs(self.vectors)))

    def to_dict(self) -> dict:
        return dict(label=self.label, masses=[format_vector(m) for m in self.masses],
                    largest_1x_um=self.largest * UM_PER_M, vectors_um=[format_vector(v * UM_PER_M) for v in self.vectors],
                    dwell_s=[r.dwell for r in self.readings], settled=[bool(r.settled) for r in self.readings],
                    recording=self.recording)


@dataclass(frozen=True)
class Iteration:
    """One correction: the total installed (N,) [kg m], the predicted and measured residual (M,) [m]."""

    corrections: np.ndarray
    predicted: np.ndarray
    measured: np.ndarray
    before: np.ndarray

    @property
    def linearity_error(self) -> float:
        """max |measured - predicted| / max |1X before this correction| [-]."""
        return float(np.max(np.abs(self.measured - self.predicted)) / np.max(np.abs(self.before)))


@dataclass
class BalancingSession:
    """The procedure's state and steps (reference, trial, solve, verify, run): see the module docstring.

    ``planes``: station names or axial positions z [m]; ``speeds`` [rad/s]; ``trials``: one
    complex trial m r [kg m] per plane (or one for all), None: :func:`suggest_trial` per plane
    (needs ``suggest``, a callable (plane, speeds, reference run) -> complex trial);
    ``target_reduction`` [%]; ``grade`` [mm/s] or None; ``rotor_mass`` [kg], ``service_speed``
    [rad/s] and ``plane_z`` [m] for ISO 21940-11.
    """

    rig: object
    planes: Sequence
    speeds: Sequence[float]
    trials: Sequence[complex] | None = None
    method: str = "least_squares"
    max_mass: Sequence[float] | None = None
    slow_roll_speed: float | None = None
    target_reduction: float = 95.0
    grade: float | None = None
    max_corrections: int = 3
    rotor_mass: float = 1.0
    service_speed: float = 1.0
    plane_z: Sequence[float] = ()
    suggest: object = None
    on_run: object = None          # called with each Run as it completes (a command's progress line)
    runs: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    influence: np.ndarray | None = None
    slow_roll: np.ndarray | None = None
    stop_reason: str = ""
    kept: tuple = ()

    # --- the steps ---------------------------------------------------------------------------

    def _measure(self, label: str, masses: np.ndarray) -> Run:
        installed = tuple((p, complex(m)) for p, m in zip(self.planes, masses) if m != 0)
        readings, recording = self.rig.measure(label, installed, list(self.speeds))
        vectors = np.concatenate([r.vectors - (0 if self.slow_roll is None else self.slow_roll) for r in readings])
        run = Run(label, np.asarray(masses, complex), vectors, tuple(readings), recording)
        self.runs.append(run)
        if self.on_run is not None:
            self.on_run(run)
        return run

    def reference(self) -> Run:
        """The reference run (no masses); reads the slow roll first when a slow-roll speed is set."""
        if self.slow_roll_speed is not None:
            readings, _ = self.rig.measure("slow roll", (), [self.slow_roll_speed])
            self.slow_roll = readings[0].vectors
        return self._measure("reference", np.zeros(len(self.planes), complex))

    def trial_mass(self, k: int) -> complex:
        if self.trials is None:
            return complex(self.suggest(self.planes[k], self.speeds, self.runs[0]))
        return complex(self.trials[k] if len(self.trials) > 1 else self.trials[0])

    def trial(self, k: int) -> Run:
        """Trial run of plane k (0-based): its trial mass alone (the others removed)."""
        masses = np.zeros(len(self.planes), complex)
        masses[k] = self.trial_mass(k)
        return self._measure(f"trial {k + 1} ({self.planes[k]})", masses)

    def coefficients(self) -> np.ndarray:
        """H (M x N) [m / kg m] from the reference and the trial runs."""
        ref, trials = self.runs[0], self.runs[1:1 + len(self.planes)]
        masses = np.array([t.masses[k] for k, t in enumerate(trials)])
        self.influence = influence_from_trials(ref.vectors, np.array([t.vectors for t in trials]), masses)
        return self.influence

    def solve(self, vectors: np.ndarray) -> np.ndarray:
        """The correction increment dW [kg m] minimising |vectors + H dW| by the session's method."""
        if self.method == "min_max":
            return min_max(self.influence, vectors, self.max_mass)
        return least_squares(self.influence, vectors, max_mass=self.max_mass)

    def verify(self, corrections: np.ndarray) -> Run:
        """Verification run with ``corrections`` (total, (N,) [kg m]) installed."""
        return self._measure(f"verification {len(self.iterations) + 1}", corrections)

    # --- the procedure --------------------------------------------------------------------------

    def run(self) -> "BalanceResult":
        reference = self.reference()
        for k in range(len(self.planes)):
            self.trial(k)
        self.coefficients()
        before, total = reference, np.zeros(len(self.planes), complex)
        for _ in range(self.max_corrections):
            step = self.solve(before.vectors)
            check = self.verify(total + step)
            self.iterations.append(Iteration(total + step, residual(self.influence, before.vectors, step),
                                             check.vectors, before.vectors))
            if check.largest >= before.largest and len(self.iterations) > 1:
                # put the better correction back and check it: the last verification is of what is reported
                self.kept = (total, self.verify(total))
                self.stop_reason = "no improvement: the last correction raised the largest 1X; the one before is kept"
                break
            self.kept = (total + step, check)
            if self.reduction(check) >= self.target_reduction:
                self.stop_reason = f"target reduction {self.target_reduction:g} % reached"
                break
            if self.grade is not None and self.grade_achieved(check) <= self.grade:
                self.stop_reason = f"grade G {self.grade:g} met"
                break
            self._broyden(step, check.vectors - before.vectors)
            before, total = check, total + step
        else:
            self.stop_reason = f"{self.max_corrections} corrections made"
        return BalanceResult(self)

    def _broyden(self, step: np.ndarray, change: np.ndarray) -> None:
        h = self.influence
        self.influence = h + np.outer(change - h @ step, step.conj()) / np.vdot(step, step).real

    # --- figures -----------------------------------------------------------------------------

    def best(self) -> tuple[np.ndarray, Run]:
        """The corrections to install (N,) [kg m] and the last verification run, which is theirs."""
        return self.kept

    def reduction(self, run: Run) -> float:
        """Fall [%] of the largest 1X at the balance speeds from the reference run to ``run``."""
        return 100.0 * (1.0 - run.largest / self.runs[0].largest)

    def residual_unbalance(self, run: Run) -> np.ndarray:
        """(N,) complex unbalance [kg m] left at the planes, seen through H: -argmin |V + H U|."""
        return -least_squares(self.influence, run.vectors)

    def shares(self) -> np.ndarray:
        z = list(self.plane_z) or [0.0] * len(self.planes)   # unknown positions: equal shares
        return iso21940.plane_shares(z, 0.0)

    def grade_achieved(self, run: Run) -> float:
        u = self.residual_unbalance(run) * G_MM_PER_KG_M
        return iso21940.grade_achieved(u, self.shares(), self.rotor_mass, self.service_speed * RPM_PER_RAD_S)


def _plane_name(p) -> str:
    return p if isinstance(p, str) else f"{float(p):g}"


@dataclass(frozen=True)
class BalanceResult:
    """What ``balance run`` reports (the JSON contract's keys first)."""

    session: BalancingSession

    def to_dict(self) -> dict:
        s = self.session
        corrections, check = s.best()
        n_rpm = s.service_speed * RPM_PER_RAD_S
        grade = s.grade or 1.0
        u_per = iso21940.permissible_residual_unbalance(grade, s.rotor_mass, n_rpm)
        channels = list(s.rig.channel_names)
        points = [f"{c}@{w:g}" for w in s.speeds for c in channels]
        return dict(
            corrections=[dict(plane=_plane_name(p), mass_radius=abs(w), angle_deg=angle_deg(w))
                         for p, w in zip(s.planes, corrections)],
            reduction_percent=s.reduction(check),
            iterations=len(s.iterations),
            stop_reason=s.stop_reason,
            target_reduction_percent=s.target_reduction,
            speeds=list(map(float, s.speeds)), points=points,
            trials=[dict(plane=_plane_name(p), mass_radius=abs(s.runs[1 + k].masses[k]),
                         angle_deg=angle_deg(s.runs[1 + k].masses[k])) for k, p in enumerate(s.planes)],
            history=[dict(corrections=[format_vector(w) for w in it.corrections],
                          predicted_um=[format_vector(v * UM_PER_M) for v in it.predicted],
                          measured_um=[format_vector(v * UM_PER_M) for v in it.measured],
                          linearity_error_percent=100.0 * it.linearity_error,
                          largest_predicted_um=float(np.max(np.abs(it.predicted))) * UM_PER_M,
                          largest_measured_um=float(np.max(np.abs(it.measured))) * UM_PER_M)
                     for it in s.iterations],
            influence_um_per_kg_m=[[format_vector(h * UM_PER_M) for h in row] for row in s.influence],
            slow_roll_um=None if s.slow_roll is None else [format_vector(v * UM_PER_M) for v in s.slow_roll],
            iso=dict(rotor_mass_kg=s.rotor_mass, service_speed_rpm=n_rpm,
                     permissible_residual_unbalance_gmm=u_per, grade=grade,
                     plane_allocation_gmm=(s.shares() * u_per).tolist(),
                     residual_unbalance_gmm=(np.abs(s.residual_unbalance(check)) * G_MM_PER_KG_M).tolist(),
                     grade_achieved=s.grade_achieved(check)),
            runs=[r.to_dict() for r in s.runs])

    def format_text(self) -> str:
        d = self.to_dict()
        lines = ["corrections to install (all iterations together):"]
        lines += [f"  plane {c['plane']}: {c['mass_radius'] * G_MM_PER_KG_M:.4g} g mm ({c['mass_radius']:.4g} kg m) "
                  f"@ {c['angle_deg']:.1f} deg" for c in d["corrections"]]
        lines.append(f"largest 1X reduced by {d['reduction_percent']:.1f} % in {d['iterations']} "
                     f"correction(s); {d['stop_reason']}")
        for k, h in enumerate(d["history"]):
            lines.append(f"  correction {k + 1}: predicted largest {h['largest_predicted_um']:.3g} um, measured "
                         f"{h['largest_measured_um']:.3g} um, linearity error {h['linearity_error_percent']:.1f} %")
        last = d["history"][-1]
        lines.append("point               predicted      measured  (um@deg, last correction)")
        lines += [f"  {p:<18} {a:<14} {b}" for p, a, b in zip(d["points"], last["predicted_um"], last["measured_um"])]
        i = d["iso"]
        lines.append(f"ISO 21940-11: U_per = {i['permissible_residual_unbalance_gmm']:.4g} g mm at G {i['grade']:g} "
                     f"({i['rotor_mass_kg']:g} kg, {i['service_speed_rpm']:.0f} r/min), per plane "
                     + ", ".join(f"{u:.4g}" for u in i["plane_allocation_gmm"]) + " g mm; residual "
                     + ", ".join(f"{u:.4g}" for u in i["residual_unbalance_gmm"])
                     + f" g mm: grade achieved G {i['grade_achieved']:.3g}")
        return "\n".join(lines)


def suggest_trial(params, plane, speeds, reference: Run, channel_count: int) -> complex:
    """The 30 % rule's trial m r [kg m] at angle 0 for ``plane``: TRIAL_CHANGE x the largest
    reference 1X over the linear model's 1X per kg m at that point (module docstring)."""
    from ersfd_rig.analysis.balancing.simulated_rig import linear_influence

    k = int(np.argmax(np.abs(reference.vectors)))
    speed = list(speeds)[k // channel_count]
    h = linear_influence(params, plane, speed)[k % channel_count]
    if abs(h) == 0:
        raise ValueError(f"plane {plane} has no influence on the largest 1X at {speed:g} rad/s; give --trial")
    return TRIAL_CHANGE * abs(reference.vectors[k]) / abs(h) + 0j
