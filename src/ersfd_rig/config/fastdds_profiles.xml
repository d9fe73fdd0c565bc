<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profiles of the rig's processes (FASTRTPS_DEFAULT_PROFILES_FILE, set by
     ersfd_rig.ros.launcher.child_environment unless the user set one).

     A reliable writer repairs a lost datagram only after its next heartbeat, which announces what
     it holds: Fast DDS's default period is 3 s. Probe blocks arrive in bursts of large UDP
     datagrams that can overflow a reader's socket buffer, and a rare message in such a burst (a
     FaultEvent, a log line) then waited up to 3 s, longer than a recorder that stops soon after
     lives. At 0.1 s a loss is repaired within a few tenths of a second; a writer sends periodic
     heartbeats only while it holds samples some reader has not acknowledged. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="ersfd_rig_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
