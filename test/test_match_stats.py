"""Match statistics from synthetic truth."""
from __future__ import annotations

import numpy as np
import pytest

from cmsoccer_sim.match_stats import match_stats, touches

FAR = np.array([[10.0, 10.0]] * 5)


def scene(n=90):
    t = np.arange(n) / 30
    ball = np.zeros((n, 2))
    yellow = np.tile(FAR, (n, 1, 1))
    blue = np.tile(FAR, (n, 1, 1))
    return t, ball, yellow, blue


def test_pass_completed_then_shot():
    t, ball, yellow, blue = scene()
    ball[:, 0] = np.linspace(-0.5, 1.5, len(t))       # ball rolls along x at ~0.67 m/s
    yellow[0:3, 1] = [-0.57, 0.0]                      # robot 1 touches at the start
    yellow[40:45, 2] = [ball[42, 0] + 0.07, 0.0]       # robot 2 receives, the ball goes on to the goal
    st = match_stats(t, ball, {"yellow": yellow, "blue": blue})
    assert st.passes["yellow"] == 1 and st.passes_completed["yellow"] == 1
    assert st.shots["yellow"] >= 1
    assert st.touches == {"yellow": 2, "blue": 0}
    assert abs(st.possession["yellow"] - (t[-1] - t[0]) / st.duration) < 0.05


def test_lost_pass_and_possession_split():
    t, ball, yellow, blue = scene()
    yellow[0:2, 0] = [0.07, 0.0]
    blue[45:47, 3] = [0.07, 0.0]
    st = match_stats(t, ball, {"yellow": yellow, "blue": blue})
    assert st.passes["yellow"] == 1 and st.passes_completed["yellow"] == 0
    assert 0.45 < st.possession["yellow"] < 0.55 and 0.45 < st.possession["blue"] < 0.55
    assert len(touches(t, ball, {"yellow": yellow, "blue": blue})) == 2


def test_at_rest_from_finds_the_first_stop():
    from cmsoccer_sim.match_stats import at_rest_from
    ms = 1_000_000
    truth = []
    for k in range(30):                      # robot 0 moves 1 cm a frame until k = 10, then stops
        x = 0.01 * min(k, 10)
        truth.append((k * 33 * ms, np.array([[x, 0.0, 0.0], [0.0, 0.0, 0.0]])))
    assert at_rest_from(truth, 0, 0, 29 * 33 * ms) == 10 * 33 * ms
    assert at_rest_from(truth, 1, 0, 29 * 33 * ms) == 0
    assert at_rest_from(truth, 0, 0, 5 * 33 * ms) is None      # still moving in the asked range
    assert at_rest_from(truth[:12], 0, 0, 29 * 33 * ms) is None   # the truth ends before the window


def test_decision_outcomes_judge_only_the_active_robots_releases():
    from cmsoccer_sim.match_stats import Decision, Touch, decision_outcomes
    ts = [Touch(1.0, "yellow", 1), Touch(1.5, "yellow", 1),   # robot 1 dribbles, then releases at 1.5
          Touch(2.0, "yellow", 2),                            # robot 2 receives, and releases (a shot)
          Touch(4.0, "yellow", 3),                            # robot 3 was not the active robot: left out
          Touch(5.0, "yellow", 4), Touch(5.5, "blue", 0),     # robot 4's pass is lost
          Touch(7.0, "yellow", 1)]                            # robot 1's pass reaches nobody
    decisions = [Decision(0.9, 1, "pass", 2, 0.7), Decision(1.9, 2, "shoot", None, 0.4),
                 Decision(3.9, 1, "shoot", None, 0.3), Decision(4.9, 4, "pass", 1, 0.6),
                 Decision(6.9, 1, "pass", 4, 0.5)]
    out = decision_outcomes(ts, decisions, "yellow", goal_times=[2.8])
    assert [(d.attacker, d.action, r) for d, r in out] == [
        (1, "pass", "received"), (2, "shoot", "scored"), (4, "pass", "lost"), (1, "pass", "none")]
    # the opponent's goalie touching the shot on its way in does not take the goal away ...
    out = decision_outcomes([Touch(2.0, "yellow", 2), Touch(2.5, "blue", 0)],
                            [Decision(1.9, 2, "shoot", None, 0.4)], "yellow", goal_times=[2.8])
    assert [r for _, r in out] == ["scored"]
    # ... a team-mate's touch before the goal does (the goal is that touch's), and so does a goal too late
    out = decision_outcomes([Touch(2.0, "yellow", 2), Touch(2.5, "yellow", 3)],
                            [Decision(1.9, 2, "shoot", None, 0.4)], "yellow", goal_times=[2.8])
    assert [r for _, r in out] == ["missed"]       # (robot 3 was not the active robot)
    out = decision_outcomes([Touch(2.0, "yellow", 2)], [Decision(1.9, 2, "shoot", None, 0.4)], "yellow",
                            goal_times=[7.5], shot_horizon=5.0)
    assert [r for _, r in out] == ["missed"]


