"""CMUnited-98 motion control, section 3 of Bowling & Veloso (RoboCup-98).

Pure functions (math + numpy, no ROS) meant to be read beside the paper:

    paper                                    here
    ---------------------------------------  ---------------------------------
    eq. 1   alpha, (t, r), v_l, v_r          wheel_velocities_for_direction,
                                             wheel_velocities
    3.1     theta' = theta + min(gamma,      clearance_direction
            atan(c/d))  (Fig. 2b)
    3.1     T_hat = w_d d + w_a alpha        time_estimate, TimeWeights
                  + w_g gamma
    3.2     theta' -> theta'' tangent to a   avoid_obstacles
            clearance circle (Fig. 4)
    3.3     t* = min{t > 0: T_hat(f(t))<=t}  intercept
    3       the per-frame composition        control_step

Conventions: poses are (x, y, phi) in the fixed field frame (metres,
radians); targets are (x*, y*, theta*); every returned angle is wrapped to
(-pi, pi] with `cmsoccer_msgs_py.field.wrap_angle`. Wheel speeds are in the
unit of `v` (m/s). Differential drive: v = (v_l + v_r)/2,
omega = (v_r - v_l)/wheel_base.

Notes on the text (read against the extracted paper):

* Eq. 1: the paper says the squares restrict (t - r) to [0, 1]; since
  |t| + |r| = cos^2 + sin^2 = 1 the values lie in [-1, 1], hence
  |v_l|, |v_r| <= v (what the text means).
* Eq. 1 drives backwards when the target is behind (t < 0), but its rotation
  term always turns the robot's *front* towards the target: with the target
  far away, d(alpha)/dt = -omega = -2 v sin^2(alpha) sgn(sin alpha) / L, so
  alpha = 0 is stable and alpha = pi is an unstable equilibrium, left only
  slowly (at a rate ~ (pi - alpha)^2): a robot facing almost exactly away
  backs a long way; one with the target well off its rear backs briefly and
  turns round.
* Eq. 1's turn rate 2 v sin^2(alpha) / L is 20 rad/s at 1 m/s with
  L = 0.10 m: far more than wheels limited to ~3 m/s^2 follow within the
  ~0.1 s the camera-radio loop lags, so the heading overshoots and weaves
  (measured in the simulator, bench/motion.py). `limit_turn` caps it.
* Everything added beyond the paper (final in-place alignment, the turn
  rate cap, the stopping slow-down, the obstacle rules for inside-a-circle and near-the-target, the
  backwards reading of alpha in T_hat) is marked as such in the docstrings.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Sequence, Tuple, Union

import numpy as np

from cmsoccer_msgs_py.field import ROBOT_RADIUS, wrap_angle

Pose = Tuple[float, float, float]
Target = Tuple[float, float, float]
Trajectory = Union[Callable[[float], Sequence[float]], np.ndarray]

_EPS = 1e-9          # m: a target closer than this is "on the robot"
_ANGLE_TOL = 1e-9    # rad: a ray exactly tangent to a circle is not blocked
_MIN_SPEED_FRACTION = 1e-3  # intercept speed floor, keeps it in (0, v_max]
_TAU = 2.0 * math.pi

__all__ = [
    "TimeWeights", "InterceptResult", "ControlParams", "ControlOutput",
    "wheel_velocities_for_direction", "wheel_velocities", "limit_turn", "stop_speed", "clearance_direction",
    "room_behind", "clearance_room",
    "avoid_obstacles", "obstacle_velocities", "lead_obstacles", "obstacle_input", "time_estimate", "time_estimates", "sample_trajectory",
    "intercept", "final_approach", "control_step", "twist_from_wheels", "wheels_from_twist",
]


# --------------------------------------------------------------- data types

@dataclass(frozen=True)
class TimeWeights:
    """Weights of T_hat (section 3.1) for a 1 m/s robot with L = 0.10 m.

    w_d     s/m   inverse translational speed: 1 / v_max = 1.0.
    w_alpha s/rad inverse rotational speed: eq. 1 turns in place at
                  2 v_max / L = 20 rad/s, so L / (2 v_max) = 0.05.
    w_gamma s/rad inverse angular speed along the circle of radius c:
                  c / v_max = 0.10 for c = 0.10 m.
    alpha_backwards  the reading of alpha's cost: True (default) charges
                  min(|alpha|, pi - |alpha|) because eq. 1 may drive
                  backwards; False charges |alpha|.

    The paper set its weights "by simple empirical measurement". Measured on
    the kinematic model (control_step without slow-down ramp, time until the
    robot is within 3 cm; 400 random start/target pairs), a least-squares fit
    gives w_d = 1.01, w_alpha = 0.054, w_gamma = 0.110 with |alpha|
    (rms 0.03 s) and w_alpha = 0.03 with the backwards reading (rms 0.06 s):
    the literal eq. 1 mostly turns round rather than reversing (module notes). With
    these defaults T_hat is ~1-2 frames optimistic on that model. Refit
    against the acceleration-limited simulator or robot.
    """

    w_d: float = 1.0
    w_alpha: float = 0.05
    w_gamma: float = 0.10
    alpha_backwards: bool = True


@dataclass(frozen=True)
class InterceptResult:
    """Result of `intercept` (section 3.3).

    t_star  first sampled t > 0 with T_hat(f(t)) <= t, or None
    target  f(t_star) as (x, y, theta), or the last sampled point if not found
    found   whether t_star exists within the horizon
    speed   speed in (0, v_max] that makes T_hat(f(t_star)) equal t_star
            (v_max when not found)
    t_hat   T_hat(target) at full speed
    """

    t_star: Optional[float]
    target: Target
    found: bool
    speed: float
    t_hat: float


@dataclass(frozen=True)
class ControlParams:
    """Parameters of `control_step`.

    v_max              m/s   top wheel speed
    c                  m     clearance of the theta' adjustment (section 3.1)
                             for moving targets (a ball: swing well behind it)
    c_stationary       m     the same for stationary targets (positions to
                             take up; final_align turns to theta* there)
    obstacle_clearance m     radius of the clearance circle around an
                             obstacle centre (section 3.2): two robot radii
                             (centre-to-centre contact) + 10 cm margin (0.16 gave
                             18 collisions per 100 crossings, 0.22 none)
    weights                  T_hat weights
    final_align              beyond the paper: turn in place to theta* once
                             within arrive_radius; False = paper rule alone
    align_tolerance    rad   heading error accepted as aligned
    arrive_radius      m     position error accepted as arrived
    turn_gain          1/s   beyond the paper: eq. 1's turn rate is capped at
                             turn_gain |alpha| (`limit_turn`); 0 = eq. 1 as is
    wheel_base         m     L, for the turn rate cap
    decel              m/s^2 beyond the paper: a stationary target is approached
                             no faster than the robot can stop from
                             (`stop_speed`); 0 = full speed until arrival
    latency            s     loop delay the stopping distance allows for
    approach_width     m     beyond the paper: a moving target closer than
                             approach_reach ahead along theta* and within
                             approach_width of that line is driven at
                             along theta* itself (`final_approach`); 0 = off
    approach_reach     m
    field              m     (half length, half width) of the field, for
                             `clearance_room`; None = no walls
    dt, horizon        s     time step and horizon of the t* search
    ahead_penalty      rad   beyond the paper: with velocity cones, each moving
                             obstacle a side passes close in front of counts as
                             this much more turn (prefer crossing behind it)
    """

    v_max: float = 1.0
    c: float = 0.50
    c_stationary: float = 0.10
    obstacle_clearance: float = 2.0 * ROBOT_RADIUS + 0.10
    weights: TimeWeights = TimeWeights()
    final_align: bool = True
    align_tolerance: float = math.radians(5.0)
    arrive_radius: float = 0.01
    turn_gain: float = 4.0
    wheel_base: float = 0.10
    decel: float = 1.5
    latency: float = 0.1
    approach_width: float = 0.08
    approach_reach: float = 0.6
    field: Optional[Tuple[float, float]] = None
    dt: float = 1.0 / 30.0
    horizon: float = 3.0
    ahead_penalty: float = 0.0


@dataclass(frozen=True)
class ControlOutput:
    """One frame of control: wheel speeds and the quantities behind them.

    reason: 'drive' (stationary target), 'align' (turning in place to
    theta*), 'arrived' (stopped), 'intercept' (moving target, t* found),
    'final_approach' (moving target, lined up behind it: along theta*),
    'no_intercept_chase_last' (moving target, no t* within the horizon:
    drive at v_max to the last predicted point).
    """

    v_l: float
    v_r: float
    theta_prime: float
    theta_dprime: float
    t_hat: float
    t_star: Optional[float]
    reason: str


# ------------------------------------------------------ differential drive

def twist_from_wheels(v_l: float, v_r: float, wheel_base: float) -> Tuple[float, float]:
    """(v, omega) of a differential drive: v = (v_l+v_r)/2, omega = (v_r-v_l)/L."""
    return 0.5 * (v_l + v_r), (v_r - v_l) / wheel_base


def wheels_from_twist(v: float, omega: float, wheel_base: float) -> Tuple[float, float]:
    """(v_l, v_r) for a twist (v, omega): the inverse of `twist_from_wheels`."""
    half = 0.5 * omega * wheel_base
    return v - half, v + half


# ---------------------------------------------------------- equation 1

def wheel_velocities_for_direction(phi: float, theta: float, v: float) -> Tuple[float, float]:
    """Equation 1 with the direction given: (v_l, v_r) to head along theta.

    alpha = theta - phi (wrapped); t = cos^2(alpha) sgn(cos alpha);
    r = sin^2(alpha) sgn(sin alpha); v_l = v (t - r); v_r = v (t + r).
    cos^2(a) sgn(cos a) is written cos(a)|cos(a)|.
    """
    alpha = wrap_angle(theta - phi)
    ca, sa = math.cos(alpha), math.sin(alpha)
    t, r = ca * abs(ca), sa * abs(sa)
    return v * (t - r), v * (t + r)


def limit_turn(v_l: float, v_r: float, alpha: float, turn_gain: float,
               wheel_base: float) -> Tuple[float, float]:
    """Beyond the paper: cap the turn rate of (v_l, v_r) at turn_gain |alpha|.

    The forward part (v_l + v_r)/2 is kept; the rotation part (v_r - v_l)/2
    is clipped to +-(L/2) turn_gain |alpha|, so the heading error decays
    no faster than exp(-turn_gain t) (with 4/s, ~13 % per 30 Hz frame) and
    a laggy loop no longer overshoots it. Eq. 1's rotation term is always
    the smaller one for small alpha, so straight driving is unchanged.
    turn_gain <= 0: unchanged.
    """
    if turn_gain <= 0.0:
        return v_l, v_r
    fwd, rot = 0.5 * (v_l + v_r), 0.5 * (v_r - v_l)
    cap = 0.5 * wheel_base * turn_gain * abs(alpha)
    rot = max(-cap, min(cap, rot))
    return fwd - rot, fwd + rot


def stop_speed(d: float, decel: float, latency: float) -> float:
    """Beyond the paper: the fastest speed from which the robot still stops within d.

    It keeps going for `latency` s, then brakes at `decel`:
    d = v latency + v^2 / (2 decel)  ->  v = decel (sqrt(latency^2 + 2 d / decel) - latency).
    Positive for d > 0, so a robot slowing down this way does arrive.
    """
    d = max(d, 0.0)
    return decel * (math.sqrt(latency * latency + 2.0 * d / decel) - latency)


def wheel_velocities(pose: Pose, target_xy: Sequence[float], v: float) -> Tuple[float, float]:
    """Equation 1: (v_l, v_r) towards the point (x*, y*); (0, 0) if d = 0."""
    dx, dy = target_xy[0] - pose[0], target_xy[1] - pose[1]
    if math.hypot(dx, dy) <= _EPS:
        return 0.0, 0.0
    return wheel_velocities_for_direction(pose[2], math.atan2(dy, dx), v)


# ------------------------------------------------- target orientation

def clearance_direction(pose: Pose, target: Sequence[float], c: float) -> float:
    """Section 3.1, Fig. 2b: theta' = theta + sgn(gamma) min(|gamma|, atan(c/d)).

    theta is the direction from the robot to (x*, y*), d the distance,
    gamma = wrap(theta - theta*). The adjustment pushes theta further away
    from theta* (same sign as gamma); moving along theta' then rotates the
    bearing to the target towards theta*, so the robot swings round behind
    the target and arrives heading along theta* (tested with a unicycle).
    Far away atan(c/d) ~ c/d keeps the detour small; close in the robot
    passes about c from the target while it lines up. d = 0: theta*.
    """
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    d = math.hypot(dx, dy)
    if d <= _EPS:
        return wrap_angle(target[2])
    theta = math.atan2(dy, dx)
    gamma = wrap_angle(theta - target[2])
    return wrap_angle(theta + math.copysign(min(abs(gamma), math.atan2(c, d)), gamma))


def room_behind(xy: Sequence[float], theta: float, half_extent: Tuple[float, float]) -> float:
    """m from the point xy back along -theta to the edge of the field |x| <= half_extent[0],
    |y| <= half_extent[1] (the wall behind a target facing theta)."""
    ux, uy = -math.cos(theta), -math.sin(theta)
    room = math.inf
    for p, u, h in ((xy[0], ux, half_extent[0]), (xy[1], uy, half_extent[1])):
        if abs(u) > 1e-12:
            room = min(room, ((h if u > 0 else -h) - p) / u)
    return room


def clearance_room(target: Sequence[float], c: float, half_extent: Optional[Tuple[float, float]],
                   c_min: float = 0.10) -> float:
    """Beyond the paper: c limited by the room behind the target.

    The theta' rule swings the robot round the target about c away from it
    and brings it in from behind (against theta*). Against a wall there is
    no room for that: c is limited to the distance from the target to the
    field's edge (|x| <= half_extent[0], |y| <= half_extent[1]) going back
    along -theta*, less a robot radius, but not below c_min (or c, if
    smaller). half_extent None: c.
    """
    if half_extent is None:
        return c
    return min(c, max(c_min, room_behind(target, target[2], half_extent) - ROBOT_RADIUS))


# ---------------------------------------------------- obstacle avoidance

def _as_points(obstacles, velocities: bool = False) -> list:
    """Obstacle centres as a list of (x, y); extra columns are ignored.

    velocities: (x, y, vx, vy) instead, when every row has those columns
    (otherwise still the centres)."""
    if obstacles is None:
        return []
    if isinstance(obstacles, np.ndarray):
        if obstacles.size == 0:
            return []
        arr = obstacles if obstacles.ndim == 2 else obstacles.reshape(-1, 2)
        return arr[:, :4 if velocities and arr.shape[1] >= 4 else 2].tolist()
    k = 4 if velocities and all(len(o) >= 4 for o in obstacles) else 2
    return [tuple(float(v) for v in o[:k]) for o in obstacles]


def _cones(x, y, points, clearance, lookahead, target_xy, speed=0.0):
    """Forbidden cones (bearing, half-angle, distance, motion) of relevant obstacles.

    Outside a circle (D > R) the cone is |psi - beta| < asin(R/D): exactly
    the rays that enter the circle. Inside (D <= R) it widens continuously
    from pi/2 at the rim to pi at the centre, so only directions leading out
    of the circle remain. Obstacles whose circle contains the target, and
    obstacles that cannot be reached within the lookahead, are dropped.

    Points (x, y, vx, vy) that move slower than `speed` get the cone of the
    robot's motion relative to them (`_velocity_cone`); motion is then
    (rx, ry, vx, vy, speed) for the entry test, else None (the paper's still
    cone). A moving point is looked for farther, as it may come closer.
    """
    r2 = clearance * clearance
    cones = []
    for pt in points:
        ox, oy = pt[0], pt[1]
        if target_xy is not None and (ox - target_xy[0]) ** 2 + (oy - target_xy[1]) ** 2 < r2:
            continue
        dx, dy = ox - x, oy - y
        dist = math.hypot(dx, dy)
        vo = math.hypot(pt[2], pt[3]) if speed > 0.0 and len(pt) >= 4 else 0.0
        moving = vo > _EPS
        if dist <= _EPS or dist - clearance > (lookahead * (1.0 + vo / speed) if moving else lookahead):
            continue
        if dist <= clearance:
            half = math.pi - 0.5 * math.pi * dist / clearance
        else:
            half = math.asin(clearance / dist)
        beta = math.atan2(dy, dx)
        if moving:
            cone = _velocity_cone(beta, half, dist, (dx, dy), (pt[2], pt[3]), vo, speed)
            if cone is not None:
                cones.append(cone)
                continue
        cones.append((beta, half, dist, None))
    return cones


# A moving obstacle at least this fraction of the robot's speed keeps the still cone
_VO_MAX_SPEED_RATIO = 0.95


def _heading_for(e, vo, speed):
    """The heading psi at which the robot's motion relative to an obstacle moving at vo has direction e.

    Solves speed u(psi) = vo + s u(e), s > 0 (|vo| < speed: one solution)."""
    ex, ey = math.cos(e), math.sin(e)
    b = vo[0] * ex + vo[1] * ey
    s = -b + math.sqrt(max(b * b - (vo[0] ** 2 + vo[1] ** 2) + speed * speed, 0.0))
    return math.atan2(vo[1] + s * ey, vo[0] + s * ex)


def _velocity_cone(beta, half, dist, r, vo, vo_norm, speed):
    """Beyond the paper: the still cone (beta, half) of relative directions, as headings.

    Relative to an obstacle moving at vo, a robot heading psi at `speed` moves
    along speed u(psi) - vo, and it meets the clearance circle if that
    direction is in the still cone. For |vo| < speed the direction turns
    monotonically with psi, so the forbidden headings are again one arc,
    between the headings of the cone's two edges (a velocity obstacle,
    Fiorini and Shiller 1998, at one speed). None if the obstacle is too fast
    (vo_norm = |vo|).
    """
    if vo_norm >= _VO_MAX_SPEED_RATIO * speed:
        return None
    lo = _heading_for(beta - half, vo, speed)
    hi = _heading_for(beta + half, vo, speed)
    span = (hi - lo) % _TAU   # _heading_for keeps the order of directions round the circle
    return (wrap_angle(lo + 0.5 * span), 0.5 * span, dist, (r[0], r[1], vo[0], vo[1], speed))


def _relative_velocity(psi, motion):
    """(wx, wy): the velocity of a robot heading psi relative to the moving obstacle of `motion`
    (its row (rx, ry, vx, vy, speed) of `_velocity_cone`)."""
    _, _, vx, vy, speed = motion
    return speed * math.cos(psi) - vx, speed * math.sin(psi) - vy


def _moving_entry(psi, motion, dist, clearance):
    """How far a robot heading psi goes before its motion relative to a moving obstacle enters the
    clearance circle round the obstacle's present position: speed times the time of entry."""
    rx, ry, speed = motion[0], motion[1], motion[4]
    wx, wy = _relative_velocity(psi, motion)
    a = wx * wx + wy * wy
    b = wx * rx + wy * ry
    disc = b * b - a * (dist * dist - clearance * clearance)
    if a <= _EPS or b <= 0.0 or disc < 0.0:
        return math.inf
    return speed * (b - math.sqrt(disc)) / a


