"""Unit conversions and angle constants: the one home of each, for every layer.

The rig computes in SI (m, s, rad, rad/s); these convert at the edges, where people read rpm,
micrometres or degrees.
"""
import math

TWO_PI = 2.0 * math.pi                    # rad per revolution
RPM_PER_RAD_S = 60.0 / TWO_PI             # (r/min) / (rad/s): n [rpm] = omega [rad/s] * RPM_PER_RAD_S
RAD_S_PER_RPM = TWO_PI / 60.0             # (rad/s) / (r/min)
UM_PER_M = 1e6                            # micrometres per metre: x [um] = x [m] * UM_PER_M
