"""Tests of cmsoccer_control.team_play (paper section 4: shooting, passing, action selection)."""
import math

import numpy as np
import pytest

from cmsoccer_control.team_play import (
    Candidate,
    HysteresisSelector,
    ProbabilityParams,
    ShotAim,
    action_values,
    best_aim,
    enumerate_candidates,
    lane_gaps,
    pass_back,
    pass_direction,
    pr_pass,
    pr_shoot,
    pr_shoot_from,
    select_action,
    select_with_hysteresis,
    shoot_direction,
    shot_aims,
)
from cmsoccer_msgs_py.field import BALL_RADIUS, HALF_LENGTH, ROBOT_RADIUS, goal_attacked_by, wrap_angle

YELLOW_GOAL = goal_attacked_by("yellow")  # at +x
BLUE_GOAL = goal_attacked_by("blue")      # at -x
R = ROBOT_RADIUS + BALL_RADIUS            # blocking radius seen from the ball centre


def post_angles(ball, goal):
    """Field-frame angles of the two posts (valid for the +x goal, no wrap)."""
    return tuple(sorted(math.atan2(y - ball[1], goal.x - ball[0]) for y in (goal.y_low, goal.y_high)))


def blocker(ball, opp):
    b = math.atan2(opp[1] - ball[1], opp[0] - ball[0])
    h = math.asin(R / math.hypot(opp[0] - ball[0], opp[1] - ball[1]))
    return b - h, b + h


def analytic_sections(ball, goal, opps):
    """Open sections for the +x goal with non-overlapping blockers inside the mouth."""
    lo, hi = post_angles(ball, goal)
    edges = [lo]
    for a, b in sorted(blocker(ball, o) for o in opps):
        assert lo < a < b < hi, "test geometry: blocker must lie inside the mouth"
        edges += [a, b]
    edges.append(hi)
    return [(edges[i], edges[i + 1]) for i in range(0, len(edges), 2)]


def mirror(p):
    return (-p[0], p[1])


def angle_close(a, b, tol=1e-12):
    return abs(wrap_angle(a - b)) < tol


# ---------------------------------------------------------------- Table 1

def table1():
    return [
        Candidate(attacker=1, action="shoot", receiver=None, pr_pass=None, pr_shoot=0.6, t_hat=2.0),
        Candidate(attacker=1, action="pass", receiver=2, pr_pass=0.6, pr_shoot=0.9, t_hat=1.0),
        Candidate(attacker=2, action="shoot", receiver=None, pr_pass=None, pr_shoot=0.8, t_hat=1.5),
        Candidate(attacker=2, action="pass", receiver=1, pr_pass=0.5, pr_shoot=0.4, t_hat=0.8),
    ]


def test_table1_exact():
    cands = table1()
    assert [round(v, 2) for v in action_values(cands)] == [0.30, 0.54, 0.53, 0.25]
    index, value = select_action(cands)
    assert index == 1 and round(value, 2) == 0.54
    chosen = cands[index]
    assert (chosen.attacker, chosen.action, chosen.receiver) == (1, "pass", 2)


def test_values_edge_cases():
    c = Candidate(attacker=1, action="shoot", receiver=None, pr_pass=None, pr_shoot=0.5, t_hat=1.0)
    bad = [Candidate(1, "shoot", None, None, 0.5, t) for t in (0.0, -1.0, math.nan, math.inf)]
    assert action_values(bad) == [0.0] * 4
    assert select_action([]) == (None, 0.0)
    assert select_action([c, c]) == (0, 0.5)          # tie -> lowest index
    assert select_action(bad + [c]) == (4, 0.5)
    with pytest.raises(ValueError):
        Candidate(1, "dribble", None, None, 0.5, 1.0)
    with pytest.raises(ValueError):
        Candidate(1, "pass", None, 0.5, 0.5, 1.0)
    with pytest.raises(ValueError):
        Candidate(1, "shoot", 2, None, 0.5, 1.0)


# ---------------------------------------------------------------- shooting

def test_shoot_no_opponents_on_axis():
    ball = (0.37, 0.0)
    aim = shoot_direction(ball, YELLOW_GOAL, [])
    half = math.atan(0.25 / (HALF_LENGTH - 0.37))
    assert not aim.blocked
    assert aim.theta_star == pytest.approx(0.0, abs=1e-12)           # goal centre direction
    assert aim.width == pytest.approx(2.0 * half, abs=1e-12)
    assert isinstance(aim, ShotAim)