def test_calibration_bins_predicted_against_observed():
    from cmsoccer_sim.match_stats import calibration
    rows = calibration([(0.1, False), (0.15, True), (0.9, True), (1.0, True)], edges=(0.0, 0.5, 1.0))
    assert rows[0][:3] == (0.0, 0.5, 2) and abs(rows[0][3] - 0.125) < 1e-12 and rows[0][4] == 0.5
    assert rows[1][2] == 2 and rows[1][4] == 1.0       # 1.0 falls in the last bin
    empty = calibration([], edges=(0.0, 1.0))
    assert empty[0][2] == 0 and np.isnan(empty[0][3])


def test_decision_outcomes_with_release_names_the_release_touch():
    from cmsoccer_sim.match_stats import Decision, Touch, decision_outcomes
    ts = [Touch(1.0, "yellow", 1), Touch(1.5, "yellow", 1), Touch(2.0, "yellow", 2)]
    out = decision_outcomes(ts, [Decision(0.9, 1, "pass", 2, 0.7)], "yellow", goal_times=[], with_release=True)
    assert [(d.attacker, r, i) for d, r, i in out] == [(1, "received", 1)]   # the last of robot 1's touches


def test_flight_measures_the_ball_from_leaving_the_robot_to_the_next_touch():
    import math
    from cmsoccer_sim.match_stats import Touch, flight
    t = np.arange(8) * 0.5
    ball = np.array([[0.0, 0.0]] * 3 + [[0.3, 0.4], [0.6, 0.8], [0.6, 0.8], [0.6, 0.8], [0.6, 0.8]])
    far = np.full((8, 5, 2), 5.0)
    yellow, blue = far.copy(), far.copy()
    yellow[1:3, 1] = [-0.08, 0.0]            # robot 1 in contact at frames 1 and 2; the ball leaves at 3 ...
    blue[4:, 0] = [0.66, 0.8]                # ... and blue 0 touches it at frame 4
    robots = {"yellow": yellow, "blue": blue}
    ts = [Touch(0.5, "yellow", 1), Touch(2.0, "blue", 0)]
    after, travel, heading = flight(t, ball, robots, ts, 0)
    assert after == pytest.approx(0.5) and travel == pytest.approx(0.5)      # frame 3 to frame 4
    assert heading == pytest.approx(math.atan2(0.4, 0.3))
    # the next touch began while the robot still had the ball: blocked at the foot
    assert flight(t, ball, robots, [Touch(0.5, "yellow", 1), Touch(1.0, "blue", 0)], 0)[:2] == (0.0, 0.0)
    # the ball placed (kickoff, unstick) before the next touch: no next touch, travel up to the frame
    # before the placing; a placing after the touch changes nothing
    after, travel, _ = flight(t, ball, robots, ts, 0, cuts=[1.75])
    assert after == math.inf and travel == pytest.approx(0.0)             # frame 3 to 3
    assert flight(t, ball, robots, ts, 0, cuts=[3.0])[:2] == pytest.approx((0.5, 0.5))
    # no next touch within the horizon: inf, and the travel up to the horizon
    after, travel, _ = flight(t, ball, robots, ts, 0, horizon=1.4)
    assert after == math.inf and travel == pytest.approx(0.5)             # frame 3 to frame 4 (1.9 s)
    # a ball that did not move has no direction
    assert math.isnan(flight(t, np.zeros((8, 2)), {"yellow": far, "blue": far}, ts, 0)[2])


def test_next_goal_counts_only_a_goal_that_comes_before_the_other_teams():
    from cmsoccer_sim.match_stats import next_goal
    assert next_goal(10.0, [12.5, 40.0], [30.0]) == pytest.approx(2.5)
    assert next_goal(10.0, [12.5], [11.0]) == float("inf")      # they scored first
    assert next_goal(10.0, [10.0, 5.0], []) == float("inf")     # only goals after t count
    assert next_goal(13.0, [12.5, 40.0], [30.0]) == float("inf")
    assert next_goal(31.0, [12.5, 40.0], [30.0]) == pytest.approx(9.0)
