"""ros.shm_segments: the segment of a SIGKILLed participant is removed, a live one's never (a real
rclpy participant, the kernel's flock as the owner's sign of life), and only participant
segments are touched."""
import fcntl
import os
import signal
import subprocess
import sys
import textwrap

from ersfd_rig.ros.launcher import child_environment
from ersfd_rig.ros.shm_segments import remove_dead_segments

PARTICIPANT = textwrap.dedent("""
    import sys, time
    import rclpy
    rclpy.init()
    node = rclpy.create_node('shm_segment_owner')
    maps = sorted({line.split()[-1] for line in open('/proc/self/maps') if '/dev/shm/fastrtps_' in line})
    print(maps[0], flush=True)
    time.sleep(60)
""")


def test_a_killed_participants_segment_is_removed_and_a_live_ones_kept():
    owner = subprocess.Popen([sys.executable, '-c', PARTICIPANT], env=child_environment(),
                             stdout=subprocess.PIPE, text=True)
    try:
        segment = owner.stdout.readline().strip()
        assert os.path.basename(segment).startswith('fastrtps_') and os.path.exists(segment + '_el')
        assert os.path.basename(segment) not in remove_dead_segments()
        assert os.path.exists(segment) and os.path.exists(segment + '_el')
    finally:
        owner.send_signal(signal.SIGKILL)
        owner.wait(timeout=10)
        owner.stdout.close()
    assert os.path.exists(segment)   # a killed participant leaves it
    assert os.path.basename(segment) in remove_dead_segments()
    assert not os.path.exists(segment) and not os.path.exists(segment + '_el')


def test_only_segments_whose_lock_is_free_are_removed(tmp_path):
    dead, alive, unlocked = 'fastrtps_0123456789abcdef', 'fastrtps_fedcba9876543210', 'fastrtps_00000000000000aa'
    others = ['fastrtps_port7000', 'fastrtps_port7000_el', 'sem.fastrtps_port7000_mutex', 'lttng-ust-wait-6']
    for name in [dead, dead + '_el', dead + '_sl', alive, alive + '_el', unlocked] + others:
        (tmp_path / name).write_bytes(b'')
    held = os.open(tmp_path / (alive + '_el'), os.O_RDONLY)
    try:
        fcntl.flock(held, fcntl.LOCK_EX)   # as a live owner holds it
        assert remove_dead_segments(tmp_path) == [dead]
    finally:
        os.close(held)
    assert sorted(os.listdir(tmp_path)) == sorted([alive, alive + '_el', unlocked] + others)
    assert remove_dead_segments(tmp_path / 'missing') == []
