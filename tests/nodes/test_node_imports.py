"""What a node process loads before it can serve: the analysis node without rerun (the views are
opened only when asked for) and without scipy.signal or scipy.stats (the critical-speed peaks are
analysis.peaks'), so a run-up's start does not pay for them in every process."""
import subprocess
import sys

import pytest

NOT_AT_START = ("rerun", "scipy.signal", "scipy.stats", "matplotlib", "pyarrow")


@pytest.mark.parametrize("module", ["ersfd_rig.nodes.analysis", "ersfd_rig.nodes.simulator",
                                    "ersfd_rig.nodes.ramp_controller"])
def test_node_module_loads_no_optional_heavy_library(module):
    code = (f"import sys, importlib\nimportlib.import_module({module!r})\n"
            f"print(sorted(set(sys.modules) & set({NOT_AT_START!r})))")   # a package is there if any part is
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
