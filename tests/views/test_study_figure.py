"""study_figure from several threads at once (study all draws each study's figure in its own
thread): every PNG is written whole. matplotlib's mathtext parser is shared state, so without
study_figure's lock concurrent draws failed with a ParseException on the axis label."""
import threading

import matplotlib.image
import numpy as np

from ersfd_rig.views.study_figure import study_figure


def _curves(k):
    w = np.linspace(0.8, 1.2, 41)
    a = 1.0 / np.hypot(1 - w ** 2, 0.05 * (k + 1) * w)
    return [dict(label=f"v{k}", hb=dict(omega_1=w.tolist(), journal=a.tolist(), stable=[1] * 41,
                                        on_run_up=[1] * 41, on_run_down=[1] * 41),
                 runup=dict(omega_1=w.tolist(), journal=(0.99 * a).tolist()))]


def test_figures_drawn_from_many_threads_at_once_are_all_whole(tmp_path):
    errors, paths = [], [tmp_path / f"s{k}.png" for k in range(8)]
    start = threading.Barrier(len(paths))

    def draw(k):
        start.wait()
        try:
            study_figure(paths[k], f"study {k}: $\\Omega_1$", _curves(k))
        except Exception as exc:   # collected: an exception in a thread would not fail the test
            errors.append(exc)

    threads = [threading.Thread(target=draw, args=(k,)) for k in range(len(paths))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    for p in paths:
        image = matplotlib.image.imread(p)
        assert image.shape[:2] == (552, 840)            # 7.0 x 4.6 in at 120 dpi
        assert image[..., :3].std() > 0.05              # something is drawn, not a blank canvas
