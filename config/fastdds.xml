<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for this package's graph on one machine (FASTRTPS_DEFAULT_PROFILES_FILE points here;
  rgbd-ssm run / demo / the tests set it unless you set it yourself).

  Why: camera images are 0.3-1.5 MB. Fast DDS's default shared-memory segment (512 KB) is too small for
  them, so they fall back to UDP, where a best-effort message is lost with any of its ~20 fragments; at
  640x480 and 30 FPS camera_ingest then received 250 of 300 frames even alone (measured, README). A 32 MB
  segment carries them in shared memory (299 of 300). UDP stays for discovery and is limited to loopback,
  so DDS does not leave this machine.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm_large</transport_id>
      <type>SHM</type>
      <segment_size>33554432</segment_size>
      <maxMessageSize>16777216</maxMessageSize>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="rgbd_ssm_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>shm_large</transport_id>
        <transport_id>udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