def _nearest_blocking(psi, cones, clearance, lookahead):
    """The cone blocking direction psi whose circle the ray enters first (negative entry: inside)."""
    best, best_entry = None, math.inf
    for cone in cones:
        beta, half, dist, motion = cone
        delta = math.remainder(psi - beta, _TAU)   # [-pi, pi]: only |delta|, sin^2 and cos are used
        if abs(delta) >= half - _ANGLE_TOL:
            continue
        if dist <= clearance:
            entry = dist - clearance          # inside: negative, comes first
        elif motion is None:                  # along the ray
            e = dist * math.sin(delta)
            entry = dist * math.cos(delta) - math.sqrt(max(clearance * clearance - e * e, 0.0))
        else:
            entry = _moving_entry(psi, motion, dist, clearance)
        if entry > lookahead:
            continue
        if entry < best_entry:
            best, best_entry = cone, entry
    return best


def _turn_one_side(psi, side, cones, clearance, lookahead, max_iter, first):
    """Rotate psi monotonically (side = +1 CCW, -1 CW) past blocking cones.

    first: the cone blocking psi itself (`_nearest_blocking`, known to the
    caller). Returns (direction, total turn, cleared?).
    """
    turn = 0.0
    cone = first
    for _ in range(max_iter):
        if cone is None:
            return psi, turn, True
        beta, half = cone[0], cone[1]
        turn += half - side * wrap_angle(psi - beta)     # >= 0
        psi = wrap_angle(beta + side * half)
        cone = _nearest_blocking(psi, cones, clearance, lookahead)
        if turn > _TAU:
            break
    return psi, turn, cone is None


