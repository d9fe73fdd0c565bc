"""A node process's heap taken at start for the probe blocks it holds in flight (glibc only).

The simulator and the recorder each hold up to the back-pressure window of probe blocks at a
time: the simulator's DDS writer keeps every block until its readers acknowledge it, the
recorder queues each block until it is on disk. At max pace a block is about 0.6 MB. With
glibc's defaults those blocks come from the heap (its mmap threshold rises to their size after
the first is freed) and the heap is trimmed whenever its top is free, so the process's RSS
follows the blocks in flight: a sawtooth, and a new high-water mark whenever a hiccup lets the
window fill further, at any moment of an hour's run.

:func:`keep_heap` does what real-time processes do at start: allocations up to the largest mmap
threshold glibc allows stay in the heap, the heap is never trimmed, and ``nbytes`` of it are
touched once and freed. The blocks in flight then reuse those resident pages, so the RSS is the
working set from the first minute on, and no block costs page faults on its way. The process
keeps that memory whether or not it needs it: ``nbytes`` should be the working set, no more.
"""
from __future__ import annotations

import ctypes

M_TRIM_THRESHOLD = -1   # mallopt(3) parameters, <malloc.h>
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_MAX = 32 << 20   # bytes: glibc's largest M_MMAP_THRESHOLD on 64-bit (HEAP_MAX_SIZE / 2)
NO_TRIM = 2**31 - 1             # bytes: M_TRIM_THRESHOLD no heap top reaches
TOUCH_CHUNK = 8 << 20           # bytes per allocation while touching: below the mmap threshold
MAX_RESERVE = 1 << 40           # bytes: the largest heap_reserve a node parameter accepts


def glibc(libc=None):
    """The C library as ctypes sees it, or None when it is not glibc (musl, macOS: nothing to do)."""
    libc = ctypes.CDLL(None) if libc is None else libc
    return libc if hasattr(libc, "gnu_get_libc_version") else None


def keep_heap(nbytes: int, libc=None) -> bool:
    """Keep ``nbytes`` [B] of touched heap for this process (module docstring); True if done.

    ValueError if ``nbytes`` is negative; 0 changes nothing. The pages are touched in
    allocations of :data:`TOUCH_CHUNK`, all held at once, so they extend the heap together and
    coalesce into its free top when freed."""
    if nbytes < 0:
        raise ValueError(f"heap_reserve = {nbytes} B; must be >= 0 (0: the C library's defaults)")
    libc = glibc(libc)
    if not nbytes or libc is None:
        return False
    if not (libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_MAX) and libc.mallopt(M_TRIM_THRESHOLD, NO_TRIM)):
        return False
    libc.malloc.restype = ctypes.c_void_p
    libc.malloc.argtypes = [ctypes.c_size_t]
    libc.free.argtypes = [ctypes.c_void_p]
    chunks = [libc.malloc(TOUCH_CHUNK) for _ in range(-(-nbytes // TOUCH_CHUNK))]
    try:
        for chunk in chunks:
            if chunk:
                ctypes.memset(chunk, 0, TOUCH_CHUNK)
    finally:
        for chunk in chunks:
            libc.free(chunk)
    return all(chunks)
