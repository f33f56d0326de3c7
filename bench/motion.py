#!/usr/bin/env python3
"""Motion control in the simulator, through the real nodes: go-to-pose, obstacles, moving ball, CPU.

    python bench/motion.py [--n N] [--only a,b,c,d] [--seed S] [--weights FILE] [--also-first K]
                           [--ctrl k=v,...] [--sim k=v,...] [--b-sets static,moving] [--b-no-baselines]

(--ctrl sets MotionControllerNode parameters, --sim SimNode parameters, for
every graph: e.g. --ctrl c=0.25 or --sim preset=realistic.)

Every trial runs in one in-process graph: SimNode (lockstep clock, opponent
'none') + VisionTrackerNode + MotionControllerNode (yellow robot 0) +
RadioBridgeNode [+ BallFilterNode] in a SingleThreadedExecutor with a private
Context. A `BenchNode` publishes the robot's `target` Path and reads
/sim/truth/* for evaluation only; robots (ours, and the blue ones used as
obstacles) are teleported with sim.world.place_robot between trials, unused
robots are parked off the field (outside the camera), the ball too when it is
not part of the scenario.

Scenarios (seeded, the same trials for every configuration of a scenario):
  a  go to pose: random start and target; success = within 2 cm and 10 deg of
     (x*, y*, theta*) within 5 s of sim time. Paper rule alone
     (final_align=False), with final alignment (the default), and the baseline
     "pure pursuit to the point, then turn in place" (`pursuit_then_turn`,
     driven by a tiny node that publishes cmd_vel itself). Also
     median |T_hat - T| / T (T_hat from the weights file at the start pose).
  b  obstacles: crossings of the field (x = -1.15 -> +1.15) through 5 blue
     robots, static then moving (driven along y by sim.world.set_wheels);
     collisions per 100 crossings (centre distance < 2 R + 5 mm, from truth),
     minimum clearance, time overhead against the empty field, how many
     collisions came with our robot at a side wall and how many it closed
     faster than the other robot; baseline: the same controller with
     obstacle_clearance 0 (a straight line).
  c  moving ball: the ball rolls at 0.3-1.5 m/s (at t = 0) from random places;
     the target is f(t) = /ball/prediction of the real BallFilterNode with
     theta* = 0 (facing +x, the goal yellow attacks, as in Fig. 3a); success =
     the robot touches the ball (centre distance <= R + r_ball + 5 mm) facing
     within 20 deg of theta* within 4 s; also |t* - contact time| (t* from
     motion.intercept on the same prediction at t = 0). Baseline: chase the
     ball's current position (/ball/state) as a stationary target.
  d  CPU: control_step and intercept, measured with bench/motion_cpu.py's cases.

Progress goes to stderr, the tables to stdout; figures to docs/img/bench_motion_*.png.
Lockstep timeouts of every graph are counted and printed (they must be 0).
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from common import IMG, ROOT, parse_value, progress, pyplot, table  # noqa: I001

import rclpy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Path
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from cmsoccer_control import motion as M
from cmsoccer_control.ball_filter import predict_trajectory
from cmsoccer_control.ball_filter_node import BallFilterNode
from cmsoccer_control.motion_controller_node import MotionControllerNode
from cmsoccer_control.radio_bridge_node import RadioBridgeNode
from cmsoccer_control.vision_tracker_node import VisionTrackerNode
from cmsoccer_control.weights import load_weights
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.field import (BALL_RADIUS, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS,
                                    ROBOTS_PER_TEAM, wrap_angle)
from cmsoccer_sim import referee
from cmsoccer_sim.sim_node import SimNode
from cmsoccer_sim.world import WorldParams

NS = convert.NS
FRAME = 1.0 / 30.0
ROBOT_NS = "/yellow/robot_0"
WEIGHTS_FILE = ROOT / "config" / "motion_weights.yaml"

POS_TOL = 0.02                       # m: "reached" (go to pose, calibration)
ANG_TOL = math.radians(10.0)         # rad
COLLIDE = 2.0 * ROBOT_RADIUS + 0.005  # m: centre distance of a collision
AT_WALL = 0.03                          # m: a collision with our robot this close to a side wall is "at a wall"
TOUCH = ROBOT_RADIUS + BALL_RADIUS + 0.005  # m: centre distance of a ball touch
FACE_TOL = math.radians(20.0)
BALL_DECEL = WorldParams().ball_rolling_decel   # m/s^2: how ball_trials places a ball to roll at its speed at t = 0
AFTER_CONTACT = 4   # frames (0.13 s) after a ball contact at which the ball's direction is read (as bench/push.py)
# Off the field and outside the camera's view (the view ends at |y| ~ 0.92 m).
BALL_PARK = (0.0, 1.25)
PARK = {("yellow", i): (-2.5 - 0.2 * i, -1.5) for i in range(1, ROBOTS_PER_TEAM)}
PARK.update({("blue", i): (2.5 + 0.2 * i, 1.5) for i in range(ROBOTS_PER_TEAM)})
# Inside the field with a margin (robot radius + 12 cm) to the walls.
X_IN, Y_IN = HALF_LENGTH - 0.18, HALF_WIDTH - 0.18


# ------------------------------------------------------------------ baseline controller

def pursuit_then_turn(pose, target, turning=False, v_max=1.0, wheel_base=0.10, arrive=0.01, leave=0.05,
                      decel=1.5, latency=0.1, align_tol=math.radians(5.0)):
    """Baseline: pure pursuit to the point (x*, y*), then turn in place to theta*.

    Pure pursuit with the target point as the look-ahead point: curvature
    kappa = 2 sin(alpha) / d (the arc through the robot, tangent to its
    heading, through the point); speed min(v_max, stop_speed(d - arrive)):
    a stop at half the sim's 3 m/s^2 wheel limit after ~0.1 s of loop
    latency (camera frame, 20 Hz radio, 15 ms link, motor lag); wheel speeds
    scaled down together so neither exceeds v_max. A point behind the robot
    (|alpha| > 90 deg) is first turned to in place. Once within `arrive` of
    the point (`turning` True) it turns in place to theta* (wheel speed
    v_max err / pi, stop within align_tol) until pushed beyond `leave`
    (hysteresis, so that vision noise at the point does not restart the
    pursuit). Returns (v_l, v_r, turning).
    """
    x, y, phi = pose
    dx, dy = target[0] - x, target[1] - y
    d = math.hypot(dx, dy)
    turning = d <= arrive or (turning and d <= leave)
    if not turning:
        alpha = wrap_angle(math.atan2(dy, dx) - phi)
        if abs(alpha) > 0.5 * math.pi:
            s = v_max * alpha / math.pi
            return -s, s, False
        v = min(v_max, M.stop_speed(d - arrive, decel, latency))
        omega = v * 2.0 * math.sin(alpha) / d
        v_l, v_r = v - 0.5 * omega * wheel_base, v + 0.5 * omega * wheel_base
        peak = max(abs(v_l), abs(v_r))
        if peak > v_max:
            v_l, v_r = v_l * v_max / peak, v_r * v_max / peak
        return v_l, v_r, False
    err = wrap_angle(target[2] - phi)
    if abs(err) <= align_tol:
        return 0.0, 0.0, True
    s = v_max * err / math.pi
    return -s, s, True


class PursuitNode(Node):
    """The baseline as a controller: same topics as MotionControllerNode (target in, cmd_vel out)."""

    def __init__(self, ctx, robot_id=0, wheel_base=0.10):
        super().__init__("pursuit_baseline", namespace=ROBOT_NS, context=ctx,
                         parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.robot_id, self.wheel_base = robot_id, wheel_base
        self.target = None
        self.turning = False
        self.pub = self.create_publisher(TwistStamped, "cmd_vel", topics.STATE_QOS)
        self.create_subscription(Path, "target", self.on_target, topics.STATE_QOS)
        ours = topics.vision_team("yellow")
        self.create_subscription(ours.type, ours.name, self.on_frame, ours.qos)

    def on_target(self, msg):
        if len(msg.poses) == 1:
            target = convert.target_from_path(msg, 0, FRAME, 1.0)
            if target != self.target:
                self.target, self.turning = target, False

    def on_frame(self, msg):
        ns = convert.ns_from_stamp(msg.header.stamp)
        poses = convert.poses_from_array(msg)
        me = poses[self.robot_id] if len(poses) > self.robot_id else None
        v_l = v_r = 0.0
        if me is not None and me.valid and self.target is not None:
            v_l, v_r, self.turning = pursuit_then_turn(me.as_tuple(), self.target, self.turning,
                                                       wheel_base=self.wheel_base)
        v, w = M.twist_from_wheels(v_l, v_r, self.wheel_base)
        out = TwistStamped(header=convert.header(ns, "base_link"))
        out.twist.linear.x, out.twist.angular.z = float(v), float(w)
        self.pub.publish(out)


# ------------------------------------------------------------------ the graph

@dataclass
class Frame:
    ns: int
    t: float
    ours: np.ndarray     # (5, 3) x, y, phi
    theirs: np.ndarray   # (5, 3)
    ball: np.ndarray     # (4,) x, y, vx, vy


class BenchNode(Node):
    """Publishes robot 0's target; assembles /sim/truth/* per frame for evaluation."""

    def __init__(self, ctx, sim: SimNode, ball_topics=False):
        super().__init__("bench_motion", context=ctx)
        self.sim = sim
        self.pub_target = self.create_publisher(Path, f"{ROBOT_NS}/target", topics.STATE_QOS)
        self.parts: dict[int, dict] = {}
        self.handler = None
        self.frames = 0
        self.late = 0          # frames whose callback ran after the sim had already stepped on
        self.last: Optional[Frame] = None
        self.prediction = None
        self.ball_state = None
        self.on_prediction_hook = None
        self.on_ball_state_hook = None
        for team in ("yellow", "blue"):
            t = topics.truth_team(team)
            self.create_subscription(t.type, t.name, lambda m, team=team: self._part(m, team), t.qos)
        t = topics.TRUTH_BALL
        self.create_subscription(t.type, t.name, lambda m: self._part(m, "ball"), t.qos)
        if ball_topics:
            t = topics.BALL_PREDICTION
            self.create_subscription(t.type, t.name, self._on_prediction, t.qos)
            t = topics.BALL_STATE
            self.create_subscription(t.type, t.name, self._on_ball_state, t.qos)

    def _on_prediction(self, msg):
        if not msg.poses:  # the filter has no estimate for this frame: keep the last trajectory
            return
        self.prediction = msg
        if self.on_prediction_hook:
            self.on_prediction_hook(msg)

    def _on_ball_state(self, msg):
        self.ball_state = msg
        if self.on_ball_state_hook:
            self.on_ball_state_hook(msg)

    def _part(self, msg, key):
        ns = convert.ns_from_stamp(msg.header.stamp)
        if self.last is not None and ns <= self.last.ns:
            return
        self.parts.setdefault(ns, {})[key] = msg
        got = self.parts[ns]
        if len(got) < 3:
            return
        for old in [k for k in self.parts if k <= ns]:
            del self.parts[old]
        arr = lambda m: np.array([convert.pose2d(p).as_tuple() for p in m.poses], dtype=float)
        b = convert.ball_from_odometry(got["ball"])
        f = Frame(ns, ns / NS, arr(got["yellow"]), arr(got["blue"]), np.array([b.x, b.y, b.vx, b.vy]))
        self.frames += 1
        if self.sim.sim_ns != ns:
            self.late += 1
        self.last = f
        if self.handler is not None:
            self.handler(f)

    def target(self, ns, poses, stamps=None):
        self.pub_target.publish(convert.path_from_poses(ns, poses, stamps))


