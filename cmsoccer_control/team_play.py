"""Team play of CMUnited-98: shooting, passing and action selection.

Pure numpy/math, no ROS. Implements section 4 of M. Bowling and M. Veloso,
"Motion Control in Dynamic Multi-Robot Environments" (RoboCup-98):

* 4.1 Individual behaviours. Shooting and passing both push the ball, so the
  positional part of their target is the ball; this module computes the
  directional part theta*:
  - `shoot_direction`: the bisector of the largest unblocked angular section
    of the opponent goal, as seen from the ball (Fig. 6);
  - `pass_direction`: a direction a small amount in front of the receiver.
* 4.2 Team behaviour, decision-theoretic action selection. With n attackers
  there are n^2 choices (each shoots, or passes to one of the n-1 others who
  then shoots), valued by

      Value_pass  = Pr_pass * Pr_shoot / T_hat(f_pass)
      Value_shoot = Pr_shoot / T_hat(f_shoot)

  (`Candidate`, `action_values`, `select_action`, `enumerate_candidates`).
  The paper says only that "a heuristic function" gives the probabilities;
  `pr_shoot` and `pr_pass` are this package's own documented heuristics.
* The paper re-decides every control cycle (about 30 Hz). `select_with_
  hysteresis` / `HysteresisSelector` are an addition (not in the paper) that
  keeps the quick re-decision but stops the choice flapping between two
  nearly equal actions.

Frame and units: the `field` frame of `cmsoccer_msgs_py.field` (metres,
radians, angles in (-pi, pi]).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field as dc_field, fields
from typing import Callable, Iterable, Mapping, Optional, Sequence

import numpy as np

from cmsoccer_msgs_py.field import BALL_RADIUS, ROBOT_RADIUS, Goal, wrap_angle

__all__ = [
    "ShotAim",
    "shoot_direction",
    "pass_direction",
    "ProbabilityParams",
    "pr_shoot",
    "pr_shoot_from",
    "shot_features",
    "pr_pass",
    "pr_pass_from",
    "lane_gaps",
    "pass_back",
    "Candidate",
    "action_values",
    "select_action",
    "enumerate_candidates",
    "select_with_hysteresis",
    "HysteresisSelector",
]

# Open sections narrower than this (rad) are treated as closed: they are
# numerical slivers between two tangent discs, not a place to shoot at.
_MIN_SECTION = 1e-9


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------

def _xy(p) -> tuple[float, float]:
    """First two components of a point or pose as floats."""
    return (float(p[0]), float(p[1]))


def _opponent_array(opponents) -> np.ndarray:
    """Opponent centres as an (N, 2) float array (N may be 0)."""
    if opponents is None:
        return np.zeros((0, 2))
    arr = np.asarray(opponents, dtype=float)
    if arr.size == 0:
        return np.zeros((0, 2))
    arr = arr.reshape(-1, arr.shape[-1]) if arr.ndim > 1 else arr.reshape(1, -1)
    if arr.shape[1] < 2:
        raise ValueError(f"opponents must be (N, 2) centres, got shape {arr.shape}")
    return arr[:, :2]


def _goal_outward_sign(goal: Goal) -> float:
    """+1 if the goal is at +x (the field lies at x < goal.x), else -1."""
    return 1.0 if goal.x >= 0.0 else -1.0


def _not_in_front(point, goal: Goal) -> bool:
    """Whether `point` (x, ...) is on or behind the goal line: no mouth to shoot through from it."""
    return _goal_outward_sign(goal) * (point[0] - goal.x) >= 0.0


def _subtract(intervals: list[tuple[float, float]], lo: float, hi: float) -> list[tuple[float, float]]:
    """Remove the closed interval [lo, hi] from a list of disjoint intervals."""
    out: list[tuple[float, float]] = []
    for a, b in intervals:
        if hi <= a or lo >= b:  # no overlap
            out.append((a, b))
            continue
        if lo > a:
            out.append((a, lo))
        if hi < b:
            out.append((hi, b))
    return out


# ---------------------------------------------------------------------------
# 4.1 shooting
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ShotAim:
    """Result of `shoot_direction` (section 4.1, Fig. 6).

    theta_star: push direction for the shot, field frame (rad).
    width: angular width (rad) of the open section theta_star bisects; 0 when
        the goal is fully blocked.
    blocked: True when no open section is left.
    sections: every open section as (start, end) field-frame angles with
        start counter-clockwise-before end (end may exceed pi by wrap; use
        `wrap_angle` to display). For plotting Fig. 6 and for `shot_aims`.
    """

    theta_star: float
    width: float
    blocked: bool
    sections: tuple[tuple[float, float], ...] = dc_field(default=())


def shoot_direction(ball, goal: Goal, opponents, robot_radius: float = ROBOT_RADIUS) -> ShotAim:
    """Shot direction: bisector of the largest unblocked goal section (paper 4.1, Fig. 6).

    Seen from the ball, the goal mouth (posts at (goal.x, goal.y_low) and
    (goal.x, goal.y_high)) spans an angular interval. Every opponent is a disc
    of radius robot_radius + BALL_RADIUS (the ball's centre must clear the
    robot by the ball's radius); a disc at distance d and bearing beta blocks
    [beta - asin(r/d), beta + asin(r/d)]. All blocked intervals are
    subtracted from the goal interval; theta* bisects the widest remaining
    section.

    All angles are computed relative to the direction from the ball to the
    goal centre, so a goal at -x (angles around +-pi) needs no special case.

    Decisions:
    * Opponents considered: a disc that is not entirely behind the ball
      (along the ball->goal-line x direction) and not entirely behind the goal
      line. Discs behind the ball cannot overlap the goal interval anyway.
      A disc straddling the goal line counts as a full blocker (conservative).
    * Ball inside (or touching) a disc, d <= r: asin is clamped to pi/2, the
      disc blocks the half-plane towards its centre; d == 0 blocks everything.
    * Ties between equally wide sections: the one whose bisector is nearer the
      goal centre direction, then the one at the lower (clockwise) angle.
    * Fully blocked goal: blocked=True, width=0, theta* = direction from the
      ball to the goal centre (push at the goal anyway; the value of the shot
      is zero through `pr_shoot`).
    * Ball not strictly in front of the goal line (on it or behind it): there
      is no mouth to aim through; blocked=True, width=0, theta* = the goal's
      outward direction (0 for the goal at +x, pi for the goal at -x).
    """
    bx, by = _xy(ball)
    s = _goal_outward_sign(goal)
    if _not_in_front((bx, by), goal):
        return ShotAim(theta_star=wrap_angle(0.0 if s > 0 else math.pi), width=0.0, blocked=True)

    cx, cy = goal.centre
    ref = math.atan2(cy - by, cx - bx)  # direction to the goal centre
    a1 = wrap_angle(math.atan2(goal.y_low - by, goal.x - bx) - ref)
    a2 = wrap_angle(math.atan2(goal.y_high - by, goal.x - bx) - ref)
    lo, hi = min(a1, a2), max(a1, a2)
    open_: list[tuple[float, float]] = [(lo, hi)] if hi > lo else []

    r = float(robot_radius) + BALL_RADIUS
    for ox, oy in _opponent_array(opponents):
        if s * (ox - bx) <= -r:       # entirely behind the ball
            continue
        if s * (ox - goal.x) >= r:    # entirely behind the goal line
            continue
        dx, dy = ox - bx, oy - by
        d = math.hypot(dx, dy)
        if d == 0.0:
            beta, half = 0.0, math.pi
        else:
            beta = wrap_angle(math.atan2(dy, dx) - ref)
            half = math.asin(min(1.0, r / d))
        # The goal interval lies inside (-pi/2, pi/2); subtract the wrapped
        # copies as well so that a blocked interval crossing +-pi is exact.
        for k in (-2.0 * math.pi, 0.0, 2.0 * math.pi):
            open_ = _subtract(open_, beta - half + k, beta + half + k)

    open_ = [(a, b) for a, b in open_ if b - a > _MIN_SECTION]
    sections = tuple((ref + a, ref + b) for a, b in open_)
    if not open_:
        return ShotAim(theta_star=wrap_angle(ref), width=0.0, blocked=True, sections=sections)
    a, b = min(open_, key=lambda ab: (-(ab[1] - ab[0]), abs(0.5 * (ab[0] + ab[1])), ab[0]))
    return ShotAim(theta_star=wrap_angle(ref + 0.5 * (a + b)), width=b - a, blocked=False,
                   sections=sections)


def shot_aims(ball, goal: Goal, aim: ShotAim, post_margin: float = 2 * BALL_RADIUS
              ) -> list[tuple[float, float]]:
    """Every direction a shot from `ball` may take, as (theta, open width w), beyond the paper.

    `aim` is `shoot_direction(ball, ...)`; its own (theta*, width) comes first. With the goal
    open, the bisector of every other open section follows, with that section's width. With the
    goal fully blocked every aim at the mouth is as blocked (w = 0): the goal centre and a point
    `post_margin` inside either post, so that a robot on one side may push at the near post
    rather than come round to the centre. A ball on or behind the goal line has only `aim`.
    """
    out = [(aim.theta_star, aim.width)]
    bx, by = _xy(ball)
    if _not_in_front((bx, by), goal):
        return out
    if aim.blocked:
        half = 0.5 * (goal.y_high - goal.y_low) - float(post_margin)
        cy = goal.centre[1]
        others = [(math.atan2(cy + dy - by, goal.x - bx), 0.0) for dy in (-half, half)]
    else:
        others = [(wrap_angle(0.5 * (lo + hi)), hi - lo) for lo, hi in aim.sections]
    out += [(th, w) for th, w in others if abs(wrap_angle(th - aim.theta_star)) > 1e-9]
    return out


def best_aim(values: Sequence[float], margin: float = 0.10) -> int:
    """Index of the aim to shoot at, given each aim's Pr_shoot / T_hat (`shot_aims` order).

    The first (the paper's theta*) unless another's value exceeds (1 + margin) times its value:
    the largest such one (ties to the lower index). The margin keeps a robot from flapping
    between two aims of nearly the same value. Non-finite values count as 0.
    """
    v = [x if math.isfinite(x) else 0.0 for x in values]
    best = 0
    for i in range(1, len(v)):
        if v[i] > (1.0 + margin) * v[0] and v[i] > v[best]:
            best = i
    return best


# ---------------------------------------------------------------------------
# 4.1 passing
# ---------------------------------------------------------------------------

def _lead_point(receiver_xy, lead: float, receiver_heading: Optional[float],
                goal: Optional[Goal]) -> tuple[float, float]:
    """The point `lead` m in front of the receiver (see `pass_direction`)."""
    rx, ry = receiver_xy
    ux = uy = 0.0
    if goal is not None:
        gx, gy = goal.centre
        n = math.hypot(gx - rx, gy - ry)
        if n > 0.0:
            ux, uy = (gx - rx) / n, (gy - ry) / n
    elif receiver_heading is not None:
        ux, uy = math.cos(receiver_heading), math.sin(receiver_heading)
    return (rx + float(lead) * ux, ry + float(lead) * uy)


def pass_direction(ball, receiver, lead: float = 0.05, receiver_heading: Optional[float] = None,
                   goal: Optional[Goal] = None) -> float:
    """Pass direction: towards a point `lead` metres in front of the receiver (paper 4.1).

    "In front of" the receiver is, in order of preference:
    * towards the centre of `goal` (the goal the passing team attacks) if
      `goal` is given: the receiver then meets the ball on its way to shoot;
    * along `receiver_heading` (rad, field frame) if given;
    * nowhere: no lead, theta* points at the receiver itself.
    `receiver` may be (x, y) or a pose (x, y, phi); phi is NOT used implicitly,
    pass it as receiver_heading if that is the intended "front".

    Degenerate cases: a receiver at the goal centre gets no lead; if the ball
    is exactly on the lead point, the direction to the receiver is used; if
    the ball is also on the receiver, 0.0 is returned.
    """
    bx, by = _xy(ball)
    rx, ry = _xy(receiver)
    px, py = _lead_point((rx, ry), lead, receiver_heading, goal)
    if px == bx and py == by:
        px, py = rx, ry
    if px == bx and py == by:
        return 0.0
    return math.atan2(py - by, px - bx)


# ---------------------------------------------------------------------------
# 4.2 success probabilities (the paper's "heuristic function")
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ProbabilityParams:
    """Parameters of the success-probability heuristics `pr_shoot` / `pr_pass`.

    The paper (4.2) only says CMUnited-98 "uses a heuristic function"; these
    are this package's own choices, set by judgement, not taken from the paper.

    Shooting (see `pr_shoot`):
      shoot_max = 0.95         best possible Pr_shoot (never certain)
      shoot_width_ref = 0.15   rad; open width at which the angle factor is 1-1/e
      shoot_dist_free = 0.5    m; no distance penalty closer than this to the goal
      shoot_dist_scale = 1.5   m; e-folding length of the distance penalty
      shoot_blocked = 0.3      the angle factor of a fully blocked goal: a pushed
                               ball that meets a blocker is deflected, not
                               stopped, and scrambles near the goal score too
    Passing (see `pr_pass`):
      pass_max = 0.95          best possible Pr_pass
      pass_block = 0.95        probability an opponent right on the pass line
                               stops the ball
      pass_lane_width = 0.15   m; Gaussian width of the lane around the line
      pass_dist_free = 0.5     m; no length penalty for passes shorter than this
      pass_dist_scale = 2.0    m; e-folding length of the length penalty
      pass_time_scale = 3.0    s; e-folding time of the receiver-time penalty
      pass_back_scale = 0.3    m; e-folding length of the penalty on a pass whose
                               receiver is farther from the attacked goal than
                               the ball (0 = no penalty)
    Both:
      opponent_radius = ROBOT_RADIUS  m; opponent disc radius (the ball's
                               radius is added where the ball must pass by)
    """

    shoot_max: float = 0.95
    shoot_width_ref: float = 0.15
    shoot_dist_free: float = 0.5
    shoot_dist_scale: float = 1.5
    shoot_blocked: float = 0.3
    pass_max: float = 0.95
    pass_block: float = 0.95
    pass_lane_width: float = 0.15
    pass_dist_free: float = 0.5
    pass_dist_scale: float = 2.0
    pass_time_scale: float = 3.0
    pass_back_scale: float = 0.3
    opponent_radius: float = ROBOT_RADIUS

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"ProbabilityParams.{f.name} must be a finite number, got {v!r}")
        for name in ("shoot_max", "shoot_blocked", "pass_max", "pass_block"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"ProbabilityParams.{name} must be in [0, 1], got {getattr(self, name)!r}")
        for name in ("shoot_width_ref", "shoot_dist_scale", "pass_lane_width",
                     "pass_dist_scale", "pass_time_scale"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"ProbabilityParams.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("shoot_dist_free", "pass_dist_free", "pass_back_scale", "opponent_radius"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"ProbabilityParams.{name} must be >= 0, got {getattr(self, name)!r}")

    @classmethod
    def from_dict(cls, d: Optional[Mapping[str, object]]) -> "ProbabilityParams":
        """Build from a config mapping (e.g. YAML); missing keys keep their defaults.

        Unknown keys raise ValueError naming them (a typo in the config must
        not silently fall back to a default). Values are converted with float().
        """
        d = dict(d or {})
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown ProbabilityParams keys: {', '.join(map(str, unknown))} "
                             f"(known: {', '.join(sorted(known))})")
        kwargs = {}
        for k, v in d.items():
            if isinstance(v, bool):
                raise ValueError(f"ProbabilityParams.{k} must be a number, got {v!r}")
            try:
                kwargs[k] = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"ProbabilityParams.{k} must be a number, got {v!r}") from None
        return cls(**kwargs)


def pr_shoot_from(width, distance, params: ProbabilityParams = ProbabilityParams()):
    """`pr_shoot`'s formula from its two features: the open width w (rad) and the distance D (m)
    from the ball to the goal centre (scalars or numpy arrays of the same shape).

        a = 1 - exp(-w / shoot_width_ref)  (0 for w <= 0)
        Pr_shoot = shoot_max * (shoot_blocked + (1 - shoot_blocked) a)
                             * exp(-max(0, D - shoot_dist_free) / shoot_dist_scale)

    clipped to [0, 1]. Split out of `pr_shoot` so that its parameters can be fitted to shot
    outcomes (`pr_fit`) without recomputing the geometry for every trial.
    """
    w = np.asarray(width, float)
    d = np.asarray(distance, float)
    p_angle = np.where(w > 0.0, 1.0 - np.exp(-np.maximum(w, 0.0) / params.shoot_width_ref), 0.0)
    p_angle = params.shoot_blocked + (1.0 - params.shoot_blocked) * p_angle
    p_dist = np.exp(-np.maximum(0.0, d - params.shoot_dist_free) / params.shoot_dist_scale)
    p = np.clip(params.shoot_max * p_angle * p_dist, 0.0, 1.0)
    return float(p) if p.ndim == 0 else p


def shot_features(ball, goal: Goal, aim: ShotAim) -> tuple[float, float]:
    """(w, D) of a shot from `ball`: the open width of `aim` and the distance to the goal centre;
    (nan, nan) for a ball on or behind the goal line, where `pr_shoot` is 0 whatever its parameters."""
    bx, by = _xy(ball)
    if _not_in_front((bx, by), goal):
        return math.nan, math.nan
    cx, cy = goal.centre
    return float(aim.width), math.hypot(cx - bx, cy - by)


def _pr_shoot_from_aim(aim: ShotAim, ball, goal: Goal, params: ProbabilityParams) -> float:
    w, d = shot_features(ball, goal, aim)
    if math.isnan(d):
        return 0.0                                   # on or behind the goal line
    return pr_shoot_from(w, d, params)


def pr_shoot(ball, goal: Goal, opponents, params: ProbabilityParams = ProbabilityParams()) -> float:
    """Heuristic probability that a shot from `ball` scores (paper 4.2, "heuristic function").

        w = shoot_direction(ball, goal, opponents, params.opponent_radius).width
        D = |goal centre - ball|
        a = 1 - exp(-w / shoot_width_ref)
        Pr_shoot = shoot_max * (shoot_blocked + (1 - shoot_blocked) a)
                             * exp(-max(0, D - shoot_dist_free) / shoot_dist_scale)

    In [0, shoot_max]; strictly increasing in the open width w; for a fully
    blocked goal shoot_max * shoot_blocked * the distance factor (0 with
    shoot_blocked = 0); 0 for a ball not in front of the goal line;
    non-increasing in D.
    """
    aim = shoot_direction(ball, goal, opponents, robot_radius=params.opponent_radius)
    return _pr_shoot_from_aim(aim, ball, goal, params)


def pr_pass(ball, receiver, opponents, receiver_time: float,
            params: ProbabilityParams = ProbabilityParams(), goal: Optional[Goal] = None) -> float:
    """Heuristic probability that a pass from `ball` to `receiver` arrives (paper 4.2).

    For every opponent whose centre projects strictly between the ball and
    the receiver on the segment ball->receiver (others are ignored), with
    e_i its perpendicular distance to the segment and
    gap_i = max(0, e_i - (opponent_radius + BALL_RADIUS)):

        p_clear = prod_i (1 - pass_block * exp(-(gap_i / pass_lane_width)^2))
        p_len   = exp(-max(0, L - pass_dist_free) / pass_dist_scale),  L = |receiver - ball|
        p_recv  = exp(-max(0, receiver_time) / pass_time_scale)
        p_back  = exp(-max(0, |goal - receiver| - |goal - ball|) / pass_back_scale)
        Pr_pass = pass_max * p_clear * p_len * p_recv * p_back

    p_back (1 without `goal` or with pass_back_scale = 0) is not about the
    ball arriving: a pass back, away from the goal being attacked, makes the
    attacker circle the ball and hands the opponents a ball nearer our goal;
    pushed rather than kicked, such a pass rarely pays.

    `receiver_time` is the receiver's estimated time (s) to get to the ball's
    arrival point; a NaN or infinite time gives 0 (the receiver cannot get
    there). In [0, pass_max]; lower with an opponent nearer the line, a longer
    pass or a slower receiver.
    """
    t = float(receiver_time)
    if not math.isfinite(t):
        return 0.0
    back = pass_back(ball, receiver, goal) if goal is not None else -math.inf
    return pr_pass_from(math.dist(_xy(ball), _xy(receiver)), lane_gaps(ball, receiver, opponents,
                                                                        params.opponent_radius), t, back, params)


def pr_pass_from(length, gaps, receiver_time, back, params: ProbabilityParams = ProbabilityParams()):
    """`pr_pass`'s formula from its features: the pass length L (m), the lane gaps gap_i (m) of the
    opponents between ball and receiver, the receiver's time (s) and `pass_back` (m; -inf for no
    goal). Scalars give a float; for n passes give L, time and back as (n,) arrays and gaps as
    (n, m), padded with inf (an inf gap, no opponent, leaves p_clear alone). A time that is not
    finite gives 0. Split out of `pr_pass` so that its parameters can be fitted to pass outcomes
    (`pr_fit.fit_pr_pass`) without recomputing the geometry for every trial. (numpy's exp may
    differ from math.exp in the last bits, so Pr_pass before 0475fe7 can differ by rounding.)
    """
    length = np.asarray(length, float)
    t = np.asarray(receiver_time, float)
    back = np.asarray(back, float)
    g = np.asarray(gaps, float)
    g = g.reshape(*length.shape, -1) if g.size else np.full((*length.shape, 1), np.inf)   # no gaps: none in a lane
    block = params.pass_block * np.exp(-(g / params.pass_lane_width) ** 2)   # 0 for an inf gap
    p_clear = np.prod(1.0 - block, axis=-1)
    # fmax/fmin treat NaN as Python's max/min do in `pr_pass`'s terms: max(0, nan) is 0
    p_len = np.exp(-np.fmax(0.0, length - params.pass_dist_free) / params.pass_dist_scale)
    p_recv = np.exp(-np.fmax(0.0, t) / params.pass_time_scale)
    p_back = np.exp(-np.fmax(0.0, back) / params.pass_back_scale) if params.pass_back_scale > 0.0 else 1.0
    p = np.fmin(1.0, np.fmax(0.0, params.pass_max * p_clear * p_len * p_recv * p_back))
    p = np.where(np.isfinite(t), p, 0.0)
    return float(p) if p.ndim == 0 else p


def lane_gaps(ball, receiver, opponents, opponent_radius: float) -> list[float]:
    """`pr_pass`'s gap_i of every opponent whose centre projects strictly between the ball and the
    receiver: its distance to the segment less opponent_radius + BALL_RADIUS, floored at 0."""
    bx, by = _xy(ball)
    rx, ry = _xy(receiver)
    vx, vy = rx - bx, ry - by
    length = math.hypot(vx, vy)
    if length == 0.0:
        return []
    ux, uy = vx / length, vy / length
    r = opponent_radius + BALL_RADIUS
    return [max(0.0, abs((ox - bx) * uy - (oy - by) * ux) - r) for ox, oy in _opponent_array(opponents)
            if 0.0 < (ox - bx) * ux + (oy - by) * uy < length]


def pass_back(ball, receiver, goal: Goal) -> float:
    """How much farther from the attacked goal's centre the receiver is than the ball, m (negative:
    a forward pass); `pr_pass`'s p_back penalises the positive part."""
    gx, gy = goal.centre
    return math.dist((gx, gy), _xy(receiver)) - math.dist((gx, gy), _xy(ball))


