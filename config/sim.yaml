# Parameters of the simulator node (`ros2 run cmsoccer sim --ros-args --params-file config/sim.yaml`).
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
sim:
  ros__parameters:
    # random seed (radio drops; same seed and inputs give the same lockstep run)
    seed: 0
    # realtime: sim time follows the wall clock; lockstep: wait for the radio
    clock: "realtime"
    # sim seconds per wall second in realtime mode
    real_time_factor: 1.0
    # wall seconds lockstep waits for the packet answering a frame
    lockstep_timeout: 0.5
    # sim seconds to run, then exit (0 = until stopped)
    duration: 0.0
    # camera frames per sim second
    frame_rate: 30.0
    # image width in pixels (480x270 rgb8 = 389 KB fits Fast DDS)
    camera_width: 480
    # image height in pixels
    camera_height: 270
    # vertical field of view, degrees
    camera_fov_y_deg: 26.0
    # camera height above the floor, m
    camera_z: 4.0
    # our team: its robots carry id/heading markers, /radio/tx drives it
    team: "yellow"
    # scripted opponent policy, or radio (/radio/opponent/tx drives them)
    opponent: "mix"
    # top wheel speed of scripted opponents, m/s
    opponent_speed: 0.6
    # s from packet arrival to wheels
    radio_latency: 0.015
    # fraction of radio packets lost
    radio_drop: 0.0
    # distance between the wheels, m
    wheel_base: 0.1
    # wheel speed limit, m/s; faster commands are rejected
    max_wheel_speed: 1.0
    # wheel acceleration limit, m/s^2
    max_wheel_accel: 3.0
    # motor lag time constant, s
    motor_tau: 0.03
    # wheel friction; traction force limit mu m g
    traction_mu: 0.8
    # ball rolling deceleration, m/s^2
    ball_rolling_decel: 0.4
    # s between a goal and the kickoff
    goal_pause: 1.0
    # s a still ball waits before it is moved to a free point
    stuck_time: 10.0
    # publish /sim/truth/* (evaluation only)
    publish_truth: true
