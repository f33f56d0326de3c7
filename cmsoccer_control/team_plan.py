"""One frame of team play: candidates, selection and every robot's target. Pure.

The team node and the ROS-free quick match (bench/quick_match.py) both call
`plan_frame`; the node only turns messages into its arguments and its result
into messages. The per-frame steps (paper 4.2, plus the roles the paper
leaves open, see `roles`):

1. the n^2 candidates over the attackers (every robot but the goalie), with
   T_hat from the motion controller's own functions: the intercept time t*
   of the ball's predicted path for the attacker, T_hat to the pass lead
   point for a receiver;
2. selection: the paper's Value = Pr / T_hat (with hysteresis), or one of
   the two baselines;
3. targets: the active agent gets the ball's predicted path as f(t) with
   theta* of the chosen shot or pass; the receiver, goalie, defender and
   supporters get positions, handed out by least total distance.

Beyond the paper (each a TeamParams field, 0/False = off; bench/quick_match.py
measured each over 16 to 96 seeded matches, README "Team play"): `pressers` more
robots go for the ball with theta* of the shot; within `clear_radius` of our
goal theta* points straight away from our goal; a ball in our defense area
(`area_depth` x 2 `area_half_width`) is the goalie's, the field players wait
outside it; `goalie_predict` puts the goalie where the ball's path crosses
its line; `shoot_at_meeting` aims and values each attacker's shot from where it
will meet the ball (`meeting_points`) rather than from the ball now; `shoot_sections`
lets each attacker's shot take whichever of the ball's aims (any open section, or a post
of a blocked goal) has the highest Pr_shoot / T_hat; `pressers_own_aim` has each presser push
along its own shot's theta* (the aim the selection would give it as the shooter) instead of the
widest section's. Both go beyond the paper and are on by default (since 25 Dec, after the pressers run,
fixed in advance, in docs/team_play.md); with both off, every shot and push aims at the widest section's
bisector (the paper's Fig. 6).

A target is either a stationary (x*, y*, theta*) tuple or an (N, 3) array
f(k DT), k = 0..N-1 (a trajectory, as `motion.control_step` takes it).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

import numpy as np

from cmsoccer_control import roles
from cmsoccer_control.motion import TimeWeights, intercept, time_estimate
from cmsoccer_control.team_play import (Candidate, HysteresisSelector, ProbabilityParams,
                                        enumerate_candidates, pass_direction, select_always_shoot,
                                        select_pass_nearest, shoot_direction)
from cmsoccer_msgs_py.field import goal_attacked_by, goal_defended_by

DT = 1.0 / 30.0
SELECTORS = ("paper", "always_shoot", "pass_nearest")


@dataclass(frozen=True)
class TeamParams:
    """team: our colour; selector: one of SELECTORS; goalie_id: our keeper (not an
    attacker); pass_lead: m in front of the receiver; horizon: s of the t* search."""

    team: str = "yellow"
    selector: str = "paper"
    goalie_id: int = 0
    pass_lead: float = 0.05
    horizon: float = 2.0
    pressers: int = 3
    clear_radius: float = 0.5
    area_depth: float = 0.25
    area_half_width: float = 0.45
    goalie_predict: bool = True
    shoot_at_meeting: bool = False
    shoot_sections: bool = True
    pressers_own_aim: bool = True

    def __post_init__(self) -> None:
        if self.selector not in SELECTORS:
            raise ValueError(f"selector must be one of {SELECTORS}, got {self.selector!r}")


@dataclass(frozen=True)
class Plan:
    """targets: robot id -> stationary tuple or (N, 3) trajectory; roles: id -> role;
    candidates and the index of the chosen one (None: nothing chosen)."""

    targets: dict
    roles: dict
    candidates: list
    chosen: Optional[int]


def _with_heading(path: np.ndarray, theta: float) -> np.ndarray:
    """The ball's (K, 2) path as a (K, 3) target f(t) with the same theta* at every t."""
    return np.column_stack([path, np.full(len(path), theta)])