def test_shoot_no_opponents_off_axis_bisects_posts():
    ball = (0.3, 0.4)
    lo, hi = post_angles(ball, YELLOW_GOAL)
    aim = shoot_direction(ball, YELLOW_GOAL, np.zeros((0, 2)))
    assert aim.width == pytest.approx(hi - lo, abs=1e-12)
    assert aim.theta_star == pytest.approx(0.5 * (lo + hi), abs=1e-12)


def test_shoot_one_opponent_in_middle_two_equal_halves():
    ball, opp = (0.5, 0.0), (1.0, 0.0)
    p = math.atan(0.25 / (HALF_LENGTH - 0.5))
    h = math.asin(R / 0.5)
    aim = shoot_direction(ball, YELLOW_GOAL, [opp])
    assert not aim.blocked
    assert aim.width == pytest.approx(p - h, abs=1e-12)
    assert abs(aim.theta_star) == pytest.approx(0.5 * (p + h), abs=1e-12)
    assert len(aim.sections) == 2


def test_shoot_one_opponent_off_centre_picks_larger_side():
    ball, opp = (0.5, 0.0), (1.0, 0.05)
    (a0, a1), (b0, b1) = analytic_sections(ball, YELLOW_GOAL, [opp])
    assert a1 - a0 > b1 - b0  # the side away from the opponent is larger
    aim = shoot_direction(ball, YELLOW_GOAL, [opp])
    assert aim.width == pytest.approx(a1 - a0, abs=1e-12)
    assert aim.theta_star == pytest.approx(0.5 * (a0 + a1), abs=1e-12)
    assert aim.theta_star < 0.0


def test_shoot_two_opponents_fig6():
    # Goalie near the top post, a defender low: the widest gap is between them.
    ball, opps = (0.3, 0.0), [(1.30, 0.12), (1.25, -0.10)]
    secs = analytic_sections(ball, YELLOW_GOAL, opps)
    assert len(secs) == 3
    widths = [b - a for a, b in secs]
    k = int(np.argmax(widths))
    assert k == 1  # the middle section, as in Fig. 6
    aim = shoot_direction(ball, YELLOW_GOAL, np.array(opps))
    assert not aim.blocked
    assert aim.width == pytest.approx(widths[k], abs=1e-12)
    assert aim.theta_star == pytest.approx(0.5 * sum(secs[k]), abs=1e-12)
    assert len(aim.sections) == 3


def test_shoot_fully_blocked_wall():
    ball = (0.8, 0.1)
    wall = [(1.0, y) for y in np.arange(-0.4, 0.41, 0.1)]
    aim = shoot_direction(ball, YELLOW_GOAL, wall)
    assert aim.blocked and aim.width == 0.0
    assert aim.theta_star == pytest.approx(math.atan2(-0.1, HALF_LENGTH - 0.8), abs=1e-12)
    assert pr_shoot(ball, YELLOW_GOAL, wall, ProbabilityParams(shoot_blocked=0.0)) == 0.0
    # by default a blocked goal keeps shoot_blocked of the angle factor: below any open shot
    blocked = pr_shoot(ball, YELLOW_GOAL, wall)
    assert 0.0 < blocked < pr_shoot(ball, YELLOW_GOAL, [])
    p = ProbabilityParams()
    assert blocked == pytest.approx(p.shoot_max * p.shoot_blocked * math.exp(
        -(math.dist(ball, YELLOW_GOAL.centre) - p.shoot_dist_free) / p.shoot_dist_scale))


def test_shoot_ball_touching_opponent_in_front_is_blocked():
    ball = (0.5, 0.0)
    aim = shoot_direction(ball, YELLOW_GOAL, [(0.5 + 0.5 * R, 0.0)])  # ball inside the disc
    assert aim.blocked


def test_shoot_opponents_behind_ball_or_goal_line_ignored():
    ball = (0.5, 0.1)
    free = shoot_direction(ball, YELLOW_GOAL, [])
    ignored = [(0.2, 0.1), (-0.5, 0.0), (0.5 - R - 0.01, 0.1), (HALF_LENGTH + R + 0.01, 0.0)]
    aim = shoot_direction(ball, YELLOW_GOAL, ignored)
    assert aim.theta_star == pytest.approx(free.theta_star, abs=1e-15)
    assert aim.width == pytest.approx(free.width, abs=1e-15)


