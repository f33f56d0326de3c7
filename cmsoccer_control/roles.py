"""Roles the paper leaves open, as target configurations (x*, y*, theta*). Pure.

The paper's team behaviour picks an active agent and its action (shoot, or
pass to a receiver); the other robots need places too. These are simple,
documented choices: a goalkeeper on the goal line between ball and goal, a
defender on the ball-goal line, and support robots in open lanes ahead of
the ball on the far side.
"""
from __future__ import annotations

import math

from cmsoccer_msgs_py.field import (GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS, attack_sign,
                                    goal_attacked_by, goal_defended_by)

GOALIE, ACTIVE, RECEIVER, DEFENDER, SUPPORT = "goalie", "active", "receiver", "defender", "support"
MARGIN = ROBOT_RADIUS + 0.03


def _clamp(x: float, y: float) -> tuple[float, float]:
    return (max(-HALF_LENGTH + MARGIN, min(HALF_LENGTH - MARGIN, x)),
            max(-HALF_WIDTH + MARGIN, min(HALF_WIDTH - MARGIN, y)))


def goalie_target(ball, team: str) -> tuple[float, float, float]:
    """On our goal line, at the ball's y clamped to the mouth, facing along the line
    (a differential-drive keeper moves fastest along its heading)."""
    g = goal_defended_by(team)
    x = g.x + attack_sign(team) * (ROBOT_RADIUS + 0.02)
    y = max(-GOAL_WIDTH / 2 + ROBOT_RADIUS / 2, min(GOAL_WIDTH / 2 - ROBOT_RADIUS / 2, ball[1]))
    return (x, y, math.pi / 2)


def defender_target(ball, team: str, fraction: float = 0.35) -> tuple[float, float, float]:
    """On the line from our goal centre to the ball, `fraction` of the way, facing the ball."""
    gx, gy = goal_defended_by(team).centre
    x, y = _clamp(gx + fraction * (ball[0] - gx), gy + fraction * (ball[1] - gy))
    return (x, y, math.atan2(ball[1] - y, ball[0] - x))


def support_target(ball, team: str, k: int = 0) -> tuple[float, float, float]:
    """Ahead of the ball towards their goal, on the other side of the field from
    the ball (an open lane for a pass), facing their goal; k staggers several."""
    s = attack_sign(team)
    side = -1.0 if ball[1] >= 0 else 1.0
    x = ball[0] + s * (0.45 + 0.25 * k)
    x = max(-0.2 * HALF_LENGTH, min(0.8 * HALF_LENGTH, s * x)) * s
    x, y = _clamp(x, side * (0.35 + 0.2 * k))
    gx, gy = goal_attacked_by(team).centre
    return (x, y, math.atan2(gy - y, gx - x))


def receiver_target(receiver_xy, lead_point, team: str) -> tuple[float, float, float]:
    """Where the pass is aimed, facing their goal (ready to shoot on arrival)."""
    gx, gy = goal_attacked_by(team).centre
    x, y = _clamp(*lead_point)
    return (x, y, math.atan2(gy - y, gx - x))


def assign_roles(ids, active: int | None, receiver: int | None, goalie: int = 0) -> dict[int, str]:
    """Role per robot id: the goalie keeps its id; active and receiver from the
    selection; the rest, by ascending id, a defender first, then supporters."""
    roles, rest = {}, []
    for i in sorted(ids):
        if i == goalie:
            roles[i] = GOALIE
        elif i == active:
            roles[i] = ACTIVE
        elif i == receiver:
            roles[i] = RECEIVER
        else:
            rest.append(i)
    for n, i in enumerate(rest):
        roles[i] = DEFENDER if n == 0 else SUPPORT
    return roles
