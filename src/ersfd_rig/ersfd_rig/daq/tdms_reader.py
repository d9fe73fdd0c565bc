"""NI TDMS files (npTDMS), streamed: the file is opened without loading its data and each channel
is read ``chunk`` samples at a time (``TdmsChannel.read_data``).

Channel names: ``group/channel``, or ``channel`` where only one group has it. The waveform
properties give the time base: ``wf_increment`` (s, the sample rate is 1 / increment),
``wf_start_time`` (absolute start, kept in the provenance) and ``wf_start_offset`` (s).
"""
from __future__ import annotations

import numpy as np
from nptdms import TdmsFile

from .source import DEFAULT_CHUNK, ChannelInfo, DaqError, DaqSource, Rechunker


class TdmsSource(DaqSource):
    format = "tdms"

    def __init__(self, path, channel_map=None):
        super().__init__(path)
        try:
            self._file = TdmsFile.open(self.path)
        except Exception as exc:   # npTDMS raises ValueError/struct.error/KeyError on a bad file
            raise DaqError(f"{self.path.name}: not a readable TDMS file ({exc})") from exc
        self._channels = {}
        short: dict[str, list] = {}
        for group in self._file.groups():
            for channel in group.channels():
                self._channels[f"{group.name}/{channel.name}"] = channel
                short.setdefault(channel.name, []).append(channel)
        for name, found in short.items():
            if len(found) == 1 and name not in self._channels:
                self._channels[name] = found[0]

    @property
    def available(self) -> list[str]:
        return list(self._channels)

    def info(self, name: str) -> ChannelInfo:
        self.require([name])
        ch = self._channels[name]
        props = ch.properties
        inc = props.get("wf_increment")
        start = props.get("wf_start_time")
        start_s = None
        if start is not None:
            try:
                start_s = float((np.datetime64(start, "ns") - np.datetime64(0, "ns")) / np.timedelta64(1, "s"))
            except (TypeError, ValueError):
                start_s = None
        return ChannelInfo(name, len(ch), 1.0 / float(inc) if inc else None, start_s)

    def read(self, names, chunk: int = DEFAULT_CHUNK):
        self.require(names)
        channels = [self._channels[n] for n in names]
        lengths = [len(c) for c in channels]
        total = max(lengths)
        joiner = Rechunker(names, chunk)
        for offset in range(0, total, chunk):
            for i, c in enumerate(channels):
                if offset < lengths[i]:
                    joiner.add(i, np.asarray(c.read_data(offset, min(chunk, lengths[i] - offset)), dtype=np.float64))
            yield from joiner.ready()
        yield from joiner.ready(final=True)

    def close(self) -> None:
        self._file.close()
