"""Faults: the spec grammar, and the physical faults against the harmonic-balance answer of the
faulted rig (an independent frequency-domain solution): blade loss changes the 1X vector by the
ratio the new unbalance gives; oil loss moves the resonance peak to the no-film rig's."""
import math

import numpy as np
import pytest

from ersfd_rig.physics import load_parameters, steady_state
from ersfd_rig.physics.faults import faulted_parameters, parse_fault
from ersfd_rig.physics.integrator import Simulation
from ersfd_rig.physics.parameters import ParameterError
from ersfd_rig.physics.rotor import RotorModel

FS = 2000.0   # Hz: ample for a 20 Hz orbit, cheaper than the node's 10 kHz


def test_specs_parse_with_units_and_triggers():
    f = parse_fault("blade_loss:delta=2e-3,angle=90@speed=115")
    assert (f.kind, f.values, f.trigger, f.trigger_value) == ("blade_loss", {"delta": 2e-3, "angle": 90.0}, "speed", 115.0)
    f = parse_fault("probe:channel=damper_x,mode=stuck@time=3", ["damper_x", "damper_y"])
    assert f.values == {"channel": "damper_x", "mode": "stuck"} and f.trigger == "time"
    assert parse_fault("keyphasor_loss").trigger == "" and "keyphasor lost" in parse_fault("keyphasor_loss").describe()


@pytest.mark.parametrize("spec, words", [
    ("unbalance:delta=1", "kind 'unbalance' unknown; allowed: blade_loss"),
    ("blade_loss:delta=1e-3", "needs angle=..."),
    ("blade_loss:delta=-1,angle=0", "delta = '-1' kg m; allowed: a number in [0, 10] kg m"),
    ("rub:clearance=0", "clearance must be > 0 m"),
    ("probe:channel=nose_x,mode=stuck", "channel 'nose_x' is not a probe channel"),
    ("probe:channel=damper_x,mode=wobbly", "mode = 'wobbly'; allowed: stuck, out_of_range"),
    ("oil_loss:duration=2@when=3", "trigger 'when=3'; allowed: @time=S"),
])
def test_bad_specs_say_what_is_wrong(spec, words):
    with pytest.raises(ParameterError, match="fault") as info:
        parse_fault(spec, ["damper_x", "damper_y"])
    assert words in str(info.value)


def _damper_1x(sim, seconds, omega):
    """Complex 1X of the damper station's x + i y over ``seconds`` of whole revolutions at constant ``omega``."""
    n_rev = math.floor(seconds * omega / (2 * math.pi))
    chunk = sim.advance(n_rev * 2 * math.pi / omega, omega, 0.0, FS, stations=("damper",))
    z = chunk.stations[:, 0, 0] + 1j * chunk.stations[:, 0, 1]
    return np.mean(z * np.exp(-1j * chunk.phi))


def _hb_damper(params, omega):
    from ersfd_rig.physics import linear

    rotor = RotorModel.from_parameters(params)
    [orbit] = steady_state.harmonic_balance(rotor, omega, stability=False).orbits
    return complex(linear.station_vector(rotor, rotor.damper_z) @ orbit.q)


def test_blade_loss_changes_the_1x_vector_as_harmonic_balance_says():
    omega = 115.0
    before = load_parameters()
    fault = parse_fault("blade_loss:delta=3e-3,angle=60")
    after = faulted_parameters(before, fault, before)
    assert after.unbalance.delta == pytest.approx(abs(3.5e-3 + 3e-3 * np.exp(1j * np.pi / 3)))
    sim = Simulation(before, start="orbit", omega0=omega)
    sim.advance(3.0, omega, 0.0, FS)                 # the linear start orbit settles on the film's
    v0 = _damper_1x(sim, 1.0, omega)
    sim.change_parameters(after)
    sim.advance(4.0, omega, 0.0, FS)                 # ~10 time constants of the first mode
    v1 = _damper_1x(sim, 1.0, omega)
    expected = _hb_damper(after, omega) / _hb_damper(before, omega)
    measured = v1 / v0
    assert abs(measured) > 1.2                       # a real rise of the 1X amplitude ...
    assert abs(measured) == pytest.approx(abs(expected), rel=0.01)
    turn = math.degrees(np.angle(measured / expected))
    assert abs(turn) < 1.0, f"phase turned {math.degrees(np.angle(measured)):.2f} deg, expected " \
                            f"{math.degrees(np.angle(expected)):.2f} deg"


