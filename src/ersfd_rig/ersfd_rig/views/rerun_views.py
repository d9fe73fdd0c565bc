"""Rerun views of a run-up: what a vibration engineer looks at, live or from a recording.

:class:`RunUpViews` is the ``views`` of a :class:`~ersfd_rig.analysis.session.RunUpSession`; the
session calls it as data arrive, so the same code serves the analysis node (block by block) and
``ersfd-rig analyze`` (a recording). It logs (entity paths in :mod:`.paths`):

- Bode per channel: measured 1X amplitude (um peak-to-peak) and phase lag (deg) against speed,
  one series per ramp direction, the theory curve of :mod:`.theory` overlaid, critical speeds
  marked (API 684 peaks of :func:`~ersfd_rig.analysis.curve_features.find_critical_speeds`);
- polar (Nyquist) plot of the 1X vector, ``2 |C| e^{-i lag}`` in um pk-pk (the lag grows
  against rotation, as on a Bently polar plot);
- unfiltered and 1X-filtered orbits (machine x/y, um) every few rad/s with the keyphasor dot;
- the cascade: each full spectrum (um vs Hz, negative = backward whirl) as a bar chart on the
  speed timeline, and at the end the whole cascade (speed x frequency) as a tensor whose axis
  names give their rpm and Hz spans (:func:`cascade_axes`);
- probe waveforms, shaft speed, support and film forces, eccentricity ratio, ring contact state
  and rub events against time;
- the elastic ring: its centre's orbit beside the journal's (damper station, um; the last
  revolution of each batch, when the ring moves: ``damper.ring_state = dynamic``) and, at the
  end, the fraction of time in each contact state against speed (:mod:`~ersfd_rig.analysis.contact_states`).

Timelines: ``sim_time`` (simulated time, s) and ``speed_rpm`` (integer rpm, the x axis of the
Bode plots). Rerun's 2D views draw +y downwards, so 2D points are logged as (x, -y): +y up on screen.

Cost: the time series (waveforms, speed, forces) and the Bode/polar points are gathered and sent
as one column batch per entity every :data:`FLUSH_INTERVAL` of simulated time, but at most once
per ``min_flush_wall`` of wall time (default :data:`MIN_FLUSH_WALL`: a fast run or a recording
sends fewer, larger batches; Rerun's cost is mostly per call), and at ``restart``/``finish``/``close``.
A batch spans at most :data:`MAX_BATCH_SPAN` of simulated time (plus the call that reaches it),
whatever the wall time: views that catch up on a backlog (the live node's worker, after its
probe callback held it) send batches of the size they send at max pace, not one of the whole
backlog, so Rerun's memory does not depend on how far the views fell behind.
Orbits, spectra and events are logged as they come. The live analysis node makes these calls on
a worker thread (:mod:`.background`), so none of this delays its curve updates.

Output (:meth:`RunUpViews.open`): an ``.rrd`` file and, on request, a spawned native viewer or a
gRPC server bound to 127.0.0.1 only (its address is returned in ``RunUpViews.address``).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import rerun as rr

from ersfd_rig.analysis.contact_states import history_state_sequence
from ersfd_rig.analysis.curve_features import rad_s_to_rpm
from ersfd_rig.analysis.samples import CONTACT_STATE_LABELS, contact_state_label
from ersfd_rig.analysis.run_summary import DIRECTIONS, PP_UM_PER_M, UM_PER_M

from . import paths
from .blueprint import SPEED_TIMELINE, TIME_TIMELINE, run_up_blueprint

APPLICATION_ID = "ersfd_rig"
LOOPBACK = "127.0.0.1"
COLORS = {"run_up": (31, 119, 180), "run_down": (214, 39, 40),
          "theory_run_up": (120, 120, 120), "theory_run_down": (188, 130, 60)}
CASCADE_MAX_ORDER = 4.0   # the cascade tensor spans +-4X of the top speed
FLUSH_INTERVAL = 0.5      # s of simulated time between batches of time series and curve points
MIN_FLUSH_WALL = 0.2      # s of wall time at least between two batches (Rerun's cost is per batch)
MAX_BATCH_SPAN = 20.0     # s of simulated time at most in one batch, whatever the wall time


def speed_index(omega) -> np.ndarray:
    """The ``speed_rpm`` sequence index of speeds in rad/s: rpm rounded to an integer."""
    return np.rint(rad_s_to_rpm(omega)).astype(np.int64)


def cascade_axes(records, frequency_hz: np.ndarray) -> list[str]:
    """The cascade tensor's two axes, named with their values: rows the spectra by ascending speed
    (rpm span), columns the frequency bins (Hz span and bin width; < 0 backward whirl). Rerun's
    tensor view draws no tick values, so the axis is stated in the name it shows."""
    rpm = rad_s_to_rpm(np.array([r.speed for r in records]))
    step = float(frequency_hz[1] - frequency_hz[0]) if frequency_hz.size > 1 else 0.0
    return [f"speed {rpm.min():.0f}..{rpm.max():.0f} rpm ({len(records)} spectra)",
            f"frequency {frequency_hz[0]:.1f}..{frequency_hz[-1]:.1f} Hz, {step:.3g} Hz/bin (< 0 backward)"]


def _flip(x, y) -> np.ndarray:
    return np.column_stack((np.asarray(x, float) * UM_PER_M, -np.asarray(y, float) * UM_PER_M))


class RunUpViews:
    """Logs a run to a Rerun recording stream (module docstring). Build with :meth:`open`.

    Args:
        recording: the ``rr.RecordingStream`` to log to (its sinks already set).
        theory: optional :class:`~ersfd_rig.analysis.theory.TheoryCurves` to overlay.
    """

    def __init__(self, recording: rr.RecordingStream, theory=None, address: str | None = None,
                 min_flush_wall: float = MIN_FLUSH_WALL):
        self.rec = recording
        self.min_flush_wall = float(min_flush_wall)
        self.theory = theory
        self.address = address
        self._started: tuple | None = None   # (channels, pairs) of the blueprint sent
        self._channel_names: tuple[str, ...] = ()
        self._waveforms: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []   # (t, omega, x) not yet sent
        self._forces: list = []                                                  # ForceSample not yet sent
        self._curve: list[tuple[str, np.ndarray, list]] = []   # (direction, speeds, per-channel rows) not yet sent
        self._flush_wall_due = 0.0              # s, time.monotonic() before which no batch is sent
        self._batch_start: float | None = None  # s, simulated time the batch gathered now began
        self._latest_time: float | None = None  # s, latest simulated time seen
        self._spectrum_axes: dict[str, np.ndarray] = {}   # spectrum entity -> its static frequency axis, Hz

    @classmethod
    def open(cls, rrd: str | Path | None = None, *, spawn: bool = False, serve: bool = False,
             port: int = 9876, theory=None, recording_id: str | None = None,
             min_flush_wall: float = MIN_FLUSH_WALL) -> "RunUpViews":
        """A recording stream saving to ``rrd`` and/or shown live.

        ``spawn``: start a native viewer (``rerun``) on ``port`` and stream to it. ``serve``: host a
        gRPC server on 127.0.0.1:``port`` that a viewer connects to (``rerun <address>``).
        """
        if rrd is None and not spawn and not serve:
            raise ValueError("rrd: give an output .rrd file, or spawn=True / serve=True for a live view")
        if not 0 < int(port) < 65536:
            raise ValueError(f"port: must be in 1..65535, got {port!r}")
        # rerun's first bar chart or tensor imports pyarrow.compute, long enough to stall the live
        # probe blocks at the start of the ramp (the first spectrum): pay it here, once, instead
        import pyarrow.compute  # noqa: F401

        rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
        sinks, address = [], None
        if rrd is not None:
            rrd = Path(rrd)
            rrd.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(rrd)))
        if serve:
            server = rr.GrpcServerSink(bind_ip=LOOPBACK, port=int(port))
            sinks.append(server)
            address = server.uri
        elif spawn:
            rec.spawn(port=int(port), connect=False)
            address = f"rerun+http://{LOOPBACK}:{int(port)}/proxy"
            sinks.append(rr.GrpcSink(address))
        rec.set_sinks(*sinks)
        return cls(rec, theory=theory, address=address, min_flush_wall=min_flush_wall)

    def close(self) -> None:
        """Flush and end the stream (the .rrd is complete after this)."""
        self.flush()
        self.rec.flush()
        self.rec.disconnect()

    # -- session callbacks ---------------------------------------------------------------------
    def start(self, session) -> None:
        """First block: :meth:`prepare` (if the node has not), then the blueprint (it needs the block's
        probe pairs); again for a session with other channels (a live node that follows the stream's)."""
        layout = (tuple(session.channel_names), tuple(p.name for p in session.pairs))
        if self._started == layout:
            return
        self._started = layout
        self.prepare(session.channel_names)
        self.rec.send_blueprint(run_up_blueprint(self._channel_names, [p.name for p in session.pairs]))

    def prepare(self, channels) -> None:
        """Series styles and the theory overlay of ``channels``: what needs no probe block. The live
        node calls it when it starts, so the first block does not wait for it."""
        channels = tuple(channels)
        if channels == self._channel_names:
            return
        self._channel_names = channels
        log = self.rec.log
        for ch in channels:
            for d in DIRECTIONS:
                label = d.replace("_", "-")
                log(f"{paths.amplitude(ch)}/{d}", rr.SeriesLines(colors=COLORS[d], names=f"measured {label}"),
                    static=True)
                log(f"{paths.phase(ch)}/{d}", rr.SeriesLines(colors=COLORS[d], names=f"measured {label}"),
                    static=True)
                log(f"{paths.amplitude(ch)}/critical_{d}",
                    rr.SeriesPoints(colors=COLORS[d], markers="diamond", marker_sizes=8.0,
                                    names=f"critical speed {label}"), static=True)
        log(paths.SPEED, rr.SeriesLines(colors=(0, 0, 0), names="speed [rpm]"), static=True)
        log(f"{paths.CONTACT}/rub_events", rr.SeriesPoints(colors=(214, 39, 40), markers="cross",
                                                           marker_sizes=6.0, names="rub event"), static=True)
        if self.theory is not None:
            self.log_theory(self.theory, channels)

    def restart(self, session) -> None:
        """The run's curve starts anew (a new ramp): clear the speed-domain views logged so far."""
        self._flush_at_latest_time()
        for root in ("/bode", "/polar", "/orbit", "/spectrum"):
            self.rec.log(root, rr.Clear(recursive=True))
        if self.theory is not None:
            self.log_theory(self.theory, session.channel_names)

    def log_theory(self, theory, channels) -> None:
        """Overlay the theory curves (:class:`~ersfd_rig.analysis.theory.TheoryCurves`) on the Bode plots."""
        self.theory = th = theory
        index = [rr.TimeColumn(SPEED_TIMELINE, sequence=speed_index(th.speeds))]
        for ch in channels:
            curve = th.channel(ch)
            if curve is None:
                continue
            for d in DIRECTIONS:
                name = f"theory_{d}"
                label = f"theory {d.replace('_', '-')} ({th.method.replace('_', ' ')})"
                for base, values in ((paths.amplitude(ch), PP_UM_PER_M * curve.amplitude[d]),
                                     (paths.phase(ch), np.degrees(curve.phase[d]))):
                    self.rec.log(f"{base}/{name}", rr.SeriesLines(colors=COLORS[name], names=label, widths=1.0),
                                 static=True)
                    self.rec.send_columns(f"{base}/{name}", indexes=index,
                                          columns=rr.Scalars.columns(scalars=values))

    def waveforms(self, session, t: np.ndarray, omega: np.ndarray, x: np.ndarray) -> None:
        """Decimated probe samples (m) and speed (rad/s) at times t (s)."""
        self._waveforms.append((t, omega, x))
        self._advance(float(t[-1]))

    def forces(self, session, sample, event: bool) -> None:
        """One bearing-force sample; ``event``: a rub event started at this sample."""
        self._forces.append(sample)
        if event:
            rec = self.rec
            rec.set_time(TIME_TIMELINE, duration=sample.t)
            rec.log(f"{paths.CONTACT}/rub_events", rr.Scalars(1.0))
            rec.log(paths.EVENTS, rr.TextLog(
                f"rub event {sample.contact_event_count} at t = {sample.t:.3f} s: eps = e/c_s = "
                f"{sample.eccentricity_ratio:.3f}, rub force {sample.rub_force:.1f} N, ring state "
                f"{contact_state_label(sample.contact_state)}",
                level=rr.TextLogLevel.WARN))
        self._advance(sample.t)

    def force_block(self, session, samples, events) -> None:
        """Bearing-force samples in time order with their rub-event flags, each as :meth:`forces`."""
        for sample, event in zip(samples, events):
            self.forces(session, sample, event)

    def fault(self, session, event) -> None:
        """An injected fault began or ended: a WARN line on the events log at its time."""
        state = "fault" if event.active else "fault ended"
        self.warning(event.t, f"{state} at t = {event.t:.3f} s, {event.speed:.2f} rad/s: {event.description} "
                              f"[{event.spec}]")

    def warning(self, t: float, text: str) -> None:
        """A WARN line on the events log at simulated time ``t`` [s]."""
        self.rec.set_time(TIME_TIMELINE, duration=t)
        self.rec.log(paths.EVENTS, rr.TextLog(text, level=rr.TextLogLevel.WARN))
        self._advance(t)

    def _advance(self, t: float) -> None:
        """Simulated time reached ``t`` (s): send the gathered batches every FLUSH_INTERVAL."""
        self._latest_time = t if self._latest_time is None else max(self._latest_time, t)
        if self._batch_start is None:
            self._batch_start = t
            return
        span = t - self._batch_start   # s simulated gathered since the last batch
        if span >= FLUSH_INTERVAL and (time.monotonic() >= self._flush_wall_due or span >= MAX_BATCH_SPAN):
            self.flush()
            self._batch_start = t
            self._flush_wall_due = time.monotonic() + self.min_flush_wall

    def flush(self) -> None:
        """Send the gathered time series and curve points now, one column batch per entity."""
        self._send_waveforms()
        self._send_forces()
        self._send_curve()

    def _flush_at_latest_time(self) -> None:
        """Flush, and log what follows at the latest simulated time seen."""
        self.flush()
        if self._latest_time is not None:
            self.rec.set_time(TIME_TIMELINE, duration=self._latest_time)

    def _send_waveforms(self) -> None:
        if not self._waveforms:
            return
        pending, self._waveforms = self._waveforms, []
        t = np.concatenate([w[0] for w in pending])
        omega = np.concatenate([w[1] for w in pending])
        x = np.concatenate([w[2] for w in pending], axis=1)
        index = [rr.TimeColumn(TIME_TIMELINE, duration=t), rr.TimeColumn(SPEED_TIMELINE, sequence=speed_index(omega))]
        self.rec.send_columns(paths.SPEED, indexes=index, columns=rr.Scalars.columns(scalars=rad_s_to_rpm(omega)))
        for ch, row in zip(self._channel_names, x):
            self.rec.send_columns(paths.waveform(ch), indexes=index, columns=rr.Scalars.columns(scalars=row * UM_PER_M))

    def _send_forces(self) -> None:
        if not self._forces:
            return
        samples, self._forces = self._forces, []
        # nanoseconds rounded as rec.set_time does (a float array would be truncated)
        nanos = np.rint(1e9 * np.array([f.t for f in samples])).astype("timedelta64[ns]")
        index = [rr.TimeColumn(TIME_TIMELINE, duration=nanos)]
        fx = np.array([f.support_force_x for f in samples], dtype=float)
        fy = np.array([f.support_force_y for f in samples], dtype=float)
        series = {f"{paths.SUPPORT_FORCES}/support{i + 1}_{axis}": forces[:, i]
                  for i in range(3) for axis, forces in (("x", fx), ("y", fy))}
        series.update({
            f"{paths.FILM_FORCES}/radial": [f.damper_force_radial for f in samples],
            f"{paths.FILM_FORCES}/tangential": [f.damper_force_tangential for f in samples],
            paths.ECCENTRICITY: [f.eccentricity_ratio for f in samples],
            f"{paths.CONTACT}/state": [float(f.contact_state) for f in samples],
            f"{paths.CONTACT}/rub": [1.0 if f.rub else 0.0 for f in samples]})
        for entity, values in series.items():
            self.rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=np.asarray(values, float)))
        self._log_ring_orbit(samples)

    def _log_ring_orbit(self, samples) -> None:
        """The journal's and the ring centre's path over the batch's last revolution (by the last
        sample's whirl rate), when the ring centre moved."""
        if not any(f.ring_x != 0.0 or f.ring_y != 0.0 for f in samples):
            return
        last = samples[-1]
        period = 2.0 * np.pi / abs(last.whirl_rate) if last.whirl_rate != 0.0 else np.inf
        recent = [f for f in samples if f.t >= last.t - period] or samples
        self.rec.set_time(TIME_TIMELINE, duration=last.t)
        for name, xy, color in (("journal", [(f.damper_x, f.damper_y) for f in recent], (31, 119, 180)),
                                ("ring", [(f.ring_x, f.ring_y) for f in recent], (214, 39, 40))):
            xy = np.asarray(xy, float)
            self.rec.log(f"{paths.RING_ORBIT}/{name}", rr.LineStrips2D([_flip(xy[:, 0], xy[:, 1])], colors=[color],
                                                                      radii=0.05, labels=[name]))

    def _log_ring_states(self, session) -> None:
        """Fraction of time per contact state against speed, one series per state (bins with samples)."""
        if not session.history.forces:
            return
        seq = history_state_sequence(session.history)
        filled = seq.counts > 0
        index = [rr.TimeColumn(SPEED_TIMELINE, sequence=speed_index(seq.centres[filled]))]
        for code, name in enumerate(CONTACT_STATE_LABELS):
            entity = f"{paths.RING_STATES}/{name.replace(' ', '_')}"
            self.rec.log(entity, rr.SeriesLines(names=seq.labels[code]), static=True)
            self.rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=seq.fractions[code, filled]))

    def orbit(self, session, snap) -> None:
        """An orbit snapshot: unfiltered and 1X orbits with their keyphasor dots."""
        rec = self.rec
        rec.set_time(TIME_TIMELINE, duration=snap.t)
        rec.set_time(SPEED_TIMELINE, sequence=int(speed_index(snap.speed)))
        base = f"{paths.orbit(snap.pair)}/{snap.direction}"
        color = COLORS[snap.direction]
        rec.log(f"{base}/unfiltered", rr.LineStrips2D([_flip(snap.x, snap.y)], colors=[color], radii=0.15,
                                                      labels=[f"unfiltered {rad_s_to_rpm(snap.speed):.0f} rpm"]))
        rec.log(f"{base}/filtered_1x", rr.LineStrips2D([_flip(snap.x_1x, snap.y_1x)], colors=[(0, 150, 0)],
                                                       radii=0.15, labels=["1X"]))
        rec.log(f"{base}/keyphasor", rr.Points2D(_flip([snap.kp[0], snap.kp_1x[0]], [snap.kp[1], snap.kp_1x[1]]),
                                                 colors=[(0, 0, 0)], radii=1.0))

    def spectrum(self, session, record) -> None:
        """One full spectrum of the cascade (amplitude um vs frequency Hz).

        The frequency axis and the colour are static components of the spectrum's entity, logged
        with its first spectrum, so each spectrum sends only its amplitudes (Rerun converts every
        tensor in Python on each call; a temporal Clear, as :meth:`restart` logs, leaves static
        data alone). One axis per entity, as the cascade tensor of :meth:`finish` assumes: a
        spectrum on another axis (a stream whose sample rate changed) logs the new one, which the
        entity's earlier spectra then share.
        """
        rec = self.rec
        entity = f"{paths.spectrum(record.pair)}/{record.direction}"
        axis = self._spectrum_axes.get(entity)
        if axis is None or not np.array_equal(axis, record.frequency_hz):
            self._spectrum_axes[entity] = record.frequency_hz
            abscissa = rr.components.TensorDataBatch(record.frequency_hz).described(rr.BarChart.descriptor_abscissa())
            color = rr.components.ColorBatch(COLORS[record.direction]).described(rr.BarChart.descriptor_color())
            rec.log(entity, [abscissa, color], static=True)
        rec.set_time(TIME_TIMELINE, duration=record.t)
        rec.set_time(SPEED_TIMELINE, sequence=int(speed_index(record.speed)))
        rec.log(entity, rr.BarChart(record.amplitude * UM_PER_M))

    def curve_points(self, session, direction: str, speeds: np.ndarray, channels, index: np.ndarray) -> None:
        """New points of a direction's Bode curve: ``channels[c].*[index]`` at ``speeds`` (rad/s)."""
        self._curve.append((direction, np.asarray(speeds, float),
                            [(ch.name, ch.amplitude_1x[index], ch.phase_1x[index]) for ch in channels]))

    def _send_curve(self) -> None:
        pending, self._curve = self._curve, []
        for direction in DIRECTIONS:
            batches = [(speeds, rows) for d, speeds, rows in pending if d == direction]
            if not batches:
                continue
            speeds = np.concatenate([b[0] for b in batches])
            times = [rr.TimeColumn(SPEED_TIMELINE, sequence=speed_index(speeds))]
            for c, (name, _, _) in enumerate(batches[0][1]):
                amp = np.concatenate([rows[c][1] for _, rows in batches])
                lag = np.concatenate([rows[c][2] for _, rows in batches])
                self.rec.send_columns(f"{paths.amplitude(name)}/{direction}", indexes=times,
                                      columns=rr.Scalars.columns(scalars=PP_UM_PER_M * amp))
                self.rec.send_columns(f"{paths.phase(name)}/{direction}", indexes=times,
                                      columns=rr.Scalars.columns(scalars=np.degrees(lag)))
                vector = 2.0 * amp * np.exp(-1j * lag)
                self.rec.send_columns(f"{paths.polar(name)}/{direction}", indexes=times,
                                      columns=rr.Points2D.columns(positions=_flip(vector.real, vector.imag),
                                                                  colors=np.tile(COLORS[direction], (speeds.size, 1)),
                                                                  radii=np.full(speeds.size, 0.4)))

    def finish(self, session, results: dict) -> None:
        """End of the run: critical speeds, the cascade tensors and a summary line per direction
        (``results``: direction -> its finished RunUpResult)."""
        self._flush_at_latest_time()
        rec = self.rec
        for direction, result in results.items():
            for c in result.critical_speeds:
                rec.set_time(SPEED_TIMELINE, sequence=int(speed_index(c.speed)))
                rec.log(f"{paths.amplitude(c.channel)}/critical_{direction}", rr.Scalars(PP_UM_PER_M * c.peak_amplitude))
                af = "n/a" if c.amplification_factor is None else f"{c.amplification_factor:.2f}"
                rec.log(paths.EVENTS, rr.TextLog(
                    f"{direction}: critical speed on {c.channel} at {c.speed_rpm:.0f} rpm ({c.speed:.2f} rad/s), "
                    f"{PP_UM_PER_M * c.peak_amplitude:.1f} um pk-pk, AF {af}", level=rr.TextLogLevel.INFO))
        for pair in session.pairs:
            for direction in DIRECTIONS:
                self._log_cascade(session, pair.name, direction)
        self._log_ring_states(session)
        rec.flush()

    def _log_cascade(self, session, pair: str, direction: str) -> None:
        records = sorted((r for r in session.spectra if r.pair == pair and r.direction == direction),
                         key=lambda r: r.speed)
        if not records:
            return
        top = max(r.speed for r in records)
        freq = records[0].frequency_hz
        band = np.abs(freq) <= CASCADE_MAX_ORDER * top / (2.0 * np.pi)
        if band.sum() < 2:
            band = np.ones_like(freq, dtype=bool)
        amplitude = np.stack([r.amplitude[band] for r in records]) * UM_PER_M
        self.rec.log(f"{paths.cascade(pair)}/{direction}",
                     rr.Tensor(amplitude, dim_names=cascade_axes(records, freq[band])), static=True)
