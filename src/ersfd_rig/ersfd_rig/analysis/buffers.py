"""Sample buffers of the run session that cost O(block) per block, not O(buffer).

- :class:`RecentSamples`: the latest samples of the probe stream (t, phi, omega, displacements)
  in one array that is appended to in place; the orbit snapshots read it as views.
- :class:`Segmenter`: cuts a stream of blocks into segments of a fixed number of samples (the
  cascade's spectra), joining the held blocks once per segment.
- :class:`RecentBlocks`: the newest probe blocks, as they came, for a curve restart.

They hold exactly the values they were given, so what is computed from them does not depend on
how the stream was cut into blocks.
"""
from __future__ import annotations

from collections import deque

import numpy as np

MIN_CAPACITY = 4096   # samples


class RecentSamples:
    """Rows t (s), phi (rad), omega (rad/s), then one row per channel (m), of the samples held."""

    def __init__(self):
        self._data = np.empty((0, 0))
        self._lo = self._hi = 0

    def clear(self) -> None:
        self._lo = self._hi = 0

    def __len__(self) -> int:
        return self._hi - self._lo

    def extend(self, t: np.ndarray, phi: np.ndarray, omega: np.ndarray, x: np.ndarray) -> None:
        """Append a block: t, phi, omega (n,), x (n_channels, n)."""
        n, rows = t.size, 3 + x.shape[0]
        if self._data.shape[0] != rows:
            self._data, self._lo, self._hi = np.empty((rows, max(MIN_CAPACITY, 4 * n))), 0, 0
        held = len(self)
        if self._hi + n > self._data.shape[1]:
            if 2 * (held + n) > self._data.shape[1]:     # more than half full: grow
                data = np.empty((rows, 2 * (held + n)))
            else:                                         # move the held samples to the front
                data = self._data
            data[:, :held] = self._data[:, self._lo:self._hi]
            self._data, self._lo, self._hi = data, 0, held
        hi = self._hi + n
        self._data[0, self._hi:hi] = t
        self._data[1, self._hi:hi] = phi
        self._data[2, self._hi:hi] = omega
        self._data[3:, self._hi:hi] = x
        self._hi = hi

    def columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t, phi, omega, x) of the samples held, as views valid until the next ``extend``."""
        d = self._data[:, self._lo:self._hi]
        return d[0], d[1], d[2], d[3:]

    def drop(self, count: int) -> None:
        """Forget the ``count`` oldest samples."""
        self._lo += min(max(int(count), 0), len(self))


class Segmenter:
    """Joins blocks of parallel columns (samples along the last axis) and cuts them into segments of
    ``n`` samples each."""

    def __init__(self):
        self._pieces: list[tuple[np.ndarray, ...]] = []
        self._held = 0

    def add(self, n: int, *columns: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        """Add one block's columns (equal lengths); return the segments of ``n`` samples now complete."""
        self._pieces.append(columns)
        self._held += columns[0].shape[-1]
        if self._held < n:
            return []
        joined = [np.concatenate(c, axis=-1) for c in zip(*self._pieces)]
        segments, start = [], 0
        while self._held - start >= n:
            segments.append(tuple(c[..., start:start + n] for c in joined))
            start += n
        rest = tuple(c[..., start:] for c in joined)
        self._held -= start
        self._pieces = [rest] if self._held else []
        return segments


class RecentBlocks:
    """The newest blocks (anything with ``t0`` and ``n``, samples per channel), at most
    ``max_blocks`` of them and at most ``max_samples`` samples per channel in all (the newest
    block is always held); the oldest go first. Bounded in samples as well as in blocks, because
    a block's length grows with the pace: at max pace a block spans up to a second of samples."""

    def __init__(self, max_blocks: int, max_samples: int):
        for name, value in (("max_blocks", max_blocks), ("max_samples", max_samples)):
            if int(value) != value or value < 1:
                raise ValueError(f"{name}: must be an integer >= 1, got {value!r}")
        self.max_blocks, self.max_samples = int(max_blocks), int(max_samples)
        self._blocks: deque = deque()
        self.samples = 0   # per channel, over the blocks held
        self.dropped_t0: float | None = None   # s: start of the newest block let go (None: none yet)

    def __len__(self) -> int:
        return len(self._blocks)

    def append(self, block) -> None:
        self._blocks.append(block)
        self.samples += block.n
        while len(self._blocks) > 1 and (len(self._blocks) > self.max_blocks or self.samples > self.max_samples):
            oldest = self._blocks.popleft()
            self.samples -= oldest.n
            self.dropped_t0 = oldest.t0

    def since(self, t: float) -> list:
        """The blocks held that start at or after ``t`` (s), oldest first."""
        return [b for b in self._blocks if b.t0 >= t]
