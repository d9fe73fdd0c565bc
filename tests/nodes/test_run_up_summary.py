"""``ersfd-rig run-up``'s summary from the analysis node's curve message, without running nodes.

The node's message is made by the node's own ``curve_message``; the run-up command rebuilds the
RunUpResult from it and prints :func:`~ersfd_rig.analysis.run_summary.summarize`'s figures, against
the theory the node solved and sent in the same message (rebuilt, not solved again).
"""
import math

import numpy as np
import pytest

from rclpy.serialization import deserialize_message, serialize_message

from ersfd_msgs.action import RunUp
from ersfd_msgs.msg import AmplitudeFrequencyCurve
from ersfd_rig.analysis.offline import theory_peaks
from ersfd_rig.analysis.run_summary import summarize
from ersfd_rig.analysis.run_up import ChannelCurve, curve_result
from ersfd_rig.analysis.samples import ProbeBlockData
from ersfd_rig.analysis.session import RunUpSession
from ersfd_rig.analysis.theory import DIRECTIONS, ChannelTheory, TheoryCurves, theory_curves
from ersfd_rig.analysis.run_up_result import differs_from_node, live_result, result_json_fields, live_summary
from ersfd_rig.nodes.analysis import curve_message, theory_message
from ersfd_rig.physics import load_parameters, steady_state

WN, ZETA = 120.0, 0.02          # rad/s, 1: the synthetic resonance of every channel
SPEEDS = np.arange(100.0, 140.0, 0.1)
W1 = 122.914                     # rad/s


def sdof(speeds, wn, amplitude):
    """Steady unbalance response amplitude * r^2 / (1 - r^2 + 2 i zeta r), r = w / wn (complex, m)."""
    r = speeds / wn
    return amplitude * r * r / (1.0 - r * r + 2j * ZETA * r)


def channel(name, amplitude):
    h = sdof(SPEEDS, WN, amplitude)
    flat = np.full(SPEEDS.size, 1e-7)
    return ChannelCurve(name, np.abs(h), np.mod(-np.angle(h), 2 * np.pi), flat, flat)


@pytest.fixture(scope="module")
def params():
    return load_parameters()    # Table 1: probes damper, disk, support3; operating range 160..185 rad/s


@pytest.fixture(scope="module")
def node_result(params):
    """What the analysis node computed for a curve of its six channels."""
    names = [f"{p.name}_{axis}" for p in params.probes for axis in "xy"]
    return curve_result(SPEEDS, [channel(n, 50e-6 * (1 + i)) for i, n in enumerate(names)], (160.0, 185.0),
                           revolutions=400, blocks_received=900, blocks_lost=0, samples_received=180_000, t_end=21.0)


def test_the_rebuilt_result_is_the_nodes(params, node_result):
    msg = curve_message(node_result, [])
    live = live_result(msg, params)
    assert live.critical_speeds == node_result.critical_speeds and len(live.critical_speeds) == 6
    assert live.peaks == node_result.peaks
    np.testing.assert_array_equal(live.speeds, node_result.speeds)
    assert (live.revolutions, live.blocks_received, live.samples_received, live.t_end) == (400, 900, 180_000, 21.0)
    assert not differs_from_node(msg, live)
    msg.critical_speeds[0].speed += 1e-6
    assert differs_from_node(msg, live)


def _block(k: int, paused: bool) -> ProbeBlockData:
    """Block ``k`` of 100 samples at 2 kHz on a shaft at 20 rev/s (one revolution per block)."""
    fs, n, omega = 2000.0, 100, 2 * math.pi * 20.0
    t = (k * n + np.arange(n)) / fs
    phi = omega * t
    empty = np.zeros(0)
    return ProbeBlockData(t0=float(t[0]), sample_rate=fs, sequence=k, channel_names=("a_x", "a_y"),
                          station_names=("a", "a"), axial_positions=np.zeros(2), orientations=np.array([0.0, math.pi / 2]),
                          displacements=np.array([1e-5 * np.cos(phi), 1e-5 * np.sin(phi)]),
                          shaft_angles=empty if paused else phi, shaft_speeds=empty if paused else np.full(n, omega),
                          keyphasor_angle=0.0)


