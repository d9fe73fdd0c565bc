"""One run of the rig as the views see it: blocks and forces in, curves, orbits and spectra out.

:class:`RunUpSession` is fed the same probe blocks as the analysis node, live (block by block)
or from a recording (:mod:`ersfd_rig.analysis.offline`), and does in one place what every view needs:

- the run's :class:`~ersfd_rig.analysis.run_up.RunUpAnalyzer` (``session.analyzer``: the node's
  own analysis, so its ``result()`` is what the node publishes), and one more analyzer per ramp
  direction, so a run-up and the run-down after it give separate Bode curves (a nonlinear damper
  can jump at different speeds each way). A block belongs to ``run_up`` when its speed rises,
  ``run_down`` when it falls, and to the previous direction while the speed dwells. Each
  direction's analyzer sees only its own blocks; the sequence gap the other direction leaves
  restarts its tracker, so no revolution spans a turn-around. The direction analyzers take the
  run analyzer's order tracking wherever their trackers agree (:mod:`.shared_analyzers`), so a
  block is order-tracked once, except for a few blocks after each turn-around.
- orbit snapshots every ``orbit_step`` rad/s: the last complete revolution of each X/Y probe
  pair, unfiltered and 1X-filtered (order tracked), in machine x/y with the keyphasor dot;
- a streaming cascade: the full spectrum (:func:`~ersfd_rig.analysis.spectrum.full_spectrum`)
  of each pair's orbit over ``cascade_fft`` samples, kept every ``cascade_speed_step`` rad/s;
  neither during a marked spin-up (a SPIN_UP set-point came last): the ramp's restart drops its
  speed domain, and its slow first turns made the orbits' order tracking span seconds of samples;
- a history of waveforms and bearing forces at most ``history_rate`` Hz (for figures), and the
  contact (rub) events (:mod:`.run_history`). The history is bounded for runs of hours (at most
  ``history_samples`` waveform and ``force_samples`` force samples, halved when full); the contact
  statistics (:meth:`RunUpSession.contacts`) are counted as the samples come, over all of them.

Where the curve starts: the ramp controller marks the measured ramp with ``SpeedSetpoint``
phase RAMP. :meth:`RunUpSession.feed_setpoint` restarts everything in the speed domain (curves,
orbits, cascade) at the stamp of the first RAMP set-point after another phase, and feeds it the
recent blocks from that stamp on again (the newest :data:`RECENT_BLOCKS` blocks, at most
``recent_samples`` samples per channel); blocks stamped earlier never enter the curve. The rule
depends only on the stamps, not on the order set-points and blocks arrive in (within those
recent blocks), so the live node, a replayed recording and ``ersfd-rig analyze`` give the same
curve; a set-point later than that leaves ``curve_data_start`` after ``curve_start`` (the live
node logs it as a warning). The time-domain history (waveforms, forces, contacts) keeps the whole
run, spin-up included.

An optional ``views`` object (:class:`~ersfd_rig.views.rerun_views.RunUpViews`) is told about
each of these as it happens. With ``curve_only=True`` (no views allowed) a session keeps only the
run's analyzer and the force samples: no direction analyzers, waveform history, orbits or cascade,
which is all an analysis node without views needs (its result is the same). Units: s, m, rad,
rad/s, Hz, N.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ersfd_rig.analysis.orbit import probes_to_machine_xy
from ersfd_rig.analysis.order_tracking import track_orders
from ersfd_rig.analysis.run_summary import DIRECTIONS
from ersfd_rig.analysis.run_up import DEFAULT_SPEED_RESOLUTION, RunUpResult
from ersfd_rig.analysis.spectrum import full_spectrum
from ersfd_rig.physics.units import TWO_PI

from .buffers import RecentBlocks, RecentSamples, Segmenter
from .run_history import FORCE_SAMPLES, HISTORY_SAMPLES, ContactSummary, ContactTally, History
from .samples import ForceSample, ProbeBlockData, ProbePair, SetpointSample
from .shared_analyzers import FollowingAnalyzer, LeadAnalyzer

DEFAULT_ORBIT_STEP = 10.0          # rad/s between orbit snapshots (about 95 rpm)
DEFAULT_CASCADE_SECONDS = 0.5      # s of samples per cascade spectrum (rounded to a power of 2)
DEFAULT_CASCADE_SPEED_STEP = 2.0   # rad/s between kept cascade spectra
DEFAULT_HISTORY_RATE = 1000.0      # Hz, most samples per second kept for the waveform figures
DWELL_TOLERANCE = 1e-9             # rad/s: a smaller speed change across a block is a dwell
RECENT_BLOCKS = 500                # blocks kept for a curve restart (10 s at 20 ms blocks)
RECENT_SAMPLES = 2 ** 19           # samples per channel kept for it at most (52 s at 10 kHz)
"""A RAMP set-point reaches the session some blocks after the first blocks stamped at or after it
(those in the middleware and the executor's queue when it was sent, at most about the
back-pressure window), so the curve's restart feeds the recent blocks again: enough for that at
any pace, bounded in samples for runs of hours at max pace, where a block spans up to 2 s."""


@dataclass(frozen=True)
class OrbitSnapshot:
    """One revolution of a probe pair, machine x/y in m (``kp_*``: keyphasor dot position)."""

    direction: str
    pair: str
    speed: float          # rad/s, mean over the revolution
    t: float              # s, end of the revolution
    x: np.ndarray
    y: np.ndarray
    kp: tuple[float, float]
    x_1x: np.ndarray      # 1X-filtered orbit over one revolution
    y_1x: np.ndarray
    kp_1x: tuple[float, float]


@dataclass(frozen=True)
class SpectrumRecord:
    """A full spectrum of one pair's orbit: amplitude (m) at ``frequency_hz`` (< 0 backward)."""

    direction: str
    pair: str
    speed: float          # rad/s, mean over the segment
    t: float              # s, middle of the segment
    frequency_hz: np.ndarray
    amplitude: np.ndarray




