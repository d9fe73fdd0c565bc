"""A node process forked from the launcher, which has imported the node's module already.

Every node process would otherwise start an interpreter and import numpy, scipy, numba and
rclpy, about 1-2 s of CPU each: most of a short run's start, paid once per node. Forked, a child
shares the modules its parent imported (copy-on-write pages): the launcher imports each node's
module once, and the child only runs the module's ``main``. Two more first-time costs of a
node are paid once in the parent (:func:`_prepare_for_children`): numba's CPU target
(``physics.kernel_cache.initialize_target``: a process's first kernel load imports and registers
numba's implementation library) and ``inspect``'s table of module files (rclpy's logger looks up
the module of every log call's caller, resolving the path of every imported module the first time).

Forking is safe only while no DDS participant, executor or other thread of the launcher holds
a lock that the child would inherit held: :func:`fork_is_safe` admits a process whose only
Python thread is the main one and whose other threads are unnamed pools (their name is the main
thread's). Those are numpy's and scipy's OpenBLAS workers, idle from the import on; OpenBLAS
stops them before a fork and starts them again in the child (``pthread_atfork``), as every
``multiprocessing`` fork with numpy relies on. Fast DDS names its threads (``dds.*``), so a
process with a participant is refused. Anywhere else (a test process that spins rclpy, another
OS) the launcher starts an interpreter per node.

:class:`ForkedProcess` gives the parent the part of :class:`subprocess.Popen` that the launcher
uses (``pid``, ``poll``, ``wait``, ``send_signal``, ``returncode``). The child starts a session
of its own (as ``start_new_session=True`` does), reads no stdin, writes stdout and stderr to
the node's log, takes the given environment, closes every other descriptor it inherited, takes
the node's name as its process name (its command line is the parent's), runs
``main(argv)`` and leaves with ``os._exit`` (never through the parent's ``atexit`` handlers or
buffers). It freezes what it inherited out of the garbage collector at once (``gc.freeze``), as
a node freezes its start-up objects (``ros.node_process.freeze_startup_objects``): the node's
first collection would otherwise traverse everything the parent had imported, in every child.
"""
from __future__ import annotations

import ctypes
import gc
import importlib
import inspect
import os
import select
import subprocess
import sys
import threading
import traceback

FORK_AVAILABLE = sys.platform.startswith("linux") and hasattr(os, "pidfd_open")
PR_SET_NAME = 15   # prctl(2) option, <linux/prctl.h>


def fork_is_safe() -> bool:
    """Whether this process may fork node processes now (module docstring): Linux, one Python
    thread, every other thread an unnamed pool."""
    if not FORK_AVAILABLE or threading.active_count() != 1:
        return False
    try:
        names = {_thread_name(task) for task in os.listdir("/proc/self/task")}
        main = _thread_name(str(os.getpid()))
    except OSError:
        return False
    return names == {main}


def _thread_name(task: str) -> str:
    with open(f"/proc/self/task/{task}/comm") as comm:
        return comm.read().strip()


def _set_process_name(name: str) -> None:
    """The kernel's name of this process (``/proc/PID/comm``, what ``ps -e``, ``top`` and ``pgrep``
    show; at most 15 bytes): a forked child's command line is its parent's, so the name tells
    the node processes apart."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_NAME, name.encode()[:15], 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_NAME) failed")


def _prepare_for_children() -> None:
    """Do here, once, what every child would otherwise do first (module docstring): set up
    numba's CPU target (if the node runs kernels) and fill ``inspect``'s table of module files,
    which rclpy's logger walks to find a log call's caller (the realpath of every module
    imported: the first log line of a node otherwise pays it; later ones only for new modules)."""
    if "numba" in sys.modules:
        from ersfd_rig.physics.kernel_cache import initialize_target

        initialize_target()
    # inspect's own keyword: a file name never cached, so that the scan also takes the modules
    # imported since an earlier call (each module is resolved once; later scans are cheap)
    inspect.getmodule(sys._getframe(), _filename="")


class ForkedProcess:
    """``main(argv)`` of ``module`` in a forked child, with ``env`` as its environment and
    ``log_fd`` as its stdout and stderr (module docstring). ``module`` and the ``preload``
    modules are imported here first (once per process), so that the child shares them."""

    def __init__(self, module: str, argv: list[str], env: dict, log_fd: int, preload: tuple[str, ...] = (),
                 name: str = ""):
        for preloaded in preload:
            importlib.import_module(preloaded)
        main = importlib.import_module(module).main
        _prepare_for_children()
        for stream in (sys.stdout, sys.stderr):   # else the child would write the parent's buffers again
            try:
                if stream is not None:
                    stream.flush()
            except (OSError, ValueError):   # a reader gone, a stream closed: nothing to write twice then
                pass
        self.returncode: int | None = None
        self.args = [module, *argv]
        pid = os.fork()
        if pid == 0:
            _child(main, self.args, env, log_fd, name)   # never returns
        self.pid = pid
        self._pidfd = os.pidfd_open(pid)

    def poll(self) -> int | None:
        """The exit code (negative: the signal that killed it), or None while it runs."""
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self._reaped(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        """Wait for the exit, at most ``timeout`` s (subprocess.TimeoutExpired after it)."""
        if self.poll() is not None:
            return self.returncode
        ready, _, _ = select.select([self._pidfd], [], [], timeout)
        if not ready:
            raise subprocess.TimeoutExpired(self.args, timeout)
        _, status = os.waitpid(self.pid, 0)
        self._reaped(status)
        return self.returncode

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:
            os.kill(self.pid, sig)

    def _reaped(self, status: int) -> None:
        self.returncode = os.waitstatus_to_exitcode(status)
        os.close(self._pidfd)


def _child(main, args: list[str], env: dict, log_fd: int, name: str) -> None:
    """The forked child: its name, session, descriptors and environment, then ``main(args)``; exits."""
    code = 1
    try:
        gc.freeze()   # what the parent had is this process's start-up too: never traversed again here
        if name:
            _set_process_name(name)
        os.setsid()
        devnull = os.open(os.devnull, os.O_RDONLY)
        os.dup2(devnull, 0)
        os.dup2(log_fd, 1)
        os.dup2(log_fd, 2)
        os.closerange(3, os.sysconf("SC_OPEN_MAX"))
        sys.stdin = None
        sys.stdout = open(1, "w", buffering=1, encoding="utf-8", errors="backslashreplace", closefd=False)
        sys.stderr = open(2, "w", buffering=1, encoding="utf-8", errors="backslashreplace", closefd=False)
        os.environ.clear()
        os.environ.update(env)
        sys.argv = list(args)
        code = main(list(args))
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        if not isinstance(exc.code, int) and exc.code is not None:
            print(exc.code, file=sys.stderr)
    except BaseException:
        traceback.print_exc()
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code if isinstance(code, int) else 0)
