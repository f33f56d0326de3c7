# Parameters of the team node: ros2 run cmsoccer team --ros-args --params-file config/team.yaml
# Every value equals the node's built-in default (test/test_package.py checks it); copy and edit.
# The key /**/<node> matches the node in any namespace (e.g. /yellow/robot_0/motion_controller).
/**/team:
  ros__parameters:
    # our team (yellow|blue)
    team: "yellow"
    # action selection: the paper's Value = Pr / T_hat, or a baseline (paper|always_shoot|pass_nearest)
    selector: "paper"
    # our robot that keeps goal (not an attacker) [0, 4]
    goalie_id: 0
    # switch the selected action only if another is this much better [0.0, 10.0]
    hysteresis: 0.1
    # a pass aims this far in front of the receiver, m [0.0, 1.0]
    pass_lead: 0.05
    # T_hat weights YAML ('' = share/cmsoccer/config/motion_weights.yaml)
    weights_file: ""
    # s without /ball/state before the team falls back to formation [0.05, 60.0]
    ball_timeout: 0.5
    # horizon of the intercept search over the ball's prediction, s [0.1, 10.0]
    horizon: 2.0
    # robots besides the active one that also go for the ball (beyond the paper) [0, 3]
    pressers: 3
    # within this distance of our goal centre the ball is pushed straight away from our goal, m (0 = off) [0.0, 3.0]
    clear_radius: 0.5
    # depth of our defense area, m: a ball in it is the goalie's, field players keep out (0 = off) [0.0, 1.0]
    area_depth: 0.25
    # half width of our defense area, m [0.0, 0.76]
    area_half_width: 0.45
    # the goalie goes where the predicted ball path crosses its line
    goalie_predict: true
    # aim and value each attacker's shot from where it meets the moving ball, not from the ball now (beyond the paper)
    shoot_at_meeting: false
    # each attacker's shot takes the aim (any open goal section, or a post of a blocked goal) with the highest Pr_shoot / T_hat, not only the widest section's (beyond the paper)
    shoot_sections: true
    # each presser pushes along its own shot's theta* (with shoot_sections, the aim of highest Pr_shoot / T_hat for that robot), not the widest section's (beyond the paper)
    pressers_own_aim: true
    # a trajectory target is sent as the fewest poses that linear interpolation reproduces within this, m and rad (0 = one pose per frame) [0.0, 0.05]
    target_tolerance: 0.001
    # wall s a camera frame waits for the opponents' frame and the ball filter's answer to it (0 = plan at once on what has arrived; ./launch.sh --clock lockstep: 0.75, so that a seeded match repeats) [0.0, 5.0]
    sync_wait: 0.0
    # Pr_shoot with a wide-open goal close by [0.0, 1.0]
    shoot_max: 0.95
    # open goal angle (rad) at which Pr_shoot reaches 63 % of shoot_max [0.001, 3.2]
    shoot_width_ref: 0.15
    # distance to goal (m) below which distance does not lower Pr_shoot [0.0, 5.0]
    shoot_dist_free: 0.5
    # decay length (m) of Pr_shoot with distance beyond shoot_dist_free [0.001, 50.0]
    shoot_dist_scale: 1.5
    # Pr_shoot's angle factor for a fully blocked goal (a pushed ball is deflected) [0.0, 1.0]
    shoot_blocked: 0.3
    # Pr_pass of a short, clear, quickly received pass [0.0, 1.0]
    pass_max: 0.95
    # how much an opponent on the pass line lowers Pr_pass [0.0, 1.0]
    pass_block: 0.95
    # width scale (m) of an opponent's influence beside the pass line [0.001, 5.0]
    pass_lane_width: 0.15
    # pass length (m) below which length does not lower Pr_pass [0.0, 5.0]
    pass_dist_free: 0.5
    # decay length (m) of Pr_pass with pass length [0.001, 50.0]
    pass_dist_scale: 2.0
    # decay time (s) of Pr_pass with the receiver's time to its spot [0.001, 60.0]
    pass_time_scale: 3.0
    # decay length (m) of Pr_pass with how much farther from their goal the receiver is than the ball (0 = no penalty) [0.0, 50.0]
    pass_back_scale: 0.3
    # radius of an opponent when it blocks a shot or pass, m [0.0, 0.5]
    opponent_radius: 0.06