# ---------------------------------------------------------------------------
# 4.2 action values and selection
# ---------------------------------------------------------------------------

ActionKey = tuple  # (attacker, action, receiver)


@dataclass(frozen=True)
class Candidate:
    """One of the n^2 action choices of paper 4.2 (a row of Table 1).

    attacker: id of the robot that goes to the ball.
    action: 'shoot' or 'pass'.
    receiver: id of the pass receiver (None for 'shoot').
    pr_pass: Pr_pass (None for 'shoot').
    pr_shoot: Pr_shoot of the shot that ends the action (the receiver's shot
        for a pass).
    t_hat: T_hat(f_shoot) or T_hat(f_pass), seconds: the attacker's time to
        reach the ball with the push direction of its behaviour.
    theta_star: that push direction (rad, field frame); nan if unknown.
    receiver_time: for a pass, the receiver's time (s) to be at the arrival point ready to
        shoot, as Pr_pass took it; nan for a shot or if unknown.
    """

    attacker: int
    action: str
    receiver: Optional[int]
    pr_pass: Optional[float]
    pr_shoot: float
    t_hat: float
    theta_star: float = math.nan
    receiver_time: float = math.nan

    def __post_init__(self) -> None:
        if self.action == "shoot":
            if self.receiver is not None or self.pr_pass is not None:
                raise ValueError("a 'shoot' candidate has no receiver and no pr_pass")
        elif self.action == "pass":
            if self.receiver is None or self.pr_pass is None:
                raise ValueError("a 'pass' candidate needs a receiver and a pr_pass")
            if self.receiver == self.attacker:
                raise ValueError("an attacker cannot pass to itself")
        else:
            raise ValueError(f"action must be 'shoot' or 'pass', got {self.action!r}")

    @property
    def key(self) -> ActionKey:
        """(attacker, action, receiver): identifies the choice across frames."""
        return (self.attacker, self.action, self.receiver)


