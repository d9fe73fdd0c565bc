"""A keyphasor loss (blocks without shaft angles and speeds) pauses the run's curve: the blocks
count as received, not lost, no revolution spans them, and the curve goes on afterwards, for the
curve-only session (the node's) and the full one (views' analyzers) alike."""
import math

import numpy as np
import pytest

from ersfd_rig.analysis.samples import ProbeBlockData
from ersfd_rig.analysis.session import RunUpSession

FS, N, OMEGA = 2000.0, 100, 2 * math.pi * 20.0   # 20 rev/s: a revolution per 100 samples
NAMES = ("a_x", "a_y")


def _block(k: int, lost: bool) -> ProbeBlockData:
    t = (k * N + np.arange(N)) / FS
    phi = OMEGA * t
    x = np.array([1e-5 * np.cos(phi - 0.3), 1e-5 * np.sin(phi - 0.3)])
    empty = np.zeros(0)
    return ProbeBlockData(t0=float(t[0]), sample_rate=FS, sequence=k, channel_names=NAMES, station_names=("a", "a"),
                          axial_positions=np.zeros(2), orientations=np.array([0.0, math.pi / 2]), displacements=x,
                          shaft_angles=empty if lost else phi, shaft_speeds=empty if lost else np.full(N, OMEGA),
                          keyphasor_angle=0.0)


@pytest.mark.parametrize("curve_only", [True, False])
def test_blocks_without_shaft_angles_pause_the_curve(curve_only):
    session = RunUpSession(NAMES, curve_only=curve_only)
    a = session.analyzer
    for k in range(10):
        session.feed_block(_block(k, lost=False))
    before = a.revolutions
    assert before >= 8 and not session.keyphasor_lost
    for k in range(10, 15):
        assert session.feed_block(_block(k, lost=True)) == 0
    assert session.keyphasor_lost and a.revolutions == before
    assert (a.blocks_received, a.blocks_lost, a.blocks_paused, session.keyphasor_lost_blocks) == (15, 0, 5, 5)
    for k in range(15, 25):
        session.feed_block(_block(k, lost=False))
    assert not session.keyphasor_lost and a.revolutions >= before + 8
    result = session.result()
    [amp] = {round(float(v), 12) for v in result.channel("a_x").amplitude_1x}
    assert amp == pytest.approx(1e-5, rel=1e-9)      # no revolution mixed good and missing samples
