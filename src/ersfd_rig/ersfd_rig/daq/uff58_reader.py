"""Universal File Format dataset 58 (pyuff): one time record per channel, a whole-record format.

A channel is a record's name (its ``id1`` text, stripped) or its number (the 0-based position of
the dataset in the file, as pyuff numbers them). The time base is the record's
``abscissa_inc`` (s; sample rate 1 / inc) and ``abscissa_min`` (s, first sample). pyuff reads a
record whole, so memory is the mapped records' size (8 B per sample each): convert very long
records to TDMS or HDF5 first.
"""
from __future__ import annotations

import numpy as np
import pyuff

from .source import DEFAULT_CHUNK, ChannelInfo, DaqError, DaqSource


class Uff58Source(DaqSource):
    format = "uff58"
    streamed = False

    def __init__(self, path, channel_map=None):
        super().__init__(path)
        try:
            uff = pyuff.UFF(str(self.path))
            types = list(uff.get_set_types())
            sets = [uff.read_sets(i) if t == 58 else None for i, t in enumerate(types)]
        except Exception as exc:   # pyuff raises bare Exceptions on malformed files
            raise DaqError(f"{self.path.name}: not a readable UFF file ({exc})") from exc
        self._records = {}
        for i, record in enumerate(sets):
            if record is None:
                continue
            self._records[str(i)] = record
            name = str(record.get("id1", "")).strip()
            if name and name not in self._records:
                self._records[name] = record
        if not self._records:
            raise DaqError(f"{self.path.name}: no dataset 58 (function at nodal DOF) records")

    @property
    def available(self) -> list[str]:
        return list(self._records)

    def info(self, name: str) -> ChannelInfo:
        self.require([name])
        r = self._records[name]
        inc = float(r.get("abscissa_inc") or 0.0)
        return ChannelInfo(name, int(np.asarray(r["data"]).size), 1.0 / inc if inc > 0 else None)

    def read(self, names, chunk: int = DEFAULT_CHUNK):
        self.require(names)
        vectors = [np.asarray(np.real(self._records[n]["data"]), dtype=np.float64).ravel() for n in names]
        sizes = {n: v.size for n, v in zip(names, vectors)}
        if len(set(sizes.values())) > 1:
            a, b = min(sizes, key=sizes.get), max(sizes, key=sizes.get)
            raise DaqError(f"channels of different lengths: {a!r} has {sizes[a]} samples, {b!r} {sizes[b]}")
        n = vectors[0].size if vectors else 0
        for offset in range(0, n, chunk):
            yield [v[offset:offset + chunk] for v in vectors]
