"""A node process's UDP receive buffers (``ersfd_rig.ros.socket_buffers``), against the kernel's
own account: ``SO_RCVBUF`` as getsockopt reports it, which Linux gives as twice the size it
keeps, the request capped at ``/proc/sys/net/core/rmem_max``."""
import json
import os
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from ersfd_rig.ros.socket_buffers import RECEIVE_BUFFER, enlarge_receive_buffers, udp_socket_fds

RMEM_MAX = int(Path("/proc/sys/net/core/rmem_max").read_text())


def _kernel_size(asked: int) -> int:
    """What getsockopt(SO_RCVBUF) reports after asking for ``asked`` B (socket(7))."""
    return 2 * min(asked, RMEM_MAX)


def test_the_process_s_udp_sockets_are_found_and_no_others():
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tcp = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    udp.bind(("127.0.0.1", 0))
    tcp.bind(("127.0.0.1", 0))
    try:
        found = udp_socket_fds()
        assert udp.fileno() in found and tcp.fileno() not in found
    finally:
        udp.close()
        tcp.close()


def test_a_small_buffer_grows_to_what_the_kernel_allows_and_a_large_one_stays():
    small = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    large = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    small.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 64 << 10)
    large.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2 << 20)
    for sock in (small, large):
        sock.bind(("127.0.0.1", 0))   # the kernel's UDP table lists bound sockets, as the middleware's are
    try:
        before = large.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        got = enlarge_receive_buffers(1 << 20)
        assert got[small.fileno()] == small.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF) == _kernel_size(1 << 20)
        assert got[large.fileno()] == before >= _kernel_size(1 << 20)   # never made smaller
    finally:
        small.close()
        large.close()


def test_a_size_of_zero_is_refused():
    with pytest.raises(ValueError, match="nbytes = 0 B"):
        enlarge_receive_buffers(0)


NODE = textwrap.dedent("""
    import json, os, signal, socket
    import rclpy
    from ersfd_rig.ros import node_process
    from ersfd_rig.ros.socket_buffers import udp_socket_fds

    def sizes():
        return [socket.socket(fileno=os.dup(fd)).getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
                for fd in udp_socket_fds()]

    def factory():
        node = rclpy.create_node('socket_buffers_peer')
        before = sizes()   # the participant's sockets as rmw made them
        def report():
            print(json.dumps({'before': before, 'after': sizes()}), flush=True)
            os.kill(os.getpid(), signal.SIGINT)
        node.create_timer(0.1, report)
        return [node]

    raise SystemExit(node_process.run_nodes(factory))
""")


def test_a_node_process_s_participant_receives_into_enlarged_buffers():
    """The control first: the participant rmw built under the tests' localhost discovery has
    sockets with less than RECEIVE_BUFFER (the kernel's default); run_nodes enlarges every one."""
    done = subprocess.run([sys.executable, "-c", NODE], env=dict(os.environ), capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    sizes = json.loads(done.stdout.strip().splitlines()[-1])
    assert sizes["before"] and min(sizes["before"]) < _kernel_size(RECEIVE_BUFFER)
    assert len(sizes["after"]) == len(sizes["before"])
    assert all(after == max(before, _kernel_size(RECEIVE_BUFFER))
               for before, after in zip(sizes["before"], sizes["after"]))
