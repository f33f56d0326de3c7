# Parameters of the ball_filter node: ros2 run cmsoccer ball_filter --ros-args --params-file config/ball_filter.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/ball_filter:
  ros__parameters:
    # our team (its /vision/<team> marks every camera frame) (yellow|blue)
    team: "yellow"
    # white-noise acceleration spectral density q, m^2/s^3 [0.0, 100.0]
    accel_noise_psd: 0.005
    # std of one detection per axis, m [1e-05, 1.0]
    measurement_noise_std: 0.002
    # velocity std of a new track, m/s [0.001, 100.0]
    init_velocity_std: 1.0
    # squared Mahalanobis distance above which a detection is not fused [0.1, 1000.0]
    gate_chi2: 11.83
    # consecutive gated detections on a line that reset the track (a kick) [2, 30]
    kick_frames: 3
    # RMS residual of that line fit, m [1e-05, 1.0]
    kick_residual_tol: 0.006
    # fastest plausible kick, m/s [0.1, 100.0]
    kick_max_speed: 8.0
    # a robot centre this near the ball may push it within a frame, m [0.0, 1.0]
    contact_distance: 0.11
    # std of such a push's velocity change, m/s (0: no push model) [0.0, 10.0]
    contact_velocity_std: 1.0
    # s without a fused detection before the track is lost [0.01, 60.0]
    max_coast_time: 0.5
    # ball rolling deceleration used in prediction, m/s^2 [0.0, 10.0]
    rolling_decel: 0.4
    # effective wall restitution [0.0, 1.0]
    wall_restitution: 0.36
    # uncertainty of the restitution [0.0, 1.0]
    restitution_std: 0.1
    # wall bounces in the filter's prediction step
    model_walls: true
    # horizon of /ball/prediction, s [0.01, 30.0]
    prediction_horizon: 2.0
    # step of /ball/prediction, s [0.001, 1.0]
    prediction_step: 0.03333333333333333
