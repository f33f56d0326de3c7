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
    side = (TOUCH * math.cos(math.radians(45.0)), TOUCH * math.sin(math.radians(45.0)))
    assert qm.kick_velocity(pose, side, 0.0, 2.0) is None                       # beside the kicker
    assert qm.kick_velocity(pose, (TOUCH, 0.0), math.radians(45.0), 2.0) is None  # aimed elsewhere
    assert qm.kick_velocity(pose, (TOUCH, 0.0), math.pi, 2.0) is None             # back end away from the ball


def test_the_ball_leaves_along_the_axis_not_the_line_of_centres():
    """Off the axis (35 deg, inside the kicker's 40), the kick still goes along the end it touches;
    the aim is that end's, not the bearing of the ball."""
    off = math.radians(35.0)
    ball = (TOUCH * math.cos(off), TOUCH * math.sin(off))
    v = qm.kick_velocity((0.0, 0.0, 0.0), ball, math.radians(-25.0), 2.0)
    assert v == pytest.approx((2.0, 0.0))            # theta* 60 deg off the bearing, 25 off the end


def test_angles_wrap_across_pi():
    """Angles 4-10 deg apart across the +-pi seam: a robot facing 178 deg, the ball at -178 deg,
    theta* -172 deg; then the same ball at the back end of a robot facing -2 deg."""
    b = math.radians(-178.0)
    ball = (TOUCH * math.cos(b), TOUCH * math.sin(b))
    phi = math.radians(178.0)
    along = pytest.approx((2.0 * math.cos(phi), 2.0 * math.sin(phi)))
    assert qm.kick_velocity((0.0, 0.0, phi), ball, math.radians(-172.0), 2.0) == along
    assert qm.kick_velocity((0.0, 0.0, math.radians(-2.0)), ball, math.radians(-172.0), 2.0) == along
