"""A node process that dies with the launcher that started it (ROS-free: the launcher sets what
the node reads)."""
from __future__ import annotations

import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1   # prctl(2) option, <linux/prctl.h>
PARENT_ENV = "ERSFD_RIG_PARENT_PID"
"""Environment variable holding the launcher's pid in each node process. The nodes run in their
own sessions (a terminal's Ctrl-C reaches only the command, which then stops them in order), so
nothing else would end them if the command itself died: with it set, a node asks the kernel for
SIGTERM when its parent exits (:func:`die_with_parent`). The kernel sends it when the *thread*
that started the process exits: start a NodeSet from a thread that outlives it (the main thread,
as every caller here does)."""


def die_with_parent() -> None:
    """If a launcher started this process (:data:`PARENT_ENV` set, by :mod:`.launcher`), have the
    kernel send SIGTERM when that parent exits, so a node never outlives a command that crashed;
    exit at once if it already has. Elsewhere (``ros2 run``/``ros2 launch``, not Linux) nothing
    changes."""
    parent = os.environ.get(PARENT_ENV, "")
    if not parent or not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    if os.getppid() != int(parent):   # the parent died before prctl took effect
        raise SystemExit(f"launcher (pid {parent}) exited before this node started")
