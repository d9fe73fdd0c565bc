"""Rerun entity paths of the run views (one place, so views, blueprint and tests agree).

Speed-domain data are split by ramp direction (``run_up`` / ``run_down``) into separate paths.
"""
from __future__ import annotations

import rerun as rr

SPEED = "/time/speed"
WAVEFORMS = "/time/waveforms"
SUPPORT_FORCES = "/time/forces/supports"
FILM_FORCES = "/time/forces/film"
ECCENTRICITY = "/time/damper/eccentricity_ratio"
CONTACT = "/time/damper/contact"
EVENTS = "/events"
RING_ORBIT = "/ring/orbit"      # the journal's and the ring centre's last revolution (um), on sim_time
RING_STATES = "/ring/states"    # fraction of time per contact state against speed (speed_rpm)


def _part(name: str) -> str:
    return rr.escape_entity_path_part(str(name))


def amplitude(channel: str) -> str:
    return f"/bode/{_part(channel)}/amplitude"


def phase(channel: str) -> str:
    return f"/bode/{_part(channel)}/phase"


def polar(channel: str) -> str:
    return f"/polar/{_part(channel)}"


def orbit(pair: str) -> str:
    return f"/orbit/{_part(pair)}"


def spectrum(pair: str) -> str:
    return f"/spectrum/{_part(pair)}"


def cascade(pair: str) -> str:
    return f"/cascade/{_part(pair)}"


def waveform(channel: str) -> str:
    return f"{WAVEFORMS}/{_part(channel)}"
