"""Influence-coefficient balancing, ROS-free: the 1X notation, influence coefficients from trial
runs, the correction solvers (least squares, min-max), splitting onto fixed positions, and
ISO 21940-11's permissible residual unbalance.

Convention: a measured 1X vector and a mass are complex numbers ``a exp(j p)`` (amplitude a,
angle p); the residual after a correction W is ``R = A + H W`` (A the initial 1X, H the
influence coefficients, rows: measurement points, columns: correction planes). Any consistent
sense of angles gives the same answer, so the solvers take none.
"""
