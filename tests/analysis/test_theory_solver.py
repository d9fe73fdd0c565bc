"""The background theory solver: one solve per key, the worker off the caller's thread, the
barrier (``result``) solving a job the worker has not begun, and the theory it returns equal to
the one solved at start.

Truths: threading events the solves set (which thread ran them, how often), and the theory of
:func:`ersfd_rig.analysis.theory.theory_curves` called directly on the same rig and grid
(bit-equal: the worker runs the same solve, only elsewhere)."""
import threading
import time

import numpy as np

from ersfd_rig.analysis.theory import theory_curves
from ersfd_rig.analysis.theory_solver import TheorySolver
from ersfd_rig.physics import linear
from ersfd_rig.physics.parameters import load_parameters, parse_overrides
from ersfd_rig.physics.rotor import RotorModel

WAIT = 30.0   # s (wall): a worker that has not solved by then is stuck


def test_equal_keys_share_one_solve_run_on_the_worker():
    solver, calls, threads = TheorySolver(), [], set()

    def solve(value):
        def run():
            calls.append(value)
            threads.add(threading.get_ident())
            return value
        return run
    a = solver.submit(("rig", 1), solve("a"))
    b = solver.submit(("rig", 1), solve("b"))   # same key: the first rig's job
    c = solver.submit(("rig", 2), solve("c"))
    assert a is b and a is not c
    deadline = time.monotonic() + WAIT
    while not (a.done() and c.done()) and time.monotonic() < deadline:
        time.sleep(0.01)
    assert a.done() and c.done()   # solved by the worker, before anyone asked
    assert (a.result(), b.result(), c.result()) == ("a", "a", "c")
    assert calls == ["a", "c"]
    assert threading.get_ident() not in threads   # not the submitting thread


def test_result_solves_a_job_the_worker_has_not_begun_in_the_callers_thread():
    solver, begun, release, ran_in = TheorySolver(), threading.Event(), threading.Event(), {}

    def blocking():
        ran_in["first"] = threading.get_ident()
        begun.set()
        release.wait(WAIT)
        return "first"

    def second():
        ran_in["second"] = threading.get_ident()
        return "second"
    first = solver.submit("first", blocking)       # the worker is held on this one
    assert begun.wait(WAIT)
    waiting = solver.submit("second", second)
    assert waiting.result() == "second"            # not queued behind the held job
    assert ran_in["second"] == threading.get_ident()
    assert not first.done()
    release.set()
    assert first.result() == "first"
    assert ran_in["first"] != threading.get_ident()   # the worker's, waited for


def test_a_failed_solve_raises_where_the_theory_is_needed():
    solver = TheorySolver()

    def fails():
        raise ValueError("speeds: need >= 2")
    job = solver.submit("bad", fails)
    try:
        job.result()
    except ValueError as exc:
        assert "speeds" in str(exc)
    else:
        raise AssertionError("the solve's error must reach result()")


def test_background_theory_equals_the_theory_solved_at_start():
    params = load_parameters(None, parse_overrides(["unbalance.delta=4.0e-3"]))
    w1 = linear.first_critical_speed(RotorModel.from_parameters(params))
    names, positions, angles = params.probe_channels()
    speeds = np.linspace(0.5 * w1, 1.5 * w1, 31)
    job = TheorySolver().submit("rig", lambda: theory_curves(params, speeds, names, positions, angles))
    background, direct = job.result(), theory_curves(params, speeds, names, positions, angles)
    assert len(background.stations) == len(direct.stations) == len(params.probes)
    for got, want in zip(background.stations, direct.stations):
        for field in ("speeds", "amplitudes", "phases", "eccentricities"):
            np.testing.assert_array_equal(getattr(got, field), getattr(want, field), err_msg=field)
        assert (got.stable, got.run_up, got.run_down) == (want.stable, want.run_up, want.run_down)
