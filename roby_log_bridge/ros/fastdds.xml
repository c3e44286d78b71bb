<?xml version="1.0" encoding="UTF-8" ?>
<!-- roby_log_bridge's nodes: Fast DDS writers send a heartbeat every 0.1 s (not
     every 3 s) while samples are unacknowledged, so reliable subscribers
     acknowledge the last messages of a replay at once (ros/fastdds.py). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="roby_log_bridge_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
