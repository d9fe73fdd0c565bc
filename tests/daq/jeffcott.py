"""A measured run-up from a model that is not the rig's: a Jeffcott (single-mass) rotor.

An isotropic rotor of natural frequency W_N and damping ratio ZETA with a mass eccentricity EPS
whirls forward at 1X with the closed-form steady response (r = Omega / W_N)

    X(Omega) = EPS r^2 / (1 - r^2 + 2 i ZETA r)        [m],  x + i y = X e^{i phi}

so a probe along angle theta reads d = Re(X e^{i phi} e^{-i theta}). The signal is generated
quasi-steadily through a slow linear ramp (the closed form holds at every instant, so it is the
exact truth of the recorded 1X curve), plus a 1X runout fixed to the shaft (RUNOUT at phase
RUNOUT_PHASE per channel), white noise NOISE rms and a DC gap voltage; the probes output
V = GAP - S d. The keyphasor is a 0/5 V pulse whose rising edge (a linear edge EDGE_WIDTH rad
wide, centred on phi = 2 pi k) marks phi = 0. Closed-form figures: peak speed
W_N / sqrt(1 - 2 ZETA^2), peak |X|, and the API 684 half-power AF of |X| on a fine grid.
"""
from __future__ import annotations

import numpy as np

W_N = 100.0            # rad/s
ZETA = 0.05
EPS = 10e-6            # m
W_FROM, W_TO = 20.0, 125.0   # rad/s
ALPHA = 6.0            # rad/s^2 (0.38 rad/s per revolution at W_N)
SAMPLE_RATE = 2048.0   # Hz
NOISE = 0.3e-6         # m rms
GAP = -9.5             # V
SENSITIVITY_V_PER_MM = 7.874
RUNOUT = 4e-6          # m
EDGE_WIDTH = 0.3       # rad
PULSE_WIDTH = 1.0      # rad
STATIONS = (("damper", 45.0, 135.0, 0.3), ("disk", 45.0, 135.0, 1.1))   # name, angle x, angle y, runout phase
FILE_NAMES = {"damper_x": "Prox 1X", "damper_y": "Prox 1Y", "disk_x": "Prox 2X", "disk_y": "Prox 2Y"}


def response(omega):
    r = np.asarray(omega, dtype=float) / W_N
    return EPS * r**2 / (1.0 - r**2 + 2j * ZETA * r)


def closed_form() -> dict:
    """Peak speed [rad/s], peak 0-pk amplitude [m], half-power AF of |X| (fine grid)."""
    peak_speed = W_N / np.sqrt(1.0 - 2.0 * ZETA**2)
    grid = np.linspace(W_FROM, W_TO, 400001)
    amp = np.abs(response(grid))
    i = int(np.argmax(amp))
    half = amp[i] / np.sqrt(2.0)
    lo = np.interp(half, amp[:i + 1], grid[:i + 1])
    hi = np.interp(-half, -amp[i:], grid[i:])
    return {"peak_speed": peak_speed, "peak_amplitude": float(np.abs(response(peak_speed))),
            "af": peak_speed / (hi - lo)}


def run(seed: int = 20, runout: float = RUNOUT, noise: float = NOISE) -> dict:
    """The file channels (volts, keyphasor volts, time) and the truth per sample."""
    rng = np.random.default_rng(seed)
    duration = (W_TO - W_FROM) / ALPHA
    t = np.arange(int(duration * SAMPLE_RATE)) / SAMPLE_RATE
    omega = W_FROM + ALPHA * t
    phi = W_FROM * t + 0.5 * ALPHA * t**2 + 0.37   # starts between two marks
    x = response(omega) * np.exp(1j * phi)
    channels = {"Time": t}
    volts_per_m = SENSITIVITY_V_PER_MM * 1e3
    for name, ax, ay, runout_phase in STATIONS:
        for axis, angle in (("x", ax), ("y", ay)):
            theta = np.radians(angle)
            d = np.real(x * np.exp(-1j * theta)) + runout * np.cos(phi - runout_phase - theta)
            d = d + noise * rng.standard_normal(t.size)
            channels[FILE_NAMES[f"{name}_{axis}"]] = GAP - volts_per_m * d
    u = np.mod(phi + np.pi, 2 * np.pi) - np.pi
    rise = np.clip(0.5 + u / EDGE_WIDTH, 0.0, 1.0)
    fall = np.clip(0.5 + (PULSE_WIDTH - u) / EDGE_WIDTH, 0.0, 1.0)
    channels["Keyphasor"] = 5.0 * rise * fall
    return {"channels": channels, "t": t, "omega": omega, "phi": phi}


def map_node(**extra) -> dict:
    """The channel map of these files (the documented schema as written), with ``extra`` keys added."""
    node = {"sample_rate": SAMPLE_RATE, "time": "Time", "rotation": "ccw",
            "keyphasor": {"channel": "Keyphasor", "edge": "rising", "angle_deg": 0, "pulses_per_rev": 1},
            "probes": [{"name": name, "station": name,
                        "x": {"channel": FILE_NAMES[f"{name}_x"], "angle_deg": ax},
                        "y": {"channel": FILE_NAMES[f"{name}_y"], "angle_deg": ay},
                        "sensitivity": SENSITIVITY_V_PER_MM, "unit": "V/mm", "gap_voltage": GAP}
                       for name, ax, ay, _ in STATIONS],
            "direction": "auto"}
    node.update(extra)
    return node