class Graph:
    """The real nodes in one executor: sim (lockstep) + vision + controller + radio bridge [+ ball filter].

    controller: 'cmu' (MotionControllerNode with `ctrl` parameter overrides) or
    'pursuit' (the baseline node).
    """

    def __init__(self, controller="cmu", ctrl=None, ball_filter=False, seed=0, weights_file=WEIGHTS_FILE,
                 frame_deadline=1.0, lockstep_timeout=5.0):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        st = [Parameter("use_sim_time", value=True)]
        # stuck_time 600: the referee must not move a parked ball onto the field.
        # lockstep_timeout / frame_deadline (wall s) raised from 0.5 / 0.03: on two
        # shared cores a frame can take longer than that when other jobs run, and
        # lockstep results must not depend on the load (both are counted anyway).
        self.sim = SimNode(context=self.ctx, parameter_overrides=[
            Parameter("clock", value="lockstep"), Parameter("opponent", value="none"),
            Parameter("seed", value=int(seed)), Parameter("stuck_time", value=600.0),
            Parameter("lockstep_timeout", value=float(lockstep_timeout))]
            + [Parameter(k, value=v) for k, v in EXTRA_SIM.items()])
        self.vision = VisionTrackerNode(context=self.ctx, parameter_overrides=st)
        self.ball = BallFilterNode(context=self.ctx, parameter_overrides=st) if ball_filter else None
        if controller == "cmu":
            over = st + [Parameter("robot_id", value=0), Parameter("weights_file", value=str(weights_file))]
            over += [Parameter(k, value=v) for k, v in (ctrl or {}).items()]
            self.ctrl = MotionControllerNode(context=self.ctx, namespace=ROBOT_NS, parameter_overrides=over)
        elif controller == "pursuit":
            self.ctrl = PursuitNode(self.ctx)
        else:
            raise ValueError(controller)
        self.bridge = RadioBridgeNode(context=self.ctx, parameter_overrides=st + [
            Parameter("frame_deadline", value=float(frame_deadline))])
        self.bench = BenchNode(self.ctx, self.sim, ball_topics=ball_filter)
        self.nodes = [n for n in (self.sim, self.vision, self.ball, self.ctrl, self.bridge, self.bench) if n]
        for n in self.nodes:
            self.ex.add_node(n)
        self.wall0 = time.perf_counter()
        self.spin_until(lambda: self.sim.ref.phase == referee.RUNNING and self.bench.frames > 2, 60.0)
        self.park_all()

    @property
    def world(self):
        return self.sim.world

    def spin_until(self, pred, timeout):
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise RuntimeError(f"graph stalled (sim t={self.sim.sim_ns / NS:.2f} s)")
            self.ex.spin_once(timeout_sec=0.05)

    def park_all(self, keep=()):
        for key, (x, y) in PARK.items():
            if key not in keep:
                self.world.place_robot(*key, x, y, 0.0)

    def park_ball(self):
        # A small roll keeps the referee's "ball still" timer from ever firing.
        self.world.place_ball(*BALL_PARK, 0.05, 0.0)

    def run(self, trial, wall_timeout=300.0):
        trial.graph = self
        self.bench.handler = trial.on_frame
        try:
            self.spin_until(lambda: trial.done, wall_timeout)
        finally:
            self.bench.handler = None
            self.bench.on_prediction_hook = self.bench.on_ball_state_hook = None
        return trial

    def stats(self):
        return {"lockstep_timeouts": self.sim.stats["lockstep_timeouts"],
                "deadline_flushes": self.bridge.stats["deadline_flushes"],
                "late_bench_frames": self.bench.late, "frames": self.sim.frame,
                "sim_s": self.sim.sim_ns / NS, "wall_s": time.perf_counter() - self.wall0}

    def close(self):
        s = self.stats()
        self.ex.shutdown()
        for n in self.nodes:
            self.ex.remove_node(n)
            n.destroy_node()
        rclpy.shutdown(context=self.ctx)
        return s


