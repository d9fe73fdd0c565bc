"""Whose probes a stream carries: the rig's own, or a machine the rig does not model.

A probe block names its channels, stations and axial positions (``ProbeBlock``). The rig's
model (theory curve, w1, Omega_1) can stand for a stream only where every probe sits at a
station of the rig by name and axial position z [m]: a recording or a replay of the rig itself.
Probes anywhere else (``brg1`` at z = 0.12 m, from a physical rig's DAQ file) belong to a machine
the rig does not model: its curve, critical speeds, AF and margins are measured, its model
figures missing (:data:`NO_RIG_MODEL` says which).
"""
from __future__ import annotations

NO_RIG_MODEL = "no rig model: no theory curve, no w1, no Omega_1"
STATION_TOLERANCE = 1e-9   # m: a probe's z against the rig station of its name


def is_rig_channel_set(station_names, axial_positions, params) -> bool:
    """Whether every probe (``station_names``, ``axial_positions`` m, one per channel) sits at a
    station of the rig ``params`` (RigParameters) by name and z within STATION_TOLERANCE m."""
    stations = tuple(station_names)
    for station, z in zip(stations, axial_positions):
        try:
            expected = params.station_z(str(station))
        except KeyError:
            return False
        if not abs(float(z) - expected) <= STATION_TOLERANCE:
            return False
    return bool(stations)
