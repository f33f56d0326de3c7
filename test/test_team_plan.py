"""The pure per-frame team planner (team_plan) and the roles it hands out (roles). numpy only."""
import math

import numpy as np
import pytest

from cmsoccer_control import roles, team_plan
from cmsoccer_control.motion import TimeWeights, intercept
from cmsoccer_control.team_play import (HysteresisSelector, ProbabilityParams, pr_pass, pr_shoot, shoot_direction,
                                        shot_aims)
from cmsoccer_msgs_py.field import GOAL_WIDTH, HALF_LENGTH, goal_attacked_by

W = TimeWeights(w_d=1.15, w_alpha=0.36, w_gamma=0.62)
POSES = {0: (-1.25, 0.0, math.pi / 2), 1: (-0.6, 0.3, 0.0), 2: (-0.6, -0.3, 0.0), 3: (-0.2, 0.2, 0.0),
         4: (-0.2, -0.2, 0.0)}


def still_path(x, y, n=61):
    return np.tile([x, y], (n, 1)).astype(float)


WIDEST_AIMS = dict(shoot_sections=False, pressers_own_aim=False)   # every shot and push at the widest section
WALL_BEFORE_GOAL = np.array([[1.3, y] for y in np.arange(-0.3, 0.31, 0.1)])  # opponents across the goal yellow attacks


def plan(path, params=team_plan.TeamParams(), opponents=np.zeros((0, 2)), poses=POSES, sel=None):
    return team_plan.plan_frame(poses, path, opponents, W, ProbabilityParams(), params,
                                sel or HysteresisSelector())


def test_shoot_at_meeting_values_each_shot_where_the_ball_is_met():
    """A ball rolling towards their goal: with shoot_at_meeting each attacker's shot is valued where
    its intercept meets the ball, so the shots differ; without it they all take the ball's Pr_shoot."""
    path = np.array([(0.0 + 0.6 * k / 30, 0.2 * k / 30) for k in range(61)])
    opps = np.array([[0.9, 0.1]])
    goal = goal_attacked_by("yellow")
    plain = plan(path, team_plan.TeamParams(**WIDEST_AIMS), opponents=opps)
    meet = plan(path, team_plan.TeamParams(shoot_at_meeting=True, **WIDEST_AIMS), opponents=opps)
    attackers = {i: q for i, q in POSES.items() if i != 0}
    points = team_plan.meeting_points(attackers, path, goal, opps, W, ProbabilityParams(), 2.0)
    # the expected points, by hand: intercept with the ball's shot, then with the shot from there
    th0 = shoot_direction(path[0], goal, opps).theta_star
    for i, pose in attackers.items():
        first = intercept(pose, np.column_stack([path, np.full(61, th0)]), W, team_plan.DT, 2.0)
        if not first.found:
            assert i not in points
            continue
        th1 = shoot_direction(first.target[:2], goal, opps).theta_star
        second = intercept(pose, np.column_stack([path, np.full(61, th1)]), W, team_plan.DT, 2.0)
        assert points[i] == pytest.approx(second.target[:2])
    assert points and set(points) != set(attackers)   # some meet the ball in time, some do not
    shots = {c.attacker: c for c in meet.candidates if c.action == "shoot"}
    plain_shots = {c.attacker: c for c in plain.candidates if c.action == "shoot"}
    assert len({c.pr_shoot for c in plain_shots.values()}) == 1
    for i in attackers:
        if i in points:
            assert shots[i].pr_shoot == pytest.approx(pr_shoot(points[i], goal, opps))
            assert shots[i].pr_shoot != pytest.approx(plain_shots[i].pr_shoot)
        else:
            assert shots[i] == plain_shots[i]
    assert [c for c in meet.candidates if c.action == "pass"] == [c for c in plain.candidates if c.action == "pass"]
    active = meet.candidates[meet.chosen].attacker
    assert meet.targets[active][0, 2] == pytest.approx(meet.candidates[meet.chosen].theta_star)


def test_every_robot_gets_one_target_and_the_active_one_the_ball_path():
    p = plan(still_path(0.0, 0.0), team_plan.TeamParams(pressers=0))
    assert set(p.targets) == set(POSES) and set(p.roles) == set(POSES)
    assert len(p.candidates) == 16                       # n^2 for the four attackers
    c = p.candidates[p.chosen]
    f = p.targets[c.attacker]
    assert isinstance(f, np.ndarray) and f.shape == (61, 3)
    assert np.allclose(f[:, 2], c.theta_star) and p.roles[c.attacker] == roles.ACTIVE
    assert p.roles[0] == roles.GOALIE
    for i, t in p.targets.items():                       # the others take up positions
        if i != c.attacker:
            assert not isinstance(t, np.ndarray) and len(t) == 3


