"""The referee: goals, score, kickoff positions, and unsticking the ball. Pure."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from cmsoccer_msgs_py.field import (BALL_RADIUS, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH,
                                    ROBOT_RADIUS, attack_sign)

KICKOFF, RUNNING, GOAL = "kickoff", "running", "goal"

# Kickoff formation for the team attacking +x (yellow), in its own half; the
# other team's is mirrored through the centre. Index = robot id.
_FORMATION = ((-1.20, 0.00), (-0.70, 0.35), (-0.70, -0.35), (-0.30, 0.20), (-0.30, -0.20))
# Free points where a stuck ball is put back (the centre and four quarter points).
_FREE_POINTS = ((0.0, 0.0), (0.6, 0.4), (0.6, -0.4), (-0.6, 0.4), (-0.6, -0.4))


def kickoff_pose(team: str, robot_id: int) -> tuple[float, float, float]:
    """(x, y, phi) of a robot at kickoff: in its own half, facing the opponent goal."""
    s = attack_sign(team)
    x, y = _FORMATION[robot_id]
    return (s * x, s * y, 0.0 if s > 0 else math.pi)


def goal_scored(ball_x: float, ball_y: float) -> str | None:
    """The team that scored if the ball is wholly inside a goal, else None."""
    if abs(ball_y) >= GOAL_WIDTH / 2:
        return None
    if ball_x > HALF_LENGTH + BALL_RADIUS:
        return "yellow"   # yellow attacks +x
    if ball_x < -(HALF_LENGTH + BALL_RADIUS):
        return "blue"
    return None


def free_point(ball_xy, robots_xy) -> tuple[float, float]:
    """The free point nearest the ball with no robot within two robot radii."""
    clear = 2.0 * ROBOT_RADIUS + BALL_RADIUS
    best = None
    for p in sorted(_FREE_POINTS, key=lambda q: math.dist(q, ball_xy)):
        if all(math.dist(p, r) > clear for r in robots_xy):
            return p
        best = best or p
    return best


@dataclass(frozen=True)
class RefereeParams:
    goal_pause: float = 1.0        # s between a goal and the kickoff
    kickoff_pause: float = 0.5     # s robots stand still after the restart
    stuck_time: float = 10.0       # s the ball stays near one spot before it is moved
    # m: the ball counts as still while it stays within this distance of the spot where it
    # came to rest. A distance, not a speed: a ball squeezed between robots and a wall
    # jitters (0.0001-0.027 m/s in one such deadlock), and each jitter above a speed
    # threshold restarted the wait, so the match stood still for minutes.
    stuck_radius: float = 0.05


@dataclass
class Referee:
    """State machine: kickoff -> running -> goal -> kickoff ...

    `update` is called once per camera frame with the sim time and the ball;
    it returns the actions the simulator must carry out.
    """

    params: RefereeParams = field(default_factory=RefereeParams)
    score: dict = field(default_factory=lambda: {"yellow": 0, "blue": 0})
    phase: str = KICKOFF
    phase_since: float = 0.0
    still_since: float = 0.0
    still_at: tuple[float, float] | None = None
    last_scorer: str | None = None

    def update(self, t: float, ball_x: float, ball_y: float) -> list[str]:
        """Returns actions among 'goal', 'kickoff' (reset positions), 'start', 'unstick'."""
        prm, actions = self.params, []
        if self.phase == KICKOFF and t - self.phase_since >= prm.kickoff_pause:
            self._enter(RUNNING, t)
            self._rest(t, ball_x, ball_y)
            actions.append("start")
        elif self.phase == RUNNING:
            scorer = goal_scored(ball_x, ball_y)
            if scorer:
                self.score[scorer] += 1
                self.last_scorer = scorer
                self._enter(GOAL, t)
                actions.append("goal")
            elif self.still_at is None or math.dist(self.still_at, (ball_x, ball_y)) > prm.stuck_radius:
                self._rest(t, ball_x, ball_y)
            elif t - self.still_since >= prm.stuck_time:
                self.still_at = None   # the ball is moved: it rests anew where it is put
                actions.append("unstick")
        elif self.phase == GOAL and t - self.phase_since >= prm.goal_pause:
            self._enter(KICKOFF, t)
            actions.append("kickoff")
        return actions

    def _rest(self, t: float, ball_x: float, ball_y: float) -> None:
        self.still_since, self.still_at = t, (float(ball_x), float(ball_y))

    def _enter(self, phase: str, t: float) -> None:
        self.phase, self.phase_since = phase, t


def inside_field(x: float, y: float, margin: float = 0.0) -> bool:
    return abs(x) <= HALF_LENGTH - margin and abs(y) <= HALF_WIDTH - margin