def test_oil_loss_moves_the_peak_to_the_no_film_value():
    base = load_parameters()
    dry = base.replace(**{"damper.viscosity": 0.0})
    grid = np.linspace(110.0, 136.0, 261)
    peaks = {name: steady_state.harmonic_balance_curve(RotorModel.from_parameters(p), grid, stability=False).peak()["e"]
             for name, p in [("film", base), ("dry", dry)]}
    assert peaks["dry"] > 1.05 * peaks["film"]       # the test can tell the two apart
    fault = parse_fault("oil_loss:duration=2")
    sim = Simulation(base, start="orbit", omega0=105.0)
    elapsed, radii, speeds = 0.0, [], []
    while sim.speed[0] < 136.0:
        if elapsed <= 2.0 + 1e-9:                    # the viscosity falls in steps of 0.1 s, as in the node
            sim.change_parameters(faulted_parameters(sim.params, fault, base, elapsed))
        chunk = sim.advance(0.1, 136.0, 1.0, FS, stations=("damper",))
        elapsed += 0.1
        radii.append(np.hypot(chunk.stations[:, 0, 0], chunk.stations[:, 0, 1]).max())
        speeds.append(chunk.omega.mean())
    assert sim.params.damper.viscosity == 0.0
    assert max(radii) == pytest.approx(peaks["dry"], rel=0.02)   # the ramp lowers it a little


def test_next_change_is_when_stepping_at_every_block_would_fire_or_end_a_fault():
    """Stepping a schedule on a fine 1 ms grid (the truth) and asking next_change at each step
    must agree: every time step() begins or ends a fault is the first grid time at or after
    the next_change() asked just before it (a ramp of 1 rad/s^2 from 110 towards 136 rad/s)."""
    from ersfd_rig.physics.faults import FaultSchedule

    schedule = FaultSchedule(load_parameters(), ("damper_x", "damper_y"))
    for spec in ("keyphasor_loss:duration=0.5@time=0.3", "rub:clearance=2.0e-4@speed=111.25"):
        schedule.add(spec)
    schedule.ramp_started(1.0)
    dt, accel, target = 1e-3, 1.0, 136.0
    due, changes = [], []
    for i in range(round(1.0 / dt), round(3.0 / dt)):
        t = i * dt
        speed = 110.0 + accel * (t - 1.0)
        events, _ = schedule.step(t, speed)
        changes += [t for _ in events]
        due.append(schedule.next_change(t, speed, target, accel))
    assert changes == pytest.approx([1.3, 1.8, 2.25], abs=dt + 1e-9)
    asked = [d for d in due if d is not None]
    assert sorted(set(round(d, 6) for d in asked)) == pytest.approx([1.3, 1.8, 2.25], abs=1e-6)


def test_wear_steps_add_their_growth_on_top_of_earlier_faults():
    """A blade loss, then two wear steps: the unbalance magnitude grows by the wear's increments
    along the present angle (closed form of the vector sum), the clearance by its increments;
    the viscosity is set, but not while an oil loss drains the damper."""
    from ersfd_rig.physics.faults import FaultSchedule
    rig = load_parameters()
    schedule = FaultSchedule(rig)
    schedule.add("blade_loss:delta=1e-3,angle=90")
    _, after_loss = schedule.step(0.0, 100.0)
    combined = abs(3.5e-3 + 1e-3j)
    assert after_loss.unbalance.delta == pytest.approx(combined, rel=1e-12)
    schedule.add("wear:delta=3.6e-3,clearance=3.01e-4,viscosity=5e-3")
    events, worn = schedule.step(1.0, 100.0)
    assert [e.fault.kind for e in events] == ["wear"]
    assert worn.unbalance.delta == pytest.approx(combined + 1e-4, rel=1e-12)
    assert worn.unbalance.phase == pytest.approx(math.atan2(1e-3, 3.5e-3), rel=1e-12)
    assert worn.damper.clearance == pytest.approx(3.01e-4, rel=1e-12)
    assert worn.damper.viscosity == 5e-3
    schedule.add("wear:delta=3.7e-3")
    _, worn = schedule.step(2.0, 100.0)
    assert worn.unbalance.delta == pytest.approx(combined + 2e-4, rel=1e-12)
    schedule.add("oil_loss:duration=0")
    schedule.step(3.0, 100.0)
    schedule.add("wear:viscosity=6e-3")
    _, worn = schedule.step(4.0, 100.0)
    assert worn.damper.viscosity == 0.0
    assert not any(f.kind == "wear" for f, _ in schedule._active)


def test_wear_spec_needs_a_value():
    with pytest.raises(ParameterError, match="wear needs one of delta"):
        parse_fault("wear")
    with pytest.raises(ParameterError, match=r"viscosity = '-1' Pa s; allowed"):
        parse_fault("wear:viscosity=-1")
