"""Identification tests: rig-format run-ups of known machines (twin_recordings.py)."""
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


@pytest.fixture(scope="session")
def table1():
    """The start rig of every fit: Table 1 as a plain dict."""
    from ersfd_rig.physics.parameters import load_parameters

    return load_parameters().to_dict()
