<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles for a lift node and its clients across a lossy network (docs/node.md,
  "Across hosts, on a lossy network"). Load it in every process of the system:
    FASTRTPS_DEFAULT_PROFILES_FILE=<share>/lift_kinematics/config/fastdds_lossy.xml
  (Fast DDS 2.x; FASTDDS_DEFAULT_PROFILES_FILE for 3.x). What it changes, on purpose:
  - reliable writers: a heartbeat every 100 ms instead of 3 s, so a lost datagram of a
    reliable sample (a service request or answer, a goal, a result) is repaired within a
    few hundred ms instead of in steps of 3 s; readers answer heartbeats and writers
    NACKs after 5 ms;
  - discovery: 20 initial announcements 100 ms apart (5 by default) and a participant
    announcement every second (3 s by default), so that a participant (a new client
    process) is found under loss within a second or two.
  Transports and QoS policies (history, depth, reliability, durability) stay the node's.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="lift_lossy_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>20</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <initialAnnouncements>
              <count>20</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="lift_lossy_writer" is_default_profile="true">
      <times>
        <initialHeartbeatDelay><sec>0</sec><nanosec>10000000</nanosec></initialHeartbeatDelay>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>5000000</nanosec></nackResponseDelay>
      </times>
    </data_writer>
    <data_reader profile_name="lift_lossy_reader" is_default_profile="true">
      <times>
        <initialAcknackDelay><sec>0</sec><nanosec>10000000</nanosec></initialAcknackDelay>
        <heartbeatResponseDelay><sec>0</sec><nanosec>5000000</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
