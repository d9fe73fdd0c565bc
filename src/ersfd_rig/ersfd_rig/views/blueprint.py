"""The Rerun blueprint of a run: where each plot of :mod:`.rerun_views` goes.

Tab "Speed" (timeline ``speed_rpm``): per channel the Bode plot (1X amplitude and phase lag vs
speed, measured run-up / run-down and theory, critical speeds marked) and its polar plot; per
probe pair the unfiltered and 1X orbits and the current full spectrum of the cascade.
The ring's contact-state fractions against speed sit under the orbits.
Tab "Time" (timeline ``sim_time``): speed, probe waveforms, bearing forces, eccentricity ratio,
ring contact state and rub events beside the journal's and the ring centre's orbits, and the
event log.
The time panel opens on ``speed_rpm``; the 2D plots show everything logged up to the cursor.
"""
from __future__ import annotations

from typing import Sequence

import rerun.blueprint as rrb

from ersfd_rig.analysis.run_summary import DIRECTIONS

from . import paths

SPEED_TIMELINE = "speed_rpm"
TIME_TIMELINE = "sim_time"


def _history_ranges() -> list:
    """Show all data up to the time cursor on both timelines (polar curves accumulate)."""
    return [rrb.VisibleTimeRange(tl, start=rrb.TimeRangeBoundary.infinite(),
                                 end=rrb.TimeRangeBoundary.cursor_relative())
            for tl in (SPEED_TIMELINE, TIME_TIMELINE)]


def run_up_blueprint(channel_names: Sequence[str], pair_names: Sequence[str]) -> rrb.Blueprint:
    """The blueprint for a run with these probe channels and X/Y pairs."""
    bode = []
    for ch in channel_names:
        bode.append(rrb.Vertical(
            rrb.TimeSeriesView(origin=paths.amplitude(ch), name=f"{ch} 1X amplitude [um pk-pk]"),
            rrb.TimeSeriesView(origin=paths.phase(ch), name=f"{ch} 1X phase lag [deg]"),
            rrb.Spatial2DView(origin=paths.polar(ch), name=f"{ch} polar 1X [um 0-pk]",
                              time_ranges=_history_ranges()),
            row_shares=[2, 2, 2]))
    pairs = []
    for pair in pair_names:
        pairs.append(rrb.Vertical(
            rrb.Spatial2DView(origin=paths.orbit(pair), name=f"{pair} orbit [um] (dot: keyphasor)"),
            rrb.BarChartView(origin=paths.spectrum(pair), name=f"{pair} full spectrum [um] vs Hz"),
            *(rrb.TensorView(origin=f"{paths.cascade(pair)}/{d}", name=f"{pair} cascade {d} (speed x frequency)")
              for d in DIRECTIONS)))
    ring_states = rrb.TimeSeriesView(origin=paths.RING_STATES, name="Ring contact state: fraction of time vs speed")
    speed_tab = rrb.Horizontal(rrb.Grid(*bode, name="Bode and polar"), rrb.Vertical(*pairs, ring_states, name="Orbits"),
                               column_shares=[3, 1], name="Speed")
    time_tab = rrb.Vertical(
        rrb.TimeSeriesView(origin=paths.SPEED, name="Shaft speed [rpm]"),
        rrb.TimeSeriesView(origin=paths.WAVEFORMS, name="Probe waveforms [um]"),
        rrb.Horizontal(rrb.TimeSeriesView(origin=paths.SUPPORT_FORCES, name="Support forces [N]"),
                       rrb.TimeSeriesView(origin=paths.FILM_FORCES, name="Film forces F_r, F_t [N]")),
        rrb.Horizontal(rrb.TimeSeriesView(origin=paths.ECCENTRICITY, name="Eccentricity ratio e/c_s [-]"),
                       rrb.TimeSeriesView(origin=paths.CONTACT, name="Ring contact state / rub"),
                       rrb.Spatial2DView(origin=paths.RING_ORBIT, name="Journal and ring centre orbits [um]")),
        rrb.TextLogView(origin=paths.EVENTS, name="Events"),
        name="Time")
    return rrb.Blueprint(rrb.Tabs(speed_tab, time_tab), rrb.TimePanel(timeline=SPEED_TIMELINE),
                         collapse_panels=False)
