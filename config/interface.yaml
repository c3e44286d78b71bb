# The interface node's parameters with their defaults: copy, edit, and pass with
#   ros2 run roby_log_bridge interface --ros-args --params-file interface.yaml
#   ros2 launch roby_log_bridge interface.launch.py params_file:=interface.yaml
# '/**' applies them whatever the node's name and namespace.
/**:
  ros__parameters:
    host: localhost           # Roby's remote interface V2 (roby run --v2)
    port: 20203
    timeout: 10.0
    reconnect_period: 1.0
    commands: false           # true: anyone on the DDS domain can start and kill jobs
    wait_for_subscribers: 0
    topic_prefix: /roby