def _value(c: Candidate) -> float:
    t = float(c.t_hat)
    if not math.isfinite(t) or t <= 0.0:
        return 0.0
    p = float(c.pr_shoot) if c.action == "shoot" else float(c.pr_pass) * float(c.pr_shoot)
    if not math.isfinite(p):
        return 0.0
    return p / t


def action_values(candidates: Iterable[Candidate]) -> list[float]:
    """Values of paper 4.2: Value_pass = Pr_pass*Pr_shoot/T_hat(f_pass), Value_shoot = Pr_shoot/T_hat(f_shoot).

    A T_hat that is <= 0 or not finite (NaN, inf: the robot cannot do it) or
    a non-finite probability gives value 0: such a choice is never preferred
    to a valid one. Callers should therefore keep T_hat > 0 for a robot that
    is already in place (`enumerate_candidates` floors it at `min_time`).
    Probabilities are used as given (Table 1 values are not clamped).
    """
    return [_value(c) for c in candidates]


def select_action(candidates: Sequence[Candidate]) -> tuple[Optional[int], float]:
    """The largest-valued choice (paper 4.2): returns (index, value).

    Ties go to the lowest index; an empty list gives (None, 0.0). If every
    value is 0, index 0 is returned with value 0.0.
    """
    values = action_values(candidates)
    if not values:
        return None, 0.0
    best = 0
    for i, v in enumerate(values):
        if v > values[best]:
            best = i
    return best, values[best]


