"""RunUpSession(curve_only=True), what an analysis node without views needs: the same run result, none
of the per-block work for the figures."""
import numpy as np
import pytest

from ersfd_rig.analysis.samples import PHASE_RAMP, PHASE_SPIN_UP, ProbeBlockData, SetpointSample
from ersfd_rig.analysis.session import RunUpSession

FS, BLOCK = 2000.0, 40
NAMES = ("a_x", "a_y", "b_x", "b_y")


def _blocks():
    """60 -> 95 -> 70 rad/s with a 1X resonance at 80 rad/s, two X/Y pairs, blocks 40 and 41 lost."""
    t = np.arange(int(7.0 * FS)) / FS
    omega = np.interp(t, [0.0, 4.0, 7.0], [60.0, 95.0, 70.0])
    phi = np.concatenate(([0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / FS)))
    amp = 1e-4 / np.sqrt((1 - (omega / 80.0) ** 2) ** 2 + (0.1 * omega / 80.0) ** 2)
    lag = np.arctan2(0.1 * omega / 80.0, 1 - (omega / 80.0) ** 2)
    x = np.array([amp * np.cos(phi - lag - th) for th in (0.0, 1.5, 0.2, 1.7)])
    x += 1e-6 * np.random.default_rng(3).standard_normal(x.shape)
    return [ProbeBlockData(t0=float(t[i]), sample_rate=FS, sequence=seq, channel_names=NAMES,
                           station_names=("a", "a", "b", "b"), axial_positions=np.array([0.1, 0.1, 0.2, 0.2]),
                           orientations=np.array([0.0, 1.5, 0.2, 1.7]), displacements=x[:, i:i + BLOCK],
                           shaft_angles=phi[i:i + BLOCK], shaft_speeds=omega[i:i + BLOCK], keyphasor_angle=0.0)
            for seq, i in enumerate(range(0, t.size, BLOCK)) if seq not in (40, 41)]


def _run(**kw) -> RunUpSession:
    session = RunUpSession(NAMES, (50.0, 100.0), **kw)
    blocks = _blocks()
    session.feed_setpoint(SetpointSample(t=0.0, speed=60.0, acceleration=0.0, phase=PHASE_SPIN_UP))
    for i, block in enumerate(blocks):
        if i == 30:   # the curve starts at a RAMP set-point stamped 0.3 s in: blocks are fed again
            session.feed_setpoint(SetpointSample(t=0.3, speed=95.0, acceleration=8.75, phase=PHASE_RAMP))
        session.feed_block(block)
    session.finish()
    return session


def test_curve_only_gives_the_same_result_without_the_figures_work():
    full, lean = _run(), _run(curve_only=True)
    assert lean.result().to_dict() == full.result().to_dict()      # floats compared exactly
    assert full.result().revolutions > 75 and full.result().critical_speeds
    assert full.orbits and full.spectra and full.history.samples and full.direction_results()
    assert not (lean.orbits or lean.spectra or lean.history.samples or lean.direction_results())


def test_curve_only_refuses_views():
    with pytest.raises(ValueError, match="^curve_only:"):
        RunUpSession(NAMES, curve_only=True, views=object())
