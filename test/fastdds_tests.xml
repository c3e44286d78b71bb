<?xml version="1.0" encoding="UTF-8" ?>
<!-- The tests' own process (test/conftest.py, the ros fixture): its participant
     announces itself every 0.2 s, not every 3 s (Fast DDS's default), so that a
     bridge started after the test's subscribers matches them within about
     0.2 s instead of 0-3 s. Only this process reads it: the bridges the tests
     start, and the subscriber processes of test_replay_first.py (a user's
     subscriber), run with Fast DDS's defaults and roby_log_bridge's own profile.
     The writers keep that profile's heartbeat period (ros/fastdds.xml). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="roby_log_bridge_tests" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>200000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
  <data_writer profile_name="roby_log_bridge_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