def avoid_obstacles(pose: Pose, direction: float, obstacles, clearance: float,
                    lookahead: Optional[float] = None, *, max_range: Optional[float] = None,
                    target_xy: Optional[Sequence[float]] = None, max_iter: int = 6,
                    speed: float = 0.0, ahead_penalty: float = 0.0) -> float:
    """Section 3.2, Fig. 4: turn theta' to theta'' tangent to a clearance circle.

    The ray from the robot along `direction` is blocked by an obstacle when
    it enters the obstacle's clearance circle (radius `clearance` round the
    centre) within `lookahead` (default: `max_range`, else the distance to
    `target_xy`, else unlimited). The nearest blocking obstacle turns the
    ray onto the tangent of its circle; the check is repeated (up to
    max_iter) turning further the same way, so overlapping circles are
    cleared together. Both turning senses are tried; the one needing the
    smaller total turn wins (ties: CCW; if neither clears, the smaller).

    Decisions beyond the paper:
    * behind: a circle the robot is outside of and that the ray does not
      enter (e.g. behind the robot) is ignored.
    * inside a circle: directions into the circle are forbidden within a
      cone of half-angle pi - (pi/2) D/R round the obstacle bearing, so the
      robot leaves tangentially at the rim and more radially the deeper it
      is; directions already leading out are kept.
    * near the target: obstacles farther than lookahead are ignored, and an
      obstacle whose circle contains `target_xy` is ignored altogether, so
      the robot can still reach (and push) a target touching an obstacle.
    * moving obstacles: rows (x, y, vx, vy) with `speed` > 0 (the robot's
      speed, m/s) block the headings whose motion relative to the obstacle
      enters its circle (`_velocity_cone`); the tangent is then taken to
      that cone, and lookahead is the robot's own travel until it enters.
      The paper's 3.2 is the case of still obstacles (rows (x, y), or
      speed 0), which the moving rule reduces to at vx = vy = 0.
      With ahead_penalty > 0 (rad), a side that passes close in front of a
      moving obstacle (`_passes_ahead`) counts as that much more turn per
      obstacle, so the robot prefers to cross behind it.
    """
    x, y = pose[0], pose[1]
    psi = wrap_angle(direction)
    points = _as_points(obstacles, velocities=speed > 0.0)
    if not points or clearance <= 0.0:
        return psi
    if lookahead is None:
        if max_range is None and target_xy is not None:
            max_range = math.hypot(target_xy[0] - x, target_xy[1] - y)
        lookahead = math.inf if max_range is None else max_range
    cones = _cones(x, y, points, clearance, lookahead, target_xy, speed)
    first = _nearest_blocking(psi, cones, clearance, lookahead)
    if first is None:
        return psi
    ccw = _turn_one_side(psi, +1.0, cones, clearance, lookahead, max_iter, first)
    cw = _turn_one_side(psi, -1.0, cones, clearance, lookahead, max_iter, first)
    if ccw[2] != cw[2]:
        return ccw[0] if ccw[2] else cw[0]
    if ahead_penalty > 0.0:
        ccw = (ccw[0], ccw[1] + ahead_penalty * _passes_ahead(ccw[0], cones, clearance, lookahead))
        cw = (cw[0], cw[1] + ahead_penalty * _passes_ahead(cw[0], cones, clearance, lookahead))
    return ccw[0] if ccw[1] <= cw[1] else cw[0]