# ------------------------------------------------------------------ trials

class Trial:
    """One trial, driven frame by frame from the truth callback.

    Frames 0..settle-1: `place` (teleport, every frame: the robot stands still
    at its start with a hold target); frame `settle` is t = 0: `begin`
    publishes the target; then `step` every frame until it returns True or the
    time limit passes. A referee phase other than 'running' voids the trial.
    """

    settle = 4
    limit = 5.0

    def __init__(self):
        self.k = 0
        self.done = False
        self.void = None
        self.t0 = None
        self.traj = []       # (t, x, y, phi) of our robot from truth
        self.graph: Optional[Graph] = None

    def on_frame(self, f: Frame):
        if self.done:
            return
        g, k = self.graph, self.k
        self.k += 1
        if g.sim.ref.phase != referee.RUNNING:
            self.void, self.done = f"referee phase {g.sim.ref.phase}", True
            return
        if k < self.settle:
            self.place(g, f, k)
            return
        if k == self.settle:
            self.t0 = f.t
            self.begin(g, f)
        t = f.t - self.t0
        self.traj.append((t, *f.ours[0]))
        if self.step(g, f, t) or t >= self.limit - 1e-9:
            self.done = True

    def place(self, g, f, k):
        raise NotImplementedError

    def begin(self, g, f):
        pass

    def step(self, g, f, t) -> bool:
        raise NotImplementedError


class PoseTrial(Trial):
    """Go to (x*, y*, theta*) from a standstill at `start`.

    Records t_point (first frame within POS_TOL) and t_pose (also within
    ANG_TOL); gives up 2 s after t_point if the heading never comes.
    """

    def __init__(self, start, target, weights, limit=5.0):
        super().__init__()
        self.start, self.goal, self.weights, self.limit = tuple(start), tuple(target), weights, limit
        self.t_point = self.t_pose = None
        self.t_hat = None
        self.start_truth = None

    def place(self, g, f, k):
        if k == 0:
            g.park_all()
            g.park_ball()
        g.world.place_robot("yellow", 0, *self.start)
        g.bench.target(f.ns, [self.start])

    def begin(self, g, f):
        self.start_truth = tuple(f.ours[0])
        self.t_hat = M.time_estimate(self.start_truth, self.goal, self.weights)
        g.bench.target(f.ns, [self.goal])

    def step(self, g, f, t):
        g.bench.target(f.ns, [self.goal])  # keep-alive (target_timeout)
        x, y, phi = f.ours[0]
        d = math.hypot(x - self.goal[0], y - self.goal[1])
        e = abs(wrap_angle(phi - self.goal[2]))
        if d <= POS_TOL and self.t_point is None:
            self.t_point = t
        if d <= POS_TOL and e <= ANG_TOL:
            self.t_pose = t
            return True
        return self.t_point is not None and t - self.t_point > 2.0

    def features(self):
        """(d, alpha-cost, gamma) exactly as motion.time_estimate computes them."""
        s, g = self.start_truth, self.goal
        return tuple(M.time_estimate(s, g, M.TimeWeights(*w)) for w in ((1, 0, 0), (0, 1, 0), (0, 0, 1)))


def random_pose(rng, margin_x=X_IN, margin_y=Y_IN):
    return (float(rng.uniform(-margin_x, margin_x)), float(rng.uniform(-margin_y, margin_y)),
            float(rng.uniform(-math.pi, math.pi)))


def pose_pairs(n, seed, min_d=0.1):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        s, t = random_pose(rng), random_pose(rng)
        if math.hypot(s[0] - t[0], s[1] - t[1]) >= min_d:
            out.append((s, t))
    return out


