"""CSV/TSV files: a header row of channel names, then one row per sample (streamed in chunks).

The delimiter (tab, ``;``, ``,`` or spaces) is detected from the header row and the decimal comma
from the first data row (a ``,`` inside fields split by another delimiter), unless the map's
``csv: {delimiter, decimal}`` gives them. A second header row that is not numeric (units) is
skipped. The file carries no sample rate: the map's ``sample_rate`` or a time column gives it.
Rows are parsed ``chunk`` at a time with numpy, so memory is bounded by the chunk.
"""
from __future__ import annotations

import csv
import io
import itertools
from pathlib import Path

import numpy as np

from .source import ChannelInfo, DaqError, DaqSource, DEFAULT_CHUNK

_CANDIDATES = ("\t", ";", ",")


def _fields(line: str, delimiter: str | None) -> list[str]:
    if delimiter is None:
        return line.split()
    return next(csv.reader([line], delimiter=delimiter))


def _is_number(text: str, decimal: str) -> bool:
    try:
        float(text.strip().replace(decimal, ".") if decimal == "," else text)
        return True
    except ValueError:
        return False


class DelimitedSource(DaqSource):
    format = "csv"

    def __init__(self, path: Path, channel_map=None):
        super().__init__(path)
        self.delimiter = getattr(channel_map, "csv_delimiter", None)
        self.decimal = getattr(channel_map, "csv_decimal", None)
        with open(self.path, newline="", encoding="utf-8-sig", errors="replace") as f:
            head = list(itertools.islice(f, 3))
        if not head or not head[0].strip():
            raise DaqError(f"{self.path.name}: empty file, or no header row of channel names in its first line")
        header = head[0].rstrip("\r\n")
        if self.delimiter is None:
            counts = {d: header.count(d) for d in _CANDIDATES}
            best = max(_CANDIDATES, key=lambda d: counts[d])
            self.delimiter = best if counts[best] else None
        self.names = [n.strip().strip('"') for n in _fields(header, self.delimiter)]
        self.skip = 1
        first = head[1].rstrip("\r\n") if len(head) > 1 else ""
        if self.decimal is None:
            self.decimal = "," if (self.delimiter != "," and "," in first) else "."
        cells = _fields(first, self.delimiter) if first else []
        if cells and not all(_is_number(c, self.decimal) for c in cells):
            self.skip = 2   # a units row
        if len(set(self.names)) != len(self.names):
            dup = sorted({n for n in self.names if self.names.count(n) > 1})
            raise DaqError(f"{self.path.name}: column {dup[0]!r} appears more than once in the header")

    @property
    def available(self) -> list[str]:
        return list(self.names)

    def info(self, name: str) -> ChannelInfo:
        return ChannelInfo(name, None, None)

    def read(self, names, chunk: int = DEFAULT_CHUNK):
        self.require(names)
        cols = [self.names.index(n) for n in names]
        with open(self.path, newline="", encoding="utf-8-sig", errors="replace") as f:
            for _ in range(self.skip):
                f.readline()
            row = self.skip + 1
            while True:
                lines = list(itertools.islice(f, chunk))
                if not lines:
                    return
                text = "".join(lines)
                if self.decimal == ",":
                    text = text.replace(",", ".")
                try:
                    data = np.loadtxt(io.StringIO(text), delimiter=self.delimiter, usecols=cols, ndmin=2,
                                      dtype=np.float64, comments=None)
                except ValueError as exc:
                    raise DaqError(f"{self.path.name}: rows {row}..{row + len(lines) - 1}: not numbers in the "
                                   f"mapped columns ({str(exc).splitlines()[0]})") from exc
                row += len(lines)
                yield [np.ascontiguousarray(data[:, i]) for i in range(len(cols))]
