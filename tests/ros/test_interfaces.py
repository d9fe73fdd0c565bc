"""ersfd_msgs: every message and the RunUp action's Goal/Feedback/Result carry the fields the
design needs and survive CDR serialization with every field set to a non-default value."""
import importlib
import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosidl_parser.definition import (AbstractNestedType, AbstractString, AbstractWString, Array,
                                      BasicType, BoundedSequence, NamespacedType)

from ersfd_msgs.action import RunUp
from ersfd_msgs.msg import (AmplitudeFrequencyCurve, AmplitudeFrequencyCurveUpdate, BearingForces, CriticalSpeed,
                            ProbeBlock, ProbeCurve, RigState, SpeedSetpoint, TheoryCurve)

MESSAGES = [ProbeBlock, BearingForces, RigState, SpeedSetpoint, ProbeCurve, CriticalSpeed, TheoryCurve,
            AmplitudeFrequencyCurve, AmplitudeFrequencyCurveUpdate, RunUp.Goal, RunUp.Feedback, RunUp.Result]

# The contract later work codes against: these fields must exist (more may be added).
REQUIRED_FIELDS = {
    ProbeBlock: ['header', 'sequence', 'sample_rate', 'samples_per_channel', 'station_names',
                 'channel_names', 'axial_positions', 'orientations', 'sensitivities',
                 'gap_voltages', 'displacements', 'shaft_angles', 'shaft_speeds'],
    BearingForces: ['header', 'sample_rate', 'samples', 'support_force_x', 'support_force_y', 'damper_force_radial',
                    'damper_force_tangential', 'damper_force_x', 'damper_force_y',
                    'eccentricity_ratio', 'seepage_velocity', 'contact_state', 'rub',
                    'contact_event_count'],
    RigState: ['header', 'speed', 'acceleration', 'shaft_angle', 'sim_time', 'real_time_factor',
               'damper_type', 'contact_state', 'status', 'message'],
    SpeedSetpoint: ['header', 'speed', 'acceleration'],
    AmplitudeFrequencyCurve: ['header', 'speeds', 'channels', 'critical_speeds', 'theory'],
    AmplitudeFrequencyCurveUpdate: ['header', 'sequence', 'speed_resolution', 'cells', 'speeds',
                                    'revolution_counts', 'channels', 'revolutions'],
    ProbeCurve: ['channel_name', 'amplitude_1x', 'phase_1x', 'amplitude_2x', 'phase_2x'],
    CriticalSpeed: ['speed', 'peak_amplitude', 'amplification_factor', 'separation_margin'],
    TheoryCurve: ['speeds', 'amplitudes', 'stable'],
    RunUp.Goal: ['start_speed', 'end_speed', 'ramp_rate', 'dwell'],
    RunUp.Feedback: ['speed', 'progress', 'amplitude_1x'],
    RunUp.Result: ['success', 'message', 'critical_speeds', 'peak_amplitudes',
                   'amplification_factors', 'recording_paths'],
}

CONSTANTS = {
    BearingForces: ['SUSPENSION', 'INNER_BOSSES', 'OUTER_BOSSES', 'BOTH_BOSSES'],
    RigState: ['STATUS_RUNNING', 'STATUS_DIVERGED'],
}


def _basic_value(typename, salt):
    """A non-default value of a rosidl basic type that round-trips exactly."""
    if typename == 'boolean':
        return True
    if typename in ('float', 'double', 'long double'):
        return 0.5 + salt * 0.25            # exact in float32 too
    if typename in ('char', 'octet', 'uint8', 'int8'):
        return 1 + salt % 100
    if typename.startswith('uint'):
        bits = int(typename[4:])
        return (1 << (bits - 1)) + salt    # high bit set: catches narrowing
    if typename.startswith('int'):
        return -(1 << (int(typename[3:]) - 2)) - salt
    raise NotImplementedError(typename)


def _value(slot_type, salt):
    if isinstance(slot_type, BasicType):
        return _basic_value(slot_type.typename, salt)
    if isinstance(slot_type, (AbstractString, AbstractWString)):
        return f'value-{salt}'
    if isinstance(slot_type, NamespacedType):
        *modules, name = slot_type.namespaced_name()
        return filled(getattr(importlib.import_module('.'.join(modules)), name), salt)
    if isinstance(slot_type, AbstractNestedType):
        size = slot_type.size if isinstance(slot_type, Array) else 3
        if isinstance(slot_type, BoundedSequence):
            size = min(size, slot_type.maximum_size)
        return [_value(slot_type.value_type, salt + i + 1) for i in range(size)]
    raise NotImplementedError(repr(slot_type))


