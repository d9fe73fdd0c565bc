"""The field engineer's ``amplitude@phase_deg`` notation of a 1X vector or a mass, e.g. ``"170@112"``.

A vector ``a@p`` is the complex number ``a exp(j p pi/180)``; amplitude a >= 0 in any unit
(um, mil, mm/s, g, kg m), phase p in degrees. Printed angles are in [0, 360).
"""
from __future__ import annotations

import cmath
import math
from typing import Any, Iterable

import numpy as np


def parse_vector(text: Any, name: str = "vector") -> complex:
    """``"170@112"`` -> 170 exp(j 112 deg). A plain number means phase 0. ``name`` goes in the error."""
    if isinstance(text, bool):
        raise ValueError(f"{name} = {text!r} is not an amplitude@phase_deg vector, e.g. \"170@112\"")
    if isinstance(text, (int, float)):
        amplitude, phase = float(text), 0.0
    elif isinstance(text, str):
        parts = text.replace(" ", "").split("@")
        if len(parts) != 2:
            raise ValueError(f"{name} = {text!r} is not an amplitude@phase_deg vector, e.g. \"170@112\"")
        try:
            amplitude, phase = float(parts[0]), float(parts[1])
        except ValueError:
            raise ValueError(f"{name} = {text!r}: amplitude and phase must be numbers "
                             f"(amplitude@phase_deg, e.g. \"170@112\")") from None
    else:
        raise ValueError(f"{name} = {text!r} is not an amplitude@phase_deg vector, e.g. \"170@112\"")
    if not (math.isfinite(amplitude) and math.isfinite(phase)):
        raise ValueError(f"{name} = {text!r} is not finite")
    if amplitude < 0:
        raise ValueError(f"{name} = {text!r}: amplitude {amplitude:g} must be >= 0 "
                         f"(give the direction by the phase)")
    return amplitude * cmath.exp(1j * math.radians(phase))


def parse_vectors(items: Any, name: str) -> np.ndarray:
    """A list of ``a@p`` texts -> complex array; ``name[i]`` in errors."""
    if not isinstance(items, (list, tuple)) or not items:
        raise ValueError(f"{name} = {items!r} must be a non-empty list of amplitude@phase_deg vectors")
    return np.array([parse_vector(v, f"{name}[{i}]") for i, v in enumerate(items)], dtype=complex)


def angle_deg(z: complex) -> float:
    """The angle of z in degrees, in [0, 360)."""
    a = math.degrees(cmath.phase(z)) % 360.0
    return 0.0 if a >= 360.0 - 5e-13 else a


def format_vector(z: complex, digits: int = 4) -> str:
    """Complex -> ``"a@p"`` with ``digits`` significant figures of a and p in [0, 360) to 0.1 deg."""
    return f"{abs(z):.{digits}g}@{angle_deg(z):.1f}"


def format_vectors(values: Iterable[complex], digits: int = 4) -> list[str]:
    return [format_vector(z, digits) for z in values]
