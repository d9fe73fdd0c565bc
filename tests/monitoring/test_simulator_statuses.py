"""The simulator's /diagnostics statuses as built from its health, without a node: level and
text against the rule written in each builder (RTF_WARN of the requested factor, rubbing, rub events)."""
import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from ersfd_rig.nodes.monitoring import RTF_WARN, damper_status, simulator_status
from ersfd_rig.physics.ring_states import CONTACT_STATES


def _simulator(**kw):
    args = dict(state="running", message="", stopped=False, running=True, achieved=20.0, requested=20.0,
                lag=0.0, sim_time=3.5, values={"blocks_published": 7})
    args.update(kw)
    return simulator_status(**args)


def _values(status):
    return {kv.key: kv.value for kv in status.values}


@pytest.mark.parametrize("achieved, level", [(20.0 * RTF_WARN + 1e-6, DiagnosticStatus.OK),
                                             (20.0 * RTF_WARN - 1e-6, DiagnosticStatus.WARN)])
def test_the_simulator_warns_below_rtf_warn_of_the_requested_factor(achieved, level):
    status = _simulator(achieved=achieved, lag=0.25)
    assert status.level == level and status.name == "simulator"
    values = _values(status)
    assert float(values["real_time_factor"]) == pytest.approx(achieved, rel=1e-5)
    assert values["real_time_factor_requested"] == "20" and values["sim_time_s"] == "3.5"
    assert values["blocks_published"] == "7" and values["status"] == "running"
    if level == DiagnosticStatus.WARN:
        assert "lag 0.25 s" in status.message


def test_no_bound_or_not_running_never_warns_and_a_stop_is_an_error():
    assert _simulator(achieved=1.0, requested=0.0).level == DiagnosticStatus.OK        # max pace: no bound
    assert _simulator(achieved=1.0, running=False, state="idle").level == DiagnosticStatus.OK
    stopped = _simulator(stopped=True, running=False, state="diverged", message="step size underflow")
    assert stopped.level == DiagnosticStatus.ERROR and stopped.message == "integration stopped: step size underflow"


@pytest.mark.parametrize("code", range(len(CONTACT_STATES)))
def test_the_damper_names_its_contact_state_and_warns_on_rubbing_or_new_rub_events(code):
    calm = damper_status("ersfd", 0.4321, code, rubbing=False, events=3, new_events=0)
    assert calm.level == DiagnosticStatus.OK
    assert calm.message == f"eccentricity ratio 0.432, ring {CONTACT_STATES[code]}"
    assert _values(calm)["contact_state"] == CONTACT_STATES[code]
    assert damper_status("ersfd", 0.9, code, rubbing=True, events=3, new_events=0).level == DiagnosticStatus.WARN
    new = damper_status("ersfd", 0.9, code, rubbing=False, events=5, new_events=2)
    assert new.level == DiagnosticStatus.WARN and new.message == "2 new rub events"
    assert _values(new)["rub_events_since_last"] == "2"


def test_an_unknown_contact_code_is_shown_as_its_number():
    assert _values(damper_status("ersfd", 0.1, 9, False, 0, 0))["contact_state"] == "9"
