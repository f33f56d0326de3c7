# Parameters of the vision_tracker node: ros2 run cmsoccer vision_tracker --ros-args --params-file config/vision_tracker.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/vision_tracker:
  ros__parameters:
    # our team: its robots carry id bars (yellow|blue)
    team: "yellow"
    # prefilter: a pixel is a candidate if max(r,g,b) - min(r,g,b) >= this [0, 255]
    min_saturation: 60
    # reference colour of class 'yellow' (RGB, brightest channel 255)
    yellow_rgb: [255, 230, 0]
    # max colour distance to the 'yellow' reference [0.0, 442.0]
    yellow_max_dist: 40.0
    # reference colour of class 'blue' (RGB, brightest channel 255)
    blue_rgb: [0, 110, 255]
    # max colour distance to the 'blue' reference [0.0, 442.0]
    blue_max_dist: 40.0
    # reference colour of class 'ball' (RGB, brightest channel 255)
    ball_rgb: [255, 120, 0]
    # max colour distance to the 'ball' reference [0.0, 442.0]
    ball_max_dist: 40.0
    # reference colour of class 'id0' (RGB, brightest channel 255)
    id0_rgb: [240, 20, 20]
    # max colour distance to the 'id0' reference [0.0, 442.0]
    id0_max_dist: 40.0
    # reference colour of class 'id1' (RGB, brightest channel 255)
    id1_rgb: [255, 40, 255]
    # max colour distance to the 'id1' reference [0.0, 442.0]
    id1_max_dist: 40.0
    # reference colour of class 'id2' (RGB, brightest channel 255)
    id2_rgb: [0, 240, 240]
    # max colour distance to the 'id2' reference [0.0, 442.0]
    id2_max_dist: 40.0
    # reference colour of class 'id3' (RGB, brightest channel 255)
    id3_rgb: [150, 255, 80]
    # max colour distance to the 'id3' reference [0.0, 442.0]
    id3_max_dist: 40.0
    # reference colour of class 'id4' (RGB, brightest channel 255)
    id4_rgb: [150, 40, 255]
    # max colour distance to the 'id4' reference [0.0, 442.0]
    id4_max_dist: 40.0
    # dot min area of a blob, pixels [0, 100000]
    dot_min_area: 15
    # dot max area of a blob, pixels [0, 100000]
    dot_max_area: 100
    # bar min area of a blob, pixels [0, 100000]
    bar_min_area: 10
    # bar max area of a blob, pixels [0, 100000]
    bar_max_area: 80
    # ball min area of a blob, pixels [0, 100000]
    ball_min_area: 6
    # ball max area of a blob, pixels [0, 100000]
    ball_max_area: 80
    # max sqrt(major/minor second moment) of a ball blob [1.0, 100.0]
    ball_max_elongation: 2.0
    # weight blob pixels by colour closeness
    colour_weighted_centroids: false
    # height of the robot markers above the floor, m [0.0, 1.0]
    robot_marker_height: 0.1
    # height of the ball centre, m [0.0, 1.0]
    ball_height: 0.02135
    # nominal centre-dot to id-bar distance, m [0.0, 0.2]
    bar_offset: 0.035
    # effective rendered radius of the team dot, m [0.0, 0.2]
    dot_radius: 0.0258
    # id bar length across the heading, m [0.0, 0.3]
    bar_length: 0.08
    # id bar width along the heading, m [0.0, 0.3]
    bar_width: 0.018
    # refine our poses by fitting the marker model to the pixels
    fit_markers: true
    # marker fit: +- heading search range, deg [0.0, 45.0]
    fit_phi_range: 4.0
    # marker fit: heading step, deg [0.01, 10.0]
    fit_phi_step: 0.5
    # marker fit: +- position search range, m [0.0, 0.05]
    fit_shift_range: 0.00175
    # marker fit: position step, m [1e-05, 0.01]
    fit_shift_step: 0.00025
    # marker fit: posterior exp(-beta * mismatched pixels) [0.0, 100.0]
    fit_beta: 3.0
    # reject a marker fit above this mismatched fraction [0.0, 1.0]
    fit_max_mismatch: 0.25
    # min dot-to-bar distance for pairing, m [0.0, 0.2]
    bar_min_dist: 0.015
    # max dot-to-bar distance for pairing, m [0.0, 0.3]
    bar_max_dist: 0.06
    # start heading: 0 dot->bar direction, 1 bar axis normal [0.0, 1.0]
    heading_axis_weight: 0.5
    # s an unseen robot keeps its last pose before it is reported NaN [0.0, 10.0]
    max_coast: 0.2
    # max jump of an opponent track between frames, m [0.0, 5.0]
    opponent_gate: 0.3
