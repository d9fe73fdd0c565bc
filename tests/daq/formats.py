"""Each format's own library writes the Jeffcott run (tests/daq/jeffcott.py) as a DAQ file would hold it."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from jeffcott import SAMPLE_RATE


def write_csv(path: Path, channels: dict, delimiter: str = ",", decimal: str = ".") -> Path:
    names = list(channels)
    rows = np.column_stack([channels[n] for n in names])
    with open(path, "w", newline="") as f:
        f.write(delimiter.join(names) + "\n")
        for row in rows:
            text = delimiter.join(repr(float(v)) for v in row)
            f.write((text.replace(".", ",") if decimal == "," else text) + "\n")
    return path
