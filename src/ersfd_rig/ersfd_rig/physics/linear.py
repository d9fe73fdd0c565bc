"""Linear rotordynamics of the rotor-support system (paper eq. 17-28, model.md).

The rotor of eq. 15 is axisymmetric, so it is written exactly in the complex coordinates of
eq. 18: ``q1 = x + i y`` [m] and ``q2 = l2 (theta_y - i theta_x)`` [m]. A station at axial
position z then moves ``u = x_z + i y_z = q1 + (z / l2) q2``; the ERSFD station (z = l2) moves
``q1 + q2``. Forward whirl is ``exp(+i lambda t)`` with lambda > 0, backward whirl lambda < 0.

The complex equations are the real ones combined as (x-eq + i y-eq) and
(theta_y-eq - i theta_x-eq) / l2, so a rotating force ``F = F_x + i F_y`` at station z enters both
rows as ``[1, z / l2] F``: the matrices stay symmetric and the station map is its own transpose.

An optional linearised film at the damper station is an isotropic complex stiffness ``k_f``
[N/m] and damping ``c_f`` [N s/m]: the film takes ``k_f u_d + c_f u_d'`` on the left-hand side
(model.md sign: positive real part restoring). For a circular orbit of radius e whirling at w,
``k_f = (F_r + i F_t) / e`` (the harmonic-balance stiffness of :mod:`steady_state`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ersfd_rig.physics.rotor import RotorModel
from ersfd_rig.physics.units import RPM_PER_RAD_S

"""rev/min per rad/s."""


# --- complex (eq. 18) form -------------------------------------------------------------------

def _complex_maps(l2: float) -> tuple[np.ndarray, np.ndarray]:
    """(W, V): ``z = W q`` (eq. 18 coordinates) and the row combination V of the real equations."""
    W = np.array([[1.0, 1j, 0.0, 0.0], [0.0, 0.0, -1j * l2, l2]])
    V = np.array([[1.0, 1j, 0.0, 0.0], [0.0, 0.0, -1j / l2, 1.0 / l2]])
    return W, V


def to_complex(rotor: RotorModel, A: np.ndarray) -> np.ndarray:
    """(2, 2) complex form of an axisymmetric real (4, 4) rotor matrix A (M, C, K or G).

    ``V A q = A_c W q`` for every q; raises ValueError if A is not axisymmetric.
    """
    l2 = rotor.damper_z
    W, V = _complex_maps(l2)
    Ac = V @ A @ W.conj().T @ np.diag([0.5, 0.5 / l2 ** 2])
    if not np.allclose(V @ A, Ac @ W, rtol=1e-12, atol=1e-9 * max(1.0, np.abs(A).max())):
        raise ValueError("matrix is not axisymmetric: the complex (eq. 18) form does not exist")
    return Ac


def station_vector(rotor: RotorModel, z: float) -> np.ndarray:
    """(2,) complex ``b(z) = [1, z / l2]``: ``u(z) = b^T [q1, q2]`` and force entry ``b F`` (eq. 18)."""
    return np.array([1.0, z / rotor.damper_z], dtype=complex)


@dataclass(frozen=True)
class ComplexSystem:
    """``Mc z'' + (Cc + omega Gc) z' + Kc z = f`` in eq. 18 coordinates, film included if given."""

    Mc: np.ndarray
    Cc: np.ndarray   # support damping plus the linearised film damping c_f
    Gc: np.ndarray   # gyroscopic term per unit speed (-i J_p / l2^2 at the q2 entry)
    Kc: np.ndarray   # support stiffness plus the linearised film stiffness k_f
    omega: float

    def dynamic_stiffness(self, s: complex) -> np.ndarray:
        """``D(s) = Kc + s (Cc + omega Gc) + s^2 Mc`` for the time dependence exp(s t)."""
        return self.Kc + s * (self.Cc + self.omega * self.Gc) + s * s * self.Mc

    def state_matrix(self) -> np.ndarray:
        """(4, 4) complex first-order matrix of the state ``[z, z']``."""
        Minv = np.linalg.inv(self.Mc)
        return np.block([[np.zeros((2, 2)), np.eye(2)],
                         [-Minv @ self.Kc, -Minv @ (self.Cc + self.omega * self.Gc)]])


