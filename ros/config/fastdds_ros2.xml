<?xml version="1.0" encoding="UTF-8" ?>
<!--
  eProsima Fast DDS profile (2.x; what rmw_fastrtps_cpp uses) that sees a jointnet system on this
  host:
    export FASTRTPS_DEFAULT_PROFILES_FILE=<prefix>/share/jointnet/ros/fastdds_ros2.xml
    export RMW_FASTRTPS_USE_QOS_FROM_XML=0
    export ROS_DOMAIN_ID=<the run's domain>      (jointnet run prints it; default 0)
    ros2 daemon stop; ros2 topic echo /joint_states
  The same discovery as jointnet's own participants (deploy/qos/jointnet_qos.xml,
  jointnet_default): UDPv4 on 127.0.0.1 only, no multicast, unicast discovery to 127.0.0.1
  probing 64 participant ids (Fast DDS's default, 4, stops short of a run's n + 3 participants),
  and the initial announcements that make a peer match within ~0.1 s. It also keeps shared memory
  (between ROS 2 tools only: jointnet's participants have none since session 8, so a jointnet
  system's samples reach this observer over UDP loopback).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>jointnet_ros2_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>jointnet_ros2_shm</transport_id>
        <type>SHM</type>
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="jointnet_ros2_observer" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>jointnet_ros2_shm</transport_id>
          <transport_id>jointnet_ros2_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration>
              <sec>10</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
            </leaseAnnouncement>
            <!--ANNOUNCEMENTS-->
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
