"""Ball tracking and ball-trajectory prediction (CMUnited-98, section 2).

The paper's vision system "uses a Kalman-Bucy filter to provide a reasonably
accurate prediction of the ball's velocity, both speed and direction" (a
discrete Kalman filter at the 30 Hz frame rate here). This module is it, as pure numpy +
filterpy (no ROS): the ball_filter node feeds it the tracker's detections and
publishes its estimates; the motion and team code read `predict_trajectory`
as the moving target f(t) of section 3.3.

Model (a choice, documented here because the paper gives none)
---------------------------------------------------------------
State ``x = [x, y, vx, vy]`` (field frame, m and m/s), measurement
``z = [x, y]`` from the overhead tracker at 30 Hz.

* Covariance: the linear constant-velocity model of filterpy's
  ``KalmanFilter``::

      F(dt) = [[I, dt I], [0, I]]       H = [I 0]       R = sigma^2 I
      Q(dt) = q [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]]

  (continuous white-noise acceleration of spectral density q, m^2/s^3).
* Mean: propagated *deterministically* by the same piecewise motion that
  `predict_trajectory` uses: a constant rolling deceleration along the
  velocity until the ball stops (the simulator's ``_roll_ball``), and, with
  ``model_walls``, reflections off the walls with restitution e. The
  difference between that mean and ``F x`` enters filterpy's predict as a
  control input (``B = I``, ``u = f(x) - F_eff x``), so filterpy does all the
  matrix work. This is an EKF in all but name, with two simplifications of the
  Jacobian: (1) the friction term's Jacobian is dropped; it only shrinks the
  velocity covariance across the direction of travel by a dt/|v| (1.3 % per
  frame at 1 m/s) and is zero along it; (2) a wall contact during the step
  multiplies the normal rows by -e (``F_eff = M F``, M = diag(fx, fy, fx, fy)),
  and adds ``(restitution_std * v_normal)^2`` of velocity variance because e
  is not well known (the simulator's Bullet contacts measured e = 0.2-0.38,
  see `BallFilterParams.wall_restitution`).
  Why not a friction state: the deceleration is a known carpet constant; a
  third unknown per axis would only make the velocity estimate noisier.

Gating and kick reset
---------------------
* A measurement whose squared Mahalanobis distance ``y' S^-1 y`` exceeds
  ``gate_chi2`` (default 11.83 = chi-square, 2 dof, 99.73 %: the 3-sigma
  equivalent) does not enter the filter (status 'gated'; the filter only
  predicts, exactly as for a missed frame).
* Gated measurements are kept. When the last ``kick_frames`` of them
  (consecutive: no accepted measurement in between; missed frames allowed)
  fit a straight line in time with an RMS residual <= ``kick_residual_tol``
  and a speed <= ``kick_max_speed``, the ball has changed velocity in a way
  the model cannot explain (a kick, a push, a robot deflection, the referee
  placing the ball): the filter is reset to the least-squares line (position
  at the newest measurement, velocity from the fit, corrected for the rolling
  deceleration over the window, covariance sigma^2 (A'A)^-1 of the fit), status
  'kick_reset'. Isolated outliers never fit a line with the good frames that
  follow them, because those frames are accepted and clear the buffer (but
  see the push below: beside a robot an outlier is let through).
* A robot push (beyond the paper): when the caller passes the robots' centres
  (``update(t, z, robots)``), a detection that the gate refuses while a robot
  centre is within ``contact_distance`` of the ball (its position before the
  step, or the detection) is taken as a push. The step is predicted again
  with the noise of an unknown velocity change of std
  ``contact_velocity_std`` per axis at its start (``sigma^2 [[dt^2, dt],
  [dt, 1]]`` on (position, velocity); if the ball also bounces in the step,
  the bounce scales it on that axis by the restitution, as it scales the
  state), and the detection is gated against that prediction: if it
  passes, it is fused at once (status 'push') instead of at the third gated
  detection; if not, it is gated exactly as without the robot (the wider
  prediction is dropped). A frame without a detection
  while a robot is beside the ball (the robot often hides the ball it
  pushes) gets the same noise (its status stays 'coasting'), so that the
  ball is taken back where it shows again. A detection that the model
  explains beside a robot (a ball at rest against it, rolling past) is fused
  exactly as without the robot.
  ``contact_velocity_std`` 0 turns the push model off. The price: a single
  wrong detection beside a robot (a partly hidden ball) within about 11 cm
  of the prediction is fused too; one 1.5 cm off a resting ball moves the
  estimate 15 mm and gives it a false velocity of 0.4-0.5 m/s, changing
  sign, for 3 frames; one 10 cm off, a false 3 m/s until the kick reset. Requiring the shift to point away from the robot,
  as a push along the centres' line would, lost much of the gain in
  bench/perception.py. In the in-process executor the ball_filter node
  passes the robots of the frame before the ball's (it takes a frame's ball
  before its robots); across processes, whichever frame arrived last. The
  margin in ``contact_distance`` allows for that.
* With no accepted measurement for more than ``max_coast_time`` the track is
  'lost'; the next finite measurement starts a new one ('init': position from
  the measurement, velocity 0 with std ``init_velocity_std``).

Edge cases
----------
* ``update(t, z)`` with a timestamp that is not finite or not strictly later
  than the last accepted call: 'rejected_time', nothing changes.
* ``z`` with a NaN/inf component (or a None component): 'rejected_nan',
  nothing changes (no predict, the filter time does not advance either).
* Rejected calls return the current estimate (its t is the filter's time, not
  the rejected one) with the rejection status.
* 'init' carries the first detection and velocity 0 (std ``init_velocity_std``):
  do not use its velocity.
* Before the first measurement and while lost, estimates carry the last known
  state (NaN before any measurement) and status 'lost': treat as "no ball".
* ``predict_trajectory`` clamps a start position outside the reachable area
  onto the nearest wall (vision noise puts a ball at rest against a wall up to a
  few mm "inside" it); the filter itself never clamps its state (that would
  bias it), it only reflects an outward velocity at a wall.
* The goal mouth is decided by the ball centre (|y| < GOAL_WIDTH / 2 where it
  crosses the goal line); a ball inside the goal stops at the first goal wall
  it touches (back wall, or the goal's side walls): "clamped". A post hit (the
  ball within one radius of a post) is not modelled as a round-corner bounce.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field as dc_field, fields, replace
from typing import Any, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from filterpy.kalman import KalmanFilter

from cmsoccer_msgs_py.field import BALL_RADIUS, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH

__all__ = [
    "STATUSES", "FieldGeometry", "BallFilterParams", "BallEstimate", "BallFilter",
    "predict_trajectory", "finite_difference_velocity", "robot_contact",
]

STATUSES = ("init", "tracking", "coasting", "gated", "kick_reset", "push", "lost",
            "rejected_nan", "rejected_time")

_V_STOP = 1e-6        # m/s: slower than this the ball is at rest
_MAX_EVENTS = 256     # wall contacts simulated per call before the ball is frozen
_TIE = 1e-12          # m: two walls closer than this along the path are hit together
_INF = math.inf


# --------------------------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FieldGeometry:
    """The walls the ball centre can reach (defaults: cmsoccer_msgs_py.field)."""

    half_length: float = HALF_LENGTH
    half_width: float = HALF_WIDTH
    goal_width: float = GOAL_WIDTH
    goal_depth: float = GOAL_DEPTH
    ball_radius: float = BALL_RADIUS

    @property
    def x_wall(self) -> float:
        """|x| of the ball centre touching an end wall (outside the mouth)."""
        return self.half_length - self.ball_radius

    @property
    def y_wall(self) -> float:
        """|y| of the ball centre touching a side wall."""
        return self.half_width - self.ball_radius

    @property
    def x_back(self) -> float:
        """|x| of the ball centre touching a goal's back wall."""
        return self.half_length + self.goal_depth - self.ball_radius

    @property
    def y_mouth(self) -> float:
        """|y| below which a ball centre crossing the goal line enters the goal."""
        return 0.5 * self.goal_width

    @property
    def y_goal_side(self) -> float:
        """|y| of the ball centre touching a goal's side wall (inside the goal)."""
        return 0.5 * self.goal_width - self.ball_radius


