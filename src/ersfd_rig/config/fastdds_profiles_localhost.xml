<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profiles of the rig's processes under localhost discovery
     (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; chosen by ersfd_rig.ros.launcher.dds_environment
     unless the user set FASTRTPS_DEFAULT_PROFILES_FILE). The writer profile is
     fastdds_profiles.xml's (tests/ros/test_dds_transport.py keeps the two equal); see there why.

     Under localhost discovery rmw_fastrtps_cpp (8.4) adds a shared-memory transport to every
     participant, whatever FASTDDS_BUILTIN_TRANSPORTS or a participant profile's transports say.
     A participant receives through shared memory only on the locators it announces, and Fast
     DDS announces a shared-memory port only when the participant's default unicast locators are
     left to it. This profile names them, UDPv4 on 127.0.0.1, so user data travels over loopback
     UDP, as it does off localhost discovery, and no participant opens or maps another's port
     segment: a peer SIGKILLed mid-run is then only silence, not a port left locked in shared
     memory that a survivor's teardown trips over (SIGSEGV). Discovery traffic is rmw's own
     (UDPv4 to 127.0.0.1). Each participant still creates its own segment at start; nobody
     writes to it. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="ersfd_rig_localhost_participant" is_default_profile="true">
      <rtps>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
    <data_writer profile_name="ersfd_rig_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
