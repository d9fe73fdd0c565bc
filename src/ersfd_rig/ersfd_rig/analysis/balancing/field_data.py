"""A balancing problem from field data (the ``balance solve`` file) and its solution.

File schema (YAML; amplitudes in any one unit, masses in any one unit, phases and angles in deg):

    method: least_squares          # least_squares | min_max
    keep_trial: false              # true: each trial mass stayed on for the later trial runs
    initial: ["170@112", "53@78"]  # 1X per measurement point (probe x speed): amplitude@phase_deg
    trials:                        # one per correction plane, in plane order
      - mass: "1.15@0"             # trial mass@angle_deg
        response: ["235@94", "58@68"]
      - mass: "1.15@0"
        response: ["189@115", "77@104"]
    # or, instead of trials, the influence coefficients (rows: points, columns: planes):
    # influence: [["78.26@58", "18.26@140"], ["9.48@10", "32.96@142"]]
    max_mass: [3.4, 3.4]           # optional per-plane limits [mass unit] (both methods)
    weights: [1, 1]                # optional per-point weights (both methods)
    slow_roll: ["2@30", "1@200"]   # optional slow-roll 1X per point, subtracted from every run
    split:                         # optional: put plane P's correction into holes
      - plane: 1
        hole_angles_deg: [0, 30, 60, 90, 120, 150, 180, 210, 240, 270, 300, 330]
        weights: [0.5, 1.0, 2.0]   # available masses, in the trial masses' unit
    iso:                           # optional: ISO 21940-11 grade of the predicted residual
      grade: 2.5                   # G [mm/s] to meet
      rotor_mass: 643.0            # m [kg]
      speed_rpm: 1767.0            # n [r/min], maximum service speed
      unbalance_per_mass: 250.0    # [g mm] per mass unit (e.g. the radius in mm for masses in g)
      plane_z: [-0.5, 0.5]         # optional [m] plane positions, for the two-plane allocation
      centre_z: 0.0                # optional [m] mass centre

Corrections are relative to the initial run's rotor with the trial masses removed. The
arithmetic is convention-free: whatever sense the phases and angles were measured in, the
corrections come out in the same sense.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ersfd_rig.analysis.balancing import iso21940
from ersfd_rig.analysis.balancing.influence import influence_from_trials, subtract_slow_roll
from ersfd_rig.analysis.balancing.notation import angle_deg, format_vector, format_vectors, parse_vector, parse_vectors
from ersfd_rig.analysis.balancing.solvers import least_squares, min_max, residual
from ersfd_rig.analysis.balancing.splitting import split_correction

METHODS = ("least_squares", "min_max")
KEYS = ("method", "keep_trial", "initial", "trials", "influence", "max_mass", "weights", "slow_roll",
        "split", "iso")


@dataclass(frozen=True)
class BalanceProblem:
    """Initial 1X A (M,), influence coefficients H (M x N), the method and its options."""

    initial: np.ndarray
    influence: np.ndarray
    method: str = "least_squares"
    max_mass: np.ndarray | None = None
    weights: np.ndarray | None = None
    split: tuple = ()
    iso: Mapping | None = None

    def solve(self) -> "BalanceSolution":
        if self.method == "min_max":
            w = min_max(self.influence, self.initial, self.max_mass, self.weights)
        else:
            w = least_squares(self.influence, self.initial, self.weights, self.max_mass)
        return BalanceSolution(self, w)


@dataclass(frozen=True)
class BalanceSolution:
    """The corrections W (N,) and everything the report derives from them."""

    problem: BalanceProblem
    corrections: np.ndarray
    splits: dict = field(default_factory=dict)

    @property
    def residual(self) -> np.ndarray:
        return residual(self.problem.influence, self.problem.initial, self.corrections)

    def split_results(self) -> list:
        out = []
        for spec in self.problem.split:
            plane = spec["plane"]
            s = split_correction(self.corrections[plane - 1], spec["hole_angles_deg"], spec["weights"])
            installed = self.corrections.copy()
            installed[plane - 1] = s.installed
            r = residual(self.problem.influence, self.problem.initial, installed)
            out.append(dict(plane=plane, **s.to_dict(), residual=format_vectors(r),
                            max_residual=float(np.max(np.abs(r)))))
        return out

    def iso_result(self) -> dict | None:
        iso = self.problem.iso
        if iso is None:
            return None
        n = self.corrections.size
        u_per = iso21940.permissible_residual_unbalance(iso["grade"], iso["rotor_mass"], iso["speed_rpm"])
        shares = iso21940.plane_shares(iso.get("plane_z", [0.0] * n) if n == 2 else [0.0] * n,
                                       iso.get("centre_z", 0.0))
        # the unbalance left, estimated through the influence coefficients: the next correction's size
        left = -least_squares(self.problem.influence, self.residual) * iso["unbalance_per_mass"]
        g = iso21940.grade_achieved(left, shares, iso["rotor_mass"], iso["speed_rpm"])
        return dict(permissible_residual_unbalance_gmm=u_per, plane_allocation_gmm=(shares * u_per).tolist(),
                    residual_unbalance_gmm=np.abs(left).tolist(), grade_achieved=g, grade=iso["grade"],
                    grade_met=bool(g <= iso["grade"]))

    def to_dict(self) -> dict:
        r = self.residual
        out = dict(method=self.problem.method,
                   corrections=[dict(plane=k + 1, mass=abs(w), angle_deg=angle_deg(w))
                                for k, w in enumerate(self.corrections)],
                   residual=format_vectors(r), rms_residual=float(np.sqrt(np.mean(np.abs(r) ** 2))),
                   max_residual=float(np.max(np.abs(r))),
                   initial=format_vectors(self.problem.initial),
                   influence=[format_vectors(row) for row in self.problem.influence])
        splits = self.split_results()
        if splits:
            out["splits"] = splits
        iso = self.iso_result()
        if iso is not None:
            out["iso"] = iso
        return out

    def format_text(self) -> str:
        d = self.to_dict()
        lines = [f"method: {d['method']}", "corrections (relative to the initial rotor, trial masses removed):"]
        lines += [f"  plane {c['plane']}: {c['mass']:.4g} @ {c['angle_deg']:.1f} deg" for c in d["corrections"]]
        lines.append("point  initial          predicted residual")
        lines += [f"  {i + 1:<4} {a:<16} {r}" for i, (a, r) in enumerate(zip(d["initial"], d["residual"]))]
        lines.append(f"rms residual {d['rms_residual']:.4g}, largest {d['max_residual']:.4g}")
        for s in d.get("splits", []):
            where = ", ".join(f"{p['mass']:g} in hole {p['hole']} ({p['angle_deg']:g} deg)" for p in s["placements"])
            lines.append(f"plane {s['plane']} split: {where or 'nothing'}; installed "
                         f"{s['installed']['mass']:.4g} @ {s['installed']['angle_deg']:.1f} deg, error "
                         f"{s['error']:.3g}; largest residual {s['max_residual']:.4g}")
        if "iso" in d:
            i = d["iso"]
            lines.append(f"ISO 21940-11: U_per = {i['permissible_residual_unbalance_gmm']:.4g} g mm at G {i['grade']:g}, "
                         f"per plane " + ", ".join(f"{u:.4g}" for u in i["plane_allocation_gmm"])
                         + f" g mm; grade achieved G {i['grade_achieved']:.3g} "
                         + ("(met)" if i["grade_met"] else "(not met)"))
        return "\n".join(lines)


def _number_list(value: Any, key: str, n: int, positive: bool) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError(f"{key} = {value!r} must be a list of {n} numbers")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or \
                (v <= 0 if positive else v < 0):
            raise ValueError(f"{key}[{i}] = {v!r} must be a finite number {'> 0' if positive else '>= 0'}")
        out.append(float(v))
    return np.array(out)


def _influence(data: Mapping, initial: np.ndarray, slow_roll) -> np.ndarray:
    if ("trials" in data) == ("influence" in data):
        raise ValueError("give either trials (trial masses and responses) or influence (coefficients), not "
                         + ("both" if "trials" in data else "neither"))
    if "influence" in data:
        rows = data["influence"]
        if not isinstance(rows, list) or len(rows) != initial.size:
            raise ValueError(f"influence must have one row per point ({initial.size}), got {rows!r}")
        h = np.array([parse_vectors(r, f"influence[{i}]") for i, r in enumerate(rows)])
        if h.ndim != 2:
            raise ValueError("influence rows must all have one coefficient per plane")
        return h
    trials = data["trials"]
    if not isinstance(trials, list) or not trials:
        raise ValueError(f"trials = {trials!r} must be a list of {{mass, response}}, one per plane")
    masses, responses = [], []
    for k, t in enumerate(trials):
        if not isinstance(t, Mapping) or set(t) != {"mass", "response"}:
            raise ValueError(f"trials[{k}] = {t!r} must have exactly the keys mass and response")
        masses.append(parse_vector(t["mass"], f"trials[{k}].mass"))
        r = parse_vectors(t["response"], f"trials[{k}].response")
        if r.size != initial.size:
            raise ValueError(f"trials[{k}].response has {r.size} points, initial has {initial.size}")
        responses.append(r)
    keep = data.get("keep_trial", False)
    if not isinstance(keep, bool):
        raise ValueError(f"keep_trial = {keep!r} must be true or false")
    return influence_from_trials(initial, subtract_slow_roll(np.array(responses), slow_roll),
                                 np.array(masses), keep_trial=keep)


def _angle_list(value: list, key: str) -> np.ndarray:
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{key}[{i}] = {v!r} must be an angle in deg")
    return np.array(value, dtype=float)


def _split_specs(value: Any, n: int) -> tuple:
    if not isinstance(value, list):
        raise ValueError(f"split = {value!r} must be a list of {{plane, hole_angles_deg, weights}}")
    specs = []
    for i, s in enumerate(value):
        if not isinstance(s, Mapping) or set(s) != {"plane", "hole_angles_deg", "weights"}:
            raise ValueError(f"split[{i}] = {s!r} must have exactly the keys plane, hole_angles_deg, weights")
        if not isinstance(s["plane"], int) or not 1 <= s["plane"] <= n:
            raise ValueError(f"split[{i}].plane = {s['plane']!r} must be a plane number in [1, {n}]")
        for key in ("hole_angles_deg", "weights"):
            if not isinstance(s[key], list) or not s[key]:
                raise ValueError(f"split[{i}].{key} = {s[key]!r} must be a non-empty list of numbers")
        specs.append(dict(plane=s["plane"],
                          hole_angles_deg=_angle_list(s["hole_angles_deg"], f"split[{i}].hole_angles_deg"),
                          weights=_number_list(s["weights"], f"split[{i}].weights", len(s["weights"]), True)))
    return tuple(specs)


def _iso(value: Any, n: int) -> dict:
    required = ("grade", "rotor_mass", "speed_rpm", "unbalance_per_mass")
    if not isinstance(value, Mapping) or not set(required) <= set(value) or \
            not set(value) <= set(required) | {"plane_z", "centre_z"}:
        raise ValueError(f"iso = {value!r} must have the keys {', '.join(required)} (and optionally plane_z, centre_z)")
    iso = {k: float(_number_list([value[k]], f"iso.{k}", 1, True)[0]) for k in required}
    if "plane_z" in value:
        z = value["plane_z"]
        if not isinstance(z, list) or len(z) != n or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in z):
            raise ValueError(f"iso.plane_z = {z!r} must be a list of {n} axial positions in m")
        iso["plane_z"] = [float(v) for v in z]
    if "centre_z" in value:
        c = value["centre_z"]
        if isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c):
            raise ValueError(f"iso.centre_z = {c!r} must be an axial position in m")
        iso["centre_z"] = float(c)
    return iso


def problem_from_mapping(data: Any) -> BalanceProblem:
    """Validate a parsed ``balance solve`` file; errors name the key and the allowed values."""
    if not isinstance(data, Mapping):
        raise ValueError(f"a balancing file must be a mapping of keys ({', '.join(KEYS)}), got {type(data).__name__}")
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise ValueError(f"unknown key {unknown[0]}; known keys: {', '.join(KEYS)}")
    method = data.get("method", "least_squares")
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is not allowed; allowed: {', '.join(METHODS)}")
    if "initial" not in data:
        raise ValueError("initial (the 1X per measurement point, amplitude@phase_deg) is missing")
    initial = parse_vectors(data["initial"], "initial")
    slow_roll = parse_vectors(data["slow_roll"], "slow_roll") if "slow_roll" in data else None
    if slow_roll is not None and slow_roll.size != initial.size:
        raise ValueError(f"slow_roll has {slow_roll.size} points, initial has {initial.size}")
    h = _influence(data, initial, slow_roll)
    n = h.shape[1]
    max_mass = _number_list(data["max_mass"], "max_mass", n, True) if "max_mass" in data else None
    weights = _number_list(data["weights"], "weights", initial.size, False) if "weights" in data else None
    return BalanceProblem(initial=subtract_slow_roll(initial, slow_roll), influence=h, method=method,
                          max_mass=max_mass, weights=weights,
                          split=_split_specs(data["split"], n) if "split" in data else (),
                          iso=_iso(data["iso"], n) if "iso" in data else None)