DEFAULT_FIELD = FieldGeometry()


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BallFilterParams:
    """Tuning of `BallFilter`; every field is a ROS parameter of the ball_filter node.

    Defaults equal config/ball_filter.yaml (a test checks it).
    """

    # Spectral density q of the white-noise acceleration, m^2/s^3 (what the
    # model cannot explain between kicks: carpet bumps, spin, small nudges).
    accel_noise_psd: float = 0.005
    # Standard deviation of one tracker detection, m (per axis).
    measurement_noise_std: float = 0.002
    # Velocity std of a new track (its velocity starts at 0), m/s.
    init_velocity_std: float = 1.0
    # Gate: squared Mahalanobis distance above which a detection is not fused
    # (11.83 = chi-square 2 dof at 99.73 %, the 3-sigma equivalent).
    gate_chi2: float = 11.83
    # Kick reset: this many consecutive gated detections on one straight line...
    kick_frames: int = 3
    # ...with an RMS residual (m) of the line fit at most this...
    kick_residual_tol: float = 0.006
    # ...and a speed (m/s) at most this (faster "lines" are outlier noise).
    kick_max_speed: float = 8.0
    # A robot centre this near the ball (m) may push it within the step: R + r = 8.1 cm,
    # plus about 3 cm for a robot pose a frame old (3.3 cm at 1 m/s)...
    contact_distance: float = 0.11
    # ...and the push's velocity change has this std (m/s; 0: no push model). A robot at
    # 1 m/s sends a resting ball off at about 1.2 m/s.
    contact_velocity_std: float = 1.0
    # Seconds without a fused detection before the track is declared lost.
    max_coast_time: float = 0.5
    # Rolling deceleration of the ball on the carpet, m/s^2 (sim: ball_rolling_decel).
    rolling_decel: float = 0.4
    # Effective coefficient of restitution of a wall bounce. The sim declares 0.6
    # for ball and walls, but Bullet multiplies the two (0.36); measured bounces
    # in cmsoccer_sim.world gave 0.2-0.38.
    wall_restitution: float = 0.36
    # Uncertainty of that coefficient (adds (std * v_normal)^2 of velocity variance).
    restitution_std: float = 0.1
    # Walls in the filter's prediction step (False: friction only).
    model_walls: bool = True
    # Default horizon and step of BallFilter.trajectory(), s.
    prediction_horizon: float = 2.0
    prediction_step: float = 1.0 / 30.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            want = _FIELD_TYPES[f.name]
            if want is bool:
                ok = isinstance(v, bool)
            elif want is int:
                ok = isinstance(v, int) and not isinstance(v, bool)
            else:
                ok = isinstance(v, (int, float)) and not isinstance(v, bool)
            if not ok:
                raise ValueError(f"{f.name} must be {want.__name__}, got {v!r}")
            if want is float:
                object.__setattr__(self, f.name, float(v))
                if not math.isfinite(float(v)):
                    raise ValueError(f"{f.name} must be finite, got {v!r}")
        positive = ("measurement_noise_std", "init_velocity_std", "gate_chi2", "kick_residual_tol",
                    "kick_max_speed", "max_coast_time", "prediction_horizon", "prediction_step")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("accel_noise_psd", "rolling_decel", "restitution_std", "contact_distance",
                     "contact_velocity_std"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not 0.0 <= self.wall_restitution <= 1.0:
            raise ValueError(f"wall_restitution must be in [0, 1], got {self.wall_restitution!r}")
        if self.kick_frames < 2:
            raise ValueError(f"kick_frames must be >= 2, got {self.kick_frames!r}")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "BallFilterParams":
        """From the node's parameters (the dict under ``ros__parameters``).

        Missing keys keep their defaults; ``use_sim_time`` is ignored; any other
        unknown key raises ValueError naming it. Integers are accepted for
        float fields.
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(k for k in d if k not in known and k != "use_sim_time")
        if unknown:
            raise ValueError(f"unknown ball filter parameter(s): {', '.join(map(str, unknown))}")
        return cls(**{k: v for k, v in d.items() if k in known})

    def to_dict(self) -> dict:
        """Plain dict of ROS parameter values (float, int, bool)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


_FIELD_TYPES = {
    "accel_noise_psd": float, "measurement_noise_std": float, "init_velocity_std": float,
    "gate_chi2": float, "kick_frames": int, "kick_residual_tol": float, "kick_max_speed": float,
    "max_coast_time": float, "contact_distance": float, "contact_velocity_std": float,
    "rolling_decel": float, "wall_restitution": float,
    "restitution_std": float, "model_walls": bool, "prediction_horizon": float,
    "prediction_step": float,
}


# --------------------------------------------------------------------------------------------
# Ball motion: constant rolling deceleration, wall reflections, the goal
# --------------------------------------------------------------------------------------------
def _roll(x: float, y: float, vx: float, vy: float, duration: float, decel: float,
          restitution: float, geom: FieldGeometry, walls: bool = True,
          segments: Optional[list] = None, restitution_var: float = 0.0):
    """Move the ball for `duration` seconds; exact for the piecewise model.

    Returns (x, y, vx, vy, fx, fy, qx, qy): the end state, the products of the
    reflection factors (-e per contact) on each axis, and for each axis the
    extra process covariance [[tau^2, tau], [tau, 1]] * var_e * v_n^2 summed
    over its contacts (tau = time from the contact to the end). With
    `segments` a list, appends (t0, x0, y0, ux, uy, v0, a) per piece of
    motion, the last one lasting to `duration`.
    """
    xl, yl, xb, ym = geom.x_wall, geom.y_wall, geom.x_back, geom.y_mouth
    in_goal = walls and abs(x) > xl and abs(y) < ym
    fx = fy = 1.0
    qx = np.zeros((2, 2)) if restitution_var > 0.0 else None
    qy = np.zeros((2, 2)) if restitution_var > 0.0 else None
    t = 0.0
    a = decel
    for _ in range(_MAX_EVENTS):
        v = math.hypot(vx, vy)
        rem = duration - t
        if v <= _V_STOP:
            vx = vy = 0.0
            if segments is not None:
                segments.append((t, x, y, 0.0, 0.0, 0.0, 0.0))
            break
        ux, uy = vx / v, vy / v
        t_stop = v / a if a > 0.0 else _INF
        d_stop = 0.5 * v * t_stop if a > 0.0 else _INF
        # Distance along the path to the first wall on each axis.
        dx = dy = _INF
        if walls:
            if in_goal:
                s = 1.0 if x > 0.0 else -1.0
                if ux * s > 0.0:
                    dx = (xb - s * x) / (ux * s)          # back wall
                elif ux * s < 0.0:
                    dx = (s * x - xl) / (-ux * s)         # back out through the mouth
                yg = geom.y_goal_side
                if uy > 0.0:
                    dy = (yg - y) / uy
                elif uy < 0.0:
                    dy = (y + yg) / -uy
            else:
                if ux > 0.0:
                    dx = (xl - x) / ux
                elif ux < 0.0:
                    dx = (x + xl) / -ux
                if uy > 0.0:
                    dy = (yl - y) / uy
                elif uy < 0.0:
                    dy = (y + yl) / -uy
            dx, dy = max(dx, 0.0), max(dy, 0.0)
        d_wall = min(dx, dy)
        if d_wall < d_stop:
            disc = v * v - 2.0 * a * d_wall
            t_hit = 2.0 * d_wall / (v + math.sqrt(max(disc, 0.0)))
        else:
            t_hit = _INF
        t_event = min(t_hit, t_stop)
        if segments is not None:
            segments.append((t, x, y, ux, uy, v, a))
        if t_event >= rem:                            # no event before the end
            s_rem = v * rem - 0.5 * a * rem * rem
            x += ux * s_rem
            y += uy * s_rem
            v_end = max(v - a * rem, 0.0)
            vx, vy = ux * v_end, uy * v_end
            t = duration
            break
        t += t_event
        if t_hit > t_stop or (t_hit == _INF):         # stops before any wall
            x += ux * d_stop
            y += uy * d_stop
            vx = vy = 0.0
            continue
        x += ux * d_wall
        y += uy * d_wall
        vh = v - a * t_hit
        vx, vy = ux * vh, uy * vh
        hit_x, hit_y = dx <= d_wall + _TIE, dy <= d_wall + _TIE
        tau = duration - t
        if in_goal:
            if hit_x and ux * (1.0 if x > 0.0 else -1.0) < 0.0 and not hit_y:
                in_goal = False                       # back into the field
                x = math.copysign(xl, x)
            else:                                     # a goal wall: the ball stays there
                vx = vy = 0.0
            continue
        if hit_x:
            if abs(y) < ym:                           # through the mouth into the goal
                in_goal = True
                x = math.copysign(xl, ux)
            else:
                x = math.copysign(xl, ux)
                if qx is not None:
                    qx += restitution_var * vx * vx * np.array([[tau * tau, tau], [tau, 1.0]])
                vx = -restitution * vx
                fx *= -restitution
        if hit_y:
            y = math.copysign(yl, uy)
            if qy is not None:
                qy += restitution_var * vy * vy * np.array([[tau * tau, tau], [tau, 1.0]])
            vy = -restitution * vy
            fy *= -restitution
    else:  # too many contacts (e = 1, a = 0 in a corner...): freeze the ball there
        vx = vy = 0.0
        if segments is not None:
            segments.append((t, x, y, 0.0, 0.0, 0.0, 0.0))
    return x, y, vx, vy, fx, fy, qx, qy


def _clamp_start(x: float, y: float, geom: FieldGeometry) -> Tuple[float, float]:
    xl, yl, xb, ym = geom.x_wall, geom.y_wall, geom.x_back, geom.y_mouth
    if abs(x) > xl and abs(y) < ym:               # in a goal
        yg = geom.y_goal_side
        return max(-xb, min(xb, x)), max(-yg, min(yg, y))
    return max(-xl, min(xl, x)), max(-yl, min(yl, y))


def predict_trajectory(x: float, y: float, vx: float, vy: float, horizon: float = 2.0,
                       dt: float = 1.0 / 30.0, decel: float = 0.4, restitution: float = 0.36,
                       field: Optional[FieldGeometry] = None) -> np.ndarray:
    """Predicted ball centre positions, shape (N, 2), N = round(horizon / dt).

    Row k is the position at time (k + 1) * dt from now. Constant rolling
    deceleration `decel` (m/s^2) along the velocity until the ball stops;
    reflections off the side walls and off the end walls outside the goal mouth
    (ball centre one ball radius from the wall), the normal velocity times
    -`restitution`; a ball crossing the goal line inside the mouth rolls on
    into the goal and stops at the first goal wall. Exact for that model (the
    wall contacts are solved in closed form, then all N samples are evaluated
    at once). A start position outside the reachable area is clamped onto it.
    `field` defaults to cmsoccer_msgs_py.field.
    """
    geom = DEFAULT_FIELD if field is None else field
    n = int(round(horizon / dt)) if dt > 0.0 else 0
    if n <= 0:
        return np.empty((0, 2))
    x, y = _clamp_start(float(x), float(y), geom)
    segs: list = []
    _roll(x, y, float(vx), float(vy), n * dt, float(decel), float(restitution), geom,
          segments=segs)
    ts = dt * np.arange(1, n + 1)
    if len(segs) == 1:
        t0, x0, y0, ux, uy, v0, a = segs[0]
        tau = np.minimum(ts, v0 / a) if a > 0.0 else ts
        s = tau * (v0 - 0.5 * a * tau)
        out = np.empty((n, 2))
        out[:, 0] = x0 + ux * s
        out[:, 1] = y0 + uy * s
        return out
    seg = np.array(segs)
    idx = np.searchsorted(seg[:, 0], ts, side="right") - 1
    sg = seg[idx]
    tau = ts - sg[:, 0]
    v0, a = sg[:, 5], sg[:, 6]
    with np.errstate(divide="ignore", invalid="ignore"):
        t_stop = np.where(a > 0.0, v0 / np.where(a > 0.0, a, 1.0), np.inf)
    tau = np.minimum(tau, t_stop)
    s = tau * (v0 - 0.5 * a * tau)
    return np.column_stack((sg[:, 1] + sg[:, 3] * s, sg[:, 2] + sg[:, 4] * s))


def finite_difference_velocity(history: Sequence[Sequence[float]]) -> Tuple[float, float]:
    """The naive baseline: velocity from the last two raw detections.

    `history` is a sequence of (t, x, y) (missed or NaN detections may be in it
    and are skipped). Returns (vx, vy), or (nan, nan) with fewer than two
    finite detections at distinct times.
    """
    found: List[Tuple[float, float, float]] = []
    for row in reversed(history):
        if row is None:
            continue
        t, x, y = (float(row[0]), float(row[1]), float(row[2]))
        if not (math.isfinite(t) and math.isfinite(x) and math.isfinite(y)):
            continue
        if found and t >= found[0][0]:
            continue
        found.append((t, x, y))
        if len(found) == 2:
            (t2, x2, y2), (t1, x1, y1) = found
            return ((x2 - x1) / (t2 - t1), (y2 - y1) / (t2 - t1))
    return (math.nan, math.nan)


# --------------------------------------------------------------------------------------------
# The filter
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BallEstimate:
    """One output of `BallFilter.update`: state at time t, its covariance, the status."""

    t: float
    x: float
    y: float
    vx: float
    vy: float
    P: np.ndarray = dc_field(repr=False, compare=False)   # 4x4 covariance of [x, y, vx, vy]
    status: str = "lost"

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    @property
    def valid(self) -> bool:
        """True when the estimate describes a tracked ball."""
        return self.status not in ("lost",) and math.isfinite(self.x)


_H = np.hstack((np.eye(2), np.zeros((2, 2))))
_I4 = np.eye(4)


def _cv_F(dt: float) -> np.ndarray:
    F = np.eye(4)
    F[0, 2] = F[1, 3] = dt
    return F


def _centres(robots) -> np.ndarray:
    """(N, 2) from robot centres or poses ((N, 2) or (N, >= 2): x and y are read)."""
    rob = np.asarray(robots, dtype=float)
    if rob.size == 0:
        return np.zeros((0, 2))
    if rob.ndim != 2 or rob.shape[1] < 2:
        raise ValueError(f"robots must be (N, 2) centres or (N, 3) poses, got shape {rob.shape}")
    return rob[:, :2]


def robot_contact(points, robots, distance: float) -> bool:
    """Whether a robot centre of `robots` ((N, 2), or poses (N, 3)) is within `distance` of one of
    `points` ((K, 2))."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    rob = _centres(robots)
    if len(pts) == 0 or len(rob) == 0:
        return False
    d2 = np.sum((pts[:, None, :] - rob[None, :, :]) ** 2, axis=2)
    return bool(np.any(d2 <= distance * distance))


def _axes_Q(pp: float, pv: float, vv: float) -> np.ndarray:
    """4x4 covariance of [x, y, vx, vy] with the same [[pp, pv], [pv, vv]] on each axis."""
    Q = np.zeros((4, 4))
    Q[0, 0] = Q[1, 1] = pp
    Q[0, 2] = Q[2, 0] = Q[1, 3] = Q[3, 1] = pv
    Q[2, 2] = Q[3, 3] = vv
    return Q


def _push_Q(dt: float, sigma: float) -> np.ndarray:
    """Covariance of an unknown velocity change of std `sigma` per axis at the start of a `dt` step."""
    s2 = sigma * sigma
    return _axes_Q(s2 * dt * dt, s2 * dt, s2)


def _cv_Q(dt: float, q: float) -> np.ndarray:
    return _axes_Q(q * dt ** 3 / 3.0, q * dt ** 2 / 2.0, q * dt)


class BallFilter:
    """Kalman filter of the ball from overhead-camera detections (see the module doc).

    Thin over ``filterpy.kalman.KalmanFilter`` (``self.kf``); all the
    decisions (time checks, NaN rejection, gating, kick reset, loss) are here.
    """

    def __init__(self, params: BallFilterParams = BallFilterParams(),
                 field: Optional[FieldGeometry] = None):
        self.params = params
        self.field = DEFAULT_FIELD if field is None else field
        self.kf = KalmanFilter(dim_x=4, dim_z=2)
        self.kf.H = _H.copy()
        self.kf.R = np.eye(2) * params.measurement_noise_std ** 2
        self.reset()

    # --- state -----------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the ball (the next detection starts a new track)."""
        self._t: Optional[float] = None        # time of the last accepted call
        self._t_fused: Optional[float] = None  # time of the last fused detection / reset
        self._tracking = False
        self._gated: List[Tuple[float, float, float]] = []
        nan4 = np.full((4, 4), np.nan)
        self._last = BallEstimate(math.nan, math.nan, math.nan, math.nan, math.nan, nan4, "lost")

    @property
    def tracking(self) -> bool:
        return self._tracking

    @property
    def estimate(self) -> BallEstimate:
        """The last estimate of an accepted call (rejected calls do not change it)."""
        return self._last

    @property
    def state(self) -> np.ndarray:
        """Copy of the filter state [x, y, vx, vy]."""
        return self.kf.x.reshape(-1).copy()

    @property
    def P(self) -> np.ndarray:
        return self.kf.P.copy()

    # --- one camera frame --------------------------------------------------------------------
    def update(self, t: float, z: Optional[Sequence[float]] = None, robots=None) -> BallEstimate:
        """Process the detection `z` = (x, y) taken at time `t` (None: missed frame).

        `robots` (optional): (N, 2) robot centres (or (N, 3) poses) of both teams, from this
        frame or the one before; a robot within ``contact_distance`` lets this step allow for a
        push (see the module doc).
        """
        try:
            t = float(t)
        except (TypeError, ValueError):
            return self._reject("rejected_time")
        if not math.isfinite(t) or (self._t is not None and t <= self._t):
            return self._reject("rejected_time")
        zz = None
        if z is not None:
            zz = np.asarray(z, dtype=float).reshape(-1)
            if zz.shape != (2,):
                raise ValueError(f"z must be (x, y) or None, got shape {np.shape(z)}")
            if not np.all(np.isfinite(zz)):
                return self._reject("rejected_nan")
        rob = None if robots is None else _centres(robots)   # a bad shape raises before any change
        self._t = t
        if not self._tracking:
            if zz is None:
                return self._emit(replace(self._last, t=t, P=self._last.P.copy(), status="lost"))
            self._start(t, zz)
            return self._emit(self._snapshot(t, "init"))
        dt = t - self._t_state
        push_model = rob is not None and self.params.contact_velocity_std > 0.0
        before = (self.kf.x.copy(), self.kf.P.copy()) if push_model else None
        self._predict(dt)
        self._t_state = t
        gate = self.params.gate_chi2
        m2 = None if zz is None else self._mahalanobis2(zz)
        status = "tracking"
        if (push_model and (zz is None or m2 > gate)
                and robot_contact([before[0][:2, 0]] + ([zz] if zz is not None else []), rob,
                                  self.params.contact_distance)):
            # unseen or gated with a robot beside it: predict again allowing for a push
            plain = (self.kf.x.copy(), self.kf.P.copy())
            self.kf.x, self.kf.P = before
            self._predict(dt, pushed=True)
            m2_push = None if zz is None else self._mahalanobis2(zz)
            if zz is None or m2_push <= gate:
                status, m2 = "push", m2_push
            else:
                self.kf.x, self.kf.P = plain   # not a push either: gated as without the robot
        if zz is None:
            status = "coasting"
        elif m2 <= gate:
            self.kf.update(zz)
            self._t_fused = t
            self._gated.clear()
        else:
            self._gated.append((t, float(zz[0]), float(zz[1])))
            status = "kick_reset" if self._try_kick_reset(t) else "gated"
        if status in ("coasting", "gated") and t - self._t_fused > self.params.max_coast_time:
            self._tracking = False
            self._gated.clear()
            status = "lost"
        return self._emit(self._snapshot(t, status))

    def trajectory(self, horizon: Optional[float] = None, dt: Optional[float] = None) -> np.ndarray:
        """`predict_trajectory` from the current estimate with this filter's
        parameters; (0, 2) when no ball is tracked."""
        if not self._tracking:
            return np.empty((0, 2))
        p = self.params
        e = self._last
        return predict_trajectory(e.x, e.y, e.vx, e.vy,
                                  p.prediction_horizon if horizon is None else horizon,
                                  p.prediction_step if dt is None else dt,
                                  p.rolling_decel, p.wall_restitution, self.field)

    # --- internals ---------------------------------------------------------------------------
    def _start(self, t: float, z: np.ndarray) -> None:
        p = self.params
        self.kf.x = np.array([[z[0]], [z[1]], [0.0], [0.0]])
        self.kf.P = np.diag([p.measurement_noise_std ** 2] * 2 + [p.init_velocity_std ** 2] * 2)
        self._tracking = True
        self._t_fused = t
        self._t_state = t
        self._gated.clear()

    def _predict(self, dt: float, pushed: bool = False) -> None:
        p = self.params
        xs = self.kf.x.reshape(-1)
        x1, y1, vx1, vy1, fx, fy, qx, qy = _roll(
            float(xs[0]), float(xs[1]), float(xs[2]), float(xs[3]), dt, p.rolling_decel,
            p.wall_restitution, self.field, walls=p.model_walls,
            restitution_var=p.restitution_std ** 2)
        F = _cv_F(dt)
        if fx != 1.0 or fy != 1.0:
            F = np.diag([fx, fy, fx, fy]) @ F
        Q = _cv_Q(dt, p.accel_noise_psd)
        if qx is not None:
            Q[np.ix_((0, 2), (0, 2))] += qx
            Q[np.ix_((1, 3), (1, 3))] += qy
        if pushed:
            Qp = _push_Q(dt, p.contact_velocity_std)
            if fx != 1.0 or fy != 1.0:   # a bounce after the push scales it as it scales the state
                M = np.diag([fx, fy, fx, fy])
                Qp = M @ Qp @ M
            Q += Qp
        mean = np.array([[x1], [y1], [vx1], [vy1]])
        self.kf.predict(u=mean - F @ self.kf.x, B=_I4, F=F, Q=Q)

    def _mahalanobis2(self, z: np.ndarray) -> float:
        y = z - (_H @ self.kf.x).reshape(-1)
        S = _H @ self.kf.P @ _H.T + self.kf.R
        return float(y @ np.linalg.solve(S, y))

    def _try_kick_reset(self, t: float) -> bool:
        p = self.params
        n = p.kick_frames
        if len(self._gated) < n:
            return False
        pts = np.array(self._gated[-n:])
        tr = pts[:, 0] - t
        A = np.column_stack((np.ones(n), tr))
        AtA_inv = np.linalg.inv(A.T @ A)
        coef = AtA_inv @ A.T @ pts[:, 1:]            # row 0: position at t, row 1: velocity
        resid = pts[:, 1:] - A @ coef
        rms = math.sqrt(float(np.mean(np.sum(resid ** 2, axis=1))))
        v = coef[1]
        speed = float(np.hypot(v[0], v[1]))
        if rms > p.kick_residual_tol or speed > p.kick_max_speed:
            del self._gated[:-(n - 1)]                # slide the window
            return False
        # The slope is the velocity at the window's mean time; roll it on to t.
        lag = -float(np.mean(tr))
        if speed > 0.0 and p.rolling_decel > 0.0:
            v = v * max(0.0, 1.0 - p.rolling_decel * lag / speed)
        s2 = p.measurement_noise_std ** 2
        P = np.kron(s2 * AtA_inv, np.eye(2)) + _cv_Q(max(lag, 1e-3), p.accel_noise_psd)
        self.kf.x = np.array([[coef[0, 0]], [coef[0, 1]], [v[0]], [v[1]]])
        self.kf.P = P
        self._t_fused = t
        self._gated.clear()
        return True

    def _snapshot(self, t: float, status: str) -> BallEstimate:
        xs = self.kf.x.reshape(-1)
        return BallEstimate(t, float(xs[0]), float(xs[1]), float(xs[2]), float(xs[3]),
                            self.kf.P.copy(), status)

    def _emit(self, est: BallEstimate) -> BallEstimate:
        self._last = est
        return est

    def _reject(self, status: str) -> BallEstimate:
        return replace(self._last, P=self._last.P.copy(), status=status)