def filled(msg_type, salt=1):
    """An instance of msg_type with every field, recursively, set to a non-default value."""
    msg = msg_type()
    for i, (name, slot_type) in enumerate(zip(msg_type.get_fields_and_field_types(), msg_type.SLOT_TYPES)):
        setattr(msg, name, _value(slot_type, salt + 7 * i))
    return msg


def _equal(a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    return a == b


@pytest.mark.parametrize('msg_type', MESSAGES, ids=lambda t: t.__name__)
def test_serialization_round_trip_preserves_every_field(msg_type):
    original = filled(msg_type)
    default = msg_type()
    for name in msg_type.get_fields_and_field_types():
        assert not _equal(getattr(original, name), getattr(default, name)), f'{name} was not filled'

    data = serialize_message(original)
    copy = deserialize_message(data, msg_type)

    assert copy == original
    # (CDR alignment padding is not initialized, so compare messages, never bytes)
    assert deserialize_message(serialize_message(copy), msg_type) == original


@pytest.mark.parametrize('msg_type', list(REQUIRED_FIELDS), ids=lambda t: t.__name__)
def test_required_fields_exist(msg_type):
    fields = msg_type.get_fields_and_field_types()
    missing = [f for f in REQUIRED_FIELDS[msg_type] if f not in fields]
    assert not missing, f'{msg_type.__name__} lacks {missing}'
    if 'header' in fields:
        assert next(iter(fields)) == 'header', 'std_msgs/Header must be the first field'
        assert fields['header'] == 'std_msgs/Header'


@pytest.mark.parametrize('msg_type', list(CONSTANTS), ids=lambda t: t.__name__)
def test_enum_constants_are_distinct(msg_type):
    values = [getattr(msg_type, name) for name in CONSTANTS[msg_type]]
    assert len(set(values)) == len(values)


def test_bearing_forces_block_layout_round_trips():
    """A block of 4 force samples: per-sample arrays of 4, the support forces 3 per sample,
    sample-major ([3 k + i] = support i + 1 at sample k), through CDR unchanged."""
    n = 4
    fx = [100.0 * k + i for k in range(n) for i in range(3)]
    msg = BearingForces(sample_rate=50.0, samples=n, support_force_x=fx, support_force_y=[-v for v in fx],
                        damper_force_radial=[1.5, 2.5, 3.5, 4.5], eccentricity=[1e-5] * n,
                        contact_state=[BearingForces.SUSPENSION, BearingForces.INNER_BOSSES,
                                       BearingForces.OUTER_BOSSES, BearingForces.BOTH_BOSSES],
                        rub=[False, True, True, False], contact_event_count=[0, 1, 1, 1])
    back = deserialize_message(serialize_message(msg), BearingForces)
    assert back.samples == n and back.sample_rate == 50.0
    assert list(back.support_force_x) == fx and list(back.support_force_x)[3 * 2 + 1] == 201.0
    assert list(back.support_force_y) == [-v for v in fx]
    assert list(back.contact_state) == [0, 1, 2, 3] and list(back.rub) == [False, True, True, False]
    assert list(back.contact_event_count) == [0, 1, 1, 1]


def test_probe_block_channel_major_layout_round_trips():
    """A realistic block: 2 probes, 4 samples; the flat array keeps channel-major order."""
    n = 4
    rate = 1000.0
    omega = 120.0
    angles = [omega * k / rate for k in range(n)]
    block = ProbeBlock(
        sequence=7, sample_rate=rate, samples_per_channel=n,
        station_names=['disk', 'disk'], channel_names=['disk_x', 'disk_y'],
        axial_positions=[0.0, 0.0], orientations=[0.0, math.pi / 2],
        sensitivities=[7.87e3, 7.87e3], gap_voltages=[-10.0, -10.0],
        displacements=[1e-5 * math.cos(a) for a in angles] + [1e-5 * math.sin(a) for a in angles],
        shaft_angles=angles, shaft_speeds=[omega] * n)
    copy = deserialize_message(serialize_message(block), ProbeBlock)
    y_channel = copy.displacements[1 * n:2 * n]
    assert list(y_channel) == [1e-5 * math.sin(a) for a in angles]
    assert copy.channel_names[1] == 'disk_y'


def test_contact_state_constants_are_the_ring_state_table():
    """BearingForces' contact-state constants are physics.ring_states' codes, name for name."""
    from ersfd_rig.physics import ring_states

    for code, name in enumerate(ring_states.CONTACT_STATES):
        assert getattr(BearingForces, name.upper()) == code
    assert set(ring_states.CONTACT_STATES) <= set(ring_states.RING_STATE_CHOICES)
