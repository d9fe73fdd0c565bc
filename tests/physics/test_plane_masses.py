"""Plane masses (``unbalance.masses``): the forcing against the closed form of a mass at an axial
plane, a mass at the disk against the same change of unbalance.delta/phase (vector sum) in the
harmonic balance and the time domain, a couple against the closed-form linear response, and
the linear model's forced response against the harmonic balance at small e/c."""
import cmath
import math

import numpy as np
import pytest

from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics import linear, steady_state as ss
from ersfd_rig.physics.parameters import ParameterError, load_parameters, parse_overrides
from ersfd_rig.physics.rotor import RotorModel

BASE = load_parameters()


def with_masses(params, masses, **changes):
    return params.replace(**{"unbalance.masses": masses, **changes})


def test_masses_default_to_none_and_parse_from_set():
    assert BASE.unbalance.masses == ()
    p = load_parameters(None, parse_overrides(
        ["unbalance.masses=[{plane: disk, mass_radius: 1.0e-3, angle_deg: 90}, "
         "{plane: -0.62, mass_radius: 2.0e-4, angle_deg: 10}]", "unbalance.masses.1.angle_deg=45"]))
    assert [(m.plane, m.mass_radius, m.angle_deg) for m in p.unbalance.masses] == [
        ("disk", 1e-3, 90.0), (-0.62, 2e-4, 45.0)]
    assert load_parameters(p.to_dict()) == p          # round trip through the YAML layout


@pytest.mark.parametrize("masses, message", [
    ("disk", "parameter unbalance.masses = 'disk' must be a list of {plane: disk | z in m"),
    ([{"plane": "rotor", "mass_radius": 1e-3, "angle_deg": 0}], "parameter unbalance.masses.0.plane = 'rotor' is not a station"),
    ([{"plane": 0.1, "mass_radius": -1e-3, "angle_deg": 0}], "parameter unbalance.masses.0.mass_radius = -0.001 kg m is out of range; allowed: [0, 10] kg m"),
    ([{"plane": 0.1, "mass_radius": 1e-3}], "parameter unbalance.masses.0.angle_deg is missing"),
    ([{"plane": 0.1, "mass_radius": 1e-3, "angle_deg": 0, "radius": 2}], "unknown parameter unbalance.masses.0.radius"),
])
def test_bad_masses_name_key_value_unit_and_range(masses, message):
    with pytest.raises(ParameterError) as err:
        with_masses(BASE, masses)
    assert message in str(err.value)


def test_force_of_a_mass_at_a_plane_is_m_r_w2_with_its_moment():
    z, mr, a_deg = -0.62, 2e-3, 40.0
    p = with_masses(BASE, [{"plane": z, "mass_radius": mr, "angle_deg": a_deg}], **{"unbalance.delta": 0.0})
    rotor = RotorModel.from_parameters(p)
    phi, w, alpha = 0.7, 150.0, 12.0
    b = phi + math.radians(a_deg)
    fx = mr * (w * w * math.cos(b) + alpha * math.sin(b))
    fy = mr * (w * w * math.sin(b) - alpha * math.cos(b))
    np.testing.assert_allclose(rotor.unbalance_force(phi, w, alpha), [fx, fy, -z * fy, z * fx], rtol=1e-13)


def equivalent_disk_unbalance(params, mr, angle_deg):
    u = params.unbalance
    total = u.delta * cmath.exp(1j * u.phase) + mr * cmath.exp(1j * math.radians(angle_deg))
    return params.replace(**{"unbalance.delta": abs(total), "unbalance.phase": cmath.phase(total)})


@pytest.mark.parametrize("omega", [110.0, 125.0, 160.0])
def test_a_mass_at_the_disk_is_the_vector_sum_in_the_harmonic_balance(omega):
    plane = with_masses(BASE, [{"plane": "disk", "mass_radius": 1.5e-3, "angle_deg": 120.0}])
    summed = equivalent_disk_unbalance(BASE, 1.5e-3, 120.0)
    a = ss.harmonic_balance(RotorModel.from_parameters(plane), omega)
    b = ss.harmonic_balance(RotorModel.from_parameters(summed), omega)
    assert len(a.orbits) == len(b.orbits) >= 1
    for oa, ob in zip(a.orbits, b.orbits):
        assert oa.e == pytest.approx(ob.e, rel=1e-9)
        assert oa.phase_lag == pytest.approx(ob.phase_lag, abs=1e-9)
        np.testing.assert_allclose(oa.q, ob.q, rtol=1e-8, atol=1e-12 * np.abs(ob.q).max())


