<?xml version="1.0" encoding="UTF-8"?>
<!--
  conveyor_twin: keep DDS on this host. `conveyor-twin up` (and ./run-twin) select this profile
  through FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE when the user has set
  neither those nor ROS_AUTOMATIC_DISCOVERY_RANGE; `up --network` leaves the environment alone
  (see README, "What listens where"). Every UDP socket of a participant is bound to 127.0.0.1
  (unicast data and discovery; multicast discovery joined on the loopback interface only);
  local traffic also goes through shared memory.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>conveyor_twin_loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>conveyor_twin_shared_memory</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="conveyor_twin_loopback" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>conveyor_twin_loopback_udp</transport_id>
        <transport_id>conveyor_twin_shared_memory</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
