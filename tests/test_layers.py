"""The layer rule (docs/design.md, Layers), for every package and top-level module of ersfd_rig.

Every import statement of every module (module top or inside a function, relative ones resolved)
is read from the source with :mod:`ast`. Each package or top-level module of ersfd_rig is a unit
with its place in ALLOWED: it may import only the units listed for it, and a ROS-free unit
(ROS_FREE) imports no ROS (rclpy, ersfd_msgs or any other ROS interface package) except where
OPTIONAL_ROS says why. A module the rule does not place fails the test, so a new package has to
be placed; a listed package that does not exist yet is skipped. The modules'
imports of one another (the whole package, function-local imports included) must form no cycle.
A subprocess also imports every module of the ROS-free units and checks that no ROS package was
loaded along the way.
"""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "ersfd_rig" / "ersfd_rig"
ROS = ("rclpy", "ersfd_msgs", "rcl_interfaces", "rosgraph_msgs", "diagnostic_msgs", "builtin_interfaces",
       "std_msgs", "geometry_msgs", "sensor_msgs", "action_msgs", "rosidl_runtime_py", "rosidl_parser",
       "rosbag2_py", "launch", "launch_ros", "ament_index_python")

ALLOWED = {   # unit -> the ersfd_rig units it may import (besides itself); bottom first
    "physics": (),
    # the ROS-free recording core (writer, reader, integrity, metadata, QoS records, replay timing)
    "recording": ("physics",),
    # ROS-free pacing: the back-pressure window, the simulator's block sizes and cadences
    "pacing": ("physics",),
    "analysis": ("physics", "recording"),
    # DAQ files of a physical rig: read with the recording core, checked with the analysis
    "daq": ("physics", "recording", "analysis"),
    # views get finished results: no physics (they draw, they do not compute)
    "views": ("analysis", "recording"),
    # parameter campaigns: physics and analysis only, no recordings
    "campaign": ("physics", "analysis"),
    # fitting the model to a recording: campaigns' machinery on recorded data
    "identification": ("physics", "recording", "analysis", "campaign"),
    # fleets: FLEET.yaml, profiles, wear, the ground-truth log, per-rig timelines (no ROS)
    "fleet": ("physics", "recording", "analysis"),
    # the ROS side: shared parts below the nodes, then the nodes
    "ros": ("physics", "recording", "pacing"),
    "nodes": ("physics", "recording", "pacing", "analysis", "views", "ros"),
    # on top: one module per subcommand, and the console script
    "commands": ("physics", "recording", "pacing", "analysis", "daq", "views", "campaign", "identification",
                 "fleet", "ros", "nodes"),
    "cli": ("commands",),
    "__init__": (),   # ersfd_rig/__init__.py: the version
}
ROS_FREE = ("physics", "recording", "pacing", "analysis", "daq", "views", "campaign", "identification", "fleet")
OPTIONAL_ROS = {
    # decodes a message with its installed type when ROS is there; without it, from the stored schema
    ("ersfd_rig.recording.reader", "rclpy.serialization"),
    # finds an installed .msg definition through ament's index when ROS is there; else via ROS paths
    ("ersfd_rig.recording.definitions", "ament_index_python.packages"),
}


def imported_modules(source: str, module: str) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``source``, the code of ``module``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")[:-node.level]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module
            found.append((node.lineno, name))
            found += [(node.lineno, f"{name}.{a.name}") for a in node.names]
    return found


def unit_of(module: str) -> str:
    """The unit of ``ersfd_rig.x.y``: its package ``x``, or the top-level module ``x``."""
    return module.split(".")[1]


def violations(unit: str, source: str, module: str) -> list[str]:
    bad = []
    for line, name in imported_modules(source, module):
        parts = name.split(".")
        if unit in ROS_FREE and parts[0] in ROS and not _optional_ros(module, name):
            bad.append(f"{module}:{line} imports {name} (ROS; {unit} is ROS-free)")
        if parts[0] == "ersfd_rig" and len(parts) > 1 and _is_unit(parts[1]):
            target = parts[1]
            if target != unit and target not in ALLOWED[unit]:
                bad.append(f"{module}:{line} imports {name} ({unit} may import only "
                           f"{', '.join(ALLOWED[unit]) or 'no other unit'})")
    return bad


def _optional_ros(module: str, name: str) -> bool:
    return any(module == m and (name == ros or name.startswith(ros + ".")) for m, ros in OPTIONAL_ROS)


