"""ASAM MDF4 files (asammdf), streamed a data fragment at a time (``MDF.iter_get``).

A channel is a signal name (unique in the file). Each channel group has its own master (time)
channel; the sample rate is 1 / the median step of the first fragment's timestamps (s), and
channels of groups at different rates are refused by the importer naming both. Map ``time`` to
the master channel's name (e.g. ``time``) to have its steps checked for gaps and reversals.
"""
from __future__ import annotations

import numpy as np
from asammdf import MDF

from .source import DEFAULT_CHUNK, ChannelInfo, DaqError, DaqSource, Rechunker


class Mdf4Source(DaqSource):
    format = "mdf4"

    def __init__(self, path, channel_map=None):
        super().__init__(path)
        try:
            self._mdf = MDF(str(self.path))
        except Exception as exc:   # asammdf raises MdfException and others on a bad file
            raise DaqError(f"{self.path.name}: not a readable MDF file ({exc})") from exc
        self._names = [n for n in self._mdf.channels_db if n]

    @property
    def available(self) -> list[str]:
        return list(self._names)

    def _where(self, name: str) -> tuple[int, int]:
        entries = self._mdf.channels_db[name]
        if len(entries) > 1:
            raise DaqError(f"{self.path.name}: channel {name!r} is in {len(entries)} channel groups; "
                           f"it must be unique")
        return entries[0]

    def info(self, name: str) -> ChannelInfo:
        self.require([name])
        group, index = self._where(name)
        first = next(iter(self._mdf.iter_get(group=group, index=index)), None)
        rate = None
        if first is not None and first.timestamps.size > 1:
            rate = 1.0 / float(np.median(np.diff(first.timestamps[:10000])))
        length = int(self._mdf.groups[group].channel_group.cycles_nr)
        return ChannelInfo(name, length, rate)

    def read(self, names, chunk: int = DEFAULT_CHUNK):
        self.require(names)
        iterators = [self._mdf.iter_get(group=g, index=i, samples_only=True) for g, i in map(self._where, names)]
        joiner = Rechunker(names, chunk)
        active = [True] * len(names)
        while any(active):
            for i, it in enumerate(iterators):
                if active[i] and joiner._sizes[i] < chunk:
                    piece = next(it, None)
                    if piece is None:
                        active[i] = False
                    else:
                        joiner.add(i, np.asarray(piece[0], dtype=np.float64))
            if all(joiner._sizes[i] >= chunk or not active[i] for i in range(len(names))):
                yield from joiner.ready(final=not any(active))
        yield from joiner.ready(final=True)

    def close(self) -> None:
        self._mdf.close()
