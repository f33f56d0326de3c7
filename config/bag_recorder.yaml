# Parameters of the bag_recorder node: ros2 run cmsoccer bag_recorder --ros-args --params-file config/bag_recorder.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/bag_recorder:
  ros__parameters:
    # folder for the .mcap files (created if missing; relative to the working directory)
    folder: "bags"
    # the run's seed: the file is <folder>/<UTC date-time>_<seed>.mcap [0, 2147483647]
    seed: 0
    # our team: whose /<team>/robot_<i>/* topics are recorded (yellow|blue)
    team: "yellow"
    # record camera image_raw + camera_info of every Nth frame (1 = all 30 Hz, 0 = none); 3: a 60 s match is ~5 MB (1: ~9.4 MB, 0: ~2.9 MB) [0, 100000]
    image_every: 3
    # publish_time = each message's DDS source timestamp, for the latency report (needs rclpy's SingleThreadedExecutor: ~11 % of a core for a match against ~5 % on the EventsExecutor, which passes no message info); false: publish_time = log_time
    source_times: true
    # topics to record instead of all contract topics: contract names, '/name:pkg/msg/Type' for others, '*' = all contract topics (e.g. ['*', '/x:std_msgs/msg/String'])
    topics: []