def test_roles_go_to_the_nearest_robots():
    # the ball deep in our half, no pressers: of the three robots left after the active one, the
    # nearest to the defender's place gets it (not the lowest id)
    poses = dict(POSES)
    poses[4] = (0.5, 0.0, 0.0)                           # far: it will not be the defender
    poses[1] = (0.2, 0.5, 0.0)                           # the lowest id left, and far too
    p = plan(still_path(-0.55, -0.5), team_plan.TeamParams(selector="always_shoot", pressers=0), poses=poses)
    d = [i for i, r in p.roles.items() if r == roles.DEFENDER]
    assert len(d) == 1
    spot = roles.defender_target((-0.55, -0.5), "yellow")
    others = [i for i, r in p.roles.items() if r in (roles.DEFENDER, roles.SUPPORT)]
    assert min(others, key=lambda i: math.dist(poses[i][:2], spot[:2])) == d[0]
    assert len(others) == 3 and d[0] != min(others)      # by distance, not by id


def test_presser_also_goes_for_the_ball():
    p = plan(still_path(0.3, 0.0), team_plan.TeamParams(pressers=1))
    moving = [i for i, t in p.targets.items() if isinstance(t, np.ndarray)]
    assert len(moving) == 2
    assert sorted(p.roles[i] for i in moving) == [roles.ACTIVE, roles.PRESSER]


def test_clearing_direction_points_away_from_our_goal_near_it_only():
    assert team_plan.clearing_direction((0.0, 0.0), "yellow", 0.5) is None
    assert team_plan.clearing_direction((-1.0, 0.0), "yellow", 0.0) is None
    th = team_plan.clearing_direction((-HALF_LENGTH + 0.1, -0.3), "yellow", 0.5)
    assert th == pytest.approx(math.atan2(-0.3, 0.1))
    assert team_plan.clearing_direction((HALF_LENGTH - 0.3, 0.0), "blue", 0.5) == pytest.approx(math.pi)
    # the active robot's theta* in our corner is the clearing direction, not the shot at +x
    p = plan(still_path(-HALF_LENGTH + 0.32, -0.3), team_plan.TeamParams(clear_radius=0.5))
    f = p.targets[p.candidates[p.chosen].attacker]
    assert f[0, 2] == pytest.approx(math.atan2(-0.3, 0.32))


def test_in_our_defense_area_the_goalie_clears_and_the_others_keep_out():
    ball = (-HALF_LENGTH + 0.12, 0.1)
    prm = team_plan.TeamParams(area_depth=0.25, area_half_width=0.45)
    p = plan(still_path(*ball), prm)
    g = p.targets[0]
    assert isinstance(g, np.ndarray) and g[0, 2] == pytest.approx(math.atan2(0.1, 0.12))
    for i in range(1, 5):
        t = p.targets[i]
        assert not isinstance(t, np.ndarray)               # nobody else goes for the ball
        assert not roles.in_defense_area(t, "yellow", 0.25, 0.45)


def test_formation_without_a_ball():
    p = team_plan.formation(POSES, "yellow", 0)
    assert set(p.targets) == set(POSES) and p.candidates == [] and p.chosen is None


def test_goalie_follows_the_predicted_crossing():
    x_line = -HALF_LENGTH + 0.08
    path = np.column_stack([np.linspace(-0.5, -1.5, 30), np.linspace(0.0, 0.2, 30)])
    g = roles.goalie_target((-0.5, 0.0), "yellow", path)
    k = int(np.flatnonzero(path[:, 0] <= x_line)[0])
    assert g[0] == pytest.approx(x_line) and g[1] == pytest.approx(path[k, 1])
    assert roles.goalie_target((-0.5, 0.0), "yellow")[1] == 0.0          # no path: the ball's y
    far = np.column_stack([np.linspace(-0.5, -1.5, 30), np.linspace(0.0, 2.0, 30)])
    assert roles.goalie_target((-0.5, 0.0), "yellow", far)[1] < GOAL_WIDTH / 2   # clamped to the mouth


