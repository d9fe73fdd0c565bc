"""MATLAB .mat files: v7.3 (HDF5 inside) streamed through h5py, v4-v7 through scipy.io.loadmat.

A channel is a variable holding a vector (``struct/field`` for a field of a struct). MATLAB
writes a column vector of n samples as an HDF5 dataset of shape (1, n); both orientations are
read. A v5 file is a whole-variable format: ``loadmat`` loads each mapped variable at once, so
memory is the mapped channels' size (8 B per sample each); v7.3 stays bounded by the chunk.
"""
from __future__ import annotations

import numpy as np
import scipy.io

from .hdf5_reader import Hdf5Source
from .source import DEFAULT_CHUNK, ChannelInfo, DaqError, DaqSource

V73_MAGIC = b"MATLAB 7.3 MAT-file"


def open_mat(path, channel_map=None) -> DaqSource:
    with open(path, "rb") as f:
        head = f.read(128)
    if head.startswith(V73_MAGIC):
        return Mat73Source(path, channel_map)
    return Mat5Source(path, channel_map)


class Mat73Source(Hdf5Source):
    format = "mat"

    @property
    def available(self) -> list[str]:
        return [n for n in self._datasets if not n.startswith("#")]


def _flatten(node, prefix: str, out: dict) -> None:
    if isinstance(node, dict):
        for key, value in node.items():
            if not key.startswith("__"):
                _flatten(value, f"{prefix}{key}/" if isinstance(value, dict) else prefix + key, out)
    else:
        out[prefix.rstrip("/")] = node


class Mat5Source(DaqSource):
    format = "mat"
    streamed = False

    def __init__(self, path, channel_map=None):
        super().__init__(path)
        try:
            self._vars = {}
            _flatten(scipy.io.loadmat(self.path, simplify_cells=True), "", self._vars)
        except (ValueError, TypeError, OSError, NotImplementedError) as exc:
            raise DaqError(f"{self.path.name}: not a readable MAT file ({exc})") from exc
        self._vars = {k: v for k, v in self._vars.items() if isinstance(v, np.ndarray) and v.dtype.kind in "fiub"}

    @property
    def available(self) -> list[str]:
        return list(self._vars)

    def _vector(self, name: str) -> np.ndarray:
        self.require([name])
        v = self._vars[name]
        if v.ndim > 1 and sorted(v.shape)[-2] != 1:
            raise DaqError(f"{self.path.name}: variable {name!r} has shape {v.shape}; a channel must be a vector")
        return np.asarray(v, dtype=np.float64).ravel()

    def info(self, name: str) -> ChannelInfo:
        return ChannelInfo(name, self._vector(name).size, None)

    def read(self, names, chunk: int = DEFAULT_CHUNK):
        vectors = [self._vector(n) for n in names]
        lengths = {v.size for v in vectors}
        if len(lengths) > 1:
            sizes = {n: v.size for n, v in zip(names, vectors)}
            a, b = sorted(sizes, key=sizes.get)[0], sorted(sizes, key=sizes.get)[-1]
            raise DaqError(f"channels of different lengths: {a!r} has {sizes[a]} samples, {b!r} {sizes[b]}")
        n = lengths.pop() if lengths else 0
        for offset in range(0, n, chunk):
            yield [v[offset:offset + chunk] for v in vectors]
