"""Unit tests of cmsoccer_control.motion (CMUnited-98 section 3), numpy only."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cmsoccer_control.motion import (
    ControlParams,
    InterceptResult,
    TimeWeights,
    avoid_obstacles,
    clearance_direction,
    clearance_room,
    room_behind,
    control_step,
    final_approach,
    intercept,
    lead_obstacles,
    obstacle_input,
    limit_turn,
    obstacle_velocities,
    sample_trajectory,
    stop_speed,
    time_estimate,
    time_estimates,
    twist_from_wheels,
    wheel_velocities,
    wheel_velocities_for_direction,
    wheels_from_twist,
)
from cmsoccer_msgs_py.field import BALL_RADIUS, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS, wrap_angle

L = 0.10          # wheel base of the kinematic model, m
DT = 1.0 / 30.0   # camera frame period, s
V_LIMIT = 1.0     # wheel speed limit, m/s


def in_range(a: float) -> bool:
    return -math.pi < a <= math.pi


def step_unicycle(pose, v_l, v_r, dt=DT):
    """Kinematic differential drive, wheel speeds clipped to +-V_LIMIT."""
    x, y, phi = pose
    v_l = min(V_LIMIT, max(-V_LIMIT, v_l))
    v_r = min(V_LIMIT, max(-V_LIMIT, v_r))
    v, w = twist_from_wheels(v_l, v_r, L)
    mid = phi + 0.5 * w * dt
    return x + v * math.cos(mid) * dt, y + v * math.sin(mid) * dt, wrap_angle(phi + w * dt)


def simulate(pose, target, params=ControlParams(), obstacles=(), duration=10.0):
    """Run control_step in closed loop until 'arrived' or timeout.

    Returns (final pose, reasons seen, minimum distance to any obstacle).
    """
    min_obs = math.inf
    reasons = set()
    for _ in range(int(duration / DT)):
        out = control_step(pose, target, obstacles, params)
        reasons.add(out.reason)
        if out.reason == "arrived":
            break
        pose = step_unicycle(pose, out.v_l, out.v_r)
        for ox, oy in obstacles:
            min_obs = min(min_obs, math.hypot(ox - pose[0], oy - pose[1]))
    return pose, reasons, min_obs


def ray_distance(pose, direction, point):
    """Distance from `point` to the ray from pose along direction."""
    ux, uy = math.cos(direction), math.sin(direction)
    px, py = point[0] - pose[0], point[1] - pose[1]
    s = max(0.0, px * ux + py * uy)
    return math.hypot(px - s * ux, py - s * uy)


# --------------------------------------------------------------- equation 1

@pytest.mark.parametrize("v", [1.0, 0.3])
def test_eq1_cardinal_directions(v):
    pose = (0.2, -0.1, 0.7)
    ahead = (0.2 + math.cos(0.7), -0.1 + math.sin(0.7))
    left = (0.2 + math.cos(0.7 + math.pi / 2), -0.1 + math.sin(0.7 + math.pi / 2))
    right = (0.2 + math.cos(0.7 - math.pi / 2), -0.1 + math.sin(0.7 - math.pi / 2))
    behind = (0.2 - math.cos(0.7), -0.1 - math.sin(0.7))
    assert wheel_velocities(pose, ahead, v) == pytest.approx((v, v), abs=1e-12)
    assert wheel_velocities(pose, left, v) == pytest.approx((-v, v), abs=1e-12)    # CCW in place
    assert wheel_velocities(pose, right, v) == pytest.approx((v, -v), abs=1e-12)   # CW in place
    assert wheel_velocities(pose, behind, v) == pytest.approx((-v, -v), abs=1e-12)  # backwards


def test_eq1_for_direction_matches_formula_and_bounds():
    rng = np.random.default_rng(1)
    for _ in range(2000):
        phi, theta = rng.uniform(-10, 10, size=2)
        v = rng.uniform(0, 2)
        v_l, v_r = wheel_velocities_for_direction(phi, theta, v)
        a = theta - phi
        t = math.cos(a) ** 2 * np.sign(math.cos(a))
        r = math.sin(a) ** 2 * np.sign(math.sin(a))
        assert v_l == pytest.approx(v * (t - r), abs=1e-12)
        assert v_r == pytest.approx(v * (t + r), abs=1e-12)
        assert abs(v_l) <= v + 1e-12 and abs(v_r) <= v + 1e-12
        # invariant under whole turns of either angle
        assert wheel_velocities_for_direction(phi + 4 * math.pi, theta - 2 * math.pi, v) == \
            pytest.approx((v_l, v_r), abs=1e-9)


def test_eq1_zero_distance():
    assert wheel_velocities((0.3, 0.4, 1.0), (0.3, 0.4), 1.0) == (0.0, 0.0)


def test_eq1_target_behind_drives_backwards():
    pose = (0.0, 0.0, 0.0)
    target = (-0.5, 0.05)                 # behind, slightly left
    v_l, v_r = wheel_velocities(pose, target, 1.0)
    assert v_l < 0 and v_r < 0
    nxt = step_unicycle(pose, v_l, v_r)
    assert math.hypot(nxt[0] - target[0], nxt[1] - target[1]) < math.hypot(*target)


def _alpha_after(pose, target, steps, v=0.5):
    first = step_unicycle(pose, *wheel_velocities(pose, target, v))
    for _ in range(steps):
        pose = step_unicycle(pose, *wheel_velocities(pose, target, v))
    alpha = wrap_angle(math.atan2(target[1] - pose[1], target[0] - pose[0]) - pose[2])
    return first, abs(alpha)


def test_eq1_backwards_is_weakly_unstable():
    """Module note: alpha = pi is an unstable equilibrium of eq. 1's heading,
    left at a rate ~ (pi - alpha)^2: nearly facing away the robot backs a long
    way; well off it, it backs briefly and turns round."""
    target = (-3.0, 0.0)
    first, alpha = _alpha_after((0.0, 0.0, 0.3), target, 60)     # alpha0 = pi - 0.3
    assert first[0] < 0 and alpha < math.radians(10)              # backs, then faces it
    first, alpha = _alpha_after((0.0, 0.0, 0.01), target, 60)    # alpha0 = pi - 0.01
    assert first[0] < 0 and alpha > math.radians(170)             # still reversing after 2 s


def test_twist_wheel_round_trip():
    v_l, v_r = wheels_from_twist(0.4, 3.0, L)
    assert twist_from_wheels(v_l, v_r, L) == pytest.approx((0.4, 3.0))
    assert twist_from_wheels(-1.0, 1.0, L) == pytest.approx((0.0, 20.0))


# ------------------------------------------------------------- theta' rule

def test_clearance_zero_distance_returns_theta_star():
    assert clearance_direction((1.0, 1.0, 0.0), (1.0, 1.0, 2.5), 0.1) == pytest.approx(2.5)
    assert in_range(clearance_direction((1.0, 1.0, 0.0), (1.0, 1.0, 3 * math.pi), 0.1))


def test_clearance_geometry_and_sign():
    c = 0.10
    # Target at the origin, to be approached heading +x; robot above-left.
    pose = (-1.0, 0.5, 0.0)
    target = (0.0, 0.0, 0.0)
    theta = math.atan2(-0.5, 1.0)
    gamma = wrap_angle(theta - target[2])
    d = math.hypot(1.0, 0.5)
    th1 = clearance_direction(pose, target, c)
    # magnitude: min(|gamma|, atan(c/d)); sign: that of gamma (away from theta*)
    expected = math.copysign(min(abs(gamma), math.atan(c / d)), gamma)
    assert wrap_angle(th1 - theta) == pytest.approx(expected)
    assert abs(wrap_angle(th1 - target[2])) > abs(wrap_angle(theta - target[2]))
    # close in, a small gamma is applied in full: theta' = theta + gamma
    near = (-0.05, 0.01, 0.0)
    th_n = math.atan2(-0.01, 0.05)
    assert clearance_direction(near, target, c) == pytest.approx(2 * th_n)
    # Moving a little along theta' turns the bearing to the target towards
    # theta*; straight at the target keeps it, the mirrored rule turns it away.
    def gamma_after(direction):
        p = (pose[0] + 0.05 * math.cos(direction), pose[1] + 0.05 * math.sin(direction))
        return abs(wrap_angle(math.atan2(-p[1], -p[0]) - target[2]))
    assert gamma_after(th1) < abs(gamma) - 1e-3
    assert gamma_after(theta) == pytest.approx(abs(gamma))
    assert gamma_after(wrap_angle(2 * theta - th1)) > abs(gamma) + 1e-3


def _drive_with_rule(pose, target, mode, v=0.5, duration=8.0):
    """Eq. 1 at constant speed along theta (none), theta' (adj), mirrored theta' (flip)."""
    for _ in range(int(duration / DT)):
        if math.hypot(target[0] - pose[0], target[1] - pose[1]) < 0.02:
            break
        theta = math.atan2(target[1] - pose[1], target[0] - pose[0])
        th1 = clearance_direction(pose, target, 0.10)
        direction = {"none": theta, "adj": th1, "flip": wrap_angle(2 * theta - th1)}[mode]
        pose = step_unicycle(pose, *wheel_velocities_for_direction(pose[2], direction, v))
    return abs(wrap_angle(pose[2] - target[2]))


def test_clearance_sign_unicycle_simulation():
    target = (0.0, 0.0, 0.0)
    errs = {"none": [], "adj": [], "flip": []}
    for deg in range(0, 360, 30):
        if deg == 180:
            continue                       # already behind the target: all equal
        a = math.radians(deg)
        # on a 0.6 m circle round the target, facing it
        start = (0.6 * math.cos(a), 0.6 * math.sin(a), wrap_angle(a + math.pi))
        for mode in errs:
            errs[mode].append(_drive_with_rule(start, target, mode))
    adj, none, flip = (np.array(errs[m]) for m in ("adj", "none", "flip"))
    assert np.all(adj < none) and np.all(adj < flip)
    assert adj.mean() < 0.4 * none.mean()


# ------------------------------------------------------- obstacle avoidance

def test_obstacle_in_the_way_turns_to_tangent():
    pose = (0.0, 0.0, 0.0)
    R = 0.16
    for oy in (0.0, 0.05, -0.08):
        obs = [(0.5, oy)]
        th2 = avoid_obstacles(pose, 0.0, obs, R)
        assert ray_distance(pose, th2, obs[0]) == pytest.approx(R, abs=1e-6)
        # smaller turn: the side away from the obstacle's offset; a tie turns CCW
        assert th2 < 0 if oy > 0 else th2 > 0


def test_obstacle_tangent_turn_is_the_smaller_one():
    pose = (0.0, 0.0, 0.0)
    obs = [(0.5, 0.05)]
    R = 0.16
    beta, half = math.atan2(0.05, 0.5), math.asin(R / math.hypot(0.5, 0.05))
    assert avoid_obstacles(pose, 0.0, obs, R) == pytest.approx(beta - half)


def test_obstacle_not_in_the_way_or_behind_is_ignored():
    pose = (0.0, 0.0, 0.3)
    assert avoid_obstacles(pose, 0.3, [(0.0, 1.0)], 0.16) == pytest.approx(0.3)    # to the side
    assert avoid_obstacles(pose, 0.3, [(-0.5, -0.15)], 0.16) == pytest.approx(0.3)  # behind
    assert avoid_obstacles(pose, 0.3, [], 0.16) == pytest.approx(0.3)
    assert avoid_obstacles(pose, 0.3, np.zeros((0, 2)), 0.16) == pytest.approx(0.3)
    assert avoid_obstacles(pose, 0.3 + 2 * math.pi, None, 0.16) == pytest.approx(0.3)
    # a single obstacle as a flat array, extra columns (e.g. velocities) ignored
    assert avoid_obstacles(pose, 0.0, np.array([0.5, 0.0]), 0.16) != 0.0
    assert avoid_obstacles(pose, 0.0, np.array([[0.5, 0.0, 9.0, 9.0]]), 0.16) == \
        pytest.approx(avoid_obstacles(pose, 0.0, [(0.5, 0.0)], 0.16))


def test_obstacle_beyond_target_ignored():
    pose = (0.0, 0.0, 0.0)
    obs = [(1.0, 0.0)]
    assert avoid_obstacles(pose, 0.0, obs, 0.16, max_range=0.5) == 0.0
    assert avoid_obstacles(pose, 0.0, obs, 0.16, target_xy=(0.5, 0.0)) == 0.0
    assert avoid_obstacles(pose, 0.0, obs, 0.16, lookahead=0.5) == 0.0
    assert avoid_obstacles(pose, 0.0, obs, 0.16) != 0.0                 # unlimited by default


def test_obstacle_on_target_is_ignored():
    pose = (0.0, 0.0, 0.0)
    target = (0.8, 0.0)
    touching = [(0.8 + ROBOT_RADIUS + BALL_RADIUS, 0.0)]   # robot right behind the ball
    assert avoid_obstacles(pose, 0.0, touching, 0.16, target_xy=target) == 0.0
    # control_step still drives at the target
    out = control_step(pose, (0.8, 0.0, 0.0), touching)
    assert out.theta_dprime == pytest.approx(0.0, abs=1e-9) and out.v_l > 0 and out.v_r > 0


def test_overlapping_obstacles_cleared_together():
    pose = (0.0, 0.0, 0.0)
    R = 0.16
    # circles overlap; the smaller turn round the first leads into the second
    obs = [(0.6, 0.02), (0.8, -0.15)]
    th2 = avoid_obstacles(pose, 0.0, obs, R)
    for o in obs:
        assert ray_distance(pose, th2, o) >= R - 1e-6
    assert min(ray_distance(pose, th2, o) for o in obs) == pytest.approx(R, abs=1e-6)
    # a wall of three: still clears all
    wall = [(0.6, -0.2), (0.6, 0.0), (0.6, 0.2)]
    th_w = avoid_obstacles(pose, 0.05, wall, R)
    assert all(ray_distance(pose, th_w, o) >= R - 1e-6 for o in wall)


def test_inside_clearance_circle_steers_out():
    R = 0.16
    obs = [(0.0, 0.0)]
    for depth in (0.99, 0.5, 0.1):
        pose = (R * depth, 0.0, math.pi)
        th2 = avoid_obstacles(pose, math.pi, obs, R)        # wanted: straight through
        # the obstacle bearing is pi: the allowed direction makes at least
        # pi - (pi/2) D/R with it, so the robot's distance grows
        off = abs(wrap_angle(th2 - math.pi))
        assert off == pytest.approx(math.pi - 0.5 * math.pi * depth, abs=1e-9)
        p = (pose[0] + 0.01 * math.cos(th2), pose[1] + 0.01 * math.sin(th2))
        assert math.hypot(*p) > pose[0] - 1e-12
    # a direction already leading out is kept
    assert avoid_obstacles((0.1, 0.0, 0.0), 0.2, obs, R) == pytest.approx(0.2)


def test_avoidance_outputs_wrapped():
    rng = np.random.default_rng(4)
    for _ in range(300):
        obs = rng.uniform(-1, 1, size=(5, 2))
        th = avoid_obstacles((0.0, 0.0, 0.0), rng.uniform(-20, 20), obs, 0.16)
        assert in_range(th)


# ------------------------------------------------------------ time estimate

def test_time_estimate_monotone_in_distance():
    w = TimeWeights()
    ts = [time_estimate((0.0, 0.0, 0.0), (d, 0.0, 0.0), w) for d in np.linspace(0.01, 2.0, 50)]
    assert np.all(np.diff(ts) > 0)
    assert ts[-1] == pytest.approx(w.w_d * 2.0)


def test_time_estimate_backwards_reading():
    w = TimeWeights()
    target = (1.0, 0.0, 0.0)
    facing = time_estimate((0.0, 0.0, 0.0), target, w)
    facing_away = time_estimate((0.0, 0.0, math.pi), target, w)
    sideways = time_estimate((0.0, 0.0, math.pi / 2), target, w)
    assert facing_away == pytest.approx(facing)             # may drive backwards: no turn charged
    assert sideways == pytest.approx(facing + w.w_alpha * math.pi / 2)
    fwd = TimeWeights(alpha_backwards=False)
    assert time_estimate((0.0, 0.0, math.pi), target, fwd) == \
        pytest.approx(facing + fwd.w_alpha * math.pi)
    # gamma: target to be approached from the far side costs w_gamma * pi
    assert time_estimate((0.0, 0.0, 0.0), (1.0, 0.0, math.pi), w) == \
        pytest.approx(facing + w.w_gamma * math.pi)
    # d = 0: the in-place turn to theta*
    assert time_estimate((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), w) == pytest.approx(w.w_alpha * 1.0)


def test_time_estimates_vectorised_matches_scalar():
    rng = np.random.default_rng(2)
    pose = (0.1, -0.2, 2.0)
    targets = np.c_[rng.uniform(-1, 1, (200, 2)), rng.uniform(-7, 7, 200)]
    targets[0, :2] = pose[:2]
    for w in (TimeWeights(), TimeWeights(alpha_backwards=False)):
        vec = time_estimates(pose, targets, w)
        ref = [time_estimate(pose, tuple(t), w) for t in targets]
        assert vec == pytest.approx(ref, abs=1e-12)


# --------------------------------------------------------------- intercept

def test_intercept_stationary_target():
    pose = (0.0, 0.0, 0.0)
    target = (0.8, 0.3, 1.0)
    res = intercept(pose, lambda t: target)
    t_hat = time_estimate(pose, target)
    assert isinstance(res, InterceptResult) and res.found
    assert t_hat <= res.t_star < t_hat + DT + 1e-12
    assert res.target == pytest.approx(target)
    assert 0 < res.speed <= 1.0
    assert res.speed == pytest.approx(t_hat / res.t_star)


def ball(p0, vel):
    return lambda t: (p0[0] + vel[0] * t, p0[1] + vel[1] * t, 0.0)


def test_intercept_towards_earlier_than_away():
    pose = (0.0, 0.0, 0.0)
    towards = intercept(pose, ball((1.0, 0.0), (-0.5, 0.0)))
    away = intercept(pose, ball((1.0, 0.0), (0.5, 0.0)))
    assert towards.found and away.found
    # T_hat = w_d d with gamma = alpha = 0: t* solves 1 -+ 0.5 t = t
    assert towards.t_star == pytest.approx(1.0 / 1.5, abs=DT)
    assert away.t_star == pytest.approx(2.0, abs=DT)
    assert towards.t_star < away.t_star
    assert towards.target[0] == pytest.approx(1.0 - 0.5 * towards.t_star)


def test_intercept_not_found_returns_last_point():
    pose = (0.0, 0.0, 0.0)
    f = ball((1.0, 0.0), (1.5, 0.0))           # faster than the robot
    res = intercept(pose, f, horizon=3.0)
    assert not res.found and res.t_star is None
    assert res.target == pytest.approx(f(3.0))
    assert res.speed == 1.0


def test_intercept_sampled_and_callable_agree():
    pose = (0.2, -0.4, 1.0)
    f = lambda t: (0.9 - 0.4 * t, 0.6 - 0.1 * t, 0.5 * t)
    arr = np.array([f(k * DT) for k in range(200)])    # longer than the horizon
    a, b = intercept(pose, f), intercept(pose, arr)
    assert a.found and b.found
    assert a.t_star == pytest.approx(b.t_star) and a.speed == pytest.approx(b.speed)
    assert a.target == pytest.approx(b.target)
    assert sample_trajectory(f, DT, 3.0) == pytest.approx(arr[:91])
    short = arr[:10]          # shorter than the horizon: its end is the last point
    c = intercept((5.0, 5.0, 0.0), short)
    assert not c.found and c.target == pytest.approx(tuple(short[-1]))


# ------------------------------------------------------------ control_step

def test_control_step_reasons_and_wrapping():
    p = ControlParams()
    out = control_step((0.0, 0.0, 0.0), (1.0, 0.5, 7.0), (), p)
    assert out.reason == "drive" and out.t_star is None
    assert in_range(out.theta_prime) and in_range(out.theta_dprime)
    out = control_step((0.0, 0.0, 0.0), (0.005, 0.0, 1.0), (), p)
    assert out.reason == "align" and out.v_r == -out.v_l and out.v_r > 0     # CCW
    out = control_step((0.0, 0.0, 1.0), (0.005, 0.0, 1.02), (), p)
    assert out.reason == "arrived" and (out.v_l, out.v_r) == (0.0, 0.0)
    out = control_step((0.0, 0.0, 0.0), (0.005, 0.0, 1.0), (), ControlParams(final_align=False))
    assert out.reason == "arrived"
    out = control_step((0.0, 0.0, 0.0), ball((1.0, 0.0), (-0.5, 0.0)), (), p)
    assert out.reason == "intercept" and out.t_star == pytest.approx(1 / 1.5, abs=DT)
    fast = np.array([ball((1.0, 0.0), (1.5, 0.0))(k * DT) for k in range(91)])
    out = control_step((0.0, 0.0, 0.0), fast, (), p)
    assert out.reason == "no_intercept_chase_last" and out.t_star is None


def test_stop_speed_stops_within_the_distance():
    for d in (0.0, 0.01, 0.05, 0.3, 2.0):
        v = stop_speed(d, 1.5, 0.1)
        assert v >= 0.0 and v * 0.1 + v * v / (2 * 1.5) == pytest.approx(d)
    assert stop_speed(0.01, 1.5, 0.1) > 0.0                 # still moving at the arrive radius
    assert stop_speed(-1.0, 1.5, 0.1) == 0.0
    assert stop_speed(0.2, 1.5, 0.0) == pytest.approx(math.sqrt(2 * 1.5 * 0.2))   # no latency: v^2 = 2 a d


def test_slow_down_near_target():
    p = ControlParams()
    far = control_step((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (), p)
    near = control_step((0.0, 0.0, 0.0), (0.05, 0.0, 0.0), (), p)
    assert far.v_l == pytest.approx(1.0) and far.v_r == pytest.approx(1.0)
    assert near.v_l == pytest.approx(stop_speed(0.05, p.decel, p.latency)) and near.v_l < 0.3
    full = control_step((0.0, 0.0, 0.0), (0.05, 0.0, 0.0), (), ControlParams(decel=0.0))
    assert full.v_l == pytest.approx(1.0)


def test_limit_turn_caps_rotation_keeps_forward():
    # eq. 1 at alpha = 45 deg: t = r = 1/2 -> (0, v): a 20 rad/s turn at 1 m/s, L = 0.1
    v_l, v_r = wheel_velocities_for_direction(0.0, math.pi / 4, 1.0)
    a_l, a_r = limit_turn(v_l, v_r, math.pi / 4, 4.0, 0.10)
    assert 0.5 * (a_l + a_r) == pytest.approx(0.5 * (v_l + v_r))
    assert (a_r - a_l) / 0.10 == pytest.approx(4.0 * math.pi / 4)          # omega = K |alpha|
    a_l, a_r = limit_turn(v_r, v_l, -math.pi / 4, 4.0, 0.10)               # mirror: CW
    assert (a_r - a_l) / 0.10 == pytest.approx(-4.0 * math.pi / 4)
    assert limit_turn(v_l, v_r, math.pi / 4, 0.0, 0.10) == (v_l, v_r)      # 0 = eq. 1 as is
    small = wheel_velocities_for_direction(0.0, 0.01, 1.0)                 # small alpha: eq. 1 below the cap
    assert limit_turn(*small, 0.01, 4.0, 0.10) == pytest.approx(small)


def _random_pose(rng):
    return (rng.uniform(-HALF_LENGTH + 0.1, HALF_LENGTH - 0.1),
            rng.uniform(-HALF_WIDTH + 0.1, HALF_WIDTH - 0.1),
            rng.uniform(-math.pi, math.pi))


def _success_count(params, cases):
    ok = 0
    for start, target in cases:
        pose, _, _ = simulate(start, target, params)
        ok += (math.hypot(pose[0] - target[0], pose[1] - target[1]) <= 0.02
               and abs(wrap_angle(pose[2] - target[2])) <= math.radians(10))
    return ok


def test_kinematic_reach_pose_with_final_align():
    rng = np.random.default_rng(98)
    cases = [(_random_pose(rng), _random_pose(rng)) for _ in range(200)]
    aligned = _success_count(ControlParams(final_align=True), cases)
    paper = _success_count(ControlParams(final_align=False), cases)
    print(f"\nkinematic reach (2 cm, 10 deg), 200 cases: final_align {aligned}/200, "
          f"paper rule alone {paper}/200")
    assert aligned >= 196


def test_kinematic_avoids_obstacle_on_the_line():
    obstacles = [(0.0, 0.0), (0.35, 0.25)]
    start, target = (-0.8, 0.02, 0.0), (0.8, 0.0, 0.0)
    pose, reasons, min_obs = simulate(start, target, ControlParams(), obstacles)
    assert "arrived" in reasons
    assert math.hypot(pose[0] - 0.8, pose[1]) <= 0.02
    assert min_obs > 2 * ROBOT_RADIUS                 # never touched an obstacle


def test_kinematic_intercepts_rolling_ball():
    ball_p, ball_v = np.array([0.6, 0.6]), np.array([0.0, -0.5])   # crosses in front of the robot
    pose = (0.0, 0.0, 0.0)
    hit = False
    for k in range(90):
        p0 = tuple(ball_p + ball_v * k * DT)
        f = lambda t, p0=p0: (p0[0] + ball_v[0] * t, p0[1] + ball_v[1] * t, 0.0)
        out = control_step(pose, f)
        assert out.reason in ("intercept", "final_approach")
        pose = step_unicycle(pose, out.v_l, out.v_r)
        if math.hypot(pose[0] - p0[0], pose[1] - p0[1]) <= ROBOT_RADIUS + BALL_RADIUS:
            hit = True
            break
    assert hit


# ------------------------------------------------------ obstacle lead

def test_obstacle_velocities_match_nearest_and_gate():
    prev = np.array([[0.0, 0.0], [1.0, 0.0]])
    now = np.array([[1.0, 0.01], [0.0, 0.03], [5.0, 5.0]])        # reordered, one new far away
    v = obstacle_velocities(prev, np.zeros((2, 2)), now, 0.1, smoothing=0.0)
    assert v == pytest.approx(np.array([[0.0, 0.1], [0.0, 0.3], [0.0, 0.0]]))
    v = obstacle_velocities(prev, np.array([[0.0, 1.3], [0.0, 0.0]]), now, 0.1, smoothing=0.5)
    assert v[1] == pytest.approx([0.0, 0.8])                        # EMA with the matched velocity
    assert not obstacle_velocities(np.zeros((0, 2)), np.zeros((0, 2)), now, 0.1).any()
    assert not obstacle_velocities(prev, np.zeros((2, 2)), now, 0.0).any()
    assert obstacle_velocities(prev, np.zeros((2, 2)), np.zeros((0, 2)), 0.1).shape == (0, 2)


def test_lead_obstacles_moves_along_velocity_by_reach_time():
    pose = (0.0, 0.0, 0.0)
    pts = np.array([[0.5, 0.0], [2 * ROBOT_RADIUS, 0.0], [3.0, 0.0]])
    vel = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    led = lead_obstacles(pose, pts, vel, v_max=1.0, lead=0.5)
    assert led[0] == pytest.approx([0.5, 0.5 - 2 * ROBOT_RADIUS])  # reach time (D - 2R) / v_max
    assert led[1] == pytest.approx(pts[1])                         # touching: no lead
    assert led[2] == pytest.approx([3.0, 0.5])                     # capped at `lead`
    assert lead_obstacles(pose, pts, vel, 1.0, 0.0) == pytest.approx(pts)


def _closest_approach(psi, speed, obstacle, horizon=3.0):
    """Least centre distance of a robot from the origin along psi at `speed` and an (x, y, vx, vy) obstacle."""
    t = np.linspace(0.0, horizon, 3001)
    ox, oy, vx, vy = obstacle
    return float(np.min(np.hypot(speed * math.cos(psi) * t - ox - vx * t, speed * math.sin(psi) * t - oy - vy * t)))


def test_velocity_cone_steers_tangent_to_a_crossing_robot():
    R = 0.22
    pose = (0.0, 0.0, 0.0)
    for obstacle in [(0.5, -0.25, 0.0, 0.5), (0.5, -0.4, 0.0, 0.5), (0.5, 0.3, 0.0, -0.4), (0.6, 0.0, -0.3, 0.0)]:
        assert _closest_approach(0.0, 1.0, obstacle) < R                       # straight on: collision
        still = avoid_obstacles(pose, 0.0, [obstacle[:2]], R, max_range=2.0)
        moving = avoid_obstacles(pose, 0.0, [obstacle], R, max_range=2.0, speed=1.0)
        assert _closest_approach(moving, 1.0, obstacle) == pytest.approx(R, abs=2e-3)
        assert moving != pytest.approx(0.0)
        if obstacle[3] != 0.0:   # the still cone of a robot crossing from the side misses it
            assert _closest_approach(still, 1.0, obstacle) < R


def test_velocity_cone_reduces_to_the_still_rule():
    R = 0.16
    pose = (0.1, -0.2, 0.4)
    rng = np.random.default_rng(3)
    for _ in range(50):
        pts = rng.uniform(-1.0, 1.0, (4, 2))
        d = float(rng.uniform(-math.pi, math.pi))
        still = avoid_obstacles(pose, d, pts, R, max_range=1.5)
        assert avoid_obstacles(pose, d, np.hstack([pts, np.zeros((4, 2))]), R, max_range=1.5,
                               speed=0.8) == pytest.approx(still)
        # rows with velocities but speed 0: still obstacles as in 3.2
        assert avoid_obstacles(pose, d, np.hstack([pts, np.ones((4, 2))]), R, max_range=1.5) == pytest.approx(still)


def test_velocity_cone_ignores_a_robot_moving_out_of_the_way_and_keeps_a_fast_one_still():
    R = 0.22
    pose = (0.0, 0.0, 0.0)
    leaving = (0.4, 0.05, 0.0, 0.7)          # in the still cone now, but gone by the time we get there
    assert avoid_obstacles(pose, 0.0, [leaving[:2]], R, max_range=2.0) != pytest.approx(0.0)
    assert avoid_obstacles(pose, 0.0, [leaving], R, max_range=2.0, speed=1.0) == pytest.approx(0.0)
    fast = (0.4, 0.05, 0.0, 2.0)             # faster than the robot: the still cone
    assert avoid_obstacles(pose, 0.0, [fast], R, max_range=2.0, speed=1.0) == pytest.approx(
        avoid_obstacles(pose, 0.0, [fast[:2]], R, max_range=2.0))


def test_ahead_penalty_prefers_crossing_behind_a_moving_robot():
    R = 0.22
    pose = (0.0, 0.0, 0.0)
    for obstacle in [(0.5, -0.25, 0.0, 0.5), (0.5, 0.3, 0.0, -0.4)]:
        vy = obstacle[3]
        smaller = avoid_obstacles(pose, 0.0, [obstacle], R, max_range=2.0, speed=1.0)
        behind = avoid_obstacles(pose, 0.0, [obstacle], R, max_range=2.0, speed=1.0, ahead_penalty=1.0)
        assert math.sin(smaller) * vy > 0          # the smaller turn goes the way the robot moves: ahead of it
        assert math.sin(behind) * vy < 0           # the penalty turns the other way, behind it
        assert _closest_approach(behind, 1.0, obstacle) == pytest.approx(R, abs=2e-3)
    # a still obstacle has no behind: the penalty changes nothing
    assert avoid_obstacles(pose, 0.0, [(0.5, 0.05, 0.0, 0.0)], R, max_range=2.0, speed=1.0, ahead_penalty=1.0) == \
        pytest.approx(avoid_obstacles(pose, 0.0, [(0.5, 0.05)], R, max_range=2.0))


def test_obstacle_input_chooses_the_model():
    pose = (0.0, 0.0, 0.0)
    pts, vel = np.array([[0.5, 0.0]]), np.array([[0.0, 1.0]])
    assert obstacle_input(pose, pts, vel, 1.0, 0.5) == pytest.approx(lead_obstacles(pose, pts, vel, 1.0, 0.5))
    assert obstacle_input(pose, pts, vel, 1.0, 0.5, velocity_obstacles=True) == pytest.approx(np.array([[0.5, 0.0, 0.0, 1.0]]))
    assert obstacle_input(pose, np.zeros((0, 2)), np.zeros((0, 2)), 1.0, 0.5, True).shape == (0, 4)


# ------------------------------------------------------ final approach

def test_final_approach_only_when_lined_up_behind():
    target = (1.0, 0.0, 0.0)                                         # facing +x
    assert final_approach((0.8, 0.03, 2.0), target, 0.06, 0.4) == pytest.approx(0.0)
    assert final_approach((0.8, 0.10, 0.0), target, 0.06, 0.4) is None    # too far to the side
    assert final_approach((0.5, 0.0, 0.0), target, 0.06, 0.4) is None     # too far behind
    assert final_approach((1.2, 0.0, 0.0), target, 0.06, 0.4) is None     # in front of it
    assert final_approach((0.8, 0.0, 0.0), target, 0.0, 0.4) is None      # off
    up = (0.0, 1.0, math.pi / 2)
    assert final_approach((0.02, 0.7, 0.0), up, 0.06, 0.4) == pytest.approx(math.pi / 2)


def test_control_step_final_approach_drives_along_theta_star():
    p = ControlParams(approach_width=0.06, approach_reach=0.4)
    f = np.array([(1.0 + 0.2 * k * DT, 0.0, 0.0) for k in range(91)])  # rolling away along +x
    out = control_step((0.8, 0.03, 0.0), f, (), p)
    assert out.reason == "final_approach" and out.theta_prime == pytest.approx(0.0)
    assert out.v_l == pytest.approx(out.v_r) and out.v_l > 0             # straight on, facing theta*
    assert control_step((0.8, 0.03, 0.0), f, (), ControlParams(approach_width=0.0)).reason != "final_approach"


def test_room_behind_is_the_distance_back_to_the_wall():
    field = (1.37, 0.76)
    assert room_behind((0.0, 0.0), 0.0, field) == pytest.approx(1.37)            # back along -x
    assert room_behind((-1.2, 0.3), 0.0, field) == pytest.approx(0.17)
    assert room_behind((0.0, -0.5), math.pi / 2, field) == pytest.approx(0.26)   # back along -y
    assert room_behind((1.0, 0.0), math.pi, field) == pytest.approx(0.37)        # back along +x
    # diagonal: the nearer of the two walls along the ray
    assert room_behind((0.0, 0.0), math.pi / 4, field) == pytest.approx(0.76 * math.sqrt(2.0))


def test_clearance_room_limits_c_against_a_wall_behind_the_target():
    field = (1.37, 0.76)
    assert clearance_room((0.0, 0.0, 0.0), 0.5, field) == 0.5                    # room: 1.37 - R
    assert clearance_room((-1.27, 0.0, 0.0), 0.5, field) == pytest.approx(0.10)  # 0.10 - R < c_min
    assert clearance_room((-0.9, 0.0, 0.0), 0.5, field) == pytest.approx(0.47 - ROBOT_RADIUS)
    assert clearance_room((0.0, 0.5, math.pi / 2), 0.5, field) == 0.5           # 1.26 back along -y
    assert clearance_room((0.0, -0.5, math.pi / 2), 0.5, field) == pytest.approx(0.26 - ROBOT_RADIUS)
    assert clearance_room((-1.2, 0.0, 0.0), 0.5, None) == 0.5
    assert clearance_room((-1.2, 0.0, 0.0), 0.05, field) == pytest.approx(0.05)   # never above c
