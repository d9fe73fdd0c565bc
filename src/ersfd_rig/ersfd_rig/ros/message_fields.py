"""Message fields from and to Python: float64[] <-> numpy, stamps <-> ns and s, finite values only."""
from __future__ import annotations

import array
import math

import numpy as np

from builtin_interfaces.msg import Duration, Time


def float_array(values) -> array.array:
    """A float64 ``array.array`` (what rosidl fields take without a per-element Python check).

    One copy, from the array's own buffer: ``tobytes()`` first would allocate and fill a bytes
    object of the whole block (the probe blocks at max pace hold 60,000 samples) to copy it again."""
    out = array.array("d")
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).reshape(-1).view(np.uint8))
    return out


def as_numpy(field) -> np.ndarray:
    """A float64[] message field as a numpy array (zero-copy for array.array)."""
    return np.frombuffer(field, dtype=np.float64) if isinstance(field, array.array) else np.asarray(field, float)


def time_msg(nanoseconds: int) -> Time:
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def duration_msg(nanoseconds: int) -> Duration:
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return Duration(sec=sec, nanosec=nsec)


def seconds(stamp) -> float:
    """A builtin_interfaces Time or Duration as seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def finite(value: float, fallback: float = 0.0) -> float:
    """``value`` if finite, else ``fallback``: nothing the rig publishes is NaN."""
    value = float(value)
    return value if math.isfinite(value) else fallback


def finite_array(values) -> np.ndarray:
    """``values`` as float64 with every non-finite entry 0: :func:`finite` for a whole array."""
    values = np.asarray(values, dtype=np.float64)
    return np.where(np.isfinite(values), values, 0.0)
