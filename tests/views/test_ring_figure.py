"""The report's ring figure: drawn only when the ring left suspension or moved, and then a real
plot of the state fractions against speed and the two orbits."""
from types import SimpleNamespace

import matplotlib.image as mpimg
import numpy as np

from ersfd_rig.analysis.contact_states import state_sequence
from ersfd_rig.analysis.samples import ForceSample
from ersfd_rig.views import figures


def _sample(t, state, journal, ring):
    return ForceSample(t=t, support_force_x=(0.0,) * 3, support_force_y=(0.0,) * 3, damper_force_radial=0.0,
                       damper_force_tangential=0.0, eccentricity=float(np.hypot(*journal)), eccentricity_ratio=0.5,
                       whirl_rate=100.0, contact_state=state, rub=state == 3, rub_force=0.0, contact_event_count=0,
                       damper_x=journal[0], damper_y=journal[1], ring_x=ring[0], ring_y=ring[1])


def _run(states, ring_scale):
    t = np.linspace(0.0, 10.0, states.size)
    speeds = 100.0 + 5.0 * t
    angle = 0.37 * np.arange(states.size)
    journal = 2e-4 * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    forces = [_sample(float(ti), int(s), tuple(j), tuple(ring_scale * j)) for ti, s, j in zip(t, states, journal)]
    history = SimpleNamespace(forces=forces)
    return SimpleNamespace(session=SimpleNamespace(history=history), force_speeds=lambda: speeds,
                           state_sequence=lambda: state_sequence(states, speeds))


def test_ring_figure_only_when_the_ring_left_suspension_or_moved(tmp_path):
    quiet = _run(np.zeros(400, dtype=int), 0.0)
    assert not figures._ring_matters(quiet.session.history.forces)
    states = np.where((np.arange(400) > 150) & (np.arange(400) < 260), 3, 0)
    busy = _run(states, 0.3)
    assert figures._ring_matters(busy.session.history.forces)
    assert figures._ring_matters(_run(np.zeros(400, dtype=int), 0.3).session.history.forces)
    path = figures.ring_figure(busy, tmp_path / "ring.png")
    image = mpimg.imread(path)
    gray = image[..., :3].mean(axis=2)
    assert image.shape[1] >= 800 and gray.std() > 0.05 and (gray < 0.5).mean() > 0.005