def test_a_mass_at_the_disk_is_the_vector_sum_in_the_time_domain():
    plane = with_masses(BASE, [{"plane": "disk", "mass_radius": 1.5e-3, "angle_deg": 120.0}])
    summed = equivalent_disk_unbalance(BASE, 1.5e-3, 120.0)
    runs = [ig.Simulation(p, start="orbit", omega0=100.0).advance(0.3, 130.0, 60.0, 2000)
            for p in (plane, summed)]
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=1e-9 * np.abs(runs[1].q).max())


def couple_rig(z=0.5, mr=2e-3, angle_deg=30.0):
    """Two opposite masses at +-z: no static unbalance, a couple z m r e^{ia} - (-z) m r e^{ia}."""
    return with_masses(BASE.replace(**{"unbalance.delta": 0.0, "damper.viscosity": 0.0}),
                       [{"plane": z, "mass_radius": mr, "angle_deg": angle_deg},
                        {"plane": -z, "mass_radius": mr, "angle_deg": angle_deg + 180.0}])


def closed_form_couple_response(params, w, z=0.5, mr=2e-3, angle_deg=30.0):
    """(K - w^2 M + i w (C + w G)) Q = F with F the sum over both masses of
    m r w^2 e^{ia} [1, -i, i z, z] (F_x, F_y = -i F_x, M_thx = -z F_y, M_thy = z F_x)."""
    r = RotorModel.from_parameters(params)
    F = sum(mr * w * w * np.exp(1j * math.radians(a)) * np.array([1, -1j, 1j * zz, zz])
            for zz, a in ((z, angle_deg), (-z, angle_deg + 180.0)))
    return np.linalg.solve(r.K - w * w * r.M + 1j * w * (r.C + w * r.G), F)


def test_a_couple_excites_tilt_with_the_closed_form_moment():
    w = 140.0
    p = couple_rig()
    Q = closed_form_couple_response(p, w)
    assert abs(Q[2]) > 0 and abs(Q[0]) < 0.5 * abs(Q[3]) * 1.28   # tilt dominates: a couple, no static force
    sim = ig.Simulation(p, omega0=w, rtol=1e-9)
    sim.advance(12.0, w, 0.0, 100.0)           # transients decay (zeta = 0.02)
    c = sim.advance(0.2, w, 0.0, 5000.0)
    expect = (Q[None, :] * np.exp(1j * w * c.t)[:, None]).real
    assert np.max(np.abs(c.q - expect)) <= 1e-5 * np.max(np.abs(expect))
    # the harmonic balance without film is the same linear solution, in eq. 18's coordinates:
    # forward whirl q1 = x + i y has amplitude (Q_x + i Q_y) / 2, q2 = l2 (Q_thy - i Q_thx) / 2
    hb = ss.harmonic_balance(RotorModel.from_parameters(p.replace(**{"damper.viscosity": 1e-9})), w)
    np.testing.assert_allclose(hb.orbits[0].q, [(Q[0] + 1j * Q[1]) / 2, 1.28 * (Q[3] - 1j * Q[2]) / 2],
                               rtol=1e-4)


@pytest.mark.parametrize("damper", ["ersfd", "sfd"])
@pytest.mark.parametrize("omega", [100.0, 123.0, 150.0])
def test_linear_forced_response_equals_the_harmonic_balance_at_small_eps(damper, omega):
    p = BASE.replace(**{"damper.type": damper, "unbalance.delta": 2e-5, "unbalance.phase": 0.4,
                        "unbalance.masses": [{"plane": 0.5, "mass_radius": 1e-4, "angle_deg": 30.0},
                                             {"plane": -0.5, "mass_radius": 1e-4, "angle_deg": 210.0}]})
    rotor = RotorModel.from_parameters(p)
    orbit = ss.harmonic_balance(rotor, omega).orbits
    assert len(orbit) == 1 and orbit[0].eps < 0.01
    Q, _ = ig.linear_orbit(p, omega)           # q = Re(Q e^{i phi}) from the real 4x4 system
    Qc, _ = ig.linear_orbit(p, omega, phi=-math.pi / 2)
    Q = Q + 1j * Qc                            # complex amplitude: Re(Q) at phi = 0, Re(Q e^{-i pi/2}) = Im Q
    for name, z in (("damper", 1.28), ("disk", 0.0), ("support3", -0.62)):
        ux = Q[0] + z * Q[3]                   # forward circular whirl: |u| = |Q_x(z)|
        assert orbit[0].station_amplitudes[name] == pytest.approx(abs(ux), rel=2e-3)
    assert linear.unbalance_vector(rotor, omega) == pytest.approx(
        omega ** 2 * np.array([2e-5 * np.exp(0.4j), (0.5 * 1e-4 * np.exp(1j * math.radians(30)) * 2) / 1.28]))