class CrossTrial(Trial):
    """Cross the field from x = -1.15 to +1.15 through blue robots (static or moving along y)."""

    settle = 10   # > vision max_coast: old opponent tracks expire before t = 0
    limit = 8.0

    def __init__(self, start, goal, obstacles, speeds=None):
        super().__init__()
        self.start, self.goal = start, goal
        self.obstacles = obstacles          # list of (x, y)
        self.speeds = speeds                # None (static) or signed speeds along +y
        self.sign = None if speeds is None else [1.0] * len(speeds)
        self.t_point = None
        self.min_dist = math.inf
        self.in_contact = [False] * len(obstacles)
        self.collisions = 0
        self.contacts = []                  # per collision: (our robot at a side wall?, we closed faster?)
        self.obs_traj = []
        self.prev = None                    # (our xy, their xy) of the previous frame

    def place(self, g, f, k):
        keep = {("blue", i) for i in range(len(self.obstacles))}
        if k == 0:
            g.park_all(keep)
            g.park_ball()
        g.world.place_robot("yellow", 0, *self.start)
        for i, (x, y) in enumerate(self.obstacles):
            g.world.place_robot("blue", i, x, y, 0.5 * math.pi)
        g.bench.target(f.ns, [self.start])

    def _drive(self, g, f):
        if self.speeds is None:
            return
        for i, v in enumerate(self.speeds):
            y = f.theirs[i][1]
            if y > Y_IN and v * self.sign[i] > 0:
                self.sign[i] = -self.sign[i]
            elif y < -Y_IN and v * self.sign[i] < 0:
                self.sign[i] = -self.sign[i]
            w = v * self.sign[i]
            g.world.set_wheels("blue", i, w, w)

    def begin(self, g, f):
        g.bench.target(f.ns, [self.goal])

    def _contact(self, me, them, i):
        """(our robot within AT_WALL of a side wall?, did our robot close the gap faster than the other?)"""
        at_wall = abs(me[1]) > HALF_WIDTH - ROBOT_RADIUS - AT_WALL
        if self.prev is None:
            return at_wall, None
        u = np.array([them[0] - me[0], them[1] - me[1]])
        u /= max(np.linalg.norm(u), 1e-9)
        ours = float(np.dot(np.array(me[:2]) - self.prev[0], u))
        theirs = float(np.dot(np.array(them[:2]) - self.prev[1][i], -u))
        return at_wall, ours > theirs

    def step(self, g, f, t):
        g.bench.target(f.ns, [self.goal])
        self._drive(g, f)
        me = f.ours[0]
        n = len(self.obstacles)
        dist = np.hypot(f.theirs[:n, 0] - me[0], f.theirs[:n, 1] - me[1])
        self.obs_traj.append(f.theirs[:n, :2].copy())
        if n:
            self.min_dist = min(self.min_dist, float(dist.min()))
        for i in range(n):
            c = dist[i] < COLLIDE
            if c and not self.in_contact[i]:
                self.collisions += 1
                self.contacts.append(self._contact(me, f.theirs[i], i))
            self.in_contact[i] = c
        self.prev = (np.array(me[:2], dtype=float), f.theirs[:n, :2].copy())
        if math.hypot(me[0] - self.goal[0], me[1] - self.goal[1]) <= POS_TOL:
            self.t_point = t
            return True
        return False


def crossings(n, seed, moving):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        start = (-1.15, float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.5, 0.5)))
        goal = (1.15, float(rng.uniform(-0.4, 0.4)), 0.0)
        obs = []
        tries = 0
        while len(obs) < 5 and tries < 1000:
            tries += 1
            # most obstacles near the straight line, so that crossing needs avoiding
            x = float(rng.uniform(-0.75, 0.75))
            yl = start[1] + (goal[1] - start[1]) * (x - start[0]) / (goal[0] - start[0])
            y = float(np.clip(yl + rng.normal(0.0, 0.2), -0.55, 0.55))
            ok = all(math.hypot(x - a, y - b) >= 0.26 for a, b in obs)
            if moving:
                ok = ok and all(abs(x - a) >= 0.15 for a, _ in obs)
            if ok:
                obs.append((x, y))
        if len(obs) < 5:
            continue
        speeds = [float(rng.uniform(0.2, 0.5) * rng.choice([-1, 1])) for _ in obs] if moving else None
        out.append((start, goal, obs, speeds))
    return out