def _passes_ahead(psi, cones, clearance, lookahead):
    """How many moving obstacles a robot heading psi passes close in front of (within 1.5 clearance).

    In front: at the closest approach of the relative motion the robot is on
    the side the obstacle moves towards, so the obstacle still closes in."""
    n = 0
    for cone in cones:
        motion = cone[3]
        if motion is None:
            continue
        rx, ry, vx, vy, speed = motion
        wx, wy = _relative_velocity(psi, motion)
        a = wx * wx + wy * wy
        if a <= _EPS:
            continue
        tc = (rx * wx + ry * wy) / a
        if tc <= 0.0 or speed * tc > lookahead:
            continue
        qx, qy = wx * tc - rx, wy * tc - ry       # robot relative to the obstacle then
        if qx * vx + qy * vy > 0.0 and math.hypot(qx, qy) < 1.5 * clearance:
            n += 1
    return n


def obstacle_velocities(prev_points: np.ndarray, prev_velocities: np.ndarray, points: np.ndarray, dt: float,
                        gate: float = 0.15, smoothing: float = 0.5) -> np.ndarray:
    """Beyond the paper: velocities (N, 2) of the obstacles `points` from the previous frame.

    Each point is matched to the nearest previous point; a match farther than
    `gate` m (or dt <= 0, or no previous points) gives velocity 0. The raw
    finite difference is smoothed with the matched point's previous velocity:
    v = (1 - smoothing) raw + smoothing v_prev.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    prev = np.asarray(prev_points, dtype=float).reshape(-1, 2)
    vel = np.zeros_like(pts)
    if dt <= 0.0 or len(pts) == 0 or len(prev) == 0:
        return vel
    prev_v = np.asarray(prev_velocities, dtype=float).reshape(-1, 2)
    dist = np.linalg.norm(pts[:, None, :] - prev[None, :, :], axis=2)
    j = np.argmin(dist, axis=1)
    ok = dist[np.arange(len(pts)), j] <= gate
    raw = (pts - prev[j]) / dt
    vel[ok] = (1.0 - smoothing) * raw[ok] + smoothing * prev_v[j][ok]
    return vel


def lead_obstacles(pose: Pose, points: np.ndarray, velocities: np.ndarray, v_max: float, lead: float,
                   robot_radius: float = ROBOT_RADIUS) -> np.ndarray:
    """Beyond the paper (3.2 treats obstacles as still): move each obstacle along its velocity.

    An obstacle at distance D is placed where it will be when the robot could
    reach it, p + v tau with tau = min(lead, max(D - 2 R, 0) / v_max): a robot
    crossing the field then steers round where the others are going, not
    where they were. lead = 0 returns the points unchanged.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if lead <= 0.0 or len(pts) == 0:
        return pts
    dist = np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1])
    tau = np.minimum(lead, np.maximum(dist - 2.0 * robot_radius, 0.0) / v_max)
    return pts + np.asarray(velocities, dtype=float).reshape(-1, 2) * tau[:, None]