def complex_system(rotor: RotorModel, omega: float, film_stiffness: complex = 0.0,
                   film_damping: complex = 0.0, undamped: bool = False) -> ComplexSystem:
    """The complex system at spin speed ``omega`` [rad/s].

    ``film_stiffness`` k_f [N/m] and ``film_damping`` c_f [N s/m] act at the damper station;
    ``undamped`` drops the support damping.
    """
    b = station_vector(rotor, rotor.damper_z)
    film_map = np.outer(b, b)
    C = np.zeros((2, 2), complex) if undamped else to_complex(rotor, rotor.C)
    return ComplexSystem(Mc=to_complex(rotor, rotor.M), Cc=C + film_damping * film_map,
                         Gc=to_complex(rotor, rotor.G), Kc=to_complex(rotor, rotor.K) + film_stiffness * film_map,
                         omega=float(omega))


def film_matrix_real(k: complex) -> np.ndarray:
    """(2, 2) real matrix of an isotropic complex coefficient: ``[[Re, -Im], [Im, Re]]``."""
    return np.array([[k.real, -k.imag], [k.imag, k.real]])


def state_matrix(rotor: RotorModel, omega: float, film_stiffness: complex = 0.0,
                 film_damping: complex = 0.0) -> np.ndarray:
    """(8, 8) real first-order matrix of the state ``[q, q']`` (eq. 15 with a linearised film)."""
    T = rotor.damper_matrix
    K = rotor.K + T.T @ film_matrix_real(complex(film_stiffness)) @ T
    C = rotor.C + omega * rotor.G + T.T @ film_matrix_real(complex(film_damping)) @ T
    Minv = np.linalg.inv(rotor.M)
    return np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])


# --- modes -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Mode:
    """One whirl mode at a given speed.

    ``frequency``: damped whirl frequency |Im s| [rad/s]; ``natural_frequency``: |s| [rad/s];
    ``damping_ratio``: -Re s / |s| [-]; ``direction``: "forward" or "backward";
    ``shape``: complex amplitudes [q1, q2] [m] (eq. 18), scaled to a unit damper-station amplitude
    where that is not a node.
    """

    direction: str
    frequency: float
    natural_frequency: float
    damping_ratio: float
    eigenvalue: complex
    shape: np.ndarray = field(repr=False)
    l2: float = field(repr=False)

    def station_amplitude(self, z) -> np.ndarray:
        """Complex whirl amplitude ``q1 + (z / l2) q2`` [m] at axial positions z [m]."""
        z = np.asarray(z, float)
        return self.shape[0] + (z / self.l2) * self.shape[1]

    def to_dict(self) -> dict:
        return dict(direction=self.direction, frequency=self.frequency,
                    natural_frequency=self.natural_frequency, damping_ratio=self.damping_ratio,
                    eigenvalue=[self.eigenvalue.real, self.eigenvalue.imag],
                    shape_abs=np.abs(self.shape).tolist(), shape_phase=np.angle(self.shape).tolist())


def modes(rotor: RotorModel, omega: float, film_stiffness: complex = 0.0, film_damping: complex = 0.0,
          undamped: bool = False) -> tuple[list[Mode], list[Mode]]:
    """(forward, backward) modes at spin speed ``omega`` [rad/s], each ascending in frequency.

    From the eigenvalues s of the complex 4x4 state matrix of eq. 18 (equivalently the real 8x8
    one, whose spectrum is these values and their conjugates): Im s > 0 whirls forward,
    Im s < 0 backward. Overdamped (real) roots are omitted.
    """
    system = complex_system(rotor, omega, film_stiffness, film_damping, undamped)
    values, vectors = np.linalg.eig(system.state_matrix())
    forward, backward = [], []
    b = station_vector(rotor, rotor.damper_z)
    for s, v in zip(values, vectors.T):
        wn = abs(s)
        if abs(s.imag) <= 1e-9 * max(wn, 1.0):
            continue
        shape = v[:2]
        ud = b @ shape
        ref = ud if abs(ud) > 1e-6 * np.abs(shape).max() else shape[np.argmax(np.abs(shape))]
        mode = Mode(direction="forward" if s.imag > 0 else "backward", frequency=abs(s.imag),
                    natural_frequency=wn, damping_ratio=-s.real / wn, eigenvalue=complex(s),
                    shape=shape / ref, l2=rotor.damper_z)
        (forward if s.imag > 0 else backward).append(mode)
    forward.sort(key=lambda m: m.frequency)
    backward.sort(key=lambda m: m.frequency)
    return forward, backward


