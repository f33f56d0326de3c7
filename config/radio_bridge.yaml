# Parameters of the radio_bridge node: ros2 run cmsoccer radio_bridge --ros-args --params-file config/radio_bridge.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/radio_bridge:
  ros__parameters:
    # our team (yellow|blue)
    team: "yellow"
    # wheel base to turn cmd_vel into wheel speeds, m [0.02, 0.5]
    wheel_base: 0.1
    # wheel speeds are scaled down to this, m/s [0.05, 5.0]
    max_wheel_speed: 1.0
    # radio packets per second at most (each carries all five robots) [1.0, 100.0]
    rate: 20.0
    # a robot without a new cmd_vel is stopped by a packet within this many s of sim time [0.06, 5.0]
    watchdog: 0.1
    # wall s a frame waits for all live controllers before it is sent [0.001, 1.0]
    frame_deadline: 0.03
