# Parameters of the ball filter node (`--ros-args --params-file config/ball_filter.yaml`).
# Every value equals BallFilterParams' default in cmsoccer_control/ball_filter.py
# (test/test_ball_filter.py checks it); BallFilterParams.from_dict takes this
# ros__parameters dict as it is (use_sim_time is ignored). Copy and edit.
ball_filter:
  ros__parameters:
    # our team: its /vision/<team> message marks every camera frame (a frame
    # without /vision/ball is a missed detection)
    team: "yellow"
    # white-noise acceleration spectral density q of the constant-velocity model, m^2/s^3
    accel_noise_psd: 0.005
    # std of one tracker detection per axis, m
    measurement_noise_std: 0.002
    # velocity std of a new track (velocity starts at 0), m/s
    init_velocity_std: 1.0
    # gate: squared Mahalanobis distance above which a detection is not fused
    # (11.83 = chi-square 2 dof, 99.73 %: the 3-sigma equivalent)
    gate_chi2: 11.83
    # kick reset: this many consecutive gated detections on one straight line ...
    kick_frames: 3
    # ... with an RMS line-fit residual of at most this, m ...
    kick_residual_tol: 0.006
    # ... and a speed of at most this, m/s
    kick_max_speed: 8.0
    # seconds without a fused detection before the track is lost
    max_coast_time: 0.5
    # rolling deceleration of the ball, m/s^2 (sim: ball_rolling_decel)
    rolling_decel: 0.4
    # effective wall restitution (sim declares 0.6 for ball and wall; Bullet
    # multiplies them: measured bounces gave 0.2-0.38)
    wall_restitution: 0.36
    # std of that restitution (velocity variance added at a bounce)
    restitution_std: 0.1
    # walls in the filter's prediction step (false: friction only)
    model_walls: true
    # default horizon and step of the predicted trajectory, s
    prediction_horizon: 2.0
    prediction_step: 0.03333333333333333