def _is_unit(name: str) -> bool:
    """A package or top-level module of ersfd_rig (``from ersfd_rig import __version__`` is not)."""
    return (PACKAGE / name).is_dir() or (PACKAGE / f"{name}.py").exists() or name in ALLOWED


def all_modules():
    """(path, module name) of every module of ersfd_rig; a package's __init__ as ``pkg.__init__``,
    so that its relative imports resolve against the package itself."""
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        yield path, ".".join(parts)


def test_every_module_is_placed_in_a_layer():
    units = {unit_of(m) for _, m in all_modules()}
    assert {"physics", "recording", "analysis", "views", "campaign", "ros", "nodes", "commands", "cli"} <= units
    assert not units - set(ALLOWED), f"not placed in tests/test_layers.py's ALLOWED: {units - set(ALLOWED)}"


def test_the_layers_form_no_cycle():
    """ALLOWED itself is a hierarchy: no unit may import, through others, one that imports it."""
    def reach(unit, seen):
        for other in ALLOWED[unit]:
            if other not in seen:
                seen.add(other)
                reach(other, seen)
        return seen
    assert not [u for u in ALLOWED if u in reach(u, set())]


@pytest.mark.parametrize("unit", sorted(set(ALLOWED) - {"__init__"}))
def test_no_unit_imports_ros_or_a_unit_it_is_not_allowed(unit):
    modules = [(p, m) for p, m in all_modules() if unit_of(m) == unit]
    if not modules:
        pytest.skip(f"ersfd_rig.{unit} does not exist (yet)")
    bad = [v for path, module in modules for v in violations(unit, path.read_text(), module)]
    assert not bad, "\n".join(bad)


def module_graph() -> dict[str, set[str]]:
    """Module -> the ersfd_rig modules it imports (packages' __init__ as the package's name)."""
    names = {m.removesuffix(".__init__"): p for p, m in all_modules()}
    graph = {}
    for path, module in all_modules():
        edges = set()
        for _, name in imported_modules(path.read_text(), module):
            while name and name not in names:   # `from pkg import name`: a module, or a name in pkg
                name = name.rpartition(".")[0]
            if name and name != module.removesuffix(".__init__"):
                edges.add(name)
        graph[module.removesuffix(".__init__")] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` (a list of modules, the first repeated at the end), or None."""
    state = {}   # module -> 1 while on the path, 2 once done

    def visit(node, path):
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            # a package imports its own submodules when they load: not a cycle through the package
            if nxt.startswith(node + ".") or node.startswith(nxt + "."):
                continue
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt, path)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node, [])
            if found:
                return found
    return None


def test_no_import_cycle_between_modules():
    cycle = find_cycle(module_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_scan_sees_every_kind_of_import():
    """The checker itself: top-level, function-local, from- and relative imports are all caught."""
    source = ("import rclpy\n"
              "def f():\n    from ersfd_msgs.msg import ProbeBlock\n"
              "from ..physics import linear\n"
              "from ersfd_rig.nodes.monitoring import status\n")
    bad = violations("views", source, "ersfd_rig.views.somewhere")
    assert any("ersfd_rig.physics" in b for b in bad) and any("ersfd_rig.nodes" in b for b in bad)
    bad = violations("analysis", source, "ersfd_rig.analysis.somewhere")
    assert any("rclpy" in b for b in bad) and any("ersfd_msgs" in b for b in bad)
    assert not violations("analysis", "from .run_up import RunUpResult\nimport numpy\n",
                          "ersfd_rig.analysis.somewhere")
    assert not violations("nodes", source.replace("..physics", "..views"), "ersfd_rig.nodes.somewhere")
    assert violations("ros", "from ersfd_rig.nodes import simulator\n", "ersfd_rig.ros.somewhere")


def test_the_cycle_finder_finds_a_cycle_and_only_one():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set(), "d": {"a", "c"}}) is None
    assert find_cycle({"p": {"p.x"}, "p.x": {"p"}}) is None   # a package and its own submodule


def test_importing_the_ros_free_units_loads_no_ros():
    modules = [m.removesuffix(".__init__") for _, m in all_modules() if unit_of(m) in ROS_FREE]
    code = ("import importlib, sys\n"
            f"for m in {modules!r}:\n    importlib.import_module(m)\n"
            f"print(sorted(k for k in sys.modules if k.split('.')[0] in {ROS!r}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=PACKAGE.parent)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
