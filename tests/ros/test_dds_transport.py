"""The rig's Fast DDS settings (``ersfd_rig.ros.launcher.dds_environment``) under the tests'
localhost discovery: data crosses processes and no participant maps a shared-memory port
segment, the part of Fast DDS 2.14's shared-memory transport that a SIGKILLed peer leaves for a
survivor's teardown to crash on. The truth is each process's own ``/proc/<pid>/maps``: the kernel's
list of what it has mapped, ``/dev/shm/fastrtps_port<N>`` for a port."""
import json
import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

from std_msgs.msg import UInt8MultiArray

from ersfd_rig.ros import launcher

TOPIC = 'test_dds_transport'
PAYLOAD = 200_000   # bytes: a probe block's order of size, many UDP fragments
COUNT = 20

PEER = textwrap.dedent("""
    import json, sys, time
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import UInt8MultiArray
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('dds_transport_peer')
    pub = node.create_publisher(UInt8MultiArray, sys.argv[1], 10)
    count = int(sys.argv[2])
    deadline = time.monotonic() + 20.0
    while count and pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.02)
    for i in range(count):
        pub.publish(UInt8MultiArray(data=bytes([i % 256]) * PAYLOAD))
        time.sleep(0.02)
    time.sleep(0.5)
    maps = sorted({line.split()[-1] for line in open('/proc/self/maps') if '/dev/shm/fastrtps' in line})
    print(json.dumps(maps), flush=True)
    node.destroy_node()
    rclpy.shutdown()
""").replace('PAYLOAD', str(PAYLOAD))


def _ports(segments):
    return [s for s in segments if os.path.basename(s).startswith('fastrtps_port')]


def _own_segments():
    with open('/proc/self/maps') as maps:
        return sorted({line.split()[-1] for line in maps if '/dev/shm/fastrtps' in line})


def _peer(count, env):
    done = subprocess.run([sys.executable, '-c', PEER, TOPIC, str(count)], env=env,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_data_crosses_processes_without_shared_memory_ports(ros):
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(launcher.DDS_LOCALHOST_PROFILES)
    collector = ros.collect(TOPIC, UInt8MultiArray, qos=COUNT)
    peer_segments = _peer(COUNT, launcher.child_environment())
    received = collector.wait(count=COUNT, timeout=20.0, what=TOPIC)
    assert [len(m.data) for m in received] == [PAYLOAD] * COUNT
    assert [m.data[0] for m in received] == list(range(COUNT))
    # rmw still gives each participant its own segment (so the maps do show Fast DDS's shared
    # memory), but neither side has a port: nothing travels through shared memory
    assert any(os.path.basename(s).startswith('fastrtps_') for s in peer_segments), peer_segments
    assert _ports(peer_segments) == []
    assert _ports(_own_segments()) == []


def test_without_the_localhost_profile_a_participant_maps_its_port():
    """The control: the plain profiles file under localhost discovery leaves rmw's shared-memory
    transport its default locators, and even a participant alone maps its own port."""
    env = launcher.child_environment()
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(launcher.DDS_PROFILES)
    assert _ports(_peer(0, env)) != []
    assert _ports(_peer(0, launcher.child_environment())) == []


def test_the_profiles_are_chosen_by_the_discovery_range():
    local = str(launcher.DDS_LOCALHOST_PROFILES)
    plain = str(launcher.DDS_PROFILES)
    assert launcher.dds_environment({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}) == {
        'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4', 'FASTRTPS_DEFAULT_PROFILES_FILE': local}
    assert launcher.dds_environment({'ROS_LOCALHOST_ONLY': '1'})['FASTRTPS_DEFAULT_PROFILES_FILE'] == local
    for env in ({}, {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}, {'ROS_LOCALHOST_ONLY': '0'}):
        assert launcher.dds_environment(env)['FASTRTPS_DEFAULT_PROFILES_FILE'] == plain
    mine = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'FASTRTPS_DEFAULT_PROFILES_FILE': '/my.xml',
            'FASTDDS_BUILTIN_TRANSPORTS': 'SHM'}
    assert launcher.dds_environment(mine) == {'FASTDDS_BUILTIN_TRANSPORTS': 'SHM',
                                              'FASTRTPS_DEFAULT_PROFILES_FILE': '/my.xml'}
    environ = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    launcher.use_dds_environment(environ)
    assert environ['FASTRTPS_DEFAULT_PROFILES_FILE'] == local


def test_both_profiles_files_give_writers_the_same_profile():
    def writers(path):
        ns = {'d': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
        return [ET.tostring(w) for w in ET.parse(path).getroot().findall('d:profiles/d:data_writer', ns)]

    plain, local = writers(launcher.DDS_PROFILES), writers(launcher.DDS_LOCALHOST_PROFILES)
    assert len(plain) == 1 and plain == local