def obstacle_input(pose: Pose, points: np.ndarray, velocities: np.ndarray, v_max: float, lead: float,
                   velocity_obstacles: bool = False) -> np.ndarray:
    """The obstacles `control_step` gets for other robots at `points` moving at `velocities`.

    velocity_obstacles: rows (x, y, vx, vy), which `avoid_obstacles` turns
    into velocity cones; else rows (x, y) led by `lead_obstacles`.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if velocity_obstacles:
        return np.hstack([pts, np.asarray(velocities, dtype=float).reshape(-1, 2)])
    return lead_obstacles(pose, pts, velocities, v_max, lead)


# ------------------------------------------------------- time estimate

def _abs_wrap(a):
    """|wrap(a)| for numpy arrays (in [0, pi])."""
    m = np.mod(a, 2.0 * math.pi)
    return np.minimum(m, 2.0 * math.pi - m)


def time_estimate(pose: Pose, target: Sequence[float],
                  weights: TimeWeights = TimeWeights()) -> float:
    """Section 3.1: T_hat(x*, y*, theta*) = w_d d + w_alpha |alpha| + w_gamma |gamma|.

    alpha = theta - phi, gamma = theta - theta*, theta the direction to the
    target point (Fig. 2). Reading (not in the text): eq. 1 may drive
    backwards, so the turn alpha costs is min(|alpha|, pi - |alpha|)
    (weights.alpha_backwards; False charges |alpha|). At
    d = 0, theta := theta* (as in clearance_direction): T_hat is the cost of
    the remaining in-place turn.
    """
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    d = math.hypot(dx, dy)
    theta = math.atan2(dy, dx) if d > _EPS else target[2]
    a = abs(wrap_angle(theta - pose[2]))
    if weights.alpha_backwards:
        a = min(a, math.pi - a)
    g = abs(wrap_angle(theta - target[2]))
    return weights.w_d * d + weights.w_alpha * a + weights.w_gamma * g


def time_estimates(pose: Pose, targets: np.ndarray,
                   weights: TimeWeights = TimeWeights()) -> np.ndarray:
    """`time_estimate` vectorised over an (N, 3) array of targets."""
    dx = targets[:, 0] - pose[0]
    dy = targets[:, 1] - pose[1]
    d = np.hypot(dx, dy)
    theta = np.where(d > _EPS, np.arctan2(dy, dx), targets[:, 2])
    a = _abs_wrap(theta - pose[2])
    if weights.alpha_backwards:
        a = np.minimum(a, math.pi - a)
    return (weights.w_d * d + weights.w_alpha * a
            + weights.w_gamma * _abs_wrap(theta - targets[:, 2]))


# ------------------------------------------------------ moving targets

def sample_trajectory(f: Trajectory, dt: float, horizon: float) -> np.ndarray:
    """f sampled at t = k dt, k = 0..K (K = horizon/dt), as a (K+1, 3) array.

    A callable f is evaluated at each t; an (N, 3) array is taken as already
    sampled with period dt and cut to the horizon (or to its own length).
    """
    k_max = int(math.floor(horizon / dt + 1e-9))
    if callable(f):
        return np.array([f(k * dt) for k in range(k_max + 1)], dtype=float)[:, :3]
    arr = np.asarray(f, dtype=float)
    if arr.ndim != 2 or arr.shape[1] < 3 or len(arr) == 0:
        raise ValueError(f"trajectory must be callable or an (N, 3) array, got shape {arr.shape}")
    return arr[: k_max + 1, :3]


def intercept(pose: Pose, f: Trajectory, weights: TimeWeights = TimeWeights(),
              dt: float = 1.0 / 30.0, horizon: float = 3.0, v_max: float = 1.0) -> InterceptResult:
    """Section 3.3: t* = min{t > 0 : T_hat(f(t)) <= t}, on the grid t = k dt.

    T_hat is evaluated for all samples k = 1..K at once and the first k with
    T_hat <= k dt is taken. Speed: every term of T_hat is an inverse speed
    proportional to 1/v (eq. 1 turns at 2 v r / L), so T_hat(v) =
    T_hat(v_max) v_max / v and the speed that crosses f(t*) exactly at t* is
    v_max T_hat / t*, clamped to (0, v_max]. Because t* is the first grid
    time that satisfies the inequality, this only corrects the grid error
    (speed ~ v_max) unless the target is already almost reached.
    Not found: target = last sample, speed = v_max.
    """
    samples = sample_trajectory(f, dt, horizon)
    if len(samples) < 2:
        last = tuple(float(v) for v in samples[-1])
        return InterceptResult(None, last, False, v_max, time_estimate(pose, last, weights))
    t_hat = time_estimates(pose, samples[1:], weights)
    times = dt * np.arange(1, len(samples))
    ok = t_hat <= times + 1e-12
    k = int(np.argmax(ok))
    if not ok[k]:
        last = tuple(float(v) for v in samples[-1])
        return InterceptResult(None, last, False, v_max, float(t_hat[-1]))
    t_star, th = float(times[k]), float(t_hat[k])
    speed = min(v_max, max(v_max * th / t_star, _MIN_SPEED_FRACTION * v_max))
    return InterceptResult(t_star, tuple(float(v) for v in samples[k + 1]), True, speed, th)


# ------------------------------------------------------- composition

def _is_trajectory(target) -> bool:
    if callable(target):
        return True
    if isinstance(target, np.ndarray):
        return target.ndim == 2
    return len(target) > 0 and hasattr(target[0], "__len__")


def _turn_in_place(phi: float, theta: float, v: float) -> Tuple[float, float]:
    """Beyond the paper: proportional in-place turn, wheel speed v alpha / pi.

    (Eq. 1's rotation term vanishes at alpha = pi, so it cannot be reused
    for turning a robot that faces exactly away from theta*.) At v = 1 m/s,
    L = 0.10 m and 30 Hz the heading error shrinks by ~21 % a frame without
    overshoot.
    """
    s = v * wrap_angle(theta - phi) / math.pi
    return -s, s


def _drive(pose, goal, obstacles, params, speed, c, th1=None):
    """theta' (3.1, clearance c; or th1 as given) -> theta'' (3.2) -> eq. 1 at `speed` towards goal."""
    d = math.hypot(goal[0] - pose[0], goal[1] - pose[1])
    if th1 is None:
        th1 = clearance_direction(pose, goal, clearance_room(goal, c, params.field))
    th2 = avoid_obstacles(pose, th1, obstacles, params.obstacle_clearance,
                          max_range=d, target_xy=goal, speed=speed, ahead_penalty=params.ahead_penalty)
    if d <= _EPS:
        return 0.0, 0.0, th1, th2
    v_l, v_r = wheel_velocities_for_direction(pose[2], th2, speed)
    v_l, v_r = limit_turn(v_l, v_r, wrap_angle(th2 - pose[2]), params.turn_gain, params.wheel_base)
    return v_l, v_r, th1, th2