def test_shoot_ball_behind_goal_line():
    aim = shoot_direction((HALF_LENGTH + 0.05, 0.0), YELLOW_GOAL, [])
    assert aim.blocked and aim.width == 0.0 and aim.theta_star == 0.0
    aim = shoot_direction((-HALF_LENGTH - 0.05, 0.0), BLUE_GOAL, [])
    assert aim.blocked and aim.theta_star == pytest.approx(math.pi)


@pytest.mark.parametrize("ball,opps", [
    ((0.37, 0.0), []),
    ((0.3, 0.4), []),
    ((0.5, 0.0), [(1.0, 0.05)]),
    ((0.3, 0.0), [(1.30, 0.12), (1.25, -0.10)]),
    ((0.8, 0.1), [(1.0, y) for y in np.arange(-0.4, 0.41, 0.1)]),
    ((0.5, 0.1), [(0.2, 0.1), (1.0, -0.1)]),
    ((1.2, 0.2), [(1.3, 0.0)]),  # close and steep: angles near +-pi when mirrored
])
def test_shoot_mirrored_for_blue(ball, opps):
    y = shoot_direction(ball, YELLOW_GOAL, opps)
    b = shoot_direction(mirror(ball), BLUE_GOAL, [mirror(o) for o in opps])
    assert b.blocked == y.blocked
    assert b.width == pytest.approx(y.width, abs=1e-12)
    assert angle_close(b.theta_star, math.pi - y.theta_star, 1e-12)
    assert pr_shoot(mirror(ball), BLUE_GOAL, [mirror(o) for o in opps]) == pytest.approx(
        pr_shoot(ball, YELLOW_GOAL, opps), abs=1e-12)


def test_shoot_blue_goal_interval_straddles_pi():
    # Ball on the axis in front of the blue-attacked goal: aim is exactly pi,
    # one post at +(pi - a), the other at -(pi - a) in wrapped angles.
    ball = (-0.8, 0.0)
    half = math.atan(0.25 / (HALF_LENGTH - 0.8))
    aim = shoot_direction(ball, BLUE_GOAL, [])
    assert angle_close(aim.theta_star, math.pi)
    assert aim.width == pytest.approx(2 * half, abs=1e-12)
    # goalie on the axis: two equal halves around pi
    aim = shoot_direction(ball, BLUE_GOAL, [(-1.3, 0.0)])
    h = math.asin(R / 0.5)
    assert aim.width == pytest.approx(half - h, abs=1e-12)
    assert abs(wrap_angle(aim.theta_star - math.pi)) == pytest.approx(0.5 * (half + h), abs=1e-12)


# ---------------------------------------------------------------- passing

def test_pass_lead_towards_attacked_goal():
    ball, rec, lead = (0.0, 0.0), (0.0, 0.5), 0.05
    gx, gy = YELLOW_GOAL.centre
    n = math.hypot(gx - rec[0], gy - rec[1])
    px, py = rec[0] + lead * (gx - rec[0]) / n, rec[1] + lead * (gy - rec[1]) / n
    th = pass_direction(ball, rec, lead=lead, goal=YELLOW_GOAL)
    assert th == pytest.approx(math.atan2(py, px), abs=1e-12)
    to_receiver = math.pi / 2
    assert 0.0 < to_receiver - th < 0.1   # a small angle towards +x
    # blue: the lead is towards -x, mirrored
    th_b = pass_direction(mirror(ball), mirror(rec), lead=lead, goal=BLUE_GOAL)
    assert angle_close(th_b, math.pi - th)
    assert th_b > to_receiver


def test_pass_lead_heading_and_none():
    ball, rec = (0.0, 0.0), (0.5, 0.0)
    assert pass_direction(ball, rec) == 0.0                       # no lead
    th = pass_direction(ball, rec, lead=0.05, receiver_heading=math.pi / 2)
    assert th == pytest.approx(math.atan2(0.05, 0.5), abs=1e-12)
    assert pass_direction(ball, (0.5, 0.0, 1.0)) == 0.0           # pose phi not used implicitly


# ---------------------------------------------------------------- probabilities