def test_the_counts_travel_with_the_curve_they_describe(params):
    """The run's counts are the curve message's own, through a CDR round trip: 28 blocks taken
    (0-9, 12-29; 10 and 11 never sent), 5 of them (12-16) without shaft angles."""
    session = RunUpSession(("a_x", "a_y"), curve_only=True)
    for k in [*range(10), *range(12, 30)]:
        session.feed_block(_block(k, paused=12 <= k <= 16))
    analyzer = session.analyzer
    sent = curve_message(analyzer.result(), [], blocks_paused=analyzer.blocks_paused)
    msg = deserialize_message(serialize_message(sent), AmplitudeFrequencyCurve)
    live = live_result(msg, params)
    assert (live.blocks_received, live.blocks_lost, live.samples_received, msg.blocks_paused) == (28, 2, 2800, 5)
    assert 21 <= live.revolutions <= 23          # one revolution per block with shaft angles, less the edges


def test_run_up_summary_names_the_shared_figures(params, node_result):
    live = live_result(curve_message(node_result, []), params)
    wt = 118.0   # rad/s: the theory resonance, a little below the measured one
    grid = np.linspace(100.0, 140.0, 161)
    amp = np.abs(sdof(grid, wt, 50e-6))
    theory = TheoryCurves("harmonic_balance", grid, W1, 2e-4,
                          tuple(ChannelTheory(n, {"run_up": amp, "run_down": amp},
                                              {"run_up": np.zeros_like(grid), "run_down": np.zeros_like(grid)})
                                for n in ("damper_x", "damper_y", "disk_x")), ())
    s = result_json_fields(summarize(live, W1, theory_peaks(theory)), params, theory)

    damper = next(c for c in s["critical_speeds"] if c["channel"] == "damper_x")
    w_peak = WN / math.sqrt(1.0 - 2.0 * ZETA**2)     # peak of r^2 |H|
    assert damper["speed"] == pytest.approx(w_peak, rel=2e-4)
    assert damper["omega_1"] == pytest.approx(damper["speed"] / W1, rel=1e-15)
    assert damper["speed_rpm"] == pytest.approx(damper["speed"] * 60.0 / (2.0 * math.pi), rel=1e-15)
    assert damper["peak_um_pp"] == pytest.approx(2e6 * damper["peak_amplitude"], rel=1e-15)
    assert damper["amplification_factor"] == pytest.approx(1.0 / (2.0 * ZETA), rel=0.03)
    assert damper["separation"]["position"] == "below"
    assert damper["separation"]["margin_percent"] == pytest.approx(100.0 * (160.0 - damper["speed"]) / 160.0)

    peak = next(p for p in s["peaks"] if p["channel"] == "damper_x")
    assert (peak["speed"], peak["peak_amplitude"]) == (damper["speed"], damper["peak_amplitude"])

    # measured vs theory on the x probe of each station that has a theory curve (disk_x and damper_x)
    assert [t["station"] for t in s["theory"]] == ["damper", "disk"]
    t = s["theory"][0]
    theory_peak = wt / math.sqrt(1.0 - 2.0 * ZETA**2)
    assert t["theory_speed"] == pytest.approx(theory_peak, rel=2e-4)
    assert t["speed_error_percent"] == pytest.approx(100.0 * (WN - wt) / wt, rel=2e-3)   # +1.69 %
    assert t["amplitude_error_percent"] == pytest.approx(
        100.0 * (t["measured_amplitude"] - t["theory_amplitude"]) / t["theory_amplitude"], rel=1e-12)
    assert abs(t["amplitude_error_percent"]) < 0.5    # same Q and static amplitude: the same peak height

    assert s["blocks"] == dict(blocks_published=900, blocks_received=900, blocks_lost=0, samples_published=180_000,
                               samples_received=180_000, samples_lost=0)


