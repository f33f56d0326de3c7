"""Match statistics from ground truth (evaluation only; the sim package owns truth). Pure numpy.

From per-frame truth (ball position, both teams' robot positions) it finds
touches (ball centre within robot radius + ball radius + `touch_margin` of a
robot centre), then:

- possession: the team of the last robot that touched the ball, per frame;
- passes: a touch by robot A of a team followed by the next touch by a
  different robot: completed if that robot is A's team-mate, else lost;
- shots: a touch after which the ball, within `shot_window` s, moves towards
  the opponent goal at more than `shot_speed` m/s with its straight path
  crossing the goal line inside the mouth.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cmsoccer_msgs_py.field import BALL_RADIUS, GOAL_WIDTH, HALF_LENGTH, ROBOT_RADIUS, TEAMS, attack_sign


@dataclass
class Touch:
    t: float
    team: str
    robot: int


@dataclass
class MatchStats:
    duration: float = 0.0
    possession: dict = field(default_factory=lambda: {t: 0.0 for t in TEAMS})  # fraction of time
    touches: dict = field(default_factory=lambda: {t: 0 for t in TEAMS})
    passes: dict = field(default_factory=lambda: {t: 0 for t in TEAMS})
    passes_completed: dict = field(default_factory=lambda: {t: 0 for t in TEAMS})
    shots: dict = field(default_factory=lambda: {t: 0 for t in TEAMS})


def touch_reach(touch_margin: float = 0.01) -> float:
    """The centre distance (m) within which a robot touches the ball: contact plus `touch_margin`."""
    return ROBOT_RADIUS + BALL_RADIUS + touch_margin


def touches(t, ball, robots: dict, touch_margin: float = 0.01) -> list[Touch]:
    """First frame of each contact. robots: team -> (N, 5, 2) positions (NaN = absent)."""
    reach = touch_reach(touch_margin)
    out, prev = [], set()
    for k in range(len(t)):
        now = set()
        for team, xy in robots.items():
            d = np.linalg.norm(xy[k] - ball[k][None, :], axis=1)
            now |= {(team, int(i)) for i in np.flatnonzero(d <= reach)}
        for team, i in sorted(now - prev):
            out.append(Touch(float(t[k]), team, i))
        prev = now
    return out


def _is_shot(team, k, t, ball, shot_window, shot_speed) -> bool:
    s = attack_sign(team)
    goal_x = s * HALF_LENGTH
    end = np.searchsorted(t, t[k] + shot_window)
    for j in range(k + 1, min(end, len(t) - 1)):
        dt = t[j + 1] - t[j]
        if dt <= 0:
            continue
        v = (ball[j + 1] - ball[j]) / dt
        if v[0] * s <= shot_speed * 0.5 or np.hypot(*v) < shot_speed:
            continue
        y_at_goal = ball[j, 1] + v[1] * (goal_x - ball[j, 0]) / v[0]
        if abs(y_at_goal) < GOAL_WIDTH / 2:
            return True
    return False


def match_stats(t, ball, robots: dict, touch_margin: float = 0.01, shot_window: float = 0.3,
                shot_speed: float = 0.3, ts: list[Touch] | None = None) -> MatchStats:
    """ts: these frames' touches if the caller has already found them (`touches` with the
    same `touch_margin`), else they are found here."""
    t, ball = np.asarray(t, float), np.asarray(ball, float)
    st = MatchStats(duration=float(t[-1] - t[0]) if len(t) > 1 else 0.0)
    ts = touches(t, ball, robots, touch_margin) if ts is None else ts
    for a, b in zip(ts, ts[1:]):
        if (a.team, a.robot) != (b.team, b.robot):
            st.passes[a.team] += 1
            st.passes_completed[a.team] += int(a.team == b.team)
    for x in ts:
        st.touches[x.team] += 1
        k = int(np.searchsorted(t, x.t))
        st.shots[x.team] += int(_is_shot(x.team, k, t, ball, shot_window, shot_speed))
    if ts and st.duration > 0:
        bounds = [x.t for x in ts] + [float(t[-1])]
        for x, end in zip(ts, bounds[1:]):
            st.possession[x.team] += (end - x.t) / st.duration
    return st


@dataclass(frozen=True)
class Decision:
    """The team's chosen action in one planning frame: t (s), the active robot, 'shoot' or
    'pass', the receiver (None for a shot) and the predicted probability of the action
    (Pr_pass for a pass, Pr_shoot for a shot)."""

    t: float
    attacker: int
    action: str
    receiver: int | None
    pr: float


PASS_RESULTS = ("received", "team-mate", "lost", "none")


def decision_outcomes(ts: list[Touch], decisions: list[Decision], team: str, goal_times: list[float],
                      horizon: float = 3.0, shot_horizon: float = 5.0,
                      with_release: bool = False) -> list[tuple]:
    """What became of each action the team carried out, for calibrating Pr_pass and Pr_shoot.

    ts: the touches (`touches`), decisions: time-ordered, goal_times: the moments `team`
    scored. An action is carried out at a release: a touch by one of `team`'s robots whose
    next touch is by another robot (or that is the last). It counts if the decision in
    effect at that touch (the latest with t <= the touch) names the touching robot as
    attacker; touches by the others (pressers, defenders) are left out. The result:

    - a pass: the next touch within `horizon` s by the receiver ('received'), by another
      team-mate ('team-mate'), by an opponent ('lost'), or none ('none');
    - a shot: 'scored' if `team` scores within `shot_horizon` s of the touch and before the
      next touch by one of its robots, else 'missed'. Opponents' touches do not end it: in
      most goals the opponent's goalie touched the ball last (5 of 6 in seeds 209-210). The
      horizon is longer than a pass's: the ball is pushed, not kicked, and a touch that
      dribbles it into the goal lasts seconds.

    Returns (decision, result) pairs, or with `with_release` (decision, result, i), i the
    index in ts of the release touch (for `flight`).
    """
    out = []
    times = [d.t for d in decisions]
    for i, x in enumerate(ts):
        nxt = ts[i + 1] if i + 1 < len(ts) else None
        if x.team != team or (nxt is not None and (nxt.team, nxt.robot) == (x.team, x.robot)):
            continue
        k = int(np.searchsorted(times, x.t, side="right")) - 1
        if k < 0 or decisions[k].attacker != x.robot:
            continue
        d = decisions[k]
        if d.action == "pass":
            nxt = nxt if nxt is not None and nxt.t - x.t <= horizon else None
            result = ("none" if nxt is None else "lost" if nxt.team != team
                      else "received" if nxt.robot == d.receiver else "team-mate")
        else:
            ours = next((y.t for y in ts[i + 1:] if y.team == team), np.inf)
            end = min(x.t + shot_horizon, ours)
            result = "scored" if any(x.t < g <= end for g in goal_times) else "missed"
        out.append((d, result, i) if with_release else (d, result))
    return out


def next_goal(t: float, goals_for, goals_against) -> float:
    """Seconds from t to `goals_for`'s first goal after t, if it comes before the first goal
    after t in `goals_against`; inf if the other team scores first or nobody does.

    The label of a long-horizon Pr_shoot (bench/fit_pr_shoot.py --horizon): whether a goal
    followed an action within H s, whoever touched the ball in between, so that a push that
    moves the ball up the field is credited with the goal it leads to."""
    ours = min((g for g in goals_for if g > t), default=math.inf)
    theirs = min((g for g in goals_against if g > t), default=math.inf)
    return ours - t if ours < theirs else math.inf


def flight(t, ball, robots: dict, ts: list[Touch], i: int, horizon: float = 3.0, cuts=(),
           touch_margin: float = 0.01) -> tuple[float, float, float]:
    """What the ball did after it left the robot of the release touch ts[i], until the next touch.

    t: (N,) frame times, ball: (N, 2), robots: team -> (N, 5, 2), the log ts was found in
    (`touches`, same touch_margin); ts[i] is the first frame of the robot's last contact. The
    ball leaves at the first frame at or after it with the ball out of that robot's reach. The
    next touch is ts[i + 1] (another robot's, or the same robot's later contact), if it starts
    within `horizon` s of ts[i]; `cuts` are times at which the ball was placed (a kickoff, an
    unstick): the flight ends at the frame before the first cut after ts[i]. Returns (after,
    travel, heading): the s from the leaving to the next touch (0 if it began before the ball
    left: blocked at the foot; inf if none, or a cut or the log's end came first), the straight-
    line distance (m) between where the ball left and where it was at the end, and that
    displacement's direction (rad; nan if the ball did not move).
    """
    t = np.asarray(t, dtype=float)
    ball = np.asarray(ball, dtype=float)
    last = len(t) - 1
    reach = touch_reach(touch_margin)
    x = ts[i]
    k0 = min(int(np.searchsorted(t, x.t)), last)
    cut = min((c for c in cuts if c > x.t), default=np.inf)
    k_end = last if not np.isfinite(cut) else max(k0, int(np.searchsorted(t, cut)) - 1)
    d = np.linalg.norm(np.asarray(robots[x.team])[k0:k_end + 1, x.robot] - ball[k0:k_end + 1], axis=1)
    away = np.flatnonzero(d > reach)
    k_leave = k0 + int(away[0]) if len(away) else k_end
    nxt = ts[i + 1] if i + 1 < len(ts) and ts[i + 1].t - x.t <= horizon else None
    k1 = None if nxt is None else int(np.searchsorted(t, nxt.t))
    if k1 is not None and k1 > k_end:
        k1 = None                      # the ball was placed before the next touch
    if k1 is not None and k1 <= k_leave:
        return 0.0, 0.0, float("nan")
    k_stop = k1 if k1 is not None else min(k_end, int(np.searchsorted(t, x.t + horizon)))
    dx, dy = ball[k_stop] - ball[k_leave]
    travel = float(np.hypot(dx, dy))
    heading = float(np.arctan2(dy, dx)) if travel > 0.0 else float("nan")
    return (float("inf") if k1 is None else float(t[k1] - t[k_leave])), travel, heading


def calibration(pairs, edges=(0.0, 0.2, 0.4, 0.6, 0.8, 1.0)) -> list[tuple[float, float, int, float, float]]:
    """Predicted against observed: pairs of (predicted probability, success bool) binned by
    `edges` (the last bin includes its upper edge); rows (lo, hi, n, mean predicted,
    observed rate), empty bins with NaN means."""
    p = np.array([q for q, _ in pairs], float)
    ok = np.array([bool(s) for _, s in pairs], float)
    rows = []
    for j, (lo, hi) in enumerate(zip(edges, edges[1:])):
        m = (p >= lo) & ((p < hi) | ((j == len(edges) - 2) & (p <= hi)))
        n = int(m.sum())
        rows.append((lo, hi, n, float(p[m].mean()) if n else float("nan"), float(ok[m].mean()) if n else float("nan")))
    return rows


def at_rest_from(truth, robot: int, t0_ns: int, t1_ns: int, window_ns: int = 100_000_000,
                 tol: float = 0.002, tol_phi: float = 0.02):
    """The first truth stamp in [t0_ns, t1_ns] from which `robot` moves less than `tol` m and turns
    less than `tol_phi` rad within `window_ns` (defaults: 0.02 m/s, 0.2 rad/s), or None.

    truth: a time-ordered sequence of (stamp ns, (N, 3) array of x, y, phi per robot). None also
    when the truth ends before a window closes. Only the first stop counts (a team-mate may push
    the robot later).
    """
    tr = list(truth)
    for k, (s, p) in enumerate(tr):
        if t0_ns <= s <= t1_ns:
            later = next(((s2, p2) for s2, p2 in tr[k:] if s2 >= s + window_ns), None)
            if later is None:
                return None
            q = later[1][robot]
            dphi = abs((q[2] - p[robot][2] + np.pi) % (2 * np.pi) - np.pi)
            if np.linalg.norm(q[:2] - p[robot][:2]) < tol and dphi < tol_phi:
                return s
    return None
