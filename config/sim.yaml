# Parameters of the sim node: ros2 run cmsoccer sim --ros-args --params-file config/sim.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/sim:
  ros__parameters:
    # random seed (radio drops, camera faults; same seed and inputs give the same lockstep run) [0, 2147483647]
    seed: 0
    # realtime: sim time follows the wall clock; lockstep: wait for the radio (realtime|lockstep)
    clock: "realtime"
    # sim seconds per wall second in realtime mode [0.1, 10.0]
    real_time_factor: 1.0
    # real time: warn when the median age of the camera frames the radio answers, over 3 s, exceeds this many s (the graph is short of CPU and queues) [0.001, 10.0]
    answer_warn: 0.033
    # wall seconds lockstep waits for the packet answering a frame (may be set while running: it applies from the next frame's wait) [0.01, 10.0]
    lockstep_timeout: 0.5
    # sim seconds to run, then exit (0 = until stopped) [0.0, 1000000.0]
    duration: 0.0
    # camera frames per sim second [1.0, 120.0]
    frame_rate: 30.0
    # image width in pixels (480x270 rgb8 = 389 KB fits Fast DDS) [32, 1920]
    camera_width: 480
    # image height in pixels [18, 1080]
    camera_height: 270
    # vertical field of view, degrees [5.0, 120.0]
    camera_fov_y_deg: 26.0
    # camera height above the floor, m [1.0, 20.0]
    camera_z: 4.0
    # our team: its robots carry id/heading markers, /radio/tx drives it (yellow|blue)
    team: "yellow"
    # scripted opponent policy, or radio (/radio/opponent/tx drives them) (none|static|goalie|defenders|chaser|mix|radio)
    opponent: "mix"
    # top wheel speed of scripted opponents, m/s [0.0, 2.0]
    opponent_speed: 0.6
    # s from packet arrival to wheels [0.0, 0.5]
    radio_latency: 0.015
    # fraction of radio packets lost (0 = the preset's) [0.0, 1.0]
    radio_drop: 0.0
    # fault preset: ideal (none), or realistic (ER-Force's: noise 1.5 mm and 0.01 rad, ball missing 5 %, radio_drop 3 %, camera_delay 35 ms); it sets each fault parameter left at 0 (ideal|realistic)
    preset: "ideal"
    # std of the Gaussian displacement of each rendered robot and ball per axis, m (0 = the preset's) [0.0, 0.05]
    camera_noise_xy: 0.0
    # std of the Gaussian heading displacement of each rendered robot, rad (0 = the preset's) [0.0, 0.5]
    camera_noise_phi: 0.0
    # fraction of frames rendered without the ball (0 = the preset's) [0.0, 1.0]
    ball_missing: 0.0
    # fraction of camera frames not published; lockstep does not wait for them (0 = the preset's) [0.0, 0.9]
    camera_drop: 0.0
    # s from a frame's exposure to its arrival at vision, added to the delay of every radio command (0 = the preset's) [0.0, 0.5]
    camera_delay: 0.0
    # distance between the wheels, m [0.02, 0.3]
    wheel_base: 0.1
    # wheel speed limit, m/s; faster commands are rejected [0.1, 5.0]
    max_wheel_speed: 1.0
    # wheel acceleration limit, m/s^2 [0.1, 50.0]
    max_wheel_accel: 3.0
    # motor lag time constant, s [0.001, 1.0]
    motor_tau: 0.03
    # wheel friction; traction force limit mu m g [0.05, 2.0]
    traction_mu: 0.8
    # ball rolling deceleration, m/s^2 [0.0, 5.0]
    ball_rolling_decel: 0.4
    # s between a goal and the kickoff [0.0, 10.0]
    goal_pause: 1.0
    # s a still ball waits before it is moved to a free point [0.5, 600.0]
    stuck_time: 10.0
    # publish /sim/truth/* (evaluation only)
    publish_truth: true
    # wall s between the graph being matched (radio publisher, camera subscribers; at most 10 s of waiting) and the first frame [0.0, 60.0]
    start_delay: 0.2
    # more of the graph to wait for before the first frame: 'topic:n ...', each topic with a publisher and at least n subscribers (./launch.sh lists the graph's links, so that in lockstep no node misses a first message and the same seed plays the same match; '' = only radio and camera)
    start_links: ""