TimeFn = Callable[[int, tuple, float], float]


def enumerate_candidates(attackers: Mapping[int, Sequence[float]], ball, goal: Goal, opponents,
                         t_hat_fn: TimeFn, params: ProbabilityParams = ProbabilityParams(), *,
                         lead: float = 0.05, min_time: float = 1.0 / 30.0,
                         meeting: Optional[Mapping[int, Sequence[float]]] = None,
                         sections: bool = False) -> list[Candidate]:
    """All n^2 choices of paper 4.2 for n attackers, with their estimates.

    Order: attackers by ascending id; for each, its shot then its passes to
    the other attackers by ascending id (the order of Table 1).

    * shoot by a: theta* = shoot_direction(ball, ...).theta_star,
      Pr_shoot = pr_shoot(ball, ...), t_hat = t_hat_fn(a, ball, theta*)
      = T_hat(f_shoot).
    * pass a -> b: theta* = pass_direction(ball, b, lead, goal=goal) (a point
      `lead` m in front of b towards the attacked goal), t_hat =
      t_hat_fn(a, ball, theta*) = T_hat(f_pass); Pr_shoot = pr_shoot of a shot
      from b's position (x, y); Pr_pass = pr_pass(ball, b, ...,
      receiver_time) with receiver_time = t_hat_fn(b, q, theta_b), where q is
      the lead point in front of b (where the pass is aimed) and theta_b the
      shot direction from b's position: the time b needs to be at the
      arrival point ready to shoot.

    `attackers` maps id -> pose (x, y, phi) (only x, y are read here; the
    caller's `t_hat_fn(attacker_id, point, theta_star) -> seconds` knows the
    poses). Finite times are floored at `min_time` (default one vision frame)
    so a robot already in place keeps a finite, positive T_hat; non-finite
    times are kept and give value 0. Team-mates are not treated as blockers.

    `meeting` (optional, beyond the paper) maps an attacker id to the point (x, y) where it
    will meet the moving ball (its f(t*), `team_plan.meeting_points`); that attacker's shot is
    then aimed and its Pr_shoot taken from there instead of from the ball's present position,
    and its T_hat is taken with that aim. A meeting point on or behind the goal line (a ball
    already going in, where Pr_shoot is 0) is ignored: the ball's own shot is kept.

    `sections` (beyond the paper): an attacker whose shot is the ball's (no `meeting` point, or
    one that is ignored) takes, of the ball's `shot_aims`, the one with the highest Pr_shoot /
    T_hat (`best_aim`, 10 % margin): the bisector of another open section, or with the goal
    blocked a post, when the robot reaches the ball that much sooner for it. Its Pr_shoot is
    that aim's width at the ball's distance. An attacker whose shot is aimed from its meeting
    point keeps that aim.
    """
    ball_xy = _xy(ball)
    opp = _opponent_array(opponents)
    r_opp = params.opponent_radius

    def timed(aid: int, point, theta: float) -> float:
        t = float(t_hat_fn(aid, point, theta))
        return max(t, float(min_time)) if math.isfinite(t) else t

    ids = sorted(attackers)
    pos = {a: _xy(attackers[a]) for a in ids}
    shot_from_ball = shoot_direction(ball_xy, goal, opp, robot_radius=r_opp)
    pr_ball = _pr_shoot_from_aim(shot_from_ball, ball_xy, goal, params)
    choices = []                                     # (theta, Pr_shoot) of each of the ball's shot_aims
    if sections and not _not_in_front(ball_xy, goal):
        dist = shot_features(ball_xy, goal, shot_from_ball)[1]
        choices = [(th, pr_shoot_from(w, dist, params)) for th, w in shot_aims(ball_xy, goal, shot_from_ball)]
    shot_from = {a: shoot_direction(pos[a], goal, opp, robot_radius=r_opp) for a in ids}
    pr_from = {a: _pr_shoot_from_aim(shot_from[a], pos[a], goal, params) for a in ids}

    # a pass to b has the same direction, receiver time and Pr_pass whoever passes it
    pass_to = {}
    for b in ids:
        q = _lead_point(pos[b], lead, None, goal)  # where the pass is aimed
        t_recv = timed(b, q, shot_from[b].theta_star)
        pass_to[b] = (pass_direction(ball_xy, pos[b], lead=lead, goal=goal), t_recv,
                      pr_pass(ball_xy, pos[b], opp, t_recv, params, goal))

    out: list[Candidate] = []
    for a in ids:
        th, pr = shot_from_ball.theta_star, pr_ball
        meet = _xy(meeting[a]) if meeting is not None and a in meeting else None
        from_meeting = meet is not None and not _not_in_front(meet, goal)
        if from_meeting:
            aim = shoot_direction(meet, goal, opp, robot_radius=r_opp)
            th, pr = aim.theta_star, _pr_shoot_from_aim(aim, meet, goal, params)
        t_a = timed(a, ball_xy, th)
        if choices and not from_meeting:
            times = [t_a] + [timed(a, ball_xy, th_i) for th_i, _ in choices[1:]]
            k = best_aim([p / t if t > 0 else 0.0 for (_, p), t in zip(choices, times)])
            (th, pr), t_a = choices[k], times[k]
        out.append(Candidate(attacker=a, action="shoot", receiver=None, pr_pass=None,
                             pr_shoot=pr, t_hat=t_a, theta_star=th))
        for b in ids:
            if b == a:
                continue
            th, t_recv, p_pass = pass_to[b]
            out.append(Candidate(attacker=a, action="pass", receiver=b, pr_pass=p_pass, pr_shoot=pr_from[b],
                                 t_hat=timed(a, ball_xy, th), theta_star=th, receiver_time=t_recv))
    return out


