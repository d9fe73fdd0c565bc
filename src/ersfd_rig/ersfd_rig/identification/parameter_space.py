"""The fitted parameters: dotted keys of the rig schema and the coordinates the fit moves in.

Keys are the ``--set`` names of :mod:`ersfd_rig.physics.parameters`, list elements included
(``supports.stiffness.1`` is k_2, 0-based as ``--set`` indexes lists). Only float keys can be
fitted: an integer key (``damper.boss_count``), a text key, a whole list, an empty optional
(``supports.damping.0`` while damping is null) or a key that cannot change the 1X response
(``supports.zeta1`` while ``supports.damping`` is given; the ``probes``, ``monitoring`` and
``operation`` sections) is refused with the reason. A key whose effect the model shows to be nil
at the start is refused by the fit (:mod:`fit`), which is the general check.

Coordinates (the ``x`` the least squares moves):

- **log** for a positive scale parameter (a lower bound >= 0 in the schema and a start value
  > 0): ``x = ln v``, bounded to ``[v0 / SCALE_SPAN, v0 * SCALE_SPAN]`` within the schema's
  range. Relative changes are what such a parameter's effect follows (the film damping goes as
  mu / c^3), and a confidence interval in ``x`` maps to an asymmetric one in ``v``.
- **periodic** for ``unbalance.phase`` [rad]: linear, bounded to start +- 2 pi so the fit may
  go round once either way; the rig is given (and the result reported) wrapped into (-pi, pi].
- **linear** for any other float (a parameter that may be negative), within the schema range.

With several recordings the machine's parameters are shared and every ``unbalance.*`` key is
fitted per recording (``unbalance.delta@0``, ``unbalance.delta@1``: recording 0, 1 in the
order given), e.g. a reference run and a trial-mass run of a balancing job. Plane masses
(``unbalance.masses``) are known weights and are not fitted: the per-recording unbalance takes
up a trial mass.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ersfd_rig.physics.parameters import SECTIONS, ParameterError, ProbeParameters
from ersfd_rig.physics.units import TWO_PI

SCALE_SPAN = 10.0               # a log parameter may move a factor 10 either way from its start
PER_RECORDING_SECTION = "unbalance"
NO_EFFECT_SECTIONS = ("probes", "monitoring", "operation")
LOG, LINEAR, PERIODIC = "log", "linear", "periodic"


@dataclass(frozen=True)
class FittedKey:
    """One fitted coordinate: ``name`` (``key`` or ``key@recording``), the rig ``key``, the
    ``recording`` it belongs to (None: all), its ``coordinate`` kind, ``unit``, start value
    ``start`` and bounds ``lower``, ``upper`` [in the parameter's unit]."""

    name: str
    key: str
    recording: int | None
    coordinate: str
    unit: str
    start: float
    lower: float
    upper: float

    def to_x(self, value: float) -> float:
        return math.log(value) if self.coordinate == LOG else float(value)

    def from_x(self, x: float) -> float:
        return math.exp(x) if self.coordinate == LOG else float(x)


def _field(key: str) -> dataclasses.Field:
    parts = key.split(".")
    if parts[0] == "probes":
        cls, name = ProbeParameters, parts[-1]
    elif parts[0] in SECTIONS and len(parts) >= 2:
        cls, name = SECTIONS[parts[0]], parts[1]
    else:
        raise ParameterError(f"--fit {key}: unknown parameter; known sections: {', '.join(SECTIONS)}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    if name not in fields:
        raise ParameterError(f"--fit {key}: unknown parameter; known keys of {parts[0]}: {', '.join(fields)}")
    return fields[name]


def _lookup(data: Mapping, key: str) -> Any:
    node: Any = data
    for i, part in enumerate(key.split(".")):
        if node is None:
            where = ".".join(key.split(".")[:i])
            raise ParameterError(f"--fit {key}: {where} is empty (null) in the rig; give it values with --set")
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, Mapping) and part in node:
            node = node[part]
        else:
            raise ParameterError(f"--fit {key}: unknown parameter (no {part!r} there)")
    return node


def _check_key(data: Mapping, key: str) -> tuple[float, dataclasses.Field]:
    if key.startswith("unbalance.masses"):
        raise ParameterError(f"--fit {key}: plane masses are known weights (a balancing run's trial mass), not "
                             "fitted; with several recordings each has its own unbalance.delta and unbalance.phase")
    f = _field(key)
    if key.split(".")[0] in NO_EFFECT_SECTIONS:
        raise ParameterError(f"--fit {key}: the {key.split('.')[0]} section has no effect on the 1X response")
    if f.type in ("int", int):
        raise ParameterError(f"--fit {key}: an integer parameter ({f.metadata['unit']}); only float keys can be fitted")
    if f.metadata["choices"]:
        raise ParameterError(f"--fit {key}: a choice ({', '.join(f.metadata['choices'])}), not a number")
    value = _lookup(data, key)
    if isinstance(value, list):
        raise ParameterError(f"--fit {key}: a list; fit its elements, e.g. {key}.0 .. {key}.{len(value) - 1}")
    if value is None:
        raise ParameterError(f"--fit {key}: is empty (null) in the rig; set a start value with --set")
    if key == "supports.zeta1" and data["supports"].get("damping") is not None:
        raise ParameterError("--fit supports.zeta1: no effect on the response while supports.damping is given "
                             "(set supports.damping=null to use zeta1, or fit supports.damping.N)")
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise ParameterError(f"--fit {key} = {value!r}: not a number")
    return float(value), f


def _bounds(key: str, start: float, f: dataclasses.Field) -> tuple[str, float, float]:
    meta = f.metadata
    lo = -math.inf if meta["lo"] is None else float(meta["lo"])
    hi = math.inf if meta["hi"] is None else float(meta["hi"])
    if key == "unbalance.phase":
        return PERIODIC, start - TWO_PI, start + TWO_PI
    if lo >= 0.0:
        if start <= 0.0:
            raise ParameterError(f"--fit {key}: start value {start:g} {meta['unit']} must be > 0 (a scale "
                                 f"parameter is fitted in log space); set one with --set {key}=...")
        return LOG, max(start / SCALE_SPAN, lo if lo > 0 else 0.0, 1e-300), min(start * SCALE_SPAN, hi)
    span = max(abs(start), 1.0) * SCALE_SPAN
    return LINEAR, max(lo, start - span), min(hi, start + span)


class ParameterSpace:
    """The fitted coordinates of ``keys`` on the rig ``base`` (a plain rig dict, the start)."""

    def __init__(self, base: Mapping, keys: Sequence[str], recordings: int = 1):
        keys = [k.strip() for k in keys if k.strip()]
        if not keys:
            raise ParameterError("--fit: give at least one KEY, e.g. --fit unbalance.delta,unbalance.phase")
        if len(set(keys)) != len(keys):
            raise ParameterError(f"--fit {','.join(keys)}: a key is listed twice")
        self.base = base
        self.recordings = int(recordings)
        self.keys: list[FittedKey] = []
        for key in keys:
            start, f = _check_key(base, key)
            kind, lo, hi = _bounds(key, start, f)
            per = self.recordings > 1 and key.split(".")[0] == PER_RECORDING_SECTION
            for r in (range(self.recordings) if per else [None]):
                name = key if r is None else f"{key}@{r}"
                self.keys.append(FittedKey(name, key, r, kind, f.metadata["unit"], start, lo, hi))

    @property
    def names(self) -> list[str]:
        return [k.name for k in self.keys]

    @property
    def x0(self) -> np.ndarray:
        return np.array([k.to_x(k.start) for k in self.keys])

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return (np.array([k.to_x(k.lower) for k in self.keys]), np.array([k.to_x(k.upper) for k in self.keys]))

    def values(self, x: Sequence[float]) -> dict[str, float]:
        """name -> physical value [its unit] of the coordinates ``x`` (phase wrapped to (-pi, pi])."""
        out = {}
        for k, xi in zip(self.keys, x):
            v = k.from_x(xi)
            out[k.name] = wrap_phase(v) if k.coordinate == PERIODIC else v
        return out

    def overrides(self, x: Sequence[float], recording: int = 0) -> dict[str, float]:
        """Dotted key -> value of recording ``recording``'s rig at ``x`` (for ``load_parameters``)."""
        return {k.key: wrap_phase(xi) if k.coordinate == PERIODIC else k.from_x(xi)
                for k, xi in zip(self.keys, x) if k.recording in (None, recording)}

    def coordinate_label(self, i: int) -> str:
        """How coordinate i enters a combination: ``log KEY`` or ``KEY``."""
        k = self.keys[i]
        return f"log {k.name}" if k.coordinate == LOG else k.name


def wrap_phase(angle: float) -> float:
    """``angle`` [rad] wrapped into (-pi, pi]."""
    a = math.remainder(float(angle), TWO_PI)
    return math.pi if a == -math.pi else a
