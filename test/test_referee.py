"""Referee and scripted opponents (pure)."""
from __future__ import annotations

import math

import pytest

from cmsoccer_msgs_py.field import HALF_LENGTH
from cmsoccer_sim import opponents, referee


def test_goal_detection_by_side():
    assert referee.goal_scored(HALF_LENGTH + 0.03, 0.0) == "yellow"
    assert referee.goal_scored(-HALF_LENGTH - 0.03, 0.1) == "blue"
    assert referee.goal_scored(HALF_LENGTH - 0.01, 0.0) is None      # on the line is not in
    assert referee.goal_scored(HALF_LENGTH + 0.03, 0.3) is None      # beside the mouth


def test_state_machine_goal_then_kickoff():
    ref = referee.Referee()
    assert ref.update(0.6, 0, 0) == ["start"]
    assert ref.update(1.0, HALF_LENGTH + 0.05, 0) == ["goal"]
    assert ref.score == {"yellow": 1, "blue": 0}
    assert ref.update(1.5, HALF_LENGTH + 0.05, 0) == []            # no double count while paused
    assert ref.update(2.0, HALF_LENGTH + 0.05, 0) == ["kickoff"]
    assert ref.phase == referee.KICKOFF


def test_still_ball_is_unstuck_and_free_point_avoids_robots():
    ref = referee.Referee(referee.RefereeParams(stuck_time=2.0))
    ref.update(0.6, 0.3, 0.3)
    assert ref.update(2.0, 0.3, 0.3) == []
    assert ref.update(2.7, 0.3, 0.3) == ["unstick"]
    p = referee.free_point((0.55, 0.35), [(0.6, 0.4)])
    assert p != (0.6, 0.4)


def test_a_ball_jittering_in_place_is_unstuck():
    """A ball squeezed between robots and a wall jitters: it counts as still while it stays
    near one spot, whatever its speed (a speed threshold let such a deadlock last minutes)."""
    ref = referee.Referee(referee.RefereeParams(stuck_time=2.0, stuck_radius=0.05))
    ref.update(0.6, 1.35, 0.44)
    out = []
    for k in range(1, 61):   # 2 s of frames, the ball shaking by up to 3 cm
        t = 0.6 + k / 30
        out += ref.update(t, 1.35 + 0.03 * (-1) ** k, 0.44 + 0.01 * (k % 3))
    assert out == ["unstick"]


def test_a_ball_that_moves_off_its_spot_waits_anew():
    ref = referee.Referee(referee.RefereeParams(stuck_time=2.0, stuck_radius=0.05))
    ref.update(0.6, 0.3, 0.3)
    assert ref.update(2.0, 0.3, 0.3) == []
    assert ref.update(2.1, 0.36, 0.3) == []     # 6 cm away: moved, the wait restarts here
    assert ref.update(2.7, 0.36, 0.3) == []
    assert ref.update(4.2, 0.36, 0.3) == ["unstick"]


def test_kickoff_poses_in_own_half_facing_the_other_goal():
    for i in range(5):
        x, _, phi = referee.kickoff_pose("yellow", i)
        assert x < 0 and phi == 0.0
        x, _, phi = referee.kickoff_pose("blue", i)
        assert x > 0 and phi == math.pi


@pytest.mark.parametrize("policy", [p for p in opponents.POLICIES])
def test_policies_command_bounded_speeds(policy):
    poses = {i: referee.kickoff_pose("blue", i) for i in range(5)}
    cmds = opponents.policy_commands(policy, "blue", poses, (0.2, 0.1), 0.8, 0.1, poses)
    if policy in ("none", "radio"):
        assert cmds == {}
    for vl, vr in cmds.values():
        assert abs(vl) <= 0.8 + 1e-9 and abs(vr) <= 0.8 + 1e-9


def test_go_to_turns_towards_the_target():
    vl, vr = opponents.go_to((0, 0, 0), (0, 1), 1.0, 0.1)   # target to the left
    assert vr > vl
