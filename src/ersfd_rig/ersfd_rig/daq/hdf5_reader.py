"""HDF5 files (h5py), streamed by slicing: a channel is a 1-D dataset named by its path.

The time base, when the file carries one, is a dataset attribute (or one of its group's):
``sample_rate`` [Hz], or ``wf_increment`` / ``dt`` / ``sample_interval`` [s].
"""
from __future__ import annotations

import h5py
import numpy as np

from .source import DEFAULT_CHUNK, ChannelInfo, DaqError, DaqSource, Rechunker

RATE_ATTRS = ("sample_rate", "sampling_rate", "fs")
STEP_ATTRS = ("wf_increment", "dt", "sample_interval")


def _rate(obj) -> float | None:
    for key in RATE_ATTRS:
        if key in obj.attrs:
            return float(np.asarray(obj.attrs[key]).ravel()[0])
    for key in STEP_ATTRS:
        if key in obj.attrs:
            return 1.0 / float(np.asarray(obj.attrs[key]).ravel()[0])
    return None


class Hdf5Source(DaqSource):
    format = "hdf5"

    def __init__(self, path, channel_map=None):
        super().__init__(path)
        try:
            self._file = h5py.File(self.path, "r")
        except OSError as exc:
            raise DaqError(f"{self.path.name}: not a readable HDF5 file ({exc})") from exc
        self._datasets = {}

        def collect(name, obj):   # returns None: visititems stops at the first non-None
            if isinstance(obj, h5py.Dataset):
                self._datasets[name] = obj

        self._file.visititems(collect)

    @property
    def available(self) -> list[str]:
        return list(self._datasets)

    def _dataset(self, name: str):
        self.require([name.lstrip("/")])
        return self._datasets[name.lstrip("/")]

    def require(self, names):
        super().require([n.lstrip("/") for n in names])

    def _vector(self, name: str):
        """(dataset, index of the sample axis) of a vector: shape (n,), (n, 1) or (1, n)."""
        ds = self._dataset(name)
        if ds.ndim == 1:
            return ds, 0
        if ds.ndim == 2 and 1 in ds.shape:
            return ds, int(ds.shape[0] == 1)
        raise DaqError(f"{self.path.name}: dataset {name!r} has shape {ds.shape}; a channel must be a vector")

    def info(self, name: str) -> ChannelInfo:
        ds, axis = self._vector(name)
        return ChannelInfo(name, int(ds.shape[axis]), _rate(ds) or _rate(ds.parent))

    def read(self, names, chunk: int = DEFAULT_CHUNK):
        vectors = [self._vector(n) for n in names]
        lengths = [ds.shape[axis] for ds, axis in vectors]
        joiner = Rechunker(names, chunk)
        for offset in range(0, max(lengths), chunk):
            for i, (ds, axis) in enumerate(vectors):
                if offset < lengths[i]:
                    sl = slice(offset, min(offset + chunk, lengths[i]))
                    part = ds[sl] if ds.ndim == 1 else (ds[sl, 0] if axis == 0 else ds[0, sl])
                    joiner.add(i, np.asarray(part, dtype=np.float64))
            yield from joiner.ready()
        yield from joiner.ready(final=True)

    def close(self) -> None:
        self._file.close()
