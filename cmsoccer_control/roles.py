"""Roles the paper leaves open, as target configurations (x*, y*, theta*). Pure.

The paper's team behaviour picks an active agent and its action (shoot, or
pass to a receiver); the other robots need places too. These are simple,
documented choices: a goalkeeper on the goal line between ball and goal, a
defender on the ball-goal line, and support robots in open lanes ahead of
the ball on the far side.
"""
from __future__ import annotations

import math

import numpy as np

from cmsoccer_msgs_py.field import (GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS, attack_sign,
                                    goal_attacked_by, goal_defended_by)

GOALIE, ACTIVE, RECEIVER, DEFENDER, SUPPORT, PRESSER = (
    "goalie", "active", "receiver", "defender", "support", "presser")
MARGIN = ROBOT_RADIUS + 0.03


def _clamp(x: float, y: float) -> tuple[float, float]:
    return (max(-HALF_LENGTH + MARGIN, min(HALF_LENGTH - MARGIN, x)),
            max(-HALF_WIDTH + MARGIN, min(HALF_WIDTH - MARGIN, y)))


def goalie_target(ball, team: str, path=None) -> tuple[float, float, float]:
    """On our goal line, at the ball's y clamped to the mouth, facing along the line
    (a differential-drive keeper moves fastest along its heading). With the ball's
    predicted path ((K, 2) positions), the y where it first crosses the keeper's line
    instead, if it does."""
    g = goal_defended_by(team)
    s = attack_sign(team)
    x = g.x + s * (ROBOT_RADIUS + 0.02)
    y = ball[1]
    if path is not None and len(path):
        ahead = np.flatnonzero(s * (np.asarray(path)[:, 0] - x) <= 0.0)
        if len(ahead):
            y = float(path[ahead[0], 1])
    y = max(-GOAL_WIDTH / 2 + ROBOT_RADIUS / 2, min(GOAL_WIDTH / 2 - ROBOT_RADIUS / 2, y))
    return (x, y, math.pi / 2)


def defender_target(ball, team: str, fraction: float = 0.35, gap: float = 0.0) -> tuple[float, float, float]:
    """On the line from our goal centre to the ball, facing the ball: `fraction` of the way
    from the goal, or, with gap > 0, `gap` m short of the ball (a block in the way of an
    opponent pushing the ball at our goal), but no nearer our goal than `fraction` of the way."""
    gx, gy = goal_defended_by(team).centre
    dx, dy = ball[0] - gx, ball[1] - gy
    d = math.hypot(dx, dy)
    f = fraction
    if gap > 0.0 and d > 0.0:
        f = max(fraction, 1.0 - gap / d)
    x, y = _clamp(gx + f * dx, gy + f * dy)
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


def in_defense_area(xy, team: str, depth: float, half_width: float) -> bool:
    """Whether (x, y) is within `depth` of our goal line and `half_width` of its centre line."""
    s = attack_sign(team)
    gx = goal_defended_by(team).x
    return 0.0 <= s * (xy[0] - gx) <= depth and abs(xy[1]) <= half_width


def outside_defense_area(target, team: str, depth: float, half_width: float, margin: float = ROBOT_RADIUS):
    """A target (x, y, theta) moved out of our defense area (the goalie's alone) to its edge,
    `margin` beyond it, along x; targets outside stay as they are."""
    if depth <= 0.0 or not in_defense_area(target, team, depth + margin, half_width + margin):
        return target
    s = attack_sign(team)
    gx = goal_defended_by(team).x
    return (gx + s * (depth + margin), target[1], target[2])