def test_pr_shoot_range_and_monotone():
    ball = (0.5, 0.0)
    prs = [pr_shoot(ball, YELLOW_GOAL, o) for o in ([], [(1.0, 0.12)], [(1.0, 0.05)], [(1.0, 0.0)])]
    widths = [shoot_direction(ball, YELLOW_GOAL, o).width for o in ([], [(1.0, 0.12)], [(1.0, 0.05)], [(1.0, 0.0)])]
    assert widths == sorted(widths, reverse=True)
    assert prs == sorted(prs, reverse=True) and len(set(prs)) == 4
    assert all(0.0 <= p <= 1.0 for p in prs)
    # nearer the goal (wider angle, less distance) -> higher
    far = [pr_shoot((x, 0.0), YELLOW_GOAL, []) for x in (1.0, 0.5, 0.0, -0.5, -1.0)]
    assert far == sorted(far, reverse=True)
    assert 0.0 < far[-1] < far[0] <= ProbabilityParams().shoot_max


def test_pr_pass_range_and_monotone():
    ball, rec, t = (0.0, 0.0), (1.0, 0.0), 0.5
    free = pr_pass(ball, rec, [], t)
    on_line = pr_pass(ball, rec, [(0.5, 0.0)], t)
    near = pr_pass(ball, rec, [(0.5, 0.15)], t)
    off = pr_pass(ball, rec, [(0.5, 0.5)], t)
    ignored = pr_pass(ball, rec, [(-0.2, 0.0), (1.2, 0.0)], t)  # behind ball, beyond receiver
    assert 0.0 <= on_line < near < off < free <= 1.0
    assert ignored == free
    assert pr_pass(ball, (2.0, 0.0), [], t) < free                   # longer pass
    assert pr_pass(ball, rec, [], 2.0) < free                        # slower receiver
    assert pr_pass(ball, rec, [], math.inf) == 0.0
    assert pr_pass(ball, rec, [], math.nan) == 0.0


def test_probability_params_from_dict():
    p = ProbabilityParams.from_dict({"shoot_width_ref": 0.2, "pass_time_scale": 2})
    assert p.shoot_width_ref == 0.2 and p.pass_time_scale == 2.0
    assert p.shoot_max == ProbabilityParams().shoot_max
    assert ProbabilityParams.from_dict({}) == ProbabilityParams()
    with pytest.raises(ValueError, match="shoot_widht_ref"):
        ProbabilityParams.from_dict({"shoot_widht_ref": 0.2})
    with pytest.raises(ValueError):
        ProbabilityParams.from_dict({"shoot_max": 1.5})
    with pytest.raises(ValueError):
        ProbabilityParams.from_dict({"pass_lane_width": "wide"})


# ---------------------------------------------------------------- every aim of a shot (beyond the paper)

def test_shot_aims_open_goal_every_section_widest_first():
    ball, opp = (0.5, 0.0), (1.0, 0.05)
    aim = shoot_direction(ball, YELLOW_GOAL, [opp])
    (a0, a1), (b0, b1) = analytic_sections(ball, YELLOW_GOAL, [opp])
    aims = shot_aims(ball, YELLOW_GOAL, aim)
    assert aims[0] == (aim.theta_star, aim.width)
    assert len(aims) == 2
    assert aims[1][0] == pytest.approx(0.5 * (b0 + b1), abs=1e-12) and aims[1][1] == pytest.approx(b1 - b0)
    # no opponent: the one section is theta* itself
    assert shot_aims(ball, YELLOW_GOAL, shoot_direction(ball, YELLOW_GOAL, [])) == [
        (shoot_direction(ball, YELLOW_GOAL, []).theta_star, shoot_direction(ball, YELLOW_GOAL, []).width)]