# ---------------------------------------------------------------------------
# hysteresis (addition, not in the paper)
# ---------------------------------------------------------------------------

def select_with_hysteresis(candidates: Sequence[Candidate], previous_key: Optional[ActionKey],
                           margin: float = 0.10) -> tuple[Optional[int], Optional[ActionKey], bool]:
    """Select as in paper 4.2, but keep the previous choice unless clearly beaten.

    Not in the paper (which re-decides every frame): the previous choice
    (key = (attacker, action, receiver)) is kept while it is still among the
    candidates and the best value does not exceed its value by the relative
    `margin`, i.e. it is replaced only if best > (1 + margin) * current.
    A choice no longer among the candidates is replaced by the best one.
    Returns (index, key, switched); switched is True only when a previous key
    existed and the returned key differs (the first choice is not a switch).
    An empty list gives (None, None, False): nothing to select, the previous
    choice is dropped and that is not counted as a switch.
    """
    margin = float(margin)
    if not math.isfinite(margin) or margin < 0.0:
        raise ValueError(f"margin must be finite and >= 0, got {margin!r}")
    best, best_value = select_action(candidates)
    if best is None:
        return None, None, False
    best_key = candidates[best].key
    if previous_key is None:
        return best, best_key, False
    previous_key = tuple(previous_key)
    current = next((i for i, c in enumerate(candidates) if c.key == previous_key), None)
    if current is None:
        return best, best_key, True
    current_value = _value(candidates[current])
    if best_value > (1.0 + margin) * current_value:
        return best, best_key, best_key != previous_key
    return current, previous_key, False


