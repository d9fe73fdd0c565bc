"""The film on a circular synchronous orbit: the force function every steady-state solver evaluates.

A force function ``f(xd, yd, vxd, vyd) -> FilmForce`` (fields fx, fy, state, contact; model.md's
sign: the film's reaction on the left-hand side) is by default the rig's own
:func:`ersfd_rig.physics.oil_film.film_force`. On a circular orbit of radius e whirling at w
(e_dot = 0) evaluated on the x-axis, eq. 12 gives F_x = F_r, F_y = F_t, so the film acts as the
complex stiffness ``k_f(e) = (F_r + i F_t) / e`` [N/m].

Clearances: ``clearance`` is always ``damper.clearance`` (the paper's c); ``eps = e / c_s`` with
c_s the clearance the journal's film squeezes in the ring state (:func:`squeezed_clearance`,
``oil_film.FilmModel.squeezed_clearance``), as in the time-domain film samples.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ersfd_rig.physics import oil_film
from ersfd_rig.physics.oil_film import film_xy
from ersfd_rig.physics.rotor import RotorModel

FilmForceFunction = Callable[..., object]
"""``f(xd, yd, vxd, vyd)`` [m, m, m/s, m/s] -> object with fx, fy [N], state (int), contact (bool)."""


def squeezed_clearance(rotor: RotorModel) -> float:
    """c_s [m]: the clearance the journal's film squeezes in the rig's ring state (eps = e / c_s)."""
    return oil_film.FilmModel.from_parameters(rotor.params.damper).squeezed_clearance


def default_film(rotor: RotorModel) -> FilmForceFunction:
    """The rig's film force: :func:`oil_film.film_force` bound to the damper parameters."""
    model = oil_film.FilmModel.from_parameters(rotor.params.damper)
    return functools.partial(oil_film.film_force, model)


def film_model(rotor: RotorModel) -> oil_film.FilmModel:
    """The damper's film model (ring state, clearances, the dynamic ring's films and bosses)."""
    return oil_film.FilmModel.from_parameters(rotor.params.damper)


@dataclass(frozen=True)
class CircularFilm:
    """Film force on a circular orbit of radius e whirling at w (e_dot = 0), evaluated on the x-axis."""

    film: FilmForceFunction
    omega: float

    def __call__(self, e):
        e = np.asarray(e, float)
        f = self.film(e, np.zeros_like(e), np.zeros_like(e), e * self.omega)
        return f

    def stiffness(self, e):
        """k_f(e) = (F_r + i F_t) / e [N/m]: at (e, 0) eq. 12 gives F_x = F_r, F_y = F_t."""
        f = self(e)
        return (np.asarray(f.fx) + 1j * np.asarray(f.fy)) / np.asarray(e, float)

    @property
    def scalar_stiffness(self) -> Callable[[float], complex] | None:
        """k_f(e) for one e > 0 [m] straight from the numba kernel when the film is the rig's own
        (:func:`default_film`): the same kernel and arithmetic as :meth:`stiffness`; else None."""
        vector = film_kernel_vector(self.film)
        if vector is None:
            return None
        w = self.omega

        def k(e):
            fx, fy = film_xy(vector, e, 0.0, 0.0, e * w)[:2]
            return complex(fx, fy) / e

        return k


def film_kernel_vector(film) -> np.ndarray | None:
    """The kernel vector of a :func:`default_film` (a partial of oil_film.film_force), else None."""
    if (isinstance(film, functools.partial) and film.func is oil_film.film_force and not film.keywords
            and len(film.args) == 1 and isinstance(film.args[0], oil_film.FilmModel)):
        return film.args[0].vector
    return None


class FilmStiffness:
    """``k_f`` of a :class:`CircularFilm` as the vectorised callable the root finder takes, carrying
    the scalar path as ``.scalar`` (None when the film has none)."""

    def __init__(self, circ: "CircularFilm"):
        self._circ = circ
        self.scalar = circ.scalar_stiffness

    def __call__(self, e):
        return self._circ.stiffness(e)