@pytest.mark.parametrize("goal", [YELLOW_GOAL, BLUE_GOAL])
def test_shot_aims_blocked_goal_centre_and_inside_both_posts(goal):
    s = 1.0 if goal is YELLOW_GOAL else -1.0
    ball = (s * 0.8, 0.1)
    wall = [(s * 1.0, y) for y in np.arange(-0.4, 0.41, 0.1)]
    aim = shoot_direction(ball, goal, wall)
    aims = shot_aims(ball, goal, aim, post_margin=0.02)
    assert aim.blocked and len(aims) == 3 and all(w == 0.0 for _, w in aims)
    assert aims[0][0] == aim.theta_star
    # each other aim crosses the goal line 0.02 m inside a post
    for th, _ in aims[1:]:
        y = ball[1] + (goal.x - ball[0]) * math.tan(th)
        assert min(abs(y - goal.y_low), abs(y - goal.y_high)) == pytest.approx(0.02, abs=1e-9)
    # a ball on or behind the goal line has only its own aim
    behind = (goal.x + s * 0.01, 0.0)
    assert shot_aims(behind, goal, shoot_direction(behind, goal, wall)) == [
        (shoot_direction(behind, goal, wall).theta_star, 0.0)]


def test_best_aim_keeps_theta_star_unless_clearly_better():
    assert best_aim([1.0]) == 0
    assert best_aim([1.0, 1.09, 1.05]) == 0            # within the 10 % margin
    assert best_aim([1.0, 1.2, 1.3]) == 2              # the best of those beyond it
    assert best_aim([1.0, 1.3, 1.3]) == 1              # ties to the lower index
    assert best_aim([1.0, 1.05], margin=0.0) == 1
    assert best_aim([0.0, 0.1]) == 1 and best_aim([math.nan, 0.1]) == 1 and best_aim([1.0, math.inf]) == 0


def test_enumerate_sections_lets_a_robot_shoot_the_near_section():
    """Robot 2 stands on the narrow side of the opponent: with sections its shot takes that
    section's bisector when reaching the ball for it is more than 10 % worth its lower Pr_shoot."""
    ball, opps = (0.5, 0.0), [(1.0, 0.02)]
    attackers = {1: (0.2, -0.3, 0.0), 2: (0.2, 0.3, 0.0)}
    aim = shoot_direction(ball, YELLOW_GOAL, opps)
    aims = shot_aims(ball, YELLOW_GOAL, aim)
    side = {1: -1.0, 2: 1.0}

    def t_hat(a, point, theta):     # 1 s, and 1 s more for a shot aimed to the robot's far side
        return 1.0 + (1.0 if side[a] * theta < 0.0 else 0.0)
    plain = enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, t_hat, ProbabilityParams())
    cands = enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, t_hat, ProbabilityParams(), sections=True)
    shot = {c.attacker: c for c in cands if c.action == "shoot"}
    assert aim.theta_star < 0.0 < aims[1][0]
    assert shot[1] == next(c for c in plain if c.action == "shoot" and c.attacker == 1)
    d = math.dist(ball, YELLOW_GOAL.centre)
    assert shot[2].theta_star == aims[1][0] and shot[2].t_hat == 1.0
    assert shot[2].pr_shoot == pytest.approx(pr_shoot_from(aims[1][1], d))
    assert shot[2].pr_shoot < shot[1].pr_shoot
    # a narrower near section is not worth it: 0.05 m off centre it is 0.28 against 0.62 / 2
    far = [(1.0, 0.05)]
    shot = {c.attacker: c for c in enumerate_candidates(attackers, ball, YELLOW_GOAL, far, t_hat,
                                                        ProbabilityParams(), sections=True) if c.action == "shoot"}
    assert shot[2].theta_star == shoot_direction(ball, YELLOW_GOAL, far).theta_star and shot[2].t_hat == 2.0
    assert [c for c in cands if c.action == "pass"] == [c for c in plain if c.action == "pass"]
    # an aim the robot cannot reach (no finite T_hat) is never taken; nor by a robot that cannot
    # reach the ball at all, whose shot stays the paper's with value 0
    def unreachable(a, point, theta):
        return t_hat(a, point, theta) if a == 1 or theta == aim.theta_star else math.inf
    shot = {c.attacker: c for c in enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, unreachable,
                                                        ProbabilityParams(), sections=True) if c.action == "shoot"}
    assert shot[2].theta_star == aim.theta_star and shot[2].t_hat == 2.0
    shot = {c.attacker: c for c in enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, lambda a, p, t: math.inf,
                                                        ProbabilityParams(), sections=True) if c.action == "shoot"}
    assert all(c.theta_star == aim.theta_star and c.t_hat == math.inf for c in shot.values())
    # with sections off the same call is the paper's
    assert enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, t_hat, ProbabilityParams(),
                                sections=False) == plain


# ---------------------------------------------------------------- enumeration