def formation(ids, team: str, goalie_id: int) -> Plan:
    """No ball estimate: the goalie in its goal, the others on the goal-centre line."""
    targets = {i: roles.goalie_target((0.0, 0.0), team) if i == goalie_id
               else roles.defender_target((0.0, 0.0), team, 0.2 + 0.15 * i) for i in ids}
    return Plan(targets, {i: roles.GOALIE if i == goalie_id else roles.DEFENDER for i in ids}, [], None)


def select(cands: Sequence[Candidate], attackers: Mapping[int, Sequence[float]], selector: str,
           paper: HysteresisSelector) -> Optional[int]:
    """Index of the chosen candidate with the given selector (None if there are none)."""
    if not cands:
        return None
    if selector == "always_shoot":
        return select_always_shoot(cands)
    if selector == "pass_nearest":
        return select_pass_nearest(cands, attackers)
    return paper.select(cands)


def clearing_direction(ball, team: str, radius: float) -> Optional[float]:
    """Beyond the paper: within `radius` of our goal centre the ball is cleared, pushed straight
    away from our goal (theta* = the direction from our goal centre to the ball), so that the
    robot comes in between ball and goal and never pushes the ball across the goal mouth.
    None outside the radius (or radius <= 0)."""
    gx, gy = goal_defended_by(team).centre
    dx, dy = ball[0] - gx, ball[1] - gy
    if radius <= 0.0 or math.hypot(dx, dy) > radius:
        return None
    return math.atan2(dy, dx) if (dx, dy) != (0.0, 0.0) else (0.0 if gx < 0 else math.pi)


def _slots(n: int, ball, path, opponents, goal, params: TeamParams, clear: Optional[float],
           in_area: bool) -> list:
    """The n places for the robots without a role yet, as (role, target): pressers first (the ball's
    path, pushed towards the goal; none while the ball is in our defense area), then a defender,
    then supporters."""
    slots = []
    if params.pressers > 0 and n and not in_area:
        th = shoot_direction(ball, goal, opponents).theta_star if clear is None else clear
        for _ in range(min(params.pressers, n)):
            slots.append((roles.PRESSER, _with_heading(path, th)))
    k = 0
    while len(slots) < n:
        if not any(r == roles.DEFENDER for r, _ in slots):
            slots.append((roles.DEFENDER, roles.defender_target(ball, params.team)))
        else:
            slots.append((roles.SUPPORT, roles.support_target(ball, params.team, k=k)))
            k += 1
    return slots


def _area(target, params: TeamParams):
    """A field player's position kept out of our defense area (trajectories are left alone)."""
    if isinstance(target, np.ndarray) or params.area_depth <= 0.0:
        return target
    return roles.outside_defense_area(target, params.team, params.area_depth, params.area_half_width)


def _assign(ids, poses, slots) -> list:
    """slots reordered to match ids so that the summed distance to the places is least."""
    if len(ids) <= 1:
        return list(slots)

    def place(target):
        return target[0] if isinstance(target, np.ndarray) else target

    best = min(itertools.permutations(range(len(slots)), len(ids)),
               key=lambda perm: sum(math.dist(poses[i][:2], place(slots[j][1])[:2]) for i, j in zip(ids, perm)))
    return [slots[j] for j in best]


def meeting_points(attackers: Mapping[int, Sequence[float]], path: np.ndarray, goal, opponents,
                   weights: TimeWeights, prob: ProbabilityParams, horizon: float) -> dict:
    """`shoot_at_meeting`: where each attacker will meet the ball to shoot, id -> (x, y).

    Its intercept (t* of section 3.3) of the ball's path with theta* of the shot from the ball
    gives a first point; the shot aimed from there has another theta*, so the intercept is run
    once more with that one, and the point it gives is the attacker's (one refinement: the shot
    that `enumerate_candidates` then aims from it differs from that theta* only by how far the
    two points differ). An attacker with no intercept within `horizon` in either step is left
    out (its shot stays the ball's).
    """
    def meet(pose, theta):
        res = intercept(pose, _with_heading(path, theta), weights, DT, horizon)
        return res.target[:2] if res.found else None

    r = prob.opponent_radius
    th0 = shoot_direction(path[0], goal, opponents, robot_radius=r).theta_star
    out = {}
    for i, pose in attackers.items():
        first = meet(pose, th0)
        if first is None:
            continue
        second = meet(pose, shoot_direction(first, goal, opponents, robot_radius=r).theta_star)
        if second is not None:
            out[i] = second
    return out


