"""Fast DDS shared-memory segments left in ``/dev/shm`` by participants that died.

rmw_fastrtps_cpp gives every participant a shared-memory transport under localhost discovery,
and with it a segment of its own, ``fastrtps_<16 hex or lower-case letters>``. A participant that
exits cleanly removes it; a SIGKILLed one (the fault tests, a crash) leaves it and its lock
file, about 0.5 MB for each. Nothing removes them later: a machine that runs the suite
daily gathers hundreds of megabytes of RAM-backed files.

The owner holds an exclusive ``flock`` on ``<segment>_el`` for the segment's whole life, and the
kernel drops that lock when the owner dies, however it dies. So a lock file whose exclusive lock
can be taken belongs to a dead participant: the rule of Fast DDS's own ``fastdds shm clean``.
:func:`remove_dead_segments` applies it to the segments only, never to ports
(``fastrtps_port<N>``), whose names are reused by new participants, and it removes a segment
while it holds the lock, so no participant can take the name back in between.
"""
from __future__ import annotations

import fcntl
import os
import re
from pathlib import Path

SHM = Path("/dev/shm")
SEGMENT = re.compile(r"^fastrtps_[0-9a-z]{16}$")
LOCK_SUFFIXES = ("_el", "_sl")


def remove_dead_segments(directory: str | Path = SHM) -> list[str]:
    """Remove every participant segment in ``directory`` whose owner is dead (module docstring),
    with its lock files; the names removed. Segments of live participants are left alone, and
    so is a segment without its ``_el`` lock file (not one of these)."""
    removed = []
    directory = Path(directory)
    try:
        names = os.listdir(directory)
    except FileNotFoundError:
        return removed
    for name in sorted(n for n in names if SEGMENT.match(n)):
        lock = directory / f"{name}_el"
        try:
            fd = os.open(lock, os.O_RDONLY)   # never created here: no lock file, not a segment of theirs
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:   # held: its participant is alive
            os.close(fd)
            continue
        try:
            for path in [directory / name] + [directory / f"{name}{s}" for s in LOCK_SUFFIXES]:
                try:
                    path.unlink()
                except FileNotFoundError:
                    pass
            removed.append(name)
        finally:
            os.close(fd)
    return removed
