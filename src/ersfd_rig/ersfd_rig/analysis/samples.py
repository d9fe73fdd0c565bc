"""ROS-free copies of the rig's messages that the views and the offline analysis work on.

``ProbeBlockData.from_message`` / ``ForceSample.from_message`` accept any object with the
fields of ``ersfd_msgs/msg/ProbeBlock`` / ``BearingForces`` (an rclpy message, or one decoded
from a recording's schema), so the live analysis node and the offline reader share them.
Units as the messages: s, Hz, m, rad, rad/s, N.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

# BearingForces contact_state codes (ersfd_msgs/msg/BearingForces.msg) are the ring-state table's;
# its labels are re-exported for the views, which import no physics
from ersfd_rig.physics.ring_states import CONTACT_STATE_LABELS, contact_state_label  # noqa: F401

# SpeedSetpoint phase codes (ersfd_msgs/msg/SpeedSetpoint.msg; tests/views check they agree)
SETPOINT_PHASES = ("hold", "spin_up", "ramp", "dwell")
PHASE_SPIN_UP = 1
PHASE_RAMP = 2


def stamp_seconds(header) -> float:
    """A std_msgs/Header stamp as seconds (float)."""
    return float(header.stamp.sec) + 1e-9 * float(header.stamp.nanosec)


@functools.lru_cache(maxsize=64)
def _names(values: tuple) -> tuple[str, ...]:
    """``values`` as a tuple of str; every block of a run has the same names, so they are converted once."""
    return tuple(str(v) for v in values)


@dataclass(frozen=True)
class ProbePair:
    """Two probe channels at one station forming an X/Y pair (indices into the block's channels)."""

    station: str
    x: int
    y: int
    x_name: str
    y_name: str
    theta_x: float  # rad, measuring axis of the X probe from +x towards +y
    theta_y: float  # rad
    axial_position: float  # m

    @property
    def name(self) -> str:
        return self.station


@dataclass(frozen=True)
class ProbeBlockData:
    """One ``ProbeBlock``: ``displacements`` (n_channels, n) m; per-sample phi (rad) and omega (rad/s)."""

    t0: float
    sample_rate: float
    sequence: int
    channel_names: tuple[str, ...]
    station_names: tuple[str, ...]
    axial_positions: np.ndarray
    orientations: np.ndarray
    displacements: np.ndarray
    shaft_angles: np.ndarray
    shaft_speeds: np.ndarray
    keyphasor_angle: float

    @classmethod
    def from_message(cls, msg) -> "ProbeBlockData":
        n = int(msg.samples_per_channel)
        names = _names(tuple(msg.channel_names))
        x = np.asarray(msg.displacements, dtype=float)
        if x.size != n * len(names):
            raise ValueError(f"displacements: has {x.size} values, expected samples_per_channel x channels "
                             f"= {n} x {len(names)}")
        return cls(t0=stamp_seconds(msg.header), sample_rate=float(msg.sample_rate), sequence=int(msg.sequence),
                   channel_names=names, station_names=_names(tuple(msg.station_names)),
                   axial_positions=np.asarray(msg.axial_positions, dtype=float),
                   orientations=np.asarray(msg.orientations, dtype=float),
                   displacements=x.reshape(len(names), n),
                   shaft_angles=np.asarray(msg.shaft_angles, dtype=float),
                   shaft_speeds=np.asarray(msg.shaft_speeds, dtype=float),
                   keyphasor_angle=float(msg.keyphasor_angle))

    @property
    def n(self) -> int:
        return self.displacements.shape[1]

    @property
    def t_last(self) -> float:
        """Simulated time of the block's newest sample, s."""
        return self.t0 + (self.n - 1) / self.sample_rate

    @functools.cached_property
    def times(self) -> np.ndarray:
        """(n,) sample times, s (computed once, read-only)."""
        t = self.t0 + np.arange(self.n) / self.sample_rate
        t.flags.writeable = False
        return t

    def pairs(self) -> tuple[ProbePair, ...]:
        """X/Y pairs: the first two channels of every station that has at least two."""
        by_station: dict[str, list[int]] = {}
        for i, station in enumerate(self.station_names):
            by_station.setdefault(station, []).append(i)
        pairs = []
        for station, idx in by_station.items():
            if len(idx) >= 2:
                a, b = idx[:2]
                pairs.append(ProbePair(station, a, b, self.channel_names[a], self.channel_names[b],
                                       float(self.orientations[a]), float(self.orientations[b]),
                                       float(self.axial_positions[a])))
        return tuple(pairs)


@dataclass(frozen=True)
class ForceSample:
    """One ``BearingForces`` sample (N, m, rad/s; contact_state a BearingForces code). The journal's
    and the ring's displacements (m) are 0 in recordings made before BearingForces carried them."""

    t: float
    support_force_x: tuple[float, float, float]
    support_force_y: tuple[float, float, float]
    damper_force_radial: float
    damper_force_tangential: float
    eccentricity: float
    eccentricity_ratio: float
    whirl_rate: float
    contact_state: int
    rub: bool
    rub_force: float
    contact_event_count: int
    damper_x: float = 0.0
    damper_y: float = 0.0
    ring_x: float = 0.0
    ring_y: float = 0.0

    @classmethod
    def from_message(cls, msg) -> list["ForceSample"]:
        """The samples of a ``BearingForces`` block (sample k at stamp + k / sample_rate); a
        message of the earlier one-sample layout (no ``samples`` field) gives its one sample."""
        t0 = stamp_seconds(msg.header)
        if not hasattr(msg, "samples"):
            return [cls(t=t0, support_force_x=tuple(float(v) for v in msg.support_force_x),
                        support_force_y=tuple(float(v) for v in msg.support_force_y),
                        damper_force_radial=float(msg.damper_force_radial),
                        damper_force_tangential=float(msg.damper_force_tangential),
                        eccentricity=float(msg.eccentricity), eccentricity_ratio=float(msg.eccentricity_ratio),
                        whirl_rate=float(msg.whirl_rate), contact_state=int(msg.contact_state), rub=bool(msg.rub),
                        rub_force=float(msg.rub_force), contact_event_count=int(msg.contact_event_count))]
        n = int(msg.samples)
        fields = {name: list(getattr(msg, name)) for name in (
            "damper_force_radial", "damper_force_tangential", "eccentricity", "eccentricity_ratio", "whirl_rate",
            "contact_state", "rub", "rub_force", "contact_event_count")}
        for name in _DISPLACEMENTS:   # newer fields: an older schema has none, a foreign publisher may leave them empty
            values = list(getattr(msg, name, ()))
            if values:
                fields[name] = values
        fx, fy = list(msg.support_force_x), list(msg.support_force_y)
        short = [name for name, v in fields.items() if len(v) != n]
        short += [name for name, v in (("support_force_x", fx), ("support_force_y", fy)) if len(v) != 3 * n]
        if short or not (n == 0 or msg.sample_rate > 0):
            raise ValueError(f"BearingForces: samples = {n}, sample_rate = {msg.sample_rate!r} Hz, but "
                             f"{', '.join(short) or 'sample_rate'} do not fit (need n, 3 n per support array, rate > 0)")
        dt = 1.0 / msg.sample_rate if n else 0.0
        return [cls(t=t0 + k * dt, support_force_x=tuple(fx[3 * k:3 * k + 3]), support_force_y=tuple(fy[3 * k:3 * k + 3]),
                    damper_force_radial=fields["damper_force_radial"][k],
                    damper_force_tangential=fields["damper_force_tangential"][k],
                    eccentricity=fields["eccentricity"][k], eccentricity_ratio=fields["eccentricity_ratio"][k],
                    whirl_rate=fields["whirl_rate"][k], contact_state=int(fields["contact_state"][k]),
                    rub=bool(fields["rub"][k]), rub_force=fields["rub_force"][k],
                    contact_event_count=int(fields["contact_event_count"][k]),
                    **{key: fields[name][k] for name, key in _DISPLACEMENTS.items() if name in fields})
                for k in range(n)]


_DISPLACEMENTS = {"damper_displacement_x": "damper_x", "damper_displacement_y": "damper_y",
                  "ring_displacement_x": "ring_x", "ring_displacement_y": "ring_y"}


@dataclass(frozen=True)
class SetpointSample:
    """One ``SpeedSetpoint``: issued at ``t`` (s, sim time), target ``speed`` (rad/s), ``phase`` code."""

    t: float
    speed: float
    acceleration: float
    phase: int

    @classmethod
    def from_message(cls, msg) -> "SetpointSample":
        return cls(t=stamp_seconds(msg.header), speed=float(msg.speed), acceleration=float(msg.acceleration),
                   phase=int(msg.phase))

    @property
    def is_ramp(self) -> bool:
        return self.phase == PHASE_RAMP

    @property
    def is_spin_up(self) -> bool:
        return self.phase == PHASE_SPIN_UP


@dataclass(frozen=True)
class FaultEventSample:
    """One ``FaultEvent``: a fault that began (``active``) or ended at ``t`` s, at ``speed`` rad/s."""

    t: float
    kind: str
    spec: str
    description: str
    speed: float
    active: bool

    @classmethod
    def from_message(cls, msg) -> "FaultEventSample":
        return cls(t=stamp_seconds(msg.header), kind=str(msg.kind), spec=str(msg.spec),
                   description=str(msg.description), speed=float(msg.speed), active=bool(msg.active))

    def to_dict(self) -> dict:
        return {"t_s": self.t, "kind": self.kind, "spec": self.spec, "description": self.description,
                "speed_rad_s": self.speed, "active": self.active}
