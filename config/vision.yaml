# Parameters of the vision_tracker node: colour segmentation, blob and pairing
# limits, the marker fit and the tracker (cmsoccer_control/vision.py,
# VisionParams documents each one). Everything under ros__parameters except
# `team` and `use_sim_time` is VisionParams.from_dict's input; a test checks
# that this file equals VisionParams() so the two never drift.
# Colours: reference RGB after brightness normalisation (max channel 255) and
# the max Euclidean distance (0..255) to it. Areas: pixels. Lengths: metres.
vision_tracker:
  ros__parameters:
    team: yellow
    # prefilter: max(r,g,b) - min(r,g,b)
    min_saturation: 60
    # colour classes
    yellow_rgb: [255, 230, 0]
    yellow_max_dist: 40.0
    blue_rgb: [0, 110, 255]
    blue_max_dist: 40.0
    ball_rgb: [255, 120, 0]
    ball_max_dist: 40.0
    id0_rgb: [240, 20, 20]
    id0_max_dist: 40.0
    id1_rgb: [255, 40, 255]
    id1_max_dist: 40.0
    id2_rgb: [0, 240, 240]
    id2_max_dist: 40.0
    id3_rgb: [150, 255, 80]
    id3_max_dist: 40.0
    id4_rgb: [150, 40, 255]
    id4_max_dist: 40.0
    # blob areas (pixels) and ball shape
    dot_min_area: 15
    dot_max_area: 100
    bar_min_area: 10
    bar_max_area: 80
    ball_min_area: 6
    ball_max_area: 80
    ball_max_elongation: 2.0
    colour_weighted_centroids: false
    # heights of the marker planes (m): ROBOT_HEIGHT, BALL_RADIUS
    robot_marker_height: 0.1
    ball_height: 0.02135
    # marker geometry (m) and the marker fit
    bar_offset: 0.035
    dot_radius: 0.0258
    bar_length: 0.08
    bar_width: 0.018
    fit_markers: true
    fit_phi_range: 4.0
    fit_phi_step: 0.25
    fit_shift_range: 0.00175
    fit_shift_step: 0.00025
    fit_beta: 3.0
    fit_max_mismatch: 0.25
    # pairing of our team dots with id bars (m) and heading blend
    bar_min_dist: 0.015
    bar_max_dist: 0.06
    heading_axis_weight: 0.5
    # tracker
    max_coast: 0.2
    opponent_gate: 0.3
