"""The simulator's bearing-force samples: every ``stride``-th integrator sample on one grid across
blocks, gathered until a BearingForces message is due, and the running count of rub events.

ROS-free so the sampling rule is one piece apart from the node's publishing: the grid does not
depend on how simulated time was cut into blocks (a block of any length, a rig host's batch), and
a rub event is a rising edge of the contact flag at the integrator's rate, so none is lost between
two force samples. Forces are on the shaft: the negated support reactions and film force (N);
the film's F_r, F_t (eq. 10-11) as the integrator gives them. Units: s, m, N, rad/s, m/s.
"""
from __future__ import annotations

import numpy as np


class ForceSampler:
    """Force samples of the blocks not yet published (:meth:`take`), and the rub-event count."""

    def __init__(self):
        self.contact_events = 0    # rub events so far (rising edges of chunk.contact)
        self.last_contact = False  # the contact flag of the newest sample integrated
        self.parts: list[dict] = []   # per block: field name -> its kept samples
        self._phase = 0            # samples since the last force sample

    def add(self, chunk, stride: int) -> None:
        """Keep every ``stride``-th sample of an integrator chunk (``Simulation.advance``'s) on the
        grid that runs on from the previous chunk, and count its rub events."""
        n = chunk.t.size
        first = (-self._phase) % stride
        self._phase = (self._phase + n) % stride
        rising = chunk.contact & ~np.concatenate(([self.last_contact], chunk.contact[:-1]))
        events = self.contact_events + np.cumsum(rising)          # rub events up to each sample
        self.last_contact = bool(chunk.contact[-1])
        if first < n:
            k = np.arange(first, n, stride)
            self.parts.append(dict(
                t=chunk.t[k], support=-chunk.support_force[k], fr=chunk.film_fr[k], ft=chunk.film_ft[k],
                fx=-chunk.film_fx[k], fy=-chunk.film_fy[k], e=chunk.film_e[k], eps=chunk.film_eps[k],
                whirl=chunk.film_whirl[k], journal=chunk.journal[k], ring=chunk.ring[k],
                state=chunk.film_state[k], rub=chunk.contact[k],
                rub_force=chunk.film_rub_force[k], vd=chunk.film_vd[k], events=events[k]))
        self.contact_events = int(events[-1])

    def take(self) -> dict[str, np.ndarray]:
        """The samples gathered since the last take, each field joined over the blocks (at least
        one sample must be held); the sampler is empty afterwards."""
        parts, self.parts = self.parts, []
        return {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