def _control_stationary(pose, target, obstacles, p: ControlParams) -> ControlOutput:
    goal = (float(target[0]), float(target[1]), float(target[2]))
    d = math.hypot(goal[0] - pose[0], goal[1] - pose[1])
    t_hat = time_estimate(pose, goal, p.weights)
    if d <= p.arrive_radius:
        th = wrap_angle(goal[2])
        if p.final_align and abs(wrap_angle(th - pose[2])) > p.align_tolerance:
            v_l, v_r = _turn_in_place(pose[2], th, p.v_max)
            return ControlOutput(v_l, v_r, th, th, t_hat, None, "align")
        th1 = clearance_direction(pose, goal, p.c_stationary)
        return ControlOutput(0.0, 0.0, th1, th1, t_hat, None, "arrived")
    speed = min(p.v_max, stop_speed(d, p.decel, p.latency)) if p.decel > 0 else p.v_max
    v_l, v_r, th1, th2 = _drive(pose, goal, obstacles, p, speed, p.c_stationary)
    return ControlOutput(v_l, v_r, th1, th2, t_hat, None, "drive")


def final_approach(pose: Pose, target: Sequence[float], width: float, reach: float) -> Optional[float]:
    """Beyond the paper: theta* once the robot is lined up behind a moving target.

    The target is `along` ahead of the robot on the line through it with
    direction theta* and `across` to the side of it. With 0 < along <= reach
    and |across| <= width, returns theta*: the robot drives straight on along
    theta* and meets the target with its front, facing theta*. (Eq. 1 with
    theta' alone steers at theta + gamma, so the heading is still 2 gamma off
    theta* when its front meets a ball.) Otherwise None (width <= 0: never).
    """
    if width <= 0.0:
        return None
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    c, s = math.cos(target[2]), math.sin(target[2])
    along, across = dx * c + dy * s, -dx * s + dy * c
    if 0.0 < along <= reach and abs(across) <= width:
        return wrap_angle(target[2])
    return None


