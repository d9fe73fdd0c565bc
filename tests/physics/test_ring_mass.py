"""The dynamic ring with mass (damper.ring_density > 0): the massless limit, and a massive ring
against an independent stiff solver (scipy's Radau on the full ODE, ring velocity a state)."""
import math

import numpy as np
import pytest
import scipy.integrate

from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics import oil_film as of
from ersfd_rig.physics import ring
from ersfd_rig.physics.parameters import load_parameters
from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.ring_states import BOTH_BOSSES
from ring_films import RingLayer  # noqa: E402  (tests/ is on sys.path)

DYNAMIC = load_parameters().replace(**{"damper.ring_state": "dynamic", "unbalance.delta": 2.0e-2})


def test_ring_mass_is_its_density_times_its_volume():
    d = DYNAMIC.replace(**{"damper.ring_density": 7850.0}).damper
    assert of.FilmModel.from_parameters(d).ring_mass == pytest.approx(
        7850.0 * 2 * math.pi * d.radius * d.ring_thickness * d.length, rel=1e-14)


def test_vanishing_density_equals_the_massless_ring():
    """rho_r = 1e-6 kg/m^3 (m_r = 9e-12 kg): a run-up through both boss contacts equals the
    massless ring's to 1e-9 of the orbit, through the implicit step's code path."""
    light = DYNAMIC.replace(**{"damper.ring_density": 1.0e-6})
    a = ig.run_up(light, 110.0, 135.0, 25.0, 1000.0)
    b = ig.run_up(DYNAMIC, 110.0, 135.0, 25.0, 1000.0)
    scale = np.abs(b.q[:, :2]).max()
    assert (b.film_state == BOTH_BOSSES).any()
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(a.ring, b.ring, rtol=0, atol=1e-9 * scale)


def _radau(rig, w, t_end, ts):
    """The rig at constant speed w with the ring as a body of mass m_r, as one 12-state ODE
    [q, q', u_r, w_r]: M q'' + (C + w G) q' + K q + T^T F_in = f_u, m_r w_r' = F_in - F_out."""
    rotor = RotorModel.from_parameters(rig)
    model = of.FilmModel.from_parameters(rig.damper)
    inner, outer = RingLayer(model, model.inner_clearance), RingLayer(model, model.outer_clearance)
    T = rotor.damper_matrix
    Minv = np.linalg.inv(rotor.M)
    m_r = model.ring_mass

    def rhs(t, s):
        q, qd, ur, wr = s[:4], s[4:8], s[8:10], s[10:12]
        uj, vj = T @ q, T @ qd
        fi = np.array(inner.force(*(uj - ur), *(vj - wr)))
        fo = np.array(outer.force(*ur, *wr))
        fu = rotor.unbalance_force(w * t, w)
        qdd = Minv @ (fu - (rotor.C + w * rotor.G) @ qd - rotor.K @ q - T.T @ fi)
        return np.concatenate([qd, qdd, wr, (fi - fo) / m_r])

    q0, qd0 = ig.linear_orbit(rig, w)
    ur0 = ig.ring_split(model) * (T @ q0)
    w0 = ring.ring_xy(of.FilmModel.from_parameters(rig.replace(**{"damper.ring_density": 0.0}).damper).vector,
                      *(T @ q0), *(T @ qd0), *ur0)[10:12]   # start on the massless balance, as the rig does
    sol = scipy.integrate.solve_ivp(rhs, (0.0, t_end), np.concatenate([q0, qd0, ur0, w0]), method="Radau",
                                    t_eval=ts, rtol=1e-9, atol=1e-13)
    assert sol.success, sol.message
    return sol.y.T


def test_massive_ring_against_radau_on_the_full_ode():
    """A thin oil (mu / 100) and a steel ring: time constant m_r / B ~ 0.5 ms, omega tau ~ 0.06,
    so the ring's inertia shows: over 4 revolutions at 115 rad/s from the linear orbit its orbit
    differs from the massless ring's by 13 % (of its largest excursion). The rig's integrator
    (the ring's velocity by the implicit Euler step inside DP5, first order in the inertia
    effect) agrees with Radau on the full 12-state ODE within 1/8 of that effect (1.1 % measured
    at the default rtol) in the ring's orbit and 1e-4 in the journal's."""
    rig = DYNAMIC.replace(**{"damper.viscosity": 6.76e-5, "unbalance.delta": 2.0e-3, "damper.ring_density": 7850.0})
    w, fs = 115.0, 5000.0
    n = int(4 * 2 * math.pi / w * fs)
    c = ig.Simulation(rig, start="orbit", omega0=w).advance(n / fs, w, 0.0, fs)
    ref = _radau(rig, w, n / fs, c.t)
    light = ig.Simulation(rig.replace(**{"damper.ring_density": 0.0}), start="orbit", omega0=w).advance(n / fs, w, 0.0, fs)
    T = RotorModel.from_parameters(rig).damper_matrix
    uj, uj_ref = c.q @ T.T, ref[:, :4] @ T.T
    effect = np.abs(light.ring - ref[:, 8:10]).max()
    assert effect > 0.1 * np.abs(ref[:, 8:10]).max()
    assert np.abs(c.ring - ref[:, 8:10]).max() < effect / 8
    np.testing.assert_allclose(uj, uj_ref, rtol=0, atol=1e-4 * np.abs(uj_ref).max())
