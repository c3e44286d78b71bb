# The tail node's parameters with their defaults: copy, edit, and pass with
#   ros2 run roby_log_bridge tail --ros-args --params-file tail.yaml
#   ros2 launch roby_log_bridge tail.launch.py params_file:=tail.yaml
# '/**' applies them whatever the node's name and namespace.
/**:
  ros__parameters:
    path: ''                  # a log file, or a Roby log directory (its newest log)
    server: ''                # or Roby's log server, HOST[:PORT], [IPV6][:PORT] or IPV6
    poll_period: 0.05
    wait_for_subscribers: 0
    discovery_wait: 3.5       # seconds, at most, for DDS discovery before publishing; 0: none
    quiet: false              # no start line, discovery line nor end summary
    topic_prefix: /roby
    topics: ['']              # [''] = all
    exclude_topics: ['']
    topics_regex: ''
    qos_profile_overrides_path: ''