@functools.lru_cache(maxsize=16)
def _power_of_two(n: float) -> int:
    return int(2 ** max(6, int(round(np.log2(max(n, 2.0))))))


class RunUpSession:
    """See the module docstring. ``channel_names`` in block order; other arguments as documented there."""

    def __init__(self, channel_names: Sequence[str], operating_range: tuple[float, float] | None = None, *,
                 speed_resolution: float = DEFAULT_SPEED_RESOLUTION, min_prominence: float = 0.1,
                 orbit_step: float = DEFAULT_ORBIT_STEP, cascade_fft: int | None = None,
                 cascade_speed_step: float = DEFAULT_CASCADE_SPEED_STEP,
                 history_rate: float = DEFAULT_HISTORY_RATE, views=None, curve_only: bool = False,
                 history_samples: int = HISTORY_SAMPLES, force_samples: int = FORCE_SAMPLES,
                 recent_samples: int = RECENT_SAMPLES):
        if curve_only and views is not None:
            raise ValueError("curve_only: the views need the whole session; pass curve_only=False with views")
        for name, value in (("orbit_step", orbit_step), ("cascade_speed_step", cascade_speed_step),
                            ("history_rate", history_rate)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be finite and > 0, got {value!r}")
        for name, value in (("history_samples", history_samples), ("force_samples", force_samples),
                            ("recent_samples", recent_samples)):
            if int(value) != value or value < 2:
                raise ValueError(f"{name}: must be an integer >= 2 samples, got {value!r}")
        if cascade_fft is not None and (int(cascade_fft) != cascade_fft or cascade_fft < 8):
            raise ValueError(f"cascade_fft: must be an integer >= 8 samples, got {cascade_fft!r}")
        self.channel_names = tuple(channel_names)
        kw = dict(operating_range=operating_range, speed_resolution=speed_resolution, min_prominence=min_prominence)
        self.analyzer = LeadAnalyzer(self.channel_names, **kw)
        self.directional = {d: FollowingAnalyzer(self.analyzer) for d in DIRECTIONS}
        self.speed_resolution = float(speed_resolution)
        self.orbit_step = float(orbit_step)
        self.cascade_fft = None if cascade_fft is None else int(cascade_fft)
        self.cascade_speed_step = float(cascade_speed_step)
        self.history_rate = float(history_rate)
        self.views = views
        self.curve_only = bool(curve_only)
        self.pairs: tuple[ProbePair, ...] = ()
        self.orbits: list[OrbitSnapshot] = []
        self.spectra: list[SpectrumRecord] = []
        self.history = History(max_samples=int(history_samples), max_forces=int(force_samples))
        self._contacts = ContactTally()
        self._samples_seen = 0
        self.first_block: ProbeBlockData | None = None
        self.curve_start: float | None = None   # s: stamp of the RAMP set-point the curve starts at
        # s: the first sample the curve holds: later than curve_start when the set-point came after
        # the recent blocks from its stamp on had been let go (see begin_curve)
        self.curve_data_start: float | None = None
        self._ramping = False
        self._spinning_up = False   # a SPIN_UP set-point came last: its speed domain is never shown
        self._recent = RecentBlocks(RECENT_BLOCKS, recent_samples)
        self._to_show: tuple[ProbeBlockData, bool] | None = None   # (block, in the speed domain) for show_block
        self.faults: list = []      # FaultEventSample of the run, in arrival order
        self._reset_speed_domain()

    def _reset_speed_domain(self) -> None:
        self.analyzer.reset()
        for a in self.directional.values():
            a.reset()
        self.orbits, self.spectra = [], []
        self.direction = "run_up"
        self._logged_cells = {d: set() for d in DIRECTIONS}
        self._recent_samples = RecentSamples()   # the last revolutions, for orbits
        self.keyphasor_lost = False              # the newest block had no shaft-angle reference
        self.keyphasor_lost_blocks = 0
        self._cascade = Segmenter()    # (t, omega, displacements) cut into cascade segments
        # direction -> cells that may hold a curve point not yet logged (see _publish_closed_cells)
        self._cells_pending = {d: set() for d in DIRECTIONS}
        self._last_spectrum_speed = {}
        self._last_orbit_speed = {}
        self._last_sequence = None

    # -- feeding -----------------------------------------------------------------------------
    def feed_block(self, block: ProbeBlockData) -> int:
        """Add one probe block; return the revolutions the run's analyzer completed
        (:meth:`track_block`, then :meth:`show_block`)."""
        done = self.track_block(block)
        self.show_block()
        return done

    def track_block(self, block: ProbeBlockData) -> int:
        """The first half of :meth:`feed_block`: the run's analyzer takes the block, so its curve
        update can go out before the rest, which only the views and figures use; call
        :meth:`show_block` before the next block. Returns the revolutions it completed."""
        if block.channel_names != self.channel_names:
            raise ValueError(f"channel_names: block has {list(block.channel_names)}, the session was built "
                             f"for {list(self.channel_names)}")
        self._to_show = None
        if self.first_block is None:
            self.first_block = block
            self.pairs = block.pairs()
            if self.views is not None:
                self.views.start(self)
        if block.n and block.shaft_angles.size == 0:
            return self._pause(block)
        if block.n:
            self.keyphasor_lost = False
        self._recent.append(block)
        if self.curve_start is not None and block.t0 < self.curve_start:
            self._to_show = (block, False)   # before the measured ramp began: its history only
            return 0
        self._to_show = (block, True)
        return self._track(block)

    def show_block(self) -> None:
        """The second half of :meth:`feed_block`, for the block :meth:`track_block` took last: the
        waveform history, the ramp direction's analyzer, orbits, cascade and the views' curve points."""
        pending, self._to_show = self._to_show, None
        if pending is None:
            return
        block, speed_domain = pending
        if block.n and not self.curve_only:
            kept = self._keep_history(block)
            if self.views is not None and kept is not None:
                self.views.waveforms(self, *kept)
        if speed_domain:
            self._follow(block)

    def _pause(self, block: ProbeBlockData) -> int:
        """A block without shaft angles and speeds (the keyphasor is lost): no order tracking is
        possible, so the analyzers count it and restart after it (the curve pauses); orbits and
        the cascade restart too. ``keyphasor_lost`` says why until a block with angles comes."""
        self.keyphasor_lost_blocks += 1
        if not self.keyphasor_lost and self.views is not None:
            self.views.warning(block.t0, f"keyphasor lost at t = {block.t0:.3f} s: no shaft angle, the 1X curve "
                                         "pauses until it is back")
        self.keyphasor_lost = True
        if self.curve_start is None or block.t0 >= self.curve_start:
            self.analyzer.pause(block.t0, block.sample_rate, block.n, block.sequence)
            if not self.curve_only:
                for analyzer in self.directional.values():
                    analyzer.pause(block.t0, block.sample_rate, block.n, block.sequence)
        self._last_sequence = block.sequence
        self._recent_samples.clear()
        self._cascade = Segmenter()
        return 0

    @property
    def _show_speed_domain(self) -> bool:
        """Whether the views get curve points, orbits and spectra now: not during a marked spin-up,
        whose speed domain the ramp's restart drops (a Rerun plot cannot take points back)."""
        return self.views is not None and not self._spinning_up

    def feed_setpoint(self, setpoint: SetpointSample) -> None:
        """A speed set-point: the first RAMP one after another phase starts the curve at its stamp."""
        self._spinning_up = setpoint.is_spin_up
        if setpoint.is_ramp and not self._ramping:
            self.begin_curve(setpoint.t)
        self._ramping = setpoint.is_ramp

    def begin_curve(self, t_start: float) -> None:
        """Start the speed-domain analysis anew at ``t_start`` (s): blocks stamped earlier are dropped,
        the recent ones from ``t_start`` on are fed again. When some of those had already been let go
        (the set-point came later than the recent blocks reach), ``curve_data_start`` says where the
        curve's samples begin."""
        self.curve_start = float(t_start)
        self._reset_speed_domain()
        if self.views is not None:
            self.views.restart(self)
        held = self._recent.since(self.curve_start)
        dropped = self._recent.dropped_t0
        self.curve_data_start = held[0].t0 if held and dropped is not None and dropped >= self.curve_start \
            else self.curve_start
        for block in held:
            self._track(block)
            self._follow(block)

    def _track(self, block: ProbeBlockData) -> int:
        """The run's analyzer takes a block of the speed domain; the revolutions it completed."""
        return self.analyzer.feed(block.t0, block.sample_rate, block.displacements, block.shaft_angles,
                                  block.shaft_speeds, block.sequence)

    def _follow(self, block: ProbeBlockData) -> None:
        """The rest of the speed domain for a block the run's analyzer took: its direction's
        analyzer, orbits, cascade and the views' curve points."""
        if block.n == 0 or self.curve_only:
            return
        self.direction = self._direction_of(block)
        analyzer = self.directional[self.direction]
        new = analyzer.feed(block.t0, block.sample_rate, block.displacements, block.shaft_angles,
                            block.shaft_speeds, block.sequence)
        if self._last_sequence is not None and block.sequence != self._last_sequence + 1:
            self._recent_samples.clear()
            self._cascade = Segmenter()
        self._last_sequence = block.sequence
        if self._spinning_up:   # its orbits and spectra would never be shown (_show_speed_domain): not computed
            self._recent_samples.clear()
            self._cascade = Segmenter()
        else:
            t = block.times
            self._snapshot_orbits(block, t)
            self._update_cascade(block, t)
        if self.views is not None:
            self._publish_closed_cells(block, analyzer.last_revolutions if new else None)

    def feed_fault(self, event) -> None:
        """An injected fault began or ended (``samples.FaultEventSample``): kept for the report, logged in the views."""
        self.faults.append(event)
        if self.views is not None:
            self.views.fault(self, event)

    def feed_forces(self, sample: ForceSample) -> None:
        """Add one bearing-force sample (kept for the figures; rub events detected)."""
        self.feed_force_block([sample])

    def feed_force_block(self, samples: Sequence[ForceSample]) -> None:
        """Add the samples of a ``BearingForces`` block, in time order, each as :meth:`feed_forces`
        would, and give the views all of them in one call: the live node's views run on another
        thread, where a call per sample (50 per simulated second at the simulator's default
        force_rate) would be most of the calls queued to it."""
        if not samples:
            return
        events = [self._contacts.add(sample) for sample in samples]
        for sample in samples:
            self.history.keep_force(sample)
        if self.views is not None:
            self.views.force_block(self, list(samples), events)

    def finish(self) -> dict[str, RunUpResult]:
        """End of a run (call once): log what is still open (the last curve cells) and give the
        views the finished direction results; return those results (:meth:`direction_results`,
        computed here once)."""
        results = self.direction_results()
        if self.views is not None:
            for direction in DIRECTIONS:
                self._publish_cells(direction, open_cell=None)
            self.views.finish(self, results)
        return results

    # -- results -----------------------------------------------------------------------------
    def result(self) -> RunUpResult:
        """The run's curve and critical speeds, both directions together (the analysis node's result)."""
        return self.analyzer.result()

    def direction_results(self) -> dict[str, RunUpResult]:
        """direction -> its own result, for the directions that completed any revolution (none with
        ``curve_only``)."""
        return {d: a.result() for d, a in self.directional.items() if a.revolutions}

    def contacts(self) -> ContactSummary:
        """Rub and contact statistics over every force sample of the run."""
        return self._contacts.summary()

    # -- internals ---------------------------------------------------------------------------
    def _direction_of(self, block: ProbeBlockData) -> str:
        change = float(block.shaft_speeds[-1] - block.shaft_speeds[0])
        if abs(change) <= DWELL_TOLERANCE * max(1.0, abs(float(block.shaft_speeds[-1]))):
            return self.direction
        return "run_up" if change > 0 else "run_down"

    def _keep_history(self, block: ProbeBlockData):
        """Keep samples at most ``history_rate`` Hz; return the kept (t, omega, x) or None."""
        stride = max(1, math.ceil(block.sample_rate / self.history_rate - 1e-9)) * self.history.waveform_stride
        first = -self._samples_seen % stride    # every stride-th sample of the whole stream
        self._samples_seen += block.n
        if first >= block.n:
            return None
        keep = slice(first, None, stride)
        kept = (block.times[keep].copy(), block.shaft_speeds[keep].copy(), block.displacements[:, keep].copy())
        self.history.keep_waveforms(*kept)
        return kept

    def _machine_xy(self, pair: ProbePair, x: np.ndarray):
        return probes_to_machine_xy(x[pair.x], x[pair.y], pair.theta_x, pair.theta_y)

    def _snapshot_orbits(self, block: ProbeBlockData, t: np.ndarray) -> None:
        recent = self._recent_samples
        recent.extend(t, block.shaft_angles, block.shaft_speeds, block.displacements)
        phi = recent.columns()[1]
        span = phi[-1] - phi[0]
        recent.drop(int(phi.searchsorted(phi[-1] - 2.5 * TWO_PI, side="right")) - 1)  # keep 2.5 turns
        speed = float(block.shaft_speeds[-1])
        if speed <= 0 or span < 2.0 * TWO_PI:
            return
        for pair in self.pairs:
            last = self._last_orbit_speed.get(pair.name)
            if last is not None and abs(speed - last) < self.orbit_step:
                continue
            snap = self._orbit(pair, block.keyphasor_angle, *recent.columns())
            if snap is not None:
                self._last_orbit_speed[pair.name] = speed
                self.orbits.append(snap)
                if self._show_speed_domain:
                    self.views.orbit(self, snap)

    def _orbit(self, pair: ProbePair, kp_angle: float, t, phi, w, x) -> OrbitSnapshot | None:
        track = track_orders(t, phi, w, x[[pair.x, pair.y]], orders=(1,))
        if not len(track):
            return None
        m = int(track.revolution[-1])
        lo, hi = TWO_PI * m, TWO_PI * (m + 1)
        sel = (phi >= lo) & (phi <= hi)
        mx, my = self._machine_xy(pair, x[:, sel])
        kp_phi = lo + np.mod(kp_angle, TWO_PI)
        kx, ky = self._machine_xy(pair, np.array([np.interp(kp_phi, phi, row) for row in x]))
        grid = np.linspace(0.0, TWO_PI, 73)
        cx, cy = track.vectors[-1, :, 0]
        fx, fy = np.real(cx * np.exp(1j * grid)), np.real(cy * np.exp(1j * grid))
        ox, oy = probes_to_machine_xy(fx, fy, pair.theta_x, pair.theta_y)
        ka = np.mod(kp_angle, TWO_PI)
        okx, oky = probes_to_machine_xy(np.real(cx * np.exp(1j * ka)), np.real(cy * np.exp(1j * ka)),
                                        pair.theta_x, pair.theta_y)
        return OrbitSnapshot(self.direction, pair.name, float(track.omega_mean[-1]), float(np.interp(hi, phi, t)),
                             mx, my, (float(kx), float(ky)), ox, oy, (float(okx), float(oky)))

    def _update_cascade(self, block: ProbeBlockData, t: np.ndarray) -> None:
        n_fft = self.cascade_fft or _power_of_two(DEFAULT_CASCADE_SECONDS * block.sample_rate)
        segments = self._cascade.add(n_fft, t, block.shaft_speeds, block.displacements)
        for pair in self.pairs:
            for seg_t, seg_w, seg_x in segments:
                speed = float(seg_w.mean())
                key = (self.direction, pair.name)
                last = self._last_spectrum_speed.get(key)
                if last is not None and abs(speed - last) < self.cascade_speed_step:
                    continue
                self._last_spectrum_speed[key] = speed
                spec = full_spectrum(*self._machine_xy(pair, seg_x), block.sample_rate)
                record = SpectrumRecord(self.direction, pair.name, speed, float(0.5 * (seg_t[0] + seg_t[-1])),
                                        spec.frequency_hz, spec.amplitude)
                self.spectra.append(record)
                if self._show_speed_domain:
                    self.views.spectrum(self, record)

    def _publish_closed_cells(self, block: ProbeBlockData, revolutions) -> None:
        """Publish the current direction's cells that closed with this block (``revolutions``: the ones
        it completed in that direction, or None). Only for the views: nothing else reads the cells'
        publication state.

        Reading the whole curve costs O(cells), so it is read only when a cell may have closed: the
        pending cells are every cell that can show a curve point not yet logged. A revolution of
        speed w goes to cell floor(w / resolution) (as in the analyzer), and a cell's mean speed can
        round into a neighbour, so each new revolution makes its cell and both neighbours pending;
        a pending cell leaves the set once logged, or when the curve, read while it had closed,
        showed no point in it (only a new revolution can put one there again).
        """
        open_cell = int(np.floor(float(block.shaft_speeds[-1]) / self.speed_resolution))
        pending, logged = self._cells_pending[self.direction], self._logged_cells[self.direction]
        if revolutions is not None:
            for cell in np.floor(revolutions.omega_mean / self.speed_resolution).astype(np.int64).tolist():
                pending.update((cell - 1, cell, cell + 1))
        pending -= logged
        if any(abs(c - open_cell) > 1 for c in pending):
            self._publish_cells(self.direction, open_cell)
            self._cells_pending[self.direction] = {c for c in pending if abs(c - open_cell) <= 1 and c not in logged}

    def _publish_cells(self, direction: str, open_cell: int | None) -> None:
        """Tell the views about curve cells not yet shown; ``open_cell`` (and its neighbours) may
        still gain revolutions and wait (None: publish everything)."""
        analyzer = self.directional[direction]
        keys = analyzer.cell_keys()
        if not keys:
            return
        cells = np.floor(analyzer.mean_speeds(keys) / self.speed_resolution).astype(np.int64)
        logged = self._logged_cells[direction]
        new = [i for i, c in enumerate(cells.tolist())
               if c not in logged and (open_cell is None or abs(c - open_cell) > 1)]
        if not new:
            return
        logged.update(int(cells[i]) for i in new)
        if self._show_speed_domain:   # the new cells' points only: the whole curve is O(cells) per call
            speeds, channels = analyzer.curve_cells([keys[i] for i in new])
            self.views.curve_points(self, direction, speeds, channels, np.arange(len(new)))
