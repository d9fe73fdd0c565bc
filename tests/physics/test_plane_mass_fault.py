"""The plane_mass fault: a trial or correction mass fitted to the running rig, replacing the mass
at its plane, removed with mass_radius=0, recorded as an event; bad specs name the key."""
import pytest

from ersfd_rig.physics.faults import FaultSchedule, parse_fault
from ersfd_rig.physics.parameters import ParameterError, load_parameters

BASE = load_parameters()


def test_fitting_replacing_and_removing_plane_masses():
    schedule = FaultSchedule(BASE)
    schedule.add("plane_mass:plane=disk,mass_radius=1e-3,angle=90")
    schedule.add("plane_mass:plane=-0.62,mass_radius=5e-4,angle=10")
    events, params = schedule.step(0.0, 100.0)
    assert [e.fault.describe() for e in events] == ["plane mass at disk: 0.001 kg m at 90 deg",
                                                    "plane mass at -0.62: 0.0005 kg m at 10 deg"]
    assert [(m.plane, m.mass_radius, m.angle_deg) for m in params.unbalance.masses] == [
        ("disk", 1e-3, 90.0), (-0.62, 5e-4, 10.0)]
    # the disk plane is z = 0: a mass given there by position replaces the one named "disk"
    schedule.add("plane_mass:plane=0,mass_radius=2e-3,angle=45")
    _, params = schedule.step(0.1, 100.0)
    assert [(m.plane, m.mass_radius, m.angle_deg) for m in params.unbalance.masses] == [
        (-0.62, 5e-4, 10.0), (0.0, 2e-3, 45.0)]
    schedule.add("plane_mass:plane=support3,mass_radius=0,angle=0")
    events, params = schedule.step(0.2, 100.0)
    assert events[0].fault.describe() == "plane mass at support3: removed"
    assert [(m.plane, m.mass_radius) for m in params.unbalance.masses] == [(0.0, 2e-3)]
    assert params.unbalance.delta == BASE.unbalance.delta       # the disk's own unbalance stays


@pytest.mark.parametrize("spec, message", [
    ("plane_mass:plane=rotor,mass_radius=1e-3,angle=0", "plane = 'rotor'; allowed: a station (damper, disk"),
    ("plane_mass:plane=disk,mass_radius=-1,angle=0", "mass_radius = '-1' kg m; allowed: a number in [0, 10] kg m"),
    ("plane_mass:plane=disk,angle=0", "plane_mass needs mass_radius=..."),
])
def test_bad_plane_mass_specs(spec, message):
    with pytest.raises(ParameterError) as err:
        parse_fault(spec)
    assert message in str(err.value)