def plan_frame(poses: Mapping[int, Sequence[float]], path: np.ndarray, opponents: np.ndarray,
               weights: TimeWeights, prob: ProbabilityParams, params: TeamParams,
               paper: HysteresisSelector) -> Plan:
    """One frame of team play (see the module docstring).

    poses: our visible robots, id -> (x, y, phi); path: (K+1, 2) ball positions
    at t = k DT, k = 0..K (row 0 is now); opponents: (M, 2) centres; paper: the
    hysteresis selector, whose state carries over between frames.
    """
    goal = goal_attacked_by(params.team)
    ball = (float(path[0, 0]), float(path[0, 1]))
    attackers = {i: q for i, q in poses.items() if i != params.goalie_id}

    def t_hat(robot_id, point, theta):
        pose = poses[robot_id]
        if point[0] == ball[0] and point[1] == ball[1]:  # the ball itself: it moves, intercept it
            f = _with_heading(path, theta)
            res = intercept(pose, f, weights, DT, params.horizon)
            return res.t_star if res.found else max(res.t_hat, params.horizon)
        return time_estimate(pose, (point[0], point[1], theta), weights)

    meeting = (meeting_points(attackers, path, goal, opponents, weights, prob, params.horizon)
               if params.shoot_at_meeting and attackers else None)
    cands = enumerate_candidates(attackers, ball, goal, opponents, t_hat, prob,
                                 lead=params.pass_lead, meeting=meeting,
                                 sections=params.shoot_sections) if attackers else []
    chosen = select(cands, attackers, params.selector, paper)
    active = receiver = None
    targets: dict = {}
    clear = clearing_direction(ball, params.team, params.clear_radius)
    in_area = params.area_depth > 0.0 and roles.in_defense_area(ball, params.team, params.area_depth,
                                                                 params.area_half_width)
    if chosen is not None:
        c = cands[chosen]
        active, receiver = c.attacker, c.receiver
        th = c.theta_star if clear is None else clear
        if in_area:  # the goalie clears; the active robot waits at the edge of the area
            targets[active] = _area(roles.defender_target(ball, params.team, gap=0.2), params)
        else:
            targets[active] = _with_heading(path, th)
    assigned = {i: roles.GOALIE for i in poses if i == params.goalie_id}
    if active is not None:
        assigned[active] = roles.ACTIVE
    if receiver is not None:
        assigned[receiver] = roles.RECEIVER
        th = pass_direction(ball, poses[receiver][:2], params.pass_lead, goal=goal)
        lead = (poses[receiver][0] + params.pass_lead * math.cos(th),
                poses[receiver][1] + params.pass_lead * math.sin(th))
        targets[receiver] = _area(roles.receiver_target(poses[receiver][:2], lead, params.team), params)
    for i in assigned:
        if assigned[i] == roles.GOALIE and in_area:
            th = clearing_direction(ball, params.team, math.inf)
            targets[i] = _with_heading(path, th)
        elif assigned[i] == roles.GOALIE:
            targets[i] = roles.goalie_target(ball, params.team, path if params.goalie_predict else None)
    rest = sorted(i for i in poses if i not in assigned)
    slots = _slots(len(rest), ball, path, opponents, goal, params, clear, in_area)
    own = _own_aims(cands) if params.pressers_own_aim and clear is None else {}
    for i, (role, target) in zip(rest, _assign(rest, poses, slots)):
        assigned[i] = role
        if role == roles.PRESSER and i in own:
            target = _with_heading(path, own[i])
        targets[i] = _area(target, params)
    return Plan(targets, assigned, cands, chosen)


def _own_aims(cands: Sequence[Candidate]) -> dict:
    """`pressers_own_aim`: attacker id -> theta* of its own shot candidate (where finite)."""
    return {c.attacker: c.theta_star for c in cands if c.action == "shoot" and math.isfinite(c.theta_star)}
