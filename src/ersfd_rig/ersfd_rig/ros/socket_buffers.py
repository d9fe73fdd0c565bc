"""The receive buffers of a node process's UDP sockets, enlarged once its DDS participant exists.

A probe block at max pace is up to about 1.3 MB: Fast DDS sends it as twenty 64 kB datagrams,
to each reader at once. The kernel's default receive buffer (``net.core.rmem_default``, 208 KiB
on most Linux systems) holds three datagrams, so whenever a reader's receive thread is not
scheduled at once (two busy cores, four busy processes) the rest of the burst is dropped (``RcvbufErrors``
in ``/proc/net/snmp``), and the writer resends it only after its next heartbeat and the
reader's NACK: the readers fall behind the simulator, and a goal waits for them (the README
has the figures).

Fast DDS sizes its sockets from the participant profile's ``sendSocketBufferSize`` /
``listenSocketBufferSize``, but only for its built-in transports: under localhost discovery
rmw_fastrtps_cpp builds the UDP transport itself, with the kernel's default, and no setting
reaches it. :func:`enlarge_receive_buffers` therefore sets ``SO_RCVBUF`` on the process's own
UDP sockets after rmw made them, with either discovery range. The kernel caps the request at
``net.core.rmem_max`` (and reports twice the size it keeps, for its bookkeeping); a buffer
costs memory only while datagrams wait in it.
"""
from __future__ import annotations

import os
import socket
from pathlib import Path

RECEIVE_BUFFER = 4 << 20
"""B: SO_RCVBUF asked for: three probe blocks at max pace (the longest, 2 s of 6 channels at 10 kHz;
the kernel may cap it lower, ``net.core.rmem_max``)."""


def udp_socket_fds(proc: Path = Path("/proc/self")) -> list[int]:
    """File descriptors of this process's UDP sockets (IPv4 and IPv6), from ``/proc`` (Linux;
    empty elsewhere)."""
    inodes = set()
    for table in ("udp", "udp6"):
        try:
            lines = (proc / "net" / table).read_text().splitlines()[1:]
        except OSError:
            continue
        inodes.update(fields[9] for fields in map(str.split, lines) if len(fields) > 9)
    fds = []
    try:
        entries = os.listdir(proc / "fd")
    except OSError:
        return []
    for entry in entries:
        try:
            target = os.readlink(proc / "fd" / entry)
        except OSError:
            continue
        if target.startswith("socket:[") and target[8:-1] in inodes:
            fds.append(int(entry))
    return sorted(fds)


def enlarge_receive_buffers(nbytes: int = RECEIVE_BUFFER) -> dict[int, int]:
    """Ask for ``nbytes`` [B] of receive buffer on every UDP socket of this process whose buffer
    is smaller; {fd: SO_RCVBUF the kernel reports afterwards} of the sockets it found. A socket
    that closed meanwhile is skipped."""
    if nbytes <= 0:
        raise ValueError(f"nbytes = {nbytes} B; must be > 0")
    got = {}
    for fd in udp_socket_fds():
        try:
            sock = socket.socket(fileno=os.dup(fd))
        except OSError:
            continue
        try:
            if sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF) < nbytes:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, nbytes)
            got[fd] = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        except OSError:
            continue
        finally:
            sock.close()   # the duplicate only: the middleware's descriptor stays open
    return got