def test_no_curve_gives_an_empty_summary(params):
    live = live_result(RunUp.Result().curve, params)
    assert [c.name for c in live.channels] == [f"{p.name}_{a}" for p in params.probes for a in "xy"]
    s = result_json_fields(summarize(live, W1), params, None)
    assert s["critical_speeds"] == [] and s["peaks"] == [] and s["theory"] == []
    assert s["blocks"]["blocks_published"] == 0 and s["blocks"]["samples_lost"] == 0


JUMP_RIG = {"unbalance.delta": 0.01, "supports.zeta1": 0.005}   # bistable near w1 (tests/physics/test_steady_state)


@pytest.fixture(scope="module")
def jump_rig_theory():
    """A rig whose run-up and run-down jump, and its theory as the analysis node solves it (31 speeds)."""
    params = load_parameters(None, JUMP_RIG)
    return params, theory_curves(params, np.linspace(0.9 * W1, 1.2 * W1, 31), *params.probe_channels())


def test_the_run_up_takes_the_nodes_theory_and_solves_none(jump_rig_theory, node_result, monkeypatch):
    """The figures path of ``run-up`` (:func:`live_summary`) gets its theory from the node's
    TheoryCurve messages (through CDR, as the command receives them): no harmonic-balance solve
    in the command, and the per-channel tracked branches, jumps and peaks those of the node's solve."""
    params, solved = jump_rig_theory
    sent = curve_message(node_result, [theory_message(roots) for roots in solved.stations])
    msg = deserialize_message(serialize_message(sent), AmplitudeFrequencyCurve)
    solves = []

    def counted(*args, **kwargs):
        solves.append(args)
        raise AssertionError("the run-up command solved the steady state again")

    for name in ("harmonic_balance", "harmonic_balance_curve", "ring_harmonic_balance", "single_mode_curve"):
        monkeypatch.setattr(steady_state, name, counted)
    live, theory, figures = live_summary(msg, params, W1)
    assert solves == []

    np.testing.assert_array_equal(theory.speeds, solved.speeds)
    assert (theory.method, theory.w1, theory.clearance) == (solved.method, solved.w1, solved.clearance)
    assert [c.name for c in theory.channels] == [c.name for c in solved.channels]
    for mine, node in zip(theory.channels, solved.channels):
        for d in DIRECTIONS:
            np.testing.assert_allclose(mine.amplitude[d], node.amplitude[d], rtol=1e-13, atol=0)
            lag = np.angle(np.exp(1j * (mine.phase[d] - node.phase[d])))
            np.testing.assert_allclose(lag, 0.0, rtol=0, atol=1e-12)
    up = [j for j in theory.jumps if j.direction == "run_up"]
    down = [j for j in theory.jumps if j.direction == "run_down"]
    assert len(up) == 1 and len(down) == 1 and up[0].e_to < up[0].e_from and down[0].e_to > down[0].e_from
    assert theory.jumps == solved.jumps
    for name, peak in solved.peaks.items():
        assert theory.peaks[name].speed == pytest.approx(peak.speed, rel=1e-12)
        assert theory.peaks[name].amplitude == pytest.approx(peak.amplitude, rel=1e-12)
    compared = {p.peak.name: p.theory for p in figures.peaks}
    assert compared.keys() == theory.peaks.keys() and all(compared[n] == theory.peaks[n] for n in compared)
    assert live.critical_speeds == node_result.critical_speeds


def test_a_curve_without_theory_gives_no_comparison(params, node_result):
    live, theory, figures = live_summary(curve_message(node_result, []), params, W1)
    assert theory is None and all(p.theory is None for p in figures.peaks) and len(live.peaks) == 6
