"""Scripted opponents: simple behaviours driven inside the simulator. Pure.

Each policy maps the world (the opponents' own poses, the ball) to wheel
speeds for every opponent robot. They use a plain proportional go-to law, not
the paper's controller, so that our controller plays against something else.
"""
from __future__ import annotations

import math

from cmsoccer_msgs_py.field import (GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS,
                                    ROBOTS_PER_TEAM, attack_sign, wrap_angle)

POLICIES = ("none", "static", "goalie", "defenders", "chaser", "mix", "radio")


def go_to(pose, target_xy, v_max: float, wheel_base: float, k_turn: float = 4.0,
          stop_radius: float = 0.02) -> tuple[float, float]:
    """Wheel speeds that turn towards the point and drive when roughly facing it."""
    x, y, phi = pose
    dx, dy = target_xy[0] - x, target_xy[1] - y
    d = math.hypot(dx, dy)
    if d < stop_radius:
        return (0.0, 0.0)
    err = wrap_angle(math.atan2(dy, dx) - phi)
    v = v_max * max(0.0, math.cos(err)) * min(1.0, d / 0.2)
    w = k_turn * err
    vl, vr = v - w * wheel_base / 2, v + w * wheel_base / 2
    scale = max(1.0, abs(vl) / v_max, abs(vr) / v_max)
    return (vl / scale, vr / scale)


def _clamp_field(x, y, margin=ROBOT_RADIUS + 0.01):
    return (max(-HALF_LENGTH + margin, min(HALF_LENGTH - margin, x)),
            max(-HALF_WIDTH + margin, min(HALF_WIDTH - margin, y)))


def _goalie(team, ball, v_max, wheel_base, pose):
    s = attack_sign(team)
    gx = -s * (HALF_LENGTH - ROBOT_RADIUS - 0.02)
    gy = max(-GOAL_WIDTH / 2, min(GOAL_WIDTH / 2, ball[1]))
    return go_to(pose, (gx, gy), v_max, wheel_base)


def _defender(team, ball, v_max, wheel_base, pose, offset):
    s = attack_sign(team)
    goal = (-s * HALF_LENGTH, 0.0)
    # Stand on the line from the ball to our goal, 40 % of the way.
    tx = goal[0] + 0.4 * (ball[0] - goal[0])
    ty = goal[1] + 0.4 * (ball[1] - goal[1]) + offset
    return go_to(pose, _clamp_field(tx, ty), v_max, wheel_base)


def _chaser(team, ball, v_max, wheel_base, pose):
    s = attack_sign(team)
    # Get behind the ball (on the side of our goal) and push it towards theirs.
    behind = (ball[0] - s * 0.08, ball[1])
    x, y, _ = pose
    if (ball[0] - x) * s > 0.0 and abs(ball[1] - y) < 0.08:
        target = (ball[0] + s * 0.2, ball[1])
    else:
        target = behind
    return go_to(pose, _clamp_field(*target), v_max, wheel_base)


def policy_commands(policy: str, team: str, poses: dict, ball, v_max: float = 0.8,
                    wheel_base: float = 0.10, home: dict | None = None) -> dict:
    """Wheel speeds {robot_id: (v_l, v_r)} for the scripted opponents.

    policy: one of POLICIES ('none' and 'radio' command nothing here);
    poses: {robot_id: (x, y, phi)}; ball: (x, y); home: kickoff poses for 'static'.
    """
    if policy not in POLICIES:
        raise ValueError(f"unknown opponent policy {policy!r}; choose from {POLICIES}")
    out = {}
    for i in range(ROBOTS_PER_TEAM):
        pose = poses[i]
        if policy in ("none", "radio"):
            continue
        if policy == "static" or (policy == "goalie" and i != 0):
            out[i] = go_to(pose, home[i][:2], v_max, wheel_base) if home else (0.0, 0.0)
        elif i == 0 and policy in ("goalie", "defenders", "mix"):
            out[i] = _goalie(team, ball, v_max, wheel_base, pose)
        elif policy == "defenders" or (policy == "mix" and i in (1, 2)):
            out[i] = _defender(team, ball, v_max, wheel_base, pose, (0.12 if i % 2 else -0.12) * (1 + (i >= 3)))
        else:  # chaser, or mix robots 3 and 4
            out[i] = _chaser(team, ball, v_max, wheel_base, pose)
    return out