@dataclass(frozen=True)
class CampbellDiagram:
    """Whirl frequencies [rad/s] versus spin speed [rad/s]: arrays (n_speeds, n_modes)."""

    speeds: np.ndarray
    forward: np.ndarray
    backward: np.ndarray
    forward_damping: np.ndarray
    backward_damping: np.ndarray

    def to_dict(self) -> dict:
        return dict(speeds=self.speeds, forward=self.forward, backward=self.backward,
                    forward_damping=self.forward_damping, backward_damping=self.backward_damping)


def campbell(rotor: RotorModel, speeds, film_stiffness: complex = 0.0, film_damping: complex = 0.0) -> CampbellDiagram:
    """Campbell diagram over ``speeds`` [rad/s] (rows: speeds; columns: modes, ascending)."""
    speeds = np.asarray(speeds, float)
    out = {k: np.full((speeds.size, 2), np.nan) for k in ("f", "b", "fz", "bz")}
    for i, w in enumerate(speeds):
        fwd, bwd = modes(rotor, w, film_stiffness, film_damping)
        for key, ms in (("f", fwd), ("b", bwd)):
            for j, m in enumerate(ms[:2]):
                out[key][i, j] = m.frequency
                out[key + "z"][i, j] = m.damping_ratio
    return CampbellDiagram(speeds, out["f"], out["b"], out["fz"], out["bz"])


def synchronous_critical_speeds(rotor: RotorModel, direction: str = "forward",
                                film_stiffness: float = 0.0) -> np.ndarray:
    """Undamped synchronous critical speeds [rad/s], ascending (eq. 24, model.md).

    Synchronous whirl ``z = Z exp(+-i w t)`` of the undamped system gives
    ``det(Kc - w^2 (Mc -+ i Gc)) = 0``: for forward whirl the disk's effective inertia is
    J_d - J_p, so with J_p/J_d = eta = 2 only the first root exists (eq. 25's second is
    imaginary). ``film_stiffness``: a real direct film stiffness [N/m] at the damper station.
    """
    if direction not in ("forward", "backward"):
        raise ValueError(f"direction = {direction!r}; allowed: forward, backward")
    system = complex_system(rotor, 0.0, film_stiffness=film_stiffness, undamped=True)
    sign = 1.0 if direction == "forward" else -1.0
    M_eff = (system.Mc - sign * 1j * system.Gc).real
    K = system.Kc.real
    lam = scipy.linalg.eig(K, M_eff, right=False)
    lam = lam[np.isfinite(lam)]
    roots = lam.real[(np.abs(lam.imag) <= 1e-9 * np.abs(lam)) & (lam.real > 0)]
    return np.sort(np.sqrt(roots))


# --- forced response -------------------------------------------------------------------------

def synchronous_dynamic_stiffness(rotor: RotorModel, omega: float, film_stiffness: complex = 0.0) -> np.ndarray:
    """(2, 2) complex ``D(w)`` for forward synchronous whirl ``z = Z exp(i w t)`` [N/m]."""
    return complex_system(rotor, omega, film_stiffness=film_stiffness).dynamic_stiffness(1j * omega)


def unbalance_vector(rotor: RotorModel, omega: float) -> np.ndarray:
    """(2,) complex unbalance force ``w^2 [U_s, U_c / l2]`` [N] (eq. 17's F_u; without plane masses
    ``delta w^2 exp(i phase) [1, 0]``): U_s the static, U_c the couple unbalance of
    :mod:`ersfd_rig.physics.unbalance`."""
    return rotor.unbalance.complex_vector(omega, rotor.damper_z)


