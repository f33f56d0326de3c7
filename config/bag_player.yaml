# Parameters of the bag_player node: ros2 run cmsoccer bag_player --ros-args --params-file config/bag_player.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/bag_player:
  ros__parameters:
    # playback speed factor (2 = twice as fast as recorded) [0.01, 100.0]
    rate: 1.0
    # s of bag time to skip from the bag's first message [0.0, 1000000.0]
    start_offset: 0.0
    # topics to play (empty = every topic in the bag)
    topics: []
    # start over when the bag ends (else the node exits)
    loop: false
    # /clock: auto = recorded if in the bag, else generated from log times; generated; none (auto|generated|none)
    clock: "auto"
    # wall s before the first message, for subscribers to discover the player (another process takes 1-2 s here) [0.0, 60.0]
    delay: 2.0
