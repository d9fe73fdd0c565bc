"""The rig's messages serialized to CDR without rclpy, as the ROS 2 middleware writes them.

XCDR1 little-endian with the 4-byte encapsulation header (00 01 00 00); every primitive aligned
to its size counted from the end of that header; strings as uint32 length (with the NUL), bytes,
NUL; sequences as a uint32 count, then the elements. Arrays of float64 go in as one numpy buffer,
which is what makes an import of gigabytes fast. The layouts follow the .msg files of
``ersfd_msgs/msg/ProbeBlock``, ``SpeedSetpoint`` and ``sensor_msgs/msg/JointState``;
tests/daq check them byte for byte against ``rclpy.serialization.serialize_message``.
"""
from __future__ import annotations

import struct

import numpy as np

_HEADER = b"\x00\x01\x00\x00"


class CdrBuffer:
    """An XCDR1 little-endian byte buffer with the encapsulation header."""

    def __init__(self):
        self.parts: list[bytes] = [_HEADER]
        self.size = 0   # bytes after the encapsulation header

    def _align(self, n: int) -> None:
        pad = (-self.size) % n
        if pad:
            self.parts.append(b"\x00" * pad)
            self.size += pad

    def _put(self, fmt: str, value, size: int) -> None:
        self._align(size)
        self.parts.append(struct.pack("<" + fmt, value))
        self.size += size

    def int32(self, v): self._put("i", int(v), 4)
    def uint32(self, v): self._put("I", int(v), 4)
    def uint64(self, v): self._put("Q", int(v), 8)
    def float64(self, v): self._put("d", float(v), 8)

    def uint8(self, v):
        self.parts.append(struct.pack("<B", int(v)))
        self.size += 1

    def string(self, text: str) -> None:
        data = text.encode() + b"\x00"
        self.uint32(len(data))
        self.parts.append(data)
        self.size += len(data)

    def strings(self, items) -> None:
        items = list(items)
        self.uint32(len(items))
        for s in items:
            self.string(s)

    def float64s(self, values) -> None:
        a = np.ascontiguousarray(values, dtype="<f8")
        self.uint32(a.size)
        if a.size:
            self._align(8)
            self.parts.append(a.tobytes())
            self.size += 8 * a.size

    def header(self, stamp_ns: int, frame_id: str) -> None:
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        self.int32(sec)
        self.uint32(nsec)
        self.string(frame_id)

    def bytes(self) -> bytes:
        return b"".join(self.parts)


def probe_block(*, stamp_ns: int, frame_id: str, sequence: int, sample_rate: float, station_names,
                channel_names, axial_positions, orientations, sensitivities, gap_voltages,
                displacements: np.ndarray, shaft_angles, shaft_speeds, keyphasor_angle: float) -> bytes:
    """ersfd_msgs/msg/ProbeBlock; ``displacements`` (channels, n) m, written channel-major."""
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.uint64(sequence)
    b.float64(sample_rate)
    b.uint32(displacements.shape[1])
    b.strings(station_names)
    b.strings(channel_names)
    for values in (axial_positions, orientations, sensitivities, gap_voltages):
        b.float64s(values)
    b.float64s(displacements.ravel())
    b.float64s(shaft_angles)
    b.float64s(shaft_speeds)
    b.float64(keyphasor_angle)
    return b.bytes()


class ProbeBlockEncoder:
    """ProbeBlocks of one channel set: the per-channel fields, the same in every block of a run,
    are encoded once (the header before them always has the same length, so their alignment is
    the same too); each block then adds its stamp, sequence and sample arrays."""

    def __init__(self, *, frame_id: str, sample_rate: float, station_names, channel_names, axial_positions,
                 orientations, sensitivities, gap_voltages, keyphasor_angle: float):
        self.frame_id, self.sample_rate, self.keyphasor_angle = frame_id, float(sample_rate), float(keyphasor_angle)
        self.channels = len(channel_names)
        b = CdrBuffer()
        b.header(0, frame_id)
        b.uint64(0)
        b.float64(0.0)
        b.uint32(0)
        self._head_size = b.size
        start = len(b.parts)
        b.strings(station_names)
        b.strings(channel_names)
        for values in (axial_positions, orientations, sensitivities, gap_voltages):
            b.float64s(values)
        self._constant = b"".join(b.parts[start:])
        self._tail_offset = b.size

    def encode(self, stamp_ns: int, sequence: int, displacements: np.ndarray, shaft_angles, shaft_speeds) -> bytes:
        """The CDR bytes of one block (``displacements`` (channels, n) m, channel-major)."""
        n = displacements.shape[1]
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        frame = self.frame_id.encode() + b"\x00"
        head = struct.pack("<iiI", sec, nsec, len(frame)) + frame
        pad = (-len(head)) % 8
        head += b"\x00" * pad + struct.pack("<QdI", int(sequence), self.sample_rate, n)
        parts = [_HEADER, head, self._constant]
        size = self._tail_offset
        for values in (displacements, shaft_angles, shaft_speeds):
            a = np.ascontiguousarray(values, dtype="<f8").reshape(-1)
            pad4 = (-size) % 4
            count = b"\x00" * pad4 + struct.pack("<I", a.size)
            size += pad4 + 4
            pad8 = (-size) % 8 if a.size else 0
            parts += [count, b"\x00" * pad8, a.tobytes()]
            size += pad8 + 8 * a.size
        pad8 = (-size) % 8
        parts.append(b"\x00" * pad8 + struct.pack("<d", self.keyphasor_angle))
        return b"".join(parts)


def speed_setpoint(*, stamp_ns: int, speed: float, acceleration: float, phase: int, frame_id: str = "") -> bytes:
    """ersfd_msgs/msg/SpeedSetpoint (rad/s, rad/s^2, a PHASE_* code)."""
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.float64(speed)
    b.float64(acceleration)
    b.uint8(phase)
    return b.bytes()


class JointStateEncoder:
    """sensor_msgs/msg/JointState with fixed ``names`` and ``position`` values per message."""

    def __init__(self, frame_id: str, names):
        self.frame = frame_id.encode() + b"\x00"
        b = CdrBuffer()
        b.header(0, frame_id)
        start = len(b.parts)
        b.strings(names)
        self._names = b"".join(b.parts[start:])
        self._offset = b.size
        self.count = len(names)

    def encode(self, stamp_ns: int, positions) -> bytes:
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        a = np.ascontiguousarray(positions, dtype="<f8")
        size = self._offset + (-self._offset) % 4 + 4
        pad8 = (-size) % 8 if a.size else 0
        count = b"\x00" * ((-self._offset) % 4) + struct.pack("<I", a.size)
        size += pad8 + 8 * a.size
        tail = b"\x00" * ((-size) % 4) + b"\x00" * 8   # velocity[] and effort[]: empty
        return b"".join((_HEADER, struct.pack("<iiI", sec, nsec, len(self.frame)), self.frame, self._names,
                         count, b"\x00" * pad8, a.tobytes(), tail))


def joint_state(*, stamp_ns: int, frame_id: str, names, positions) -> bytes:
    """sensor_msgs/msg/JointState with ``position`` only (the rig's ``probe_voltages`` mirror)."""
    b = CdrBuffer()
    b.header(stamp_ns, frame_id)
    b.strings(names)
    b.float64s(positions)
    b.float64s(())
    b.float64s(())
    return b.bytes()
