"""Independent pieces for the ring tests (tests/physics/test_ring*.py, test_seepage.py): one film
of the ring on its own, and the check that the integrated rig settles on a steady ring orbit."""
import math

import numpy as np
import pytest

from ersfd_rig.physics import integrator as ig
from ersfd_rig.physics import oil_film as of
from ersfd_rig.physics.ring_states import BOTH_BOSSES


class RingLayer:
    """One film of the ring on its own (a single pi-film of its clearance between the bosses,
    c_gap + h00) with its boss row: the radial force k_b (e - c_gap) beyond the gap."""

    def __init__(self, model: of.FilmModel, gap: float):
        self.film = of.FilmModel(
            damper_type="ersfd", ring_state="both_bosses", a=model.a, squeezed_clearance=gap + model.boss_height,
            inner_clearance=gap, outer_clearance=0.0, seepage_velocity=model.seepage_velocity,
            eps_max=model.eps_max, contact_stiffness=model.contact_stiffness, series=False, state=BOTH_BOSSES)
        self.gap, self.k_b = gap, model.boss_stiffness

    def force(self, x, y, vx, vy):
        """(fx, fy) [N]: the film's force plus the boss row's radial force on the body at (x, y)."""
        f = of.film_force(self.film, x, y, vx, vy)
        e = math.hypot(x, y)
        boss = self.k_b * max(e - self.gap, 0.0) / e if e > 0.0 else 0.0
        return float(f.fx) + boss * x, float(f.fy) + boss * y


def assert_settles_on(rig, rotor, orbit, w, rel):
    """The rig integrated at constant speed w (6 s from the orbit's start, then 0.2 s at 5 kHz)
    holds the steady orbit's journal and ring radii within ``rel`` and its ring state."""
    sim = ig.Simulation(rig, start="orbit", omega0=w)
    sim.advance(6.0, w, 0.0, 500.0)
    c = sim.advance(0.2, w, 0.0, 5000.0)
    e = np.hypot(*ig.station_displacement(c.q, rotor.damper_z).T)
    assert e == pytest.approx(np.full(e.size, orbit.e), rel=rel)
    assert np.hypot(*c.ring.T) == pytest.approx(np.full(e.size, abs(orbit.ring)), rel=rel)
    assert np.all(c.film_state == orbit.state)