def fake_t_hat(poses):
    calls = []

    def t_hat(aid, point, theta):
        calls.append((aid, tuple(point), theta))
        x, y = poses[aid][:2]
        return 0.5 + math.hypot(point[0] - x, point[1] - y)  # 1 m/s plus a turn
    return t_hat, calls


@pytest.mark.parametrize("n", [2, 5])
def test_enumerate_candidates_n_squared(n):
    attackers = {i + 1: (-0.5 + 0.3 * i, 0.4 * math.sin(i), 0.0) for i in range(n)}
    ball, opps = (0.2, 0.0), [(1.2, 0.0), (0.6, 0.3)]
    t_hat, calls = fake_t_hat(attackers)
    cands = enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, t_hat, ProbabilityParams())
    assert len(cands) == n * n
    assert sum(c.action == "shoot" for c in cands) == n
    assert sum(c.action == "pass" for c in cands) == n * (n - 1)
    assert len({c.key for c in cands}) == n * n
    assert [c.attacker for c in cands] == sorted(c.attacker for c in cands)
    for c in cands:
        assert 0.0 <= c.pr_shoot <= 1.0 and c.t_hat > 0.0 and math.isfinite(c.theta_star)
        if c.action == "pass":
            assert 0.0 <= c.pr_pass <= 1.0 and c.receiver != c.attacker
            assert c.pr_shoot == pytest.approx(pr_shoot(attackers[c.receiver][:2], YELLOW_GOAL, opps))
            assert c.theta_star == pytest.approx(pass_direction(ball, attackers[c.receiver], goal=YELLOW_GOAL))
        else:
            assert c.theta_star == pytest.approx(shoot_direction(ball, YELLOW_GOAL, opps).theta_star)
    # the attacker's time is taken at the ball with the candidate's direction
    for c in cands:
        assert c.t_hat == pytest.approx(0.5 + math.hypot(ball[0] - attackers[c.attacker][0],
                                                         ball[1] - attackers[c.attacker][1]))
    index, value = select_action(cands)
    assert index is not None and value > 0.0


def test_enumerate_shot_from_meeting_point():
    """With `meeting`, an attacker's shot is aimed and valued from where it meets the ball."""
    attackers = {1: (-0.5, 0.0, 0.0), 2: (0.3, -0.4, 0.0), 3: (0.5, 0.4, 0.0)}
    ball, opps = (0.0, 0.0), [(1.0, 0.15)]
    # attacker 1 has no meeting point; attacker 3's is behind the goal line (a ball going in)
    meet = {2: (0.9, -0.35), 3: (YELLOW_GOAL.x + 0.01, 0.0)}
    t_hat, calls = fake_t_hat(attackers)
    cands = enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, t_hat, ProbabilityParams(), meeting=meet)
    plain = enumerate_candidates(attackers, ball, YELLOW_GOAL, opps, t_hat, ProbabilityParams())
    shot = {c.attacker: c for c in cands if c.action == "shoot"}
    for a in (1, 3):  # both keep the ball's own shot
        assert shot[a] == next(c for c in plain if c.action == "shoot" and c.attacker == a)
    aim = shoot_direction(meet[2], YELLOW_GOAL, opps)
    assert aim.theta_star != pytest.approx(shot[1].theta_star, abs=0.05)
    assert shot[2].theta_star == pytest.approx(aim.theta_star)
    assert shot[2].pr_shoot == pytest.approx(pr_shoot(meet[2], YELLOW_GOAL, opps))
    assert shot[2].pr_shoot > shot[1].pr_shoot  # nearer the goal, out of the opponent's shadow
    # the time is still to the (moving) ball, taken with the new aim, and the passes do not change
    assert (2, ball, aim.theta_star) in calls
    assert shot[2].t_hat == pytest.approx(0.5 + math.hypot(0.3, 0.4))
    assert [c for c in cands if c.action == "pass"] == [c for c in plain if c.action == "pass"]


def test_enumerate_min_time_floor():
    attackers = {1: (0.2, 0.0, 0.0), 2: (0.5, 0.3, 0.0)}
    cands = enumerate_candidates(attackers, (0.2, 0.0), YELLOW_GOAL, [], lambda a, p, t: 0.0,
                                 ProbabilityParams())
    assert all(c.t_hat == pytest.approx(1.0 / 30.0) for c in cands)
    assert all(v > 0.0 for v in action_values(cands))


