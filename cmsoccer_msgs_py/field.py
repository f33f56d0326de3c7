"""Field geometry of the RoboCup-98 small-size league, in the `field` frame.

Pure constants, no ROS: the simulator, the controllers and the team code all
read the field from here. Frame: origin at the centre of the field, x along
the long axis towards the goal that yellow attacks, y to the left, z up;
metres, radians (REP 103).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

FRAME_ID = "field"

FIELD_LENGTH = 2.74        # m, along x (274 cm)
FIELD_WIDTH = 1.525        # m, along y (152.5 cm)
HALF_LENGTH = FIELD_LENGTH / 2.0
HALF_WIDTH = FIELD_WIDTH / 2.0
GOAL_WIDTH = 0.50          # m, mouth along y
GOAL_DEPTH = 0.18          # m, behind the goal line
WALL_HEIGHT = 0.10         # m
WALL_THICKNESS = 0.03      # m

ROBOT_RADIUS = 0.06        # m (about 12 cm diameter)
ROBOT_HEIGHT = 0.10        # m, top marker plane above the floor
BALL_RADIUS = 0.02135      # m, golf ball 42.7 mm
BALL_MASS = 0.046          # kg

TEAMS = ("yellow", "blue")
ROBOTS_PER_TEAM = 5


def other_team(team: str) -> str:
    """The opponent of `team` ('yellow' <-> 'blue')."""
    if team not in TEAMS:
        raise ValueError(f"team must be one of {TEAMS}, got {team!r}")
    return TEAMS[1] if team == TEAMS[0] else TEAMS[0]


def attack_sign(team: str) -> float:
    """+1 if `team` attacks the goal at +x (yellow), -1 otherwise (blue)."""
    other_team(team)  # validates
    return 1.0 if team == "yellow" else -1.0


@dataclass(frozen=True)
class Goal:
    """A goal mouth: centre on the goal line and the two posts (x, y)."""

    x: float
    y_low: float
    y_high: float

    @property
    def centre(self) -> tuple[float, float]:
        return (self.x, 0.5 * (self.y_low + self.y_high))

    @property
    def posts(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return ((self.x, self.y_low), (self.x, self.y_high))


def goal_attacked_by(team: str) -> Goal:
    """The opponent goal that `team` shoots at."""
    return Goal(attack_sign(team) * HALF_LENGTH, -GOAL_WIDTH / 2.0, GOAL_WIDTH / 2.0)


def goal_defended_by(team: str) -> Goal:
    """The goal that `team` defends."""
    return Goal(-attack_sign(team) * HALF_LENGTH, -GOAL_WIDTH / 2.0, GOAL_WIDTH / 2.0)


def wrap_angle(a: float) -> float:
    """Wrap an angle to (-pi, pi]."""
    w = math.remainder(a, 2.0 * math.pi)  # exact, in [-pi, pi]
    return math.pi if w <= -math.pi else w