class HysteresisSelector:
    """Stateful wrapper of `select_with_hysteresis` that also counts switches.

    selector = HysteresisSelector(margin=0.1)
    index = selector.select(candidates)   # each control cycle
    selector.key, selector.switches
    """

    def __init__(self, margin: float = 0.10) -> None:
        self.margin = float(margin)
        if not math.isfinite(self.margin) or self.margin < 0.0:
            raise ValueError(f"margin must be finite and >= 0, got {margin!r}")
        self.key: Optional[ActionKey] = None
        self.switches = 0

    def select(self, candidates: Sequence[Candidate]) -> Optional[int]:
        """Choose for this cycle; returns the index into `candidates` (or None)."""
        index, self.key, switched = select_with_hysteresis(candidates, self.key, self.margin)
        if switched:
            self.switches += 1
        return index

    def reset(self) -> None:
        """Forget the current choice and the switch count."""
        self.key = None
        self.switches = 0


# ---------------------------------------------------------------------------
# simpler selectors: the baselines of bench/match.py (not in the paper)
# ---------------------------------------------------------------------------

def select_always_shoot(candidates: Sequence[Candidate]) -> Optional[int]:
    """Baseline: the attacker that reaches the ball soonest always shoots."""
    shots = [i for i, c in enumerate(candidates) if c.action == "shoot" and math.isfinite(c.t_hat)]
    return min(shots, key=lambda i: (candidates[i].t_hat, i)) if shots else None


def select_pass_nearest(candidates: Sequence[Candidate], positions: Mapping[int, Sequence[float]]
                        ) -> Optional[int]:
    """Baseline: the attacker that reaches the ball soonest passes to its nearest team-mate."""
    first = select_always_shoot(candidates)
    if first is None:
        return None
    a = candidates[first].attacker
    passes = [i for i, c in enumerate(candidates) if c.attacker == a and c.action == "pass"]
    if not passes:
        return first
    pa = _xy(positions[a])
    return min(passes, key=lambda i: (math.dist(pa, _xy(positions[candidates[i].receiver])), i))