# ---------------------------------------------------------------- hysteresis

def two(v_a, v_b):
    return [Candidate(1, "shoot", None, None, v_a, 1.0), Candidate(2, "shoot", None, None, v_b, 1.0)]


def test_hysteresis_ignores_small_oscillation():
    sel = HysteresisSelector(margin=0.10)
    picked = []
    for k in range(60):
        eps = 0.02 if k % 2 else -0.02
        picked.append(sel.select(two(0.5 + eps, 0.5 - eps)))
    assert len(set(picked)) == 1 and sel.switches == 0
    # without hysteresis the same sequence flaps every frame
    plain = [select_action(two(0.5 + (0.02 if k % 2 else -0.02), 0.5 - (0.02 if k % 2 else -0.02)))[0]
             for k in range(60)]
    assert len(set(plain)) == 2


def test_hysteresis_switches_on_big_improvement_or_loss():
    key_a = (1, "shoot", None)
    idx, key, switched = select_with_hysteresis(two(0.5, 0.54), key_a, 0.10)
    assert (idx, key, switched) == (0, key_a, False)
    idx, key, switched = select_with_hysteresis(two(0.5, 0.8), key_a, 0.10)
    assert (idx, key, switched) == (1, (2, "shoot", None), True)
    # the current choice disappears -> best, counted as a switch
    only_b = [Candidate(2, "shoot", None, None, 0.1, 1.0)]
    assert select_with_hysteresis(only_b, key_a, 0.10) == (0, (2, "shoot", None), True)
    # first choice is not a switch; empty list drops the choice
    assert select_with_hysteresis(table1(), None, 0.10) == (1, (1, "pass", 2), False)
    assert select_with_hysteresis([], key_a, 0.10) == (None, None, False)
    # Table 1: the runner-up 2-shoot (0.53) stays active against 0.54
    assert select_with_hysteresis(table1(), (2, "shoot", None), 0.10) == (2, (2, "shoot", None), False)
    with pytest.raises(ValueError):
        select_with_hysteresis(table1(), None, -0.1)


def test_hysteresis_selector_counts_switches():
    sel = HysteresisSelector(margin=0.10)
    sel.select(two(0.5, 0.4))
    sel.select(two(0.5, 0.9))
    sel.select(two(0.95, 0.9))   # within margin: stays on 2
    sel.select(two(1.2, 0.9))
    assert sel.key == (1, "shoot", None) and sel.switches == 2


def test_simpler_selectors():
    from cmsoccer_control.team_play import select_always_shoot, select_pass_nearest
    cands = [Candidate(1, "shoot", None, None, 0.6, 2.0), Candidate(1, "pass", 2, 0.6, 0.9, 1.0),
             Candidate(1, "pass", 3, 0.6, 0.9, 1.0), Candidate(2, "shoot", None, None, 0.8, 1.5),
             Candidate(2, "pass", 1, 0.5, 0.4, 0.8), Candidate(3, "shoot", None, None, 0.1, 3.0)]
    assert select_always_shoot(cands) == 3                 # attacker 2 is at the ball soonest
    pos = {1: (0.0, 0.0), 2: (1.0, 0.0), 3: (0.2, 0.2)}
    assert select_pass_nearest(cands, pos) == 4            # 2 passes to 1, its only team-mate candidate
    assert select_always_shoot([]) is None


def test_lane_gaps_and_pass_back_are_pr_pass_geometry():
    ball, receiver = (0.0, 0.0), (1.0, 0.0)
    opponents = [(0.5, 0.3), (0.5, 0.02), (-0.2, 0.0), (1.3, 0.0)]   # beside, on, behind, beyond
    gaps = lane_gaps(ball, receiver, opponents, opponent_radius=0.06)
    assert gaps == pytest.approx([0.3 - 0.06 - BALL_RADIUS, 0.0])   # only the two between; on the line: 0
    assert lane_gaps(ball, ball, opponents, opponent_radius=0.06) == []
    goal = goal_attacked_by("yellow")   # yellow attacks +x
    assert pass_back(ball, receiver, goal) < 0 < pass_back(ball, (-1.0, 0.0), goal)
    assert pass_back(ball, (-1.0, 0.0), goal) == pytest.approx(1.0)
