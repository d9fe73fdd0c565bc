"""The layer rule: physics -> analysis -> views -> nodes/commands, nothing pointing back up.

Every import statement under ``physics/``, ``analysis/``, ``campaign/`` and ``views/`` (module top
or inside a function, relative ones resolved) is read from the source with :mod:`ast`: physics,
analysis and campaign (parameter studies, between analysis and the commands) import no ROS (rclpy, ersfd_msgs or any other ROS interface package); views import nothing from
physics; no layer imports one above it. A subprocess also imports every physics, analysis and
campaign module and checks that rclpy and ersfd_msgs were not loaded along the way.
"""
import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "ersfd_rig" / "ersfd_rig"
ROS = ("rclpy", "ersfd_msgs", "rcl_interfaces", "rosgraph_msgs", "diagnostic_msgs", "builtin_interfaces",
       "std_msgs", "rosidl_runtime_py", "rosbag2_py", "launch", "launch_ros")
ABOVE = {   # layer -> ersfd_rig packages it must not import
    "physics": ("analysis", "views", "nodes", "commands", "launcher", "cli", "recording"),
    "analysis": ("views", "nodes", "commands", "launcher", "cli"),
    "views": ("physics", "nodes", "commands", "launcher", "cli"),
    # parameter campaigns: build on physics and analysis, below the views and the commands
    "campaign": ("views", "nodes", "commands", "launcher", "cli", "recording"),
    # DAQ import/export: on physics, the recording core and analysis, below the commands
    "daq": ("views", "nodes", "commands", "launcher", "cli"),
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


def violations(layer: str, source: str, module: str) -> list[str]:
    bad = []
    for line, name in imported_modules(source, module):
        root = name.split(".")[0]
        if layer in ("physics", "analysis", "campaign", "daq") and root in ROS:
            bad.append(f"{module}:{line} imports {name} (ROS)")
        parts = name.split(".")
        if root == "ersfd_rig" and len(parts) > 1 and parts[1] in ABOVE[layer]:
            bad.append(f"{module}:{line} imports {name} ({layer} must not import ersfd_rig.{parts[1]})")
    return bad


def layer_modules(layer: str):
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1] + ["__init__"]   # relative imports resolve against the package itself
        yield path, ".".join(parts)


@pytest.mark.parametrize("layer", sorted(ABOVE))
def test_no_layer_imports_ros_or_a_layer_above_it(layer):
    modules = list(layer_modules(layer))
    assert len(modules) >= 3, f"found only {modules} under {PACKAGE / layer}"
    bad = [v for path, module in modules for v in violations(layer, path.read_text(), module)]
    assert not bad, "\n".join(bad)


def test_the_scan_sees_every_kind_of_import():
    """The checker itself: top-level, function-local, from- and relative imports are all caught."""
    source = ("import rclpy\n"
              "def f():\n    from ersfd_msgs.msg import ProbeBlock\n"
              "from ..physics import linear\n"
              "from ersfd_rig.nodes._common import run\n")
    bad = violations("views", source, "ersfd_rig.views.somewhere")
    assert any("ersfd_rig.physics" in b for b in bad) and any("ersfd_rig.nodes" in b for b in bad)
    bad = violations("analysis", source, "ersfd_rig.analysis.somewhere")
    assert any("rclpy" in b for b in bad) and any("ersfd_msgs" in b for b in bad)
    assert not violations("analysis", "from .run_up import RunUpResult\nimport numpy\n",
                          "ersfd_rig.analysis.somewhere")


def test_importing_physics_and_analysis_loads_no_ros():
    modules = [m for layer in ("physics", "analysis", "campaign", "daq") for _, m in layer_modules(layer)]
    modules = [m.removesuffix(".__init__") for m in modules]
    code = ("import importlib, sys\n"
            f"for m in {modules!r}:\n    importlib.import_module(m)\n"
            "print(sorted(k for k in sys.modules if k.split('.')[0] in ('rclpy', 'ersfd_msgs')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=PACKAGE.parent)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
