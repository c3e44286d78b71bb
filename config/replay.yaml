# The replay node's parameters with their defaults: copy, edit, and pass with
#   ros2 run roby_log_bridge replay --ros-args --params-file replay.yaml
#   ros2 launch roby_log_bridge replay.launch.py params_file:=replay.yaml
# '/**' applies them whatever the node's name and namespace.
/**:
  ros__parameters:
    log_file: ''              # the Roby event log to play (required)
    rate: 1.0                 # log seconds per wall second; 0 = as fast as possible
    loop: false
    start_offset: 0.0         # log seconds after the first message
    start_paused: false
    delay: 0.0                # wall seconds before playing (each loop)
    playback_duration: -1.0   # log seconds from the start offset; negative: to the end
    playback_until: -1.0      # log time, seconds since the epoch; negative: to the end
    min_spacing: 0.0005       # rate > 0: fewest wall seconds between two messages
    disable_keyboard_controls: false
    publish_clock: false
    clock_frequency: 100.0
    wait_for_subscribers: 0   # subscribers on <prefix>/events to wait for
    discovery_wait: 3.5       # seconds, at most, for DDS discovery before publishing; 0: none
    quiet: false              # no start line, discovery line nor end summary
    topic_prefix: /roby
    topics: ['']              # [''] = all
    exclude_topics: ['']
    topics_regex: ''
    qos_profile_overrides_path: ''
