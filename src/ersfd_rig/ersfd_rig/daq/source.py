"""The one streaming interface every DAQ reader implements, and the choice of reader by format.

A reader opens a file, names the channels it has (:attr:`DaqSource.available`), tells what the
file says of a channel (:meth:`DaqSource.info`: length, sample rate, start time) and yields
consecutive chunks of the channels asked for (:meth:`DaqSource.read`: float64 arrays of equal
length, at most ``chunk`` samples each), so memory stays bounded by the chunk whatever the file
size. Whole-variable formats (MAT v5, UFF58) load a variable at once; ``streamed`` says which.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from .formats import EXTENSIONS, IMPORT_FORMATS

DEFAULT_CHUNK = 1 << 18   # samples per channel per chunk: 2 MiB per float64 channel


class DaqError(ValueError):
    """A DAQ file that cannot be read as mapped: missing channel, bad time base, bad samples."""


@dataclass(frozen=True)
class ChannelInfo:
    """What the file itself says of one channel (None: it does not say)."""

    name: str
    length: int | None        # samples
    sample_rate: float | None  # Hz
    start_time: float | None = None   # s since the Unix epoch, of sample 0


class DaqSource:
    """Base of the readers: ``path``, ``format``, ``streamed`` and the channel look-up."""

    format = ""
    streamed = True

    def __init__(self, path: Path):
        self.path = Path(path)

    @property
    def available(self) -> list[str]:
        raise NotImplementedError

    def info(self, name: str) -> ChannelInfo:
        raise NotImplementedError

    def read(self, names: Sequence[str], chunk: int = DEFAULT_CHUNK) -> Iterator[list[np.ndarray]]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def require(self, names: Sequence[str]) -> None:
        """Raise DaqError naming the first channel of ``names`` the file lacks and what it has."""
        have = self.available
        for name in names:
            if name not in have:
                shown = ", ".join(repr(h) for h in have[:40]) + (" ..." if len(have) > 40 else "")
                raise DaqError(f"{self.path.name}: channel {name!r} not in the file; the file has: {shown or 'none'}")


_READERS = {"tdms": ("tdms_reader", "TdmsSource"), "csv": ("delimited_reader", "DelimitedSource"),
            "tsv": ("delimited_reader", "DelimitedSource"), "hdf5": ("hdf5_reader", "Hdf5Source"),
            "mat": ("mat_reader", "open_mat"), "uff58": ("uff58_reader", "Uff58Source"),
            "mdf4": ("mdf4_reader", "Mdf4Source")}


def _reader(fmt: str):
    """The reader class of ``fmt``, imported only when used (each pulls in its format's library)."""
    import importlib

    module, name = _READERS[fmt]
    return getattr(importlib.import_module(f"{__package__}.{module}"), name)


FORMATS = IMPORT_FORMATS


def format_of(path: Path, given: str | None) -> str:
    """The format: ``given`` (``--format``) or from the extension; DaqError naming the choices."""
    if given is not None:
        if given not in FORMATS:
            raise DaqError(f"--format {given!r}: unknown; allowed: {', '.join(FORMATS)}")
        return given
    fmt = EXTENSIONS.get(Path(path).suffix.lower())
    if fmt is None:
        raise DaqError(f"{Path(path).name}: format not known from the extension {Path(path).suffix!r} "
                       f"(known: {', '.join(EXTENSIONS)}); give --format {'|'.join(FORMATS)}")
    return fmt


def open_source(path, fmt: str | None = None, channel_map=None) -> DaqSource:
    """The reader of ``path`` (a DaqSource), its format from ``fmt`` or the extension."""
    path = Path(path)
    if not path.exists():
        raise DaqError(f"{path}: no such file")
    fmt = format_of(path, fmt)
    return _reader(fmt)(path, channel_map)


class Rechunker:
    """Pieces of several channels arriving in different sizes -> chunks of equal length (<= ``chunk``).

    A channel that ends before the others is a file whose channels differ in length: DaqError
    naming both.
    """

    def __init__(self, names: Sequence[str], chunk: int):
        self.names, self.chunk = list(names), int(chunk)
        self._parts: list[list[np.ndarray]] = [[] for _ in names]
        self._sizes = [0] * len(names)
        self.done = 0

    def add(self, i: int, values: np.ndarray) -> None:
        if values.size:
            self._parts[i].append(np.asarray(values, dtype=np.float64))
            self._sizes[i] += values.size

    def _take(self, i: int, n: int) -> np.ndarray:
        parts = self._parts[i]
        if parts[0].size >= n:
            out, rest, later = parts[0][:n], parts[0][n:], parts[1:]
        else:
            joined = np.concatenate(parts)
            out, rest, later = joined[:n], joined[n:], []
        self._parts[i] = ([rest] if rest.size else []) + later
        self._sizes[i] -= n
        return out

    def ready(self, final: bool = False):
        """Yield the equal-length chunks available now (``final``: also the rest, lengths checked)."""
        while min(self._sizes) >= self.chunk or (final and max(self._sizes) > 0):
            n = min(self.chunk, min(self._sizes))
            if n == 0:
                short = self._sizes.index(0)
                long_ = int(np.argmax(self._sizes))
                raise DaqError(f"channels of different lengths: {self.names[short]!r} ends after {self.done} "
                               f"samples, {self.names[long_]!r} has more (different rates, or a cut file)")
            self.done += n
            yield [self._take(i, n) for i in range(len(self.names))]


_END = object()
PREFETCH_CPU = [0.0]   # s: CPU time of the prefetch threads so far (the importer reports it)


def prefetch(chunks: Iterator, depth: int = 2) -> Iterator:
    """``chunks`` read ahead by a worker thread, at most ``depth`` chunks: file reads (which
    release the GIL) overlap the caller's work on the previous chunk. Errors are raised here."""
    import queue
    import threading

    q: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def run():
        import time

        start = time.thread_time()
        try:
            for item in chunks:
                if stop.is_set():
                    return
                q.put((item, None))
            q.put((_END, None))
        except BaseException as exc:   # raised in the consumer
            q.put((_END, exc))
        finally:
            PREFETCH_CPU[0] += time.thread_time() - start

    worker = threading.Thread(target=run, name="daq-prefetch", daemon=True)
    worker.start()
    try:
        while True:
            item, error = q.get()
            if item is _END:
                if error is not None:
                    raise error
                return
            yield item
    finally:
        stop.set()
        while worker.is_alive():   # unblock a worker waiting on a full queue, then let it end
            try:
                q.get(timeout=0.05)
            except queue.Empty:
                pass
        worker.join()
