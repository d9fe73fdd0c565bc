"""When ``ersfd-rig fleet`` may stop a rig that has run its duration: once its analysis node has
taken every probe block its simulator published up to the end (``fleet._analysed``), so a short
fleet whose analysis took its first block late (a node started as an interpreter of its own
takes it up to about a second after the rig is up) still reports the whole duration analysed.
The client's state is built here as the FleetClient holds it (statuses' values as strings, each
consumer's next sequence)."""
from types import SimpleNamespace

from ersfd_rig.commands.fleet import _analysed


def client(statuses: dict, progress: dict):
    return SimpleNamespace(diagnostics={f"{rig}/simulator": {"sim_time_s": str(t), "blocks_published": str(n)}
                                        for rig, (t, n) in statuses.items()},
                           consumers={(rig, "analysis"): n for rig, n in progress.items()})


def test_a_rig_is_analysed_once_its_analysis_has_taken_the_blocks_published_by_its_end():
    targets = {}
    # the simulator's last status is from before the end: its count is not yet the end's
    assert not _analysed(client({"a": (0.9, 45)}, {"a": 45}), {"a": 1.0}, targets)
    assert targets == {}
    # the first status at or after the end fixes the count, and the analysis is behind it
    assert not _analysed(client({"a": (1.2, 60)}, {"a": 0}), {"a": 1.0}, targets)
    assert targets == {"a": 60}
    # later statuses do not move the target (the simulator runs on while the fleet waits)
    assert not _analysed(client({"a": (2.0, 110)}, {"a": 59}), {"a": 1.0}, targets)
    assert _analysed(client({"a": (2.0, 110)}, {"a": 60}), {"a": 1.0}, targets)


def test_every_rig_must_be_analysed():
    targets = {}
    state = client({"a": (1.0, 50), "b": (1.1, 52)}, {"a": 50, "b": 12})
    assert not _analysed(state, {"a": 1.0, "b": 1.0}, targets)
    assert targets == {"a": 50, "b": 52}
    assert _analysed(client({"a": (1.0, 50), "b": (1.1, 52)}, {"a": 50, "b": 52}), {"a": 1.0, "b": 1.0}, targets)


def test_a_rig_not_heard_yet_is_not_analysed():
    assert not _analysed(client({}, {}), {"a": 1.0}, {})
    assert _analysed(client({}, {}), {}, {})   # no rig left to wait for (every one stopped)
