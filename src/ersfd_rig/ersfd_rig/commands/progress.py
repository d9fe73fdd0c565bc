"""A small progress bar for long operations (reading a recording, writing figures, a run-up).

On a terminal (``stream.isatty()``) it redraws one line on stderr::

    analyze  [##########..........]  52 %  1.3 s

When the stream is not a terminal (a pipe, a log file, a test) or ``quiet=True`` (``--json``)
it writes nothing at all, so machine-readable output is never mixed with bar text.
Redraws are limited to ``min_interval`` seconds; ``close()`` (or leaving the ``with`` block)
ends the line.
"""
from __future__ import annotations

import sys
import time
from typing import TextIO

BAR_WIDTH = 24
DEFAULT_MIN_INTERVAL = 0.1  # s between redraws


class Progress:
    """Progress of ``total`` units of work (any unit: bytes, messages, figures).

    Args:
        label: short text in front of the bar.
        total: amount of work, > 0 (None or 0: unknown; the bar then shows the count only).
        stream: where to draw (default ``sys.stderr``).
        quiet: never draw (e.g. with ``--json``).
        min_interval: seconds between redraws (>= 0).
    """

    def __init__(self, label: str, total: float | None = None, *, stream: TextIO | None = None,
                 quiet: bool = False, min_interval: float = DEFAULT_MIN_INTERVAL, clock=time.monotonic):
        if total is not None and not total >= 0:
            raise ValueError(f"total: must be >= 0 or None, got {total!r}")
        if not min_interval >= 0:
            raise ValueError(f"min_interval: must be >= 0 s, got {min_interval!r}")
        self.label = label
        self.total = float(total) if total else None
        self.done = 0.0
        self._stream = sys.stderr if stream is None else stream
        self.enabled = not quiet and _isatty(self._stream)
        self._min_interval = float(min_interval)
        self._clock = clock
        self._start = clock()
        self._last_draw: float | None = None
        self._closed = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def update(self, amount: float = 1.0) -> None:
        """Add ``amount`` units of finished work."""
        self.set(self.done + amount)

    def set(self, done: float) -> None:
        """Set the finished work to ``done`` units."""
        self.done = float(done)
        if not self.enabled or self._closed:
            return
        now = self._clock()
        if self._last_draw is not None and now - self._last_draw < self._min_interval:
            return
        self._draw(now)

    def line(self, now: float | None = None) -> str:
        """The bar's text for the current state (without the carriage return)."""
        elapsed = (self._clock() if now is None else now) - self._start
        if self.total:
            frac = min(max(self.done / self.total, 0.0), 1.0)
            filled = int(round(frac * BAR_WIDTH))
            return (f"{self.label}  [{'#' * filled}{'.' * (BAR_WIDTH - filled)}] "
                    f"{100.0 * frac:3.0f} %  {elapsed:.1f} s")
        return f"{self.label}  {self.done:g}  {elapsed:.1f} s"

    def _draw(self, now: float) -> None:
        self._last_draw = now
        self._stream.write("\r" + self.line(now))
        self._stream.flush()

    def close(self) -> None:
        """Draw the final state and end the line (nothing if the bar is disabled)."""
        if self._closed:
            return
        self._closed = True
        if self.enabled:
            self._draw(self._clock())
            self._stream.write("\n")
            self._stream.flush()


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False
