"""NodeSet.stop: every other node has exited before a recorder is asked to stop, so a recorder
still listens while the others deliver their last messages (and repair any lost one).

The processes are small Python scripts behind the launcher's spec interface: each writes the
wall time it got SIGINT and the time it exited; the producers take a while to shut down."""
import json
import sys
import textwrap
import time
from dataclasses import dataclass
from pathlib import Path

from ersfd_rig.ros.launcher import NodeSet

NODE = textwrap.dedent("""
    import json, signal, sys, time
    path, shutdown = sys.argv[1], float(sys.argv[2])
    def on_sigint(*_):
        got = time.time()
        time.sleep(shutdown)
        open(path, "w").write(json.dumps({"sigint": got, "exit": time.time()}))
        sys.exit(0)
    signal.signal(signal.SIGINT, on_sigint)
    open(path + ".up", "w").close()
    while True:
        time.sleep(0.01)
""")


@dataclass
class ScriptSpec:
    qualified_name: str
    records: bool
    shutdown: float          # s the process takes to exit after SIGINT
    out: Path

    def parameters_document(self) -> dict:
        return {}

    def command(self, params_path: Path) -> list[str]:
        return [sys.executable, "-c", NODE, str(self.out / f"{self.qualified_name}.json"), str(self.shutdown)]


def test_recorders_get_sigint_only_after_every_other_node_has_exited(tmp_path):
    specs = [ScriptSpec("recorder", True, 0.0, tmp_path), ScriptSpec("simulator", False, 0.6, tmp_path),
             ScriptSpec("analysis", False, 0.3, tmp_path), ScriptSpec("rig_b.recorder", True, 0.0, tmp_path)]
    nodes = NodeSet(specs, tmp_path / "logs", fork=False)   # scripts, not node modules
    nodes.start()
    deadline = time.monotonic() + 20.0
    while not all((tmp_path / f"{s.qualified_name}.json.up").exists() for s in specs):
        assert time.monotonic() < deadline, "the scripts did not start"
        time.sleep(0.02)
    codes = nodes.stop()
    assert codes == {s.qualified_name: 0 for s in specs}
    times = {s.qualified_name: json.loads((tmp_path / f"{s.qualified_name}.json").read_text()) for s in specs}
    last_exit = max(times[n]["exit"] for n in ("simulator", "analysis"))
    for recorder in ("recorder", "rig_b.recorder"):
        assert times[recorder]["sigint"] >= last_exit, times