def _control_moving(pose, f, obstacles, p: ControlParams) -> ControlOutput:
    res = intercept(pose, f, p.weights, p.dt, p.horizon, p.v_max)
    th = final_approach(pose, res.target, p.approach_width, p.approach_reach)
    v_l, v_r, th1, th2 = _drive(pose, res.target, obstacles, p, res.speed, p.c, th1=th)
    if th is not None:
        reason = "final_approach"
    else:
        reason = "intercept" if res.found else "no_intercept_chase_last"
    return ControlOutput(v_l, v_r, th1, th2, res.t_hat, res.t_star, reason)


def control_step(pose: Pose, target, obstacles=(),
                 params: ControlParams = ControlParams()) -> ControlOutput:
    """One control frame (section 3): target -> [t*] -> theta' -> theta'' -> eq. 1.

    target: a stationary (x*, y*, theta*) tuple, or a trajectory (callable
    t -> (x, y, theta), or (N, 3) array sampled at params.dt) for which the
    intercept point f(t*) is driven to at the intercept speed (no slow-down,
    no alignment: the robot is meant to cross the point at t*).
    Stationary: the speed is capped by `stop_speed` (decel, latency); within
    arrive_radius the robot stops ('arrived'), after turning in place to
    theta* when final_align ('align'). With final_align=False the heading at
    arrival is whatever the paper's theta' rule achieved.
    obstacles: (N, 2) centres of the other robots (may be empty), or (N, 4)
    centres and velocities for velocity cones (`obstacle_input`).
    """
    x, y, phi = float(pose[0]), float(pose[1]), float(pose[2])
    if _is_trajectory(target):
        return _control_moving((x, y, phi), target, obstacles, params)
    return _control_stationary((x, y, phi), target, obstacles, params)