def receptance(rotor: RotorModel, omega, z_out: float | None = None, z_in: float | None = None):
    """Forward synchronous receptance ``H(w)`` [m/N] between stations (default: the damper).

    Complex amplitude at z_out per unit rotating force ``F_x + i F_y`` at z_in, without film.
    """
    z_out = rotor.damper_z if z_out is None else z_out
    z_in = rotor.damper_z if z_in is None else z_in
    b_out, b_in = station_vector(rotor, z_out), station_vector(rotor, z_in)
    ws = np.atleast_1d(np.asarray(omega, float))
    out = np.array([b_out @ np.linalg.solve(synchronous_dynamic_stiffness(rotor, w), b_in) for w in ws])
    return out if np.ndim(omega) else complex(out[0])


def unbalance_response(rotor: RotorModel, omega, z: float | None = None):
    """Linear unbalance response ``G_u(w)`` [m] at station z (default: the damper), no film."""
    z = rotor.damper_z if z is None else z
    b = station_vector(rotor, z)
    ws = np.atleast_1d(np.asarray(omega, float))
    out = np.array([b @ np.linalg.solve(synchronous_dynamic_stiffness(rotor, w), unbalance_vector(rotor, w))
                    for w in ws])
    return out if np.ndim(omega) else complex(out[0])


# --- figures of the paper ----------------------------------------------------------------------

def omega_0(rotor: RotorModel) -> float:
    """omega_0 = sqrt((k1 + k2 + k3) / m) [rad/s], the paper's reference frequency (eq. 21)."""
    return math.sqrt(sum(rotor.support_stiffness) / rotor.params.rotor.mass)


def first_critical_speed(rotor: RotorModel) -> float:
    """w1 [rad/s]: the first forward synchronous critical speed without film (eq. 24)."""
    roots = synchronous_critical_speeds(rotor, "forward")
    if roots.size == 0:
        raise ValueError("the rotor has no forward synchronous critical speed")
    return float(roots[0])


@dataclass(frozen=True)
class LinearSummary:
    """The linear numbers the paper and model.md quote for a rig."""

    omega_0: float                      # [rad/s] sqrt(sum k / m)
    rest_frequencies: tuple             # [rad/s] undamped natural frequencies at rest
    w1: float                           # [rad/s] first forward synchronous critical speed, no film
    forward_criticals: tuple            # [rad/s] all forward synchronous critical speeds
    U: float                            # [-] delta / (m c), eq. 21 (delta: the static unbalance |U_s|)
    B: float                            # [-] mu R L^3 / (m c^3 omega_0), eq. 21
    eta: float                          # [-] J_p / J_d
    support_damping: tuple              # [N s/m] c_i

    @property
    def w1_rpm(self) -> float:
        return self.w1 * RPM_PER_RAD_S

    def omega_1(self, omega):
        """The paper's speed ratio Omega_1 = w / w1 [-] for speeds w [rad/s]."""
        return np.asarray(omega, float) / self.w1

    def to_dict(self) -> dict:
        return dict(omega_0=self.omega_0, rest_frequencies=list(self.rest_frequencies), w1=self.w1,
                    w1_rpm=self.w1_rpm, forward_criticals=list(self.forward_criticals), U=self.U,
                    B=self.B, eta=self.eta, support_damping=list(self.support_damping))


def linear_summary(rotor: RotorModel) -> LinearSummary:
    """omega_0, rest frequencies, w1, U and B (eq. 21, 24; model.md) of the rig."""
    p = rotor.params
    d, r = p.damper, p.rotor
    w0 = omega_0(rotor)
    crit = synchronous_critical_speeds(rotor, "forward")
    return LinearSummary(
        omega_0=w0, rest_frequencies=tuple(float(v) for v in rotor.rest_frequencies()),
        w1=first_critical_speed(rotor), forward_criticals=tuple(float(v) for v in crit),
        U=abs(rotor.unbalance.static) / (r.mass * d.clearance),   # delta with any plane masses summed in
        B=d.viscosity * d.radius * d.length ** 3 / (r.mass * d.clearance ** 3 * w0),
        eta=r.inertia_polar / r.inertia_diametral, support_damping=rotor.support_damping)