def test_pass_back_penalty():
    goal = goal_attacked_by("yellow")
    prm = ProbabilityParams(pass_back_scale=0.3)
    off = ProbabilityParams(pass_back_scale=0.0)
    ahead = pr_pass((0.0, 0.0), (0.5, 0.3), [], 1.0, prm, goal)
    behind = pr_pass((0.0, 0.0), (-0.5, 0.3), [], 1.0, prm, goal)
    assert behind == pytest.approx(pr_pass((0.0, 0.0), (-0.5, 0.3), [], 1.0, prm) * math.exp(
        -(math.dist(goal.centre, (-0.5, 0.3)) - math.dist(goal.centre, (0.0, 0.0))) / 0.3))
    assert ahead == pytest.approx(pr_pass((0.0, 0.0), (0.5, 0.3), [], 1.0, prm))   # no penalty forward
    assert pr_pass((0.0, 0.0), (-0.5, 0.3), [], 1.0, off, goal) == pytest.approx(
        pr_pass((0.0, 0.0), (-0.5, 0.3), [], 1.0, off))                  # scale 0: off


def test_shoot_sections_aims_the_active_robot_at_the_near_post_of_a_blocked_goal():
    """The goal walled off, the ball off to one side: with shoot_sections an attacker's shot takes
    the near post, the aim it reaches the ball soonest for, and the active robot's f(t) carries it."""
    path = still_path(0.9, 0.3)
    wall = WALL_BEFORE_GOAL
    goal = goal_attacked_by("yellow")
    aim = shoot_direction(path[0], goal, wall)
    assert aim.blocked
    plain = plan(path, team_plan.TeamParams(**WIDEST_AIMS), opponents=wall)
    near = plan(path, team_plan.TeamParams(shoot_sections=True, pressers_own_aim=False), opponents=wall)
    aims = [th for th, _ in shot_aims(path[0], goal, aim)]
    shots, plain_shots = ([c for c in p.candidates if c.action == "shoot"] for p in (near, plain))
    assert all(c.theta_star == aim.theta_star for c in plain_shots)
    assert all(c.theta_star in aims for c in shots)
    moved = [c for c, p in zip(shots, plain_shots) if c.theta_star != p.theta_star]
    assert moved and all(c.t_hat < p.t_hat / 1.1 for c, p in zip(shots, plain_shots) if c in moved)
    chosen = near.candidates[near.chosen]
    assert chosen.action == "shoot" and chosen in moved
    assert near.targets[chosen.attacker][0, 2] == pytest.approx(chosen.theta_star)
    assert plain.targets[chosen.attacker][0, 2] == pytest.approx(aim.theta_star)


def test_pressers_own_aim_has_each_presser_push_along_its_own_shot():
    """The blocked goal of the test above: with shoot_sections alone the pressers push along the
    ball's aim; with pressers_own_aim each pushes along its own shot candidate's theta*, and in
    this scene that is another aim for at least one of them."""
    path = still_path(0.9, 0.3)
    wall = WALL_BEFORE_GOAL
    aim = shoot_direction(path[0], goal_attacked_by("yellow"), wall)
    base = plan(path, team_plan.TeamParams(shoot_sections=True, pressers_own_aim=False), opponents=wall)
    own = plan(path, team_plan.TeamParams(shoot_sections=True, pressers_own_aim=True), opponents=wall)
    assert own.roles == base.roles and own.chosen == base.chosen
    pressers = [i for i, r in own.roles.items() if r == roles.PRESSER]
    assert len(pressers) == team_plan.TeamParams().pressers
    shot = {c.attacker: c.theta_star for c in own.candidates if c.action == "shoot"}
    for i in pressers:
        assert base.targets[i][0, 2] == pytest.approx(aim.theta_star)
        assert own.targets[i][0, 2] == pytest.approx(shot[i])
        assert own.targets[i][:, :2] == pytest.approx(base.targets[i][:, :2])   # the same path
    assert any(shot[i] != pytest.approx(aim.theta_star) for i in pressers)


def test_pressers_own_aim_keeps_the_clearing_direction_near_our_goal():
    path = still_path(-1.0, 0.1)                      # within clear_radius of our goal
    on = plan(path, team_plan.TeamParams(shoot_sections=True, pressers_own_aim=True))
    off = plan(path, team_plan.TeamParams(shoot_sections=True, pressers_own_aim=False))
    pressers = [i for i, r in on.roles.items() if r == roles.PRESSER]
    assert pressers
    for i in pressers:
        assert on.targets[i][0, 2] == pytest.approx(off.targets[i][0, 2])
