"""numba's on-disk kernel cache made safe for this project: :func:`kernel` is ``numba.njit`` with
``cache=True`` and two guards numba's own cache lacks.

numba keeps one index file per function (``<name>-<line>.py311.nbi``: signature key -> data file
number) and one data file of machine code per signature (``....<n>.nbc``), next to the source in
``__pycache__``. Two of its properties are wrong for a project whose node processes start at the
same time and whose kernels call kernels in other files:

1. **Concurrent writers.** ``IndexDataCacheFile.save`` reads the index, picks the first free data
   number, writes the index, then the data file, with no lock between processes. Two processes
   that compile two signatures of one function at the same time (a simulator and an analysis node
   starting together on an empty or stale cache) both pick number 1; the index of one can then
   name the data file of the other. The next process that loads that signature runs machine code
   compiled for other argument types: a wrong result for scalars, memory corruption for arrays
   (seen here as an LLVM assertion in a later compile). numba/numba#4807 is the same race. Guard:
   an ``fcntl.flock`` on ``<cache dir>/ersfd_kernel_cache.lock``, exclusive while an entry is
   saved (index and data together), shared while one is loaded.
2. **Callees in other files.** An entry is stale only when its own source file changes (its
   modification time and size) or its own bytecode does. A kernel's machine code also contains
   what it inlined and linked from other modules at compile time: ``_integrator_kernels.rhs`` holds
   ``oil_film.film_xy``, ``ring.ring_xy`` and the parameter-array index constants ``FP_*``. After an
   edit of oil_film.py alone, numba would load the old ``rhs``, which reads the parameter arrays
   with the old indices. Guard: every entry's key also holds the SHA-256 of :data:`KERNEL_SOURCES`
   (every module kernels read: the physics package and the order-tracking kernels), so an edit of
   any of them is a cache miss for every kernel.

The guards act on the documented unit of numba's cache (``numba.core.caching.FunctionCache``,
attached where ``Dispatcher.enable_caching`` attaches it); a numba upgrade that moves either fails
tests/physics/test_kernel_cache.py, not a run. POSIX only (``fcntl``), as ROS 2 Jazzy here is.
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
from pathlib import Path

import numba
from numba.core.caching import FunctionCache

PACKAGE_DIR = Path(__file__).resolve().parent.parent
KERNEL_SOURCES = (PACKAGE_DIR / "physics", PACKAGE_DIR / "analysis" / "_order_tracking_kernels.py",
                  PACKAGE_DIR / "analysis" / "peaks.py")
"""The files whose text a kernel's machine code can depend on: the physics package (kernels,
their callees, index constants, units), the order-tracking kernels (which read physics.units)
and the peaks' prominence kernel."""
LOCK_NAME = "ersfd_kernel_cache.lock"
"""The lock file in each cache directory (one per directory: saves are short, so one lock for all
functions of a directory costs nothing and cannot deadlock)."""


def sources_digest(sources) -> str:
    """SHA-256 (hex) over the ``.py`` files of ``sources`` (files, or directories searched
    recursively), each as its path relative to its source entry and its bytes, in sorted order."""
    h = hashlib.sha256()
    for root in map(Path, sources):
        files = sorted(root.rglob("*.py")) if root.is_dir() else [root]
        for path in files:
            h.update(str(path.relative_to(root.parent)).encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


class GuardedFunctionCache(FunctionCache):
    """numba's per-function cache with the two guards of the module docstring."""

    def __init__(self, py_func, digest: str):
        self._sources_digest = digest
        super().__init__(py_func)

    def _index_key(self, sig, codegen):
        return super()._index_key(sig, codegen) + (self._sources_digest,)

    def load_overload(self, sig, target_context):
        with self._locked(fcntl.LOCK_SH):
            return super().load_overload(sig, target_context)

    def save_overload(self, sig, data):
        with self._locked(fcntl.LOCK_EX):
            super().save_overload(sig, data)

    @contextlib.contextmanager
    def _locked(self, mode):
        self._impl.locator.ensure_cache_path()
        fd = os.open(os.path.join(self._cache_path, LOCK_NAME), os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, mode)
            yield
        finally:
            os.close(fd)   # closing the descriptor releases its lock


def guarded_kernel_decorator(sources):
    """A decorator like ``numba.njit(cache=True, **options)`` whose cache is a
    :class:`GuardedFunctionCache` keyed by the digest of ``sources`` (computed once, at the first
    decorated function)."""
    digest: list[str] = []

    def kernel(func=None, **options):
        if func is None:
            return lambda f: kernel(f, **options)
        if "cache" in options:
            raise TypeError("kernel(): the cache is always on; do not pass cache=")
        dispatcher = numba.njit(**options)(func)
        if not digest:
            digest.append(sources_digest(sources))
        dispatcher._cache = GuardedFunctionCache(dispatcher.py_func, digest[0])
        return dispatcher

    return kernel


kernel = guarded_kernel_decorator(KERNEL_SOURCES)
"""``@kernel`` or ``@kernel(error_model="numpy", ...)``: ``numba.njit`` with the guarded disk cache."""


def initialize_target() -> None:
    """numba's CPU target made ready now, as the first kernel load or compile of a process makes
    it (``CPUContext.refresh``: it imports and registers numba's implementation library, the bulk
    of a node's first kernel load). A launcher calls it before forking node processes
    (``ros.forked_process``), so that no child does it again; a second call does nothing."""
    from numba.core.registry import cpu_target   # numba's internals, as this module's cache hooks

    cpu_target.target_context.refresh()
