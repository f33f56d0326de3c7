"""bench/quick_match.py's --kick: the kicker's geometry (a what-if, not the paper's robots)."""
import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import quick_match as qm  # noqa: E402

from cmsoccer_msgs_py.field import BALL_RADIUS, ROBOT_RADIUS  # noqa: E402

TOUCH = ROBOT_RADIUS + BALL_RADIUS + 0.005


def test_kicks_along_the_front_when_the_front_faces_theta_star():
    v = qm.kick_velocity((0.0, 0.0, 0.0), (TOUCH, 0.0), math.radians(10.0), 2.0)
    assert v == pytest.approx((2.0, 0.0))


def test_a_robot_kicks_with_its_back_too():
    """A differential drive runs both ways; the end the ball touches kicks, along that end."""
    v = qm.kick_velocity((0.0, 0.0, 0.0), (-TOUCH, 0.0), math.pi, 2.0)
    assert v == pytest.approx((-2.0, 0.0))


def test_no_kick_out_of_reach_on_the_side_or_off_aim():
    pose = (0.0, 0.0, 0.0)
    assert qm.kick_velocity(pose, (TOUCH + 0.01, 0.0), 0.0, 2.0) is None        # not touching
    side = (TOUCH * math.cos(math.radians(60.0)), TOUCH * math.sin(math.radians(60.0)))
    assert qm.kick_velocity(pose, side, 0.0, 2.0) is None                       # beside the kicker
    assert qm.kick_velocity(pose, (TOUCH, 0.0), math.radians(45.0), 2.0) is None  # aimed elsewhere
    assert qm.kick_velocity(pose, (TOUCH, 0.0), math.pi, 2.0) is None             # back end away from the ball
