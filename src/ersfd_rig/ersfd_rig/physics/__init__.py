"""The rotor-ERSFD model: a plain Python library that imports no ROS.

Modules: :mod:`parameters` (the validated rig), :mod:`rotor` (eq. 15-18), :mod:`linear`
(natural frequencies, Campbell diagram, critical speeds), :mod:`oil_film` (eq. 1-12),
:mod:`rolling_bearing` (eq. 13-14), :mod:`integrator` (time domain), :mod:`steady_state`
(amplitude-frequency curves, eq. 29-40), :mod:`probes` (the virtual proximity probes).
"""
from ersfd_rig.physics.parameters import ParameterError, RigParameters, load_parameters

__all__ = ["ParameterError", "RigParameters", "load_parameters"]
