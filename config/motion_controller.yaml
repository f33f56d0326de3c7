# Parameters of the motion_controller node: ros2 run cmsoccer motion_controller --ros-args --params-file config/motion_controller.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/motion_controller:
  ros__parameters:
    # our team (yellow|blue)
    team: "yellow"
    # which of our robots this controller drives [0, 4]
    robot_id: 0
    # top wheel speed, m/s [0.05, 5.0]
    v_max: 1.0
    # clearance c of the theta' rule (paper 3.1) for moving targets f(t) (0.5 measured best for a rolling ball), m [0.0, 1.0]
    c: 0.5
    # clearance c for stationary targets (positions to take up), m [0.0, 1.0]
    c_stationary: 0.1
    # clearance circle radius around obstacles, m [0.0, 1.0]
    obstacle_clearance: 0.22
    # turn in place to theta* at the point (beyond the paper)
    final_align: true
    # position error accepted as arrived, m [0.001, 0.5]
    arrive_radius: 0.01
    # turn rate cap: at most turn_gain |alpha| rad/s (beyond the paper; 0 = eq. 1 as is), 1/s [0.0, 100.0]
    turn_gain: 4.0
    # braking the stationary approach allows for (beyond the paper; 0 = none), m/s^2 [0.0, 20.0]
    decel: 1.5
    # loop delay the stopping distance allows for, s [0.0, 1.0]
    latency: 0.1
    # YAML with w_d, w_alpha, w_gamma ('' = share/cmsoccer/config/motion_weights.yaml)
    weights_file: ""
    # wheel base L: turn rate cap and wheel speeds -> cmd_vel, m [0.02, 0.5]
    wheel_base: 0.1
    # s of sim time without a new target before stopping (0 = never) [0.0, 60.0]
    target_timeout: 0.5
    # s without seeing itself before stopping [0.0, 10.0]
    vision_timeout: 0.2
    # moving target lined up within this of the theta* line: drive along theta* (beyond the paper; 0 = off), m [0.0, 0.5]
    approach_width: 0.08
    # ... and at most this far ahead, m [0.0, 2.0]
    approach_reach: 0.6
    # limit c to the room between the target and the wall behind it (beyond the paper)
    wall_room: true
    # s: steer round where other robots will be, up to this far ahead (beyond the paper; 0 = still obstacles as in 3.2) [0.0, 5.0]
    obstacle_lead: 0.5
    # steer round other robots' motion relative to this robot (velocity cones at the commanded speed, beyond the paper) instead of leading them by obstacle_lead
    velocity_obstacles: false
    # with velocity_obstacles: each moving robot a way passes close in front of counts as this much more turn, rad (0 = the smaller turn, whichever side) [0.0, 6.3]
    ahead_penalty: 0.0
    # horizon of the t* search, s [0.1, 10.0]
    horizon: 3.0
    # wall s a camera frame waits for the opponents' frame and the team's target of the frame before (0 = act at once on what has arrived; ./launch.sh --clock lockstep: 0.75, so that a seeded match repeats) [0.0, 5.0]
    sync_wait: 0.0