class BallTrial(Trial):
    """Reach a rolling ball facing theta*; mode 'intercept' (f(t) from /ball/prediction) or 'chase'."""

    settle = 12   # the ball rolls 0.4 s before t = 0: the filter has locked on
    limit = 4.0

    def __init__(self, robot, ball0, theta_star, mode, weights, horizon=3.0):
        super().__init__()
        self.robot, self.ball0, self.theta, self.mode = robot, ball0, theta_star, mode
        self.weights, self.horizon = weights, horizon
        self.t_star0 = None
        self.target0 = None
        self.contact = None     # (t, how, heading error)
        self.after = 0          # frames seen since the contact
        self.push_error = None  # rad: the ball's direction AFTER_CONTACT frames after the contact, less theta*
        self.prev_ball = None
        self.ball_traj = []
        self.min_dist = math.inf
        self.t_star_log = []

    def place(self, g, f, k):
        if k == 0:
            g.park_all()
            g.world.place_ball(*self.ball0)
        g.world.place_robot("yellow", 0, *self.robot)
        g.bench.target(f.ns, [self.robot])

    def on_frame(self, f: Frame):
        if self.contact is not None and not self.done and self.graph.sim.ref.phase != referee.RUNNING:
            self.done = True   # the touched ball went out before its direction was read: the touch counts
            return
        super().on_frame(f)

    def _publish_prediction(self, msg):
        g = self.graph
        ns = convert.ns_from_stamp(msg.header.stamp)
        poses = [(p.pose.position.x, p.pose.position.y, self.theta) for p in msg.poses]
        stamps = [convert.ns_from_stamp(p.header.stamp) for p in msg.poses]
        if len(poses) == 1:   # one pose would read as a stationary target
            poses.append(poses[0])
            stamps.append(stamps[0] + NS // 30)
        g.bench.target(ns, poses, stamps)

    def _publish_chase(self, msg):
        p = msg.pose.pose.position
        self.graph.bench.target(convert.ns_from_stamp(msg.header.stamp), [(p.x, p.y, self.theta)])

    def begin(self, g, f):
        b = g.bench
        if self.mode == "intercept":
            pred = b.prediction
            if pred is not None and len(pred.poses) > 1:
                self._publish_prediction(pred)
                pts = [(p.pose.position.x, p.pose.position.y, self.theta) for p in pred.poses]
                traj = convert.target_from_path(
                    convert.path_from_poses(0, pts,
                                            [convert.ns_from_stamp(p.header.stamp) for p in pred.poses]),
                    f.ns, FRAME, self.horizon)
                res = M.intercept(tuple(f.ours[0]), traj, self.weights, FRAME, self.horizon)
                self.t_star0 = res.t_star
                self.target0 = res.target
            b.on_prediction_hook = self._publish_prediction
        else:
            if b.ball_state is not None:
                self._publish_chase(b.ball_state)
            b.on_ball_state_hook = self._publish_chase
        self.prev_ball = (f.t, f.ball.copy())

    def step(self, g, f, t):
        me, ball = f.ours[0], f.ball
        if self.contact is not None:   # where the ball goes: along the centres' line, not the heading
            self.after += 1
            # a ball pushed at a goal mouth is read at once: a goal would pause the referee and void the
            # trials after this one
            if self.after < AFTER_CONTACT and not near_goal_mouth(ball[0], ball[1], 0.2):
                return False
            if math.hypot(ball[2], ball[3]) > 0.05:
                self.push_error = abs(wrap_angle(math.atan2(ball[3], ball[2]) - self.theta))
            return True
        self.ball_traj.append((t, *ball[:2]))
        dist = math.hypot(me[0] - ball[0], me[1] - ball[1])
        self.min_dist = min(self.min_dist, dist)
        how = None
        if dist <= TOUCH:
            how = "distance"
        else:
            # A touch between frames: the ball's velocity jumped, the robot was close and no wall was.
            t_prev, b_prev = self.prev_ball
            dt = f.t - t_prev
            v_prev = math.hypot(b_prev[2], b_prev[3])
            k = max(0.0, 1.0 - 0.4 * dt / v_prev) if v_prev > 1e-6 else 0.0
            dv = math.hypot(ball[2] - k * b_prev[2], ball[3] - k * b_prev[3])
            near_wall = abs(ball[0]) > HALF_LENGTH - 0.045 or abs(ball[1]) > HALF_WIDTH - 0.045 \
                or abs(b_prev[0]) > HALF_LENGTH - 0.045 or abs(b_prev[1]) > HALF_WIDTH - 0.045
            if dv > 0.08 and dist <= TOUCH + 0.05 and not near_wall:
                how = "impulse"
        self.prev_ball = (f.t, ball.copy())
        if how is not None:
            self.contact = (t, how, abs(wrap_angle(me[2] - self.theta)))
            # a touch just before the limit still gets its ball direction read
            self.limit = max(self.limit, t + (AFTER_CONTACT + 1) * FRAME)
        return False

    @property
    def success(self):
        return self.contact is not None and self.contact[2] <= FACE_TOL


def near_goal_mouth(x, y, depth):
    """Where (x, y) (scalars or arrays) is within `depth` m of a goal line, in front of its mouth
    with 8 cm to spare beside each post: where a ball may go in."""
    return (np.abs(x) > HALF_LENGTH - depth) & (np.abs(y) < GOAL_WIDTH / 2 + 0.08)


def ball_trials(n, seed, settle_s=12 * FRAME, limit=4.0):
    """Random (robot pose, ball placement (x, y, vx, vy) settle_s before t = 0)."""
    rng = np.random.default_rng(seed)
    out = []
    a = BALL_DECEL
    while len(out) < n:
        ps = np.array([rng.uniform(-1.0, 1.0), rng.uniform(-0.5, 0.5)])
        s = rng.uniform(0.3, 1.5)
        h = rng.uniform(-math.pi, math.pi)
        u = np.array([math.cos(h), math.sin(h)])
        v0 = s + a * settle_s
        p0 = ps - u * (v0 * settle_s - 0.5 * a * settle_s ** 2)
        if abs(p0[0]) > X_IN or abs(p0[1]) > Y_IN:
            continue
        # no goal within the trial (the ball's own path, with wall bounces)
        path = predict_trajectory(*p0, *(u * v0), horizon=settle_s + limit + 1.0)
        if np.any(near_goal_mouth(path[:, 0], path[:, 1], 0.10)):
            continue
        r = random_pose(rng)
        dd = math.hypot(r[0] - ps[0], r[1] - ps[1])
        # robot away from the ball's settle segment, 0.3-1.3 m from the ball at t = 0
        seg = ps - p0
        w = np.clip(np.dot(np.array(r[:2]) - p0, seg) / max(np.dot(seg, seg), 1e-9), 0, 1)
        if not 0.3 <= dd <= 1.3 or np.linalg.norm(np.array(r[:2]) - (p0 + w * seg)) < 0.2:
            continue
        out.append((r, (float(p0[0]), float(p0[1]), float(u[0] * v0), float(u[1] * v0)), float(s)))
    return out


# ------------------------------------------------------------------ helpers

def pct(k, n):
    return f"{100.0 * k / n:.1f} %" if n else "-"


def med(xs, fmt="{:.2f}"):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return fmt.format(statistics.median(xs)) if xs else "-"


def rel_err(t_hat, t):
    return abs(t_hat - t) / t


class Progress:
    def __init__(self, name, n):
        self.name, self.n, self.t0, self.last = name, n, time.perf_counter(), 0.0

    def __call__(self, i, extra=""):
        now = time.perf_counter()
        if i == self.n or now - self.last > 20.0 or i == 1:
            self.last = now
            el = now - self.t0
            eta = el / i * (self.n - i) if i else 0.0
            progress(f"{self.name}: {i}/{self.n} trials, {el:.0f} s wall, eta {eta:.0f} s {extra}")


def run_trials(graph, trials, name):
    prog = Progress(name, len(trials))
    for i, tr in enumerate(trials, 1):
        graph.run(tr)
        prog(i)
    return trials


def stats_line(name, s):
    return [name, s["lockstep_timeouts"], s["deadline_flushes"], s["late_bench_frames"], s["frames"],
            f"{s['sim_s']:.0f}", f"{s['wall_s']:.0f}", f"{s['sim_s'] / max(s['wall_s'], 1e-9):.2f}"]


GRAPH_STATS = []


EXTRA_CTRL: dict = {}   # --ctrl: MotionControllerNode parameters for every configuration (theirs win)
EXTRA_SIM: dict = {}    # --sim: SimNode parameters for every graph


def with_graph(name, fn, **graph_kw):
    if graph_kw.get("controller", "cmu") == "cmu" and EXTRA_CTRL:
        graph_kw["ctrl"] = {**EXTRA_CTRL, **(graph_kw.get("ctrl") or {})}
    progress(f"{name}: starting graph {graph_kw}")
    g = Graph(**graph_kw)
    try:
        out = fn(g)
    finally:
        s = g.close()
        GRAPH_STATS.append((name, s))
        progress(f"{name}: done, lockstep timeouts {s['lockstep_timeouts']}, "
                 f"{s['sim_s']:.0f} sim s in {s['wall_s']:.0f} wall s")
    return out


# ------------------------------------------------------------------ scenario a

POSE_CONFIGS = [("paper rule alone (final_align=False)", dict(controller="cmu", ctrl={"final_align": False})),
                ("paper rule + final alignment (default)", dict(controller="cmu", ctrl={"final_align": True})),
                ("baseline: pure pursuit, then turn in place", dict(controller="pursuit"))]
POSE_LIMIT = 5.0


def scenario_pose(n, seed, weights, weights_file):
    pairs = pose_pairs(n, seed)
    results = {}
    for name, kw in POSE_CONFIGS:
        trials = [PoseTrial(s, t, weights, POSE_LIMIT) for s, t in pairs]
        results[name] = with_graph(f"a/{name}", lambda g: run_trials(g, trials, f"a/{name}"),
                                   seed=seed, weights_file=weights_file, **kw)
    return results


def report_pose(results, k=None, img=None):
    res = {name: trials[:k] for name, trials in results.items()}
    n = len(next(iter(res.values())))
    rows = []
    for name, trials in res.items():
        ok = [tr for tr in trials if tr.void is None]
        succ = [tr for tr in ok if tr.t_pose is not None]
        pt = [tr for tr in ok if tr.t_point is not None]
        rows.append([name, len(ok), pct(len(succ), len(ok)), pct(len(pt), len(ok)),
                     med([tr.t_pose for tr in succ]), med([tr.t_point for tr in pt]),
                     med([rel_err(tr.t_hat, tr.t_pose) for tr in succ], "{:.1%}"),
                     med([rel_err(tr.t_hat, tr.t_point) for tr in pt], "{:.1%}"),
                     sum(tr.void is not None for tr in trials)])
    base = res["baseline: pure pursuit, then turn in place"]
    ours = res["paper rule + final alignment (default)"]
    ratios = [a.t_pose / b.t_pose for a, b in zip(ours, base) if a.t_pose and b.t_pose]
    print(f"\n### a. Go to pose: {n} random start/target pairs, success = within {POS_TOL * 100:.0f} cm and "
          f"{math.degrees(ANG_TOL):.0f} deg within {POSE_LIMIT:g} s (sim), from truth\n")
    print(table(["controller", "trials", "success (pose)", "reached point (2 cm)", "median T pose s",
                 "median T point s", "median |T_hat-T|/T (pose)", "median |T_hat-T|/T (point)", "void"], rows))
    if ratios:
        print(f"\nT(pose), default controller / baseline, same trials where both succeed: median "
              f"{statistics.median(ratios):.2f} (n = {len(ratios)}); T_hat from the weights file at the true "
              "start pose, T measured from truth")
    if img is None:
        return
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for name, trials in res.items():
        ts = sorted(tr.t_pose for tr in trials if tr.t_pose is not None)
        axs[0].step([0.0] + ts, np.arange(0, len(ts) + 1) / len(trials), where="post", label=name)
    axs[0].set_xlabel("time to reach the pose (2 cm, 10 deg), s")
    axs[0].set_ylabel("fraction of trials")
    axs[0].set_xlim(0, POSE_LIMIT)
    axs[0].legend(fontsize=7)
    tr = [t for t in ours if t.t_point is not None]
    axs[1].scatter([t.t_point for t in tr], [t.t_hat for t in tr], s=6, label="time to the point (2 cm)")
    tp = [t for t in ours if t.t_pose is not None]
    axs[1].scatter([t.t_pose for t in tp], [t.t_hat for t in tp], s=6, label="time to the pose (2 cm, 10 deg)")
    mx = max([t.t_pose for t in tp] + [t.t_point for t in tr] + [1.0])
    axs[1].plot([0, mx], [0, mx], "k--", lw=0.8)
    axs[1].set_xlabel("measured T, s")
    axs[1].set_ylabel("T_hat at the start, s")
    axs[1].set_title("paper rule + final alignment", fontsize=9)
    axs[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(img, dpi=110)
    plt.close(fig)
    progress(f"wrote {img}")


# ------------------------------------------------------------------ scenario b

def scenario_obstacles(n, seed, weights_file, sets=("static", "moving"), baselines=True):
    """Scenario b for the obstacle sets named in `sets` ("static", "moving"), each with its empty field
    and the straight-line baseline unless not `baselines` (then only the avoiding rows)."""
    res = {}
    for kind, offset in (("static", 1), ("moving", 2)):
        if kind in sets:
            cases = crossings(n, seed + offset, moving=kind == "moving")   # a static case's speeds are None
            res[f"{kind}, avoiding"] = [CrossTrial(*c) for c in cases]
            if baselines:
                res[f"empty ({kind} set)"] = [CrossTrial(s, g, []) for s, g, _, _ in cases]
                res[f"{kind}, straight line (baseline)"] = [CrossTrial(*c) for c in cases]

    def run_set(g, keys):
        for key in keys:
            if key in res:
                run_trials(g, res[key], f"b/{key}")

    with_graph("b/avoiding", lambda g: run_set(g, ["empty (static set)", "empty (moving set)", "static, avoiding",
                                                   "moving, avoiding"]), seed=seed, weights_file=weights_file)
    if baselines:
        with_graph("b/straight", lambda g: run_set(g, ["static, straight line (baseline)",
                                                       "moving, straight line (baseline)"]),
                   seed=seed, weights_file=weights_file, ctrl={"obstacle_clearance": 0.0})
    return res


def report_obstacles(res, k=None):
    res = {key: trials[:k] for key, trials in res.items()}
    n = max(len(trials) for trials in res.values())
    rows = []
    for key, empty in [("static, avoiding", "empty (static set)"), ("static, straight line (baseline)", "empty (static set)"),
                       ("moving, avoiding", "empty (moving set)"), ("moving, straight line (baseline)", "empty (moving set)")]:
        if key not in res:
            continue
        trials = res[key]
        ok = [tr for tr in trials if tr.void is None]
        hits = sum(tr.collisions for tr in ok)
        hit_trials = sum(tr.collisions > 0 for tr in ok)
        reached = [tr for tr in ok if tr.t_point is not None]
        over = [tr.t_point / e.t_point for tr, e in zip(trials, res.get(empty, []))
                if tr.void is None and tr.t_point and e.t_point]
        gaps = [max(tr.min_dist - 2 * ROBOT_RADIUS, 0.0) for tr in ok if math.isfinite(tr.min_dist)]
        rows.append([key, len(ok), f"{100.0 * hits / max(len(ok), 1):.1f}", pct(hit_trials, len(ok)),
                     f"{100 * min(gaps):.1f}" if gaps else "-", f"{100 * statistics.median(gaps):.1f}" if gaps else "-",
                     pct(len(reached), len(ok)), med([tr.t_point for tr in reached]),
                     med([o - 1.0 for o in over], "{:+.1%}"),
                     sum(tr.void is not None for tr in trials),
                     sum(c[0] for tr in ok for c in tr.contacts), sum(c[1] is True for tr in ok for c in tr.contacts)])
    empties = res.get("empty (static set)", []) + res.get("empty (moving set)", [])
    e_ok = [tr.t_point for tr in empties if tr.t_point]
    print(f"\n### b. Obstacles: {n} crossings per row (x -1.15 -> +1.15 m, the target within 2 cm, 8 s limit) "
          f"through 5 blue robots, static or driving along y at 0.2-0.5 m/s; collision = centre distance < "
          f"{COLLIDE * 100:.1f} cm (truth), counted per contact event\n")
    print(table(["configuration", "crossings", "collisions / 100 crossings", "crossings with a collision",
                 "min clearance cm (surface gap, worst)", "median min clearance cm", "reached (8 s)",
                 "median T s", "median time overhead vs empty field", "void",
                 f"collisions at a side wall (ours within {100 * AT_WALL:.0f} cm)",
                 "collisions our robot closed faster"], rows))
    if empties:
        print(f"\nempty field (same starts and targets): {len(e_ok)}/{len(empties)} reached, median T {med(e_ok)} s")


# ------------------------------------------------------------------ scenario c

BALL_MODES = [("intercept", "moving target f(t), t* (paper 3.3)"),
              ("chase", "baseline: chase the current ball position")]


def scenario_ball(n, seed, weights, weights_file):
    specs = ball_trials(n, seed + 3)
    res = {}
    for mode, label in BALL_MODES:
        trials = [BallTrial(r, b, 0.0, mode, weights) for r, b, _ in specs]
        res[label] = with_graph(f"c/{mode}", lambda g: run_trials(g, trials, f"c/{mode}"),
                                ball_filter=True, seed=seed, weights_file=weights_file)
    return res


def report_ball(res, k=None, img=None):
    res = {key: trials[:k] for key, trials in res.items()}
    n = len(next(iter(res.values())))
    rows = []
    for label, trials in res.items():
        ok = [tr for tr in trials if tr.void is None]
        touched = [tr for tr in ok if tr.contact]
        succ = [tr for tr in ok if tr.success]
        dts = [abs(tr.t_star0 - tr.contact[0]) for tr in touched if tr.t_star0 is not None]
        pushes = [tr.push_error for tr in touched if tr.push_error is not None]
        rows.append([label, len(ok), pct(len(succ), len(ok)), pct(len(touched), len(ok)),
                     med([tr.contact[0] for tr in succ]),
                     med([math.degrees(tr.contact[2]) for tr in touched], "{:.1f}"),
                     pct(sum(e <= FACE_TOL for e in pushes), len(ok)),
                     med([math.degrees(e) for e in pushes], "{:.1f}"),
                     med(dts, "{:.3f}") if dts else "-",
                     f"{np.percentile(dts, 90):.3f}" if dts else "-",
                     sum(tr.contact is not None and tr.contact[1] == "impulse" for tr in touched),
                     sum(tr.void is not None for tr in trials)])
    inter = res[BALL_MODES[0][1]]
    found = [tr for tr in inter if tr.t_star0 is not None]
    succ_dt = [abs(tr.t_star0 - tr.contact[0]) for tr in inter if tr.success and tr.t_star0 is not None]
    print(f"\n### c. Moving ball: {n} trials, ball rolling at 0.3-1.5 m/s at t = 0 from random places, theta* = 0 "
          f"(face +x); success = a touch (centre distance <= {TOUCH * 100:.2f} cm, or a ball velocity jump beside "
          f"the robot) facing within 20 deg of theta*, within 4 s\n")
    print(table(["controller", "trials", "success", "touched at all", "median contact time s (successes)",
                 "median heading error at touch deg", "ball leaves within 20 deg of theta*",
                 "median ball direction error deg", "median |t*(0) - t_contact| s", "p90 |t*(0) - t_contact| s",
                 "touches seen only as an impulse", "void"], rows))
    print(f"\nt* found at t = 0 in {len(found)} of {len(inter)} intercept trials; successes only: median "
          f"|t*(0) - t_contact| {med(succ_dt, '{:.3f}')} s (t*(0): motion.intercept on /ball/prediction at t = 0 "
          f"with the weights file). Ball direction: of its velocity {AFTER_CONTACT} frames after the contact, "
          "against theta* (a round robot sends the ball along the line of the centres, whatever its heading; "
          "'leaves within' counts a trial with no touch, or a ball then at rest, as a miss)")
    report_ball_bands(res)
    if img is None:
        return
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 4))
    pts = [(tr.t_star0, tr.contact[0], tr.success) for tr in inter if tr.contact and tr.t_star0 is not None]
    for flag, c, lab in ((True, "tab:green", "success"), (False, "tab:red", "touch, wrong heading")):
        q = [(a, b) for a, b, s_ in pts if s_ == flag]
        if q:
            ax.scatter(*zip(*q), s=8, c=c, label=lab)
    ax.plot([0, 4], [0, 4], "k--", lw=0.8)
    ax.set_xlabel("t* at t = 0, s")
    ax.set_ylabel("measured contact time, s")
    ax.set_title("moving ball: predicted t* vs contact", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(img, dpi=110)
    plt.close(fig)
    progress(f"wrote {img}")


def ball_roll(tr):
    """(direction of roll against theta*, rad in [0, pi]; speed at t = 0, m/s) of a BallTrial."""
    vx, vy = tr.ball0[2], tr.ball0[3]
    return abs(wrap_angle(math.atan2(vy, vx) - tr.theta)), math.hypot(vx, vy) - BALL_DECEL * tr.settle * FRAME


def pinned(tr):
    """Whether the trial's ball, left alone, ends (at the trial's limit) with less than a robot's
    diameter between it and the wall behind theta*: no robot fits behind it there."""
    path = predict_trajectory(*tr.ball0, horizon=tr.settle * FRAME + BallTrial.limit)
    return M.room_behind(path[-1], tr.theta, (HALF_LENGTH, HALF_WIDTH)) < 2.0 * ROBOT_RADIUS + BALL_RADIUS


BALL_BANDS = [("rolling along theta* (within 60 deg)", lambda tr: ball_roll(tr)[0] < math.radians(60)),
              ("rolling across theta* (60-120 deg)",
               lambda tr: math.radians(60) <= ball_roll(tr)[0] <= math.radians(120)),
              ("rolling against theta* (over 120 deg)", lambda tr: ball_roll(tr)[0] > math.radians(120)),
              ("0.3-0.7 m/s", lambda tr: ball_roll(tr)[1] < 0.7),
              ("0.7-1.1 m/s", lambda tr: 0.7 <= ball_roll(tr)[1] < 1.1),
              ("1.1-1.5 m/s", lambda tr: ball_roll(tr)[1] >= 1.1),
              ("ends against the wall behind theta* (no room behind it)", pinned),
              ("all others", lambda tr: not pinned(tr))]


def report_ball_bands(res):
    """Success by the ball's direction of roll against theta*, by its speed, and by where it ends,
    for every controller."""
    rows = []
    for name, inside in BALL_BANDS:
        row = [name]
        for trials in res.values():
            band = [tr for tr in trials if tr.void is None and inside(tr)]
            row += [len(band), pct(sum(tr.success for tr in band), len(band)),
                    pct(sum(tr.contact is not None for tr in band), len(band))]
        rows.append(row)
    cols = ["ball at t = 0"]
    for label in res:
        short = label.split(":")[0].split(",")[0]
        cols += [f"{short}: trials", f"{short}: success", f"{short}: touched"]
    print("\nBy the ball's roll and where it ends (the same trials; the ball's own path, "
          "ball_filter.predict_trajectory, at the trial's limit):\n")
    print(table(cols, rows))


# ------------------------------------------------------------------ scenario d

def scenario_cpu():
    import motion_cpu as C
    p = M.ControlParams()
    cases = [("control_step stationary, 9 obstacles", lambda: M.control_step(C.POSE, C.STATIONARY, C.OBSTACLES, p), 50),
             ("control_step rolling ball (array), 9 obstacles",
              lambda: M.control_step(C.POSE, C.ARR_TOWARDS, C.OBSTACLES, p), 50),
             ("intercept array, t* found", lambda: M.intercept(C.POSE, C.ARR_TOWARDS), 500),
             ("intercept array, no t* (full 3 s)", lambda: M.intercept(C.POSE, C.ARR_AWAY), 500),
             ("intercept callable, no t* (full 3 s)", lambda: M.intercept(C.POSE, C.BALL_AWAY), 500),
             ("baseline: naive loop, array, no t*", lambda: C.naive_intercept(C.POSE, C.ARR_AWAY), None)]
    rows = []
    for i, (name, fn, target) in enumerate(cases, 1):
        progress(f"d/cpu [{i}/{len(cases)}] {name}")
        us = C.per_call_us(fn)
        rows.append([name, f"{us:.1f}", target or "", "" if target is None else ("yes" if us <= target else "NO")])
    print("\n### d. CPU (bench/motion_cpu.py cases, median us per call)\n")
    print(table(["call", "us/call", "target us", "ok"], rows))


# ------------------------------------------------------------------ main

def print_graph_stats():
    print("\n### Graphs (every run must show 0 lockstep timeouts)\n")
    print(table(["graph", "lockstep timeouts", "bridge deadline flushes", "late bench frames", "frames",
                 "sim s", "wall s", "sim s / wall s"], [stats_line(n, s) for n, s in GRAPH_STATS]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=200, help="trials per scenario and configuration")
    ap.add_argument("--only", default="a,b,c,d", help="scenarios to run, e.g. a,c")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--b-sets", default="static,moving", help="scenario b's obstacle sets: static, moving or both")
    ap.add_argument("--b-no-baselines", action="store_true",
                    help="scenario b: only the avoiding rows (no empty field, no straight line)")
    ap.add_argument("--weights", default=str(WEIGHTS_FILE), help="T_hat weights file (default config/...)")
    ap.add_argument("--also-first", type=int, default=0,
                    help="also print the tables for the first K trials (the trials are a seeded prefix-stable "
                         "sequence: equal to a --n K run, for comparing with a smaller run)")
    ap.add_argument("--ctrl", default="", help="extra MotionControllerNode parameters for every configuration, "
                    "e.g. c=0.25,obstacle_clearance=0.22 (the baseline's obstacle_clearance 0 still wins)")
    ap.add_argument("--sim", default="", help="extra SimNode parameters for every graph, e.g. radio_drop=0.03")
    args = ap.parse_args()
    for item in filter(None, args.ctrl.split(",")):
        k, _, v = item.partition("=")
        EXTRA_CTRL[k] = parse_value(v)
    for item in filter(None, args.sim.split(",")):
        k, _, v = item.partition("=")
        EXTRA_SIM[k] = parse_value(v)
    only = set(args.only.split(","))
    weights = load_weights(args.weights)
    t0 = time.perf_counter()
    print(f"bench/motion.py --n {args.n} --only {args.only} --seed {args.seed}"
          f"{' --ctrl ' + str(EXTRA_CTRL) if EXTRA_CTRL else ''}"
          f"{' --sim ' + str(EXTRA_SIM) if EXTRA_SIM else ''}"
          f"; weights {args.weights}: "
          f"w_d={weights.w_d:g} w_alpha={weights.w_alpha:g} w_gamma={weights.w_gamma:g}")
    if "a" in only:
        res = scenario_pose(args.n, args.seed, weights, args.weights)
        report_pose(res, img=IMG / f"bench_motion_pose.png")
        if args.also_first:
            print(f"\n(first {args.also_first} trials of the same run)")
            report_pose(res, args.also_first)
    if "b" in only:
        res = scenario_obstacles(args.n, args.seed, args.weights, args.b_sets.split(","), not args.b_no_baselines)
        report_obstacles(res)
        if args.also_first:
            print(f"\n(first {args.also_first} crossings of the same run)")
            report_obstacles(res, args.also_first)
    if "c" in only:
        res = scenario_ball(args.n, args.seed, weights, args.weights)
        report_ball(res, img=IMG / f"bench_motion_ball.png")
        if args.also_first:
            print(f"\n(first {args.also_first} trials of the same run)")
            report_ball(res, args.also_first)
    if "d" in only:
        scenario_cpu()
    if GRAPH_STATS:
        print_graph_stats()
    print(f"\ntotal wall time {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
