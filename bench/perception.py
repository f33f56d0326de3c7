"""Benchmark of perception against the simulator's truth: vision tracker + ball filter.

    python bench/perception.py [--seconds 60] [--seed 1] [--camera 480x270] [--no-plot]

One process, one SingleThreadedExecutor, a private rclpy Context: the real
SimNode (lockstep clock, opponent 'mix'), the real VisionTrackerNode and
BallFilterNode, and a driver node that answers every camera frame with a
radio packet (once vision and the ball filter have processed that frame, so
lockstep never outruns perception) driving our five robots on seeded smooth
wheel-speed patterns, now and then towards the ball or a team-mate, and that
kicks the ball every ~3 s (a new velocity at the ball's current position).

Recorded per camera frame and matched by header stamp: /sim/truth/{yellow,
blue,ball} (truth: only this benchmark reads it), /vision/{yellow,blue,ball},
/ball/state, /ball/prediction.

Baseline, in the same run and on the same frames: raw per-frame detections
(`cmsoccer_control.vision.detect` on the same image, no tracker: an unseen
robot is unseen), finite-difference ball velocity over the raw /vision/ball
(`finite_difference_velocity`) and a constant-velocity straight-line
prediction (no friction, no walls). Writes docs/img/bench_perception.png.
"""
from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from common import progress, pyplot, table, IMG  # noqa: I001

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import UInt8MultiArray

from cmsoccer_control.ball_filter import finite_difference_velocity
from cmsoccer_control.ball_filter_node import BallFilterNode
from cmsoccer_control.vision import VisionParams, detect
from cmsoccer_control.vision_tracker_node import VisionTrackerNode
from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_msgs_py.field import (BALL_RADIUS, FIELD_LENGTH, FIELD_WIDTH, GOAL_DEPTH, GOAL_WIDTH,
                                    HALF_LENGTH, HALF_WIDTH, ROBOT_HEIGHT, ROBOT_RADIUS,
                                    ROBOTS_PER_TEAM)
from cmsoccer_sim import opponents, referee
from cmsoccer_sim.sim_node import SimNode

NS = convert.NS
FRAME_NS = NS // 30
HORIZONS = (0.5, 1.0)           # s, prediction check points
SWAP_MARGIN = 0.03              # m: nearer another robot's truth than its own by more than this
OCCLUSION_MARGIN = 0.0          # m on the floor: occluded = the two silhouettes overlap at all
FREE_WINDOW = 0.3               # s: "free rolling" = no kick, robot contact or referee stop for this long
# The scripted chasers pin a ball in their own corner (they cannot get behind it), where
# the robot's silhouette hides it completely; the referee frees a still ball after this
# (the sim's default, 10 s, left the ball hidden in a corner for half of a 60 s run).
STUCK_TIME = 2.0
SETTLE = 0.3                    # s after a referee teleport left out of every per-frame figure
CONTACT_DIST = ROBOT_RADIUS + BALL_RADIUS + 0.02   # m: ball centre this near a robot centre = contact
# Deep queues for the recorder: it must never drop a frame's message.
REC_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)


# ------------------------------------------------------------------------------------------------
# Driving patterns for our robots (a test harness: it may read the sim's world directly)
# ------------------------------------------------------------------------------------------------
class Patterns:
    """Seeded smooth wheel speeds: forward speed and turn rate as sums of two
    sines per robot. Every 1.5-5 s a robot may switch for a while to driving
    past the ball (aimed at a point up to 9 cm beside it, so it glances it,
    pushes it or passes close: occlusions) or at a team-mate (touches); near a
    wall and heading out, it turns back towards the centre."""

    def __init__(self, rng: np.random.Generator, wheel_base: float, v_max: float = 0.95):
        self.rng, self.b, self.v_max = rng, wheel_base, v_max
        n = ROBOTS_PER_TEAM
        self.va = rng.uniform([0.25, 0.10], [0.55, 0.30], (n, 2))
        self.vf = rng.uniform(0.05, 0.35, (n, 2))
        self.vp = rng.uniform(0, 2 * math.pi, (n, 2))
        self.wa = rng.uniform([1.0, 0.5], [4.0, 2.5], (n, 2))
        self.wf = rng.uniform(0.05, 0.5, (n, 2))
        self.wp = rng.uniform(0, 2 * math.pi, (n, 2))
        self.mode = ["pattern"] * n
        self.mate = [0] * n
        self.side = np.zeros(n)
        self.until = rng.uniform(1.0, 4.0, n)
        self.mode_counts = {"pattern": 0, "ball": 0, "mate": 0, "wall": 0}

    def commands(self, t: float, poses, ball_xy) -> dict[int, tuple[float, float]]:
        out = {}
        for i in range(ROBOTS_PER_TEAM):
            if t >= self.until[i]:
                r = self.rng.random()
                self.mode[i] = "pattern" if r < 0.65 else ("ball" if r < 0.85 else "mate")
                self.mate[i] = int(self.rng.choice([j for j in range(ROBOTS_PER_TEAM) if j != i]))
                self.side[i] = self.rng.uniform(-0.09, 0.09)
                self.until[i] = t + (self.rng.uniform(1.5, 3.0) if self.mode[i] != "pattern"
                                     else self.rng.uniform(2.0, 5.0))
            x, y, phi = poses[i]
            mode = self.mode[i]
            near_wall = abs(x) > HALF_LENGTH - 0.14 or abs(y) > HALF_WIDTH - 0.14
            outward = x * math.cos(phi) / HALF_LENGTH + y * math.sin(phi) / HALF_WIDTH > 0.0
            if near_wall and outward:
                mode = "wall"
                vl, vr = opponents.go_to(poses[i], (0.0, 0.0), 0.6, self.b)
            elif mode == "ball":
                # Aim beside the ball (across the line of approach): a glance, a push or a near pass.
                dx, dy = ball_xy[0] - x, ball_xy[1] - y
                d = max(math.hypot(dx, dy), 1e-6)
                aim = (ball_xy[0] - dy / d * self.side[i], ball_xy[1] + dx / d * self.side[i])
                if d < 0.15:  # close: keep going straight through, do not circle the ball
                    aim = (x + 0.3 * math.cos(phi), y + 0.3 * math.sin(phi))
                vl, vr = opponents.go_to(poses[i], aim, 0.8, self.b, stop_radius=0.0)
            elif mode == "mate":
                vl, vr = opponents.go_to(poses[i], poses[self.mate[i]][:2], 0.7, self.b, stop_radius=0.0)
            else:
                v = sum(self.va[i, k] * math.sin(2 * math.pi * self.vf[i, k] * t + self.vp[i, k]) for k in (0, 1))
                w = sum(self.wa[i, k] * math.sin(2 * math.pi * self.wf[i, k] * t + self.wp[i, k]) for k in (0, 1))
                vl, vr = v - w * self.b / 2, v + w * self.b / 2
            self.mode_counts[mode] += 1
            scale = max(1.0, abs(vl) / self.v_max, abs(vr) / self.v_max)
            out[i] = (vl / scale, vr / scale)
        return out


# ------------------------------------------------------------------------------------------------
# The driver and recorder node
# ------------------------------------------------------------------------------------------------
class Driver(Node):
    """Records every topic of interest by stamp; answers frames when told; baseline detections."""

    def __init__(self, ctx):
        super().__init__("bench_perception", context=ctx)
        self.seq = 0
        self.truth = {"yellow": {}, "blue": {}}
        self.truth_ball, self.vis_ball, self.state, self.pred = {}, {}, {}, {}
        self.vis = {"yellow": {}, "blue": {}}
        self.raw, self.raw_nofit = {}, {}
        self.raw_ms = []
        self.camera = None
        self.last_image_ns = -1
        self.pub = self.create_publisher(UInt8MultiArray, topics.RADIO_TX.name, topics.RADIO_TX.qos)
        sub = lambda topic, cb, qos=REC_QOS: self.create_subscription(topic.type, topic.name, cb, qos)
        for team in ("yellow", "blue"):
            sub(topics.truth_team(team), lambda m, t=team: self._put(self.truth[t], m, _poses(m)))
            sub(topics.vision_team(team), lambda m, t=team: self._put(self.vis[t], m, _poses(m)))
        sub(topics.TRUTH_BALL, lambda m: self._put(self.truth_ball, m, _odom(m)))
        sub(topics.VISION_BALL, lambda m: self._put(self.vis_ball, m, (m.point.x, m.point.y)))
        sub(topics.BALL_STATE, lambda m: self._put(self.state, m, _odom(m)))
        sub(topics.BALL_PREDICTION, lambda m: self._put(self.pred, m, _path(m)))
        sub(topics.CAMERA_INFO, self.on_info, topics.CAMERA_INFO.qos)
        sub(topics.CAMERA_IMAGE, self.on_image, topics.CAMERA_IMAGE.qos)
        self.fit_params = VisionParams()
        self.nofit_params = VisionParams(fit_markers=False)

    @staticmethod
    def _put(store, msg, value):
        store[convert.ns_from_stamp(msg.header.stamp)] = value

    def on_info(self, msg):
        if self.camera is None:
            self.camera = convert.model_from_camera_info(msg)

    def on_image(self, msg):
        """Baseline: raw per-frame detections of the same image (no tracker)."""
        ns = convert.ns_from_stamp(msg.header.stamp)
        self.last_image_ns = ns
        if self.camera is None:
            return
        rgb = convert.rgb_from_image(msg)
        t0 = time.perf_counter()
        self.raw[ns] = detect(rgb, self.camera, self.fit_params, "yellow")
        self.raw_ms.append((time.perf_counter() - t0) * 1e3)
        self.raw_nofit[ns] = detect(rgb, self.camera, self.nofit_params, "yellow")

    def answer(self, ns: int, cmds: dict) -> None:
        wc = tuple(radio.WheelCommand(i, vl, vr) for i, (vl, vr) in cmds.items())
        pkt = radio.RadioPacket("yellow", self.seq & 0xFFFF, ns, wc)
        self.seq += 1
        self.pub.publish(UInt8MultiArray(data=radio.encode(pkt)))


def _poses(msg) -> np.ndarray:
    return np.array([convert.pose2d(p).as_tuple() for p in msg.poses], dtype=float).reshape(-1, 3)


def _odom(msg) -> tuple[float, float, float, float]:
    p, v = msg.pose.pose.position, msg.twist.twist.linear
    return (p.x, p.y, v.x, v.y)


def _path(msg):
    st = np.array([convert.ns_from_stamp(p.header.stamp) for p in msg.poses], dtype=np.int64)
    xy = np.array([(p.pose.position.x, p.pose.position.y) for p in msg.poses], dtype=float).reshape(-1, 2)
    return st, xy


# ------------------------------------------------------------------------------------------------
# The run
# ------------------------------------------------------------------------------------------------
def run(seconds: float, seed: int, camera: tuple[int, int] = (480, 270)):
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    sim = SimNode(context=ctx, parameter_overrides=[
        Parameter("clock", value="lockstep"), Parameter("opponent", value="mix"),
        Parameter("seed", value=seed), Parameter("stuck_time", value=STUCK_TIME),
        # Generous: on a loaded machine a frame may take longer than the default 0.5 s of wall
        # time, and a timeout would advance the sim without our commands (a different run).
        Parameter("lockstep_timeout", value=5.0),
        Parameter("camera_width", value=camera[0]), Parameter("camera_height", value=camera[1])])
    vision = VisionTrackerNode(context=ctx)
    bf = BallFilterNode(context=ctx)
    drv = Driver(ctx)
    for n in (sim, vision, bf, drv):
        ex.add_node(n)
    rng = np.random.default_rng(seed)
    pat = Patterns(rng, sim.p.wheel_base)
    kicks = []       # frames after which we gave the ball a new velocity
    teleports = []   # frames that first show a referee reset (kickoff formation, unstuck ball)
    next_kick = 1.5 + rng.uniform(0.0, 1.0)
    answered, skipped_seen = -1, 0
    prev_phase, prev_unsticks = sim.ref.phase, 0
    phases = {}
    end_ns = round(seconds * NS)
    wall0 = time.perf_counter()
    next_report = 5.0
    while True:
        ex.spin_once(timeout_sec=0.05)
        s = sim.awaiting.get("yellow")
        if s is None or s == answered:
            if sim.done.done():
                break
            continue
        # Answer once vision, the ball filter and the baseline have seen this frame.
        vision_done = s in drv.vis["yellow"] or vision.skipped > skipped_seen
        if not (vision_done and bf.last_ns >= s and drv.last_image_ns >= s):
            if not (vision.skipped > skipped_seen and drv.last_image_ns >= s):
                continue
        skipped_seen = vision.skipped
        answered = s
        t = s / NS
        phases[s] = sim.ref.phase
        if prev_phase == referee.GOAL and sim.ref.phase == referee.KICKOFF:
            teleports.append(s)       # the kickoff reset shows in frame s
        if sim.stats["unsticks"] > prev_unsticks:
            teleports.append(s)
        prev_phase, prev_unsticks = sim.ref.phase, sim.stats["unsticks"]
        poses = [sim.world.robot_pose("yellow", i) for i in range(ROBOTS_PER_TEAM)]
        bx, by, _, _ = sim.world.ball_state()
        if t >= next_kick:
            if sim.ref.phase == referee.RUNNING and abs(bx) < HALF_LENGTH and abs(by) < HALF_WIDTH:
                # A kick: a new velocity at the ball's current position, towards a random field point.
                speed = rng.uniform(0.3, 1.5)
                tx, ty = rng.uniform(-HALF_LENGTH + 0.2, HALF_LENGTH - 0.2), rng.uniform(-HALF_WIDTH + 0.2,
                                                                                        HALF_WIDTH - 0.2)
                ang = math.atan2(ty - by, tx - bx)
                sim.world.place_ball(bx, by, speed * math.cos(ang), speed * math.sin(ang))
                kicks.append(s)
                next_kick = t + rng.uniform(2.5, 3.5)
            else:
                next_kick = t + 0.2
        if s >= end_ns:
            break
        drv.answer(s, pat.commands(t, poses, (bx, by)))
        if t >= next_report:
            w = time.perf_counter() - wall0
            progress(f"{t:.0f} / {seconds:g} sim s, {w:.0f} s wall ({t / w:.2f} sim s per wall s), "
                     f"{len(kicks)} kicks, score {sim.ref.score['yellow']}-{sim.ref.score['blue']}")
            next_report += 5.0
    timeouts = sim.stats["lockstep_timeouts"]   # before the drain (the last frame is never answered)
    # Let the last messages land.
    t_drain = time.monotonic()
    while time.monotonic() - t_drain < 0.5:
        ex.spin_once(timeout_sec=0.01)
    wall = time.perf_counter() - wall0
    info = dict(wall=wall, kicks=kicks, teleports=teleports, phases=phases,
                vision_ms=list(vision.ms), raw_ms=list(drv.raw_ms), vision_skipped=vision.skipped,
                lockstep_timeouts=timeouts, score=dict(sim.ref.score),
                unsticks=sim.stats["unsticks"], modes=dict(pat.mode_counts),
                camera_z=sim.world.params.camera_z, radio_rejected=sim.stats["radio_rejected"],
                radio_bad_fields=sim.stats["radio_bad_fields"])
    ex.shutdown()
    for n in (drv, bf, vision, sim):
        n.destroy_node()
    rclpy.shutdown(context=ctx)
    return drv, info


# ------------------------------------------------------------------------------------------------
# Evaluation
# ------------------------------------------------------------------------------------------------
def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def rmse(x) -> float:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if len(x) else math.nan


def occluded(ball_xy, robots_xy, cam_z: float) -> bool:
    """True if any robot's silhouette, seen from the camera, reaches the ball's disc.

    Everything is projected through the camera centre (0, 0, cam_z) onto the
    floor. A robot (cylinder of radius R, height h) projects to the convex hull
    of its bottom disc (p, R) and its top disc (p k_h, R k_h), k_z = z_c / (z_c - z);
    that hull is the union of the discs with linearly interpolated centre and
    radius. The ball projects to about the disc (b k_r, r k_r). Occluded if the
    two overlap (with a one-pixel margin)."""
    kb = cam_z / (cam_z - BALL_RADIUS)
    c = np.asarray(ball_xy) * kb
    rb = BALL_RADIUS * kb
    kt = cam_z / (cam_z - ROBOT_HEIGHT)
    s = np.linspace(0.0, 1.0, 11)[:, None]
    for p in robots_xy:
        if not np.all(np.isfinite(p)):
            continue
        centres = np.asarray(p)[None, :] * (1.0 + s * (kt - 1.0))
        radii = ROBOT_RADIUS * (1.0 + s[:, 0] * (kt - 1.0))
        gap = np.min(np.linalg.norm(centres - c, axis=1) - radii)
        if gap < rb + OCCLUSION_MARGIN:
            return True
    return False


def raw_pose_array(det) -> np.ndarray:
    out = np.full((ROBOTS_PER_TEAM, 3), np.nan)
    for i, p in det.ours.items():
        out[i] = p.as_tuple()
    return out


def robot_errors(frames, truth, est_by_frame):
    """Position and heading errors of ours, unseen count, identity swaps."""
    pos, head, unseen, n = [], [], 0, 0
    swap_frames, swap_onsets = 0, 0
    onset_frames = []
    prev = np.zeros(ROBOTS_PER_TEAM, bool)
    for s in frames:
        T, E = truth[s], est_by_frame[s]
        now = np.zeros(ROBOTS_PER_TEAM, bool)
        for i in range(ROBOTS_PER_TEAM):
            n += 1
            if not np.all(np.isfinite(E[i])):
                unseen += 1
                continue
            d = np.linalg.norm(T[:, :2] - E[i, :2], axis=1)
            pos.append(d[i])
            head.append(float(wrap(E[i, 2] - T[i, 2])))
            others = np.delete(d, i)
            if others.min() + SWAP_MARGIN < d[i]:
                now[i] = True
        swap_frames += int(now.sum())
        new = now & ~prev
        swap_onsets += int(new.sum())
        if new.any():
            onset_frames.append((s, [int(i) for i in np.flatnonzero(new)]))
        prev = now
    return dict(pos=np.array(pos), head=np.array(head), unseen=unseen, n=n,
                swap_frames=swap_frames, swaps=swap_onsets, onset_frames=onset_frames)


def opponent_errors(frames, truth, est_by_frame):
    from scipy.optimize import linear_sum_assignment
    errs, reported, n = [], 0, 0
    for s in frames:
        T = truth[s][:, :2]
        E = np.asarray(est_by_frame[s], dtype=float).reshape(-1, 2)
        E = E[np.all(np.isfinite(E), axis=1)]
        n += len(T)
        reported += len(E)
        if len(E) == 0:
            continue
        D = np.linalg.norm(E[:, None, :] - T[None, :, :], axis=2)
        r, c = linear_sum_assignment(D)
        errs.extend(D[r, c])
    return dict(pos=np.array(errs), unseen=max(0, n - reported), n=n)


def evaluate(drv: Driver, info: dict):
    recorded = sorted(set(drv.truth["yellow"]) & set(drv.truth["blue"]) & set(drv.truth_ball))
    missing = {name: sum(1 for s in recorded if s not in store) for name, store in
               (("vision_yellow", drv.vis["yellow"]), ("vision_blue", drv.vis["blue"]), ("raw", drv.raw))}
    recorded = [s for s in recorded if s in drv.vis["yellow"] and s in drv.vis["blue"] and s in drv.raw]
    tele = np.array(info["teleports"], dtype=np.int64)
    settle_ns = round(SETTLE * NS)
    settling = lambda s: bool(np.any((tele <= s) & (s < tele + settle_ns)))
    frames = [s for s in recorded if not settling(s)]
    ty, tb = drv.truth["yellow"], drv.truth["blue"]
    R = {"n_recorded": len(recorded), "n_settling": len(recorded) - len(frames)}
    # --- our robots ---
    raw_ours = {s: raw_pose_array(drv.raw[s]) for s in recorded}
    R["ours"] = robot_errors(frames, ty, drv.vis["yellow"])
    R["ours_raw"] = robot_errors(frames, ty, raw_ours)
    R["ours_nofit"] = robot_errors(frames, ty, {s: raw_pose_array(drv.raw_nofit[s]) for s in frames})
    R["ours_all"] = robot_errors(recorded, ty, drv.vis["yellow"])
    # Coasted poses (the tracker holds a pose the raw detection did not have) and the swaps on them.
    R["coasted"] = sum(int(np.sum(np.isfinite(drv.vis["yellow"][s][:, 0]) & ~np.isfinite(raw_ours[s][:, 0])))
                       for s in frames)
    R["swaps_on_coast"] = sum(1 for s, ids in R["ours"]["onset_frames"] for i in ids
                              if not np.isfinite(raw_ours[s][i, 0]))
    # How often our robots touched another robot (where identity swaps would happen).
    touch = 0
    for s in frames:
        allr = np.vstack([ty[s][:, :2], tb[s][:, :2]])
        d = np.linalg.norm(allr[:ROBOTS_PER_TEAM, None, :] - allr[None, :, :], axis=2)
        d[np.arange(ROBOTS_PER_TEAM), np.arange(ROBOTS_PER_TEAM)] = np.inf
        touch += int(np.sum(d.min(axis=1) < 2 * ROBOT_RADIUS + 0.005))
    R["touch"] = touch
    # --- opponents ---
    R["opp"] = opponent_errors(frames, tb, {s: drv.vis["blue"][s][:, :2] for s in frames})
    R["opp_raw"] = opponent_errors(frames, tb, {s: drv.raw[s].opponents for s in frames})
    R["opp_all"] = opponent_errors(recorded, tb, {s: drv.vis["blue"][s][:, :2] for s in recorded})
    R["opp_raw_all"] = opponent_errors(recorded, tb, {s: drv.raw[s].opponents for s in recorded})
    # --- ball position ---
    cam_z = info["camera_z"]
    occ = {s: occluded(drv.truth_ball[s][:2], np.vstack([ty[s][:, :2], tb[s][:, :2]]), cam_z) for s in recorded}
    R["occ"] = occ
    tb_xy = lambda s: np.asarray(drv.truth_ball[s][:2])
    err = lambda est, s: float(np.linalg.norm(np.asarray(est[:2]) - tb_xy(s)))
    seen = [s for s in frames if s in drv.vis_ball]
    clean = [s for s in seen if not occ[s]]
    R["ball_vis_clean"] = np.array([err(drv.vis_ball[s], s) for s in clean])
    R["ball_raw_clean"] = np.array([err(drv.raw[s].ball, s) for s in clean if drv.raw[s].ball is not None])
    R["ball_vis_occ"] = np.array([err(drv.vis_ball[s], s) for s in seen if occ[s]])
    R["ball_state_clean"] = np.array([err(drv.state[s], s) for s in clean if s in drv.state])
    R["n_seen"], R["n_clean"], R["n_occ"] = len(seen), len(clean), sum(occ[s] for s in frames)
    R["n_occ_unseen"] = sum(1 for s in frames if occ[s] and s not in drv.vis_ball)
    R["n_unseen_unocc"] = sum(1 for s in frames if not occ[s] and s not in drv.vis_ball)
    # Naive: the last raw detection (whatever its age) and the finite difference of the last two.
    hist, last_det, fd_v = [], {}, {}
    for s in recorded:
        if s in drv.vis_ball:
            hist = (hist + [(s / NS, *drv.vis_ball[s])])[-2:]
        if hist:
            last_det[s] = hist[-1]
        fd_v[s] = finite_difference_velocity(hist)
    both = [s for s in frames if s in drv.state and s in last_det]
    R["ball_all_state"] = np.array([err(drv.state[s], s) for s in both])
    R["ball_all_naive"] = np.array([err(last_det[s][1:], s) for s in both])
    R["n_state"] = sum(1 for s in frames if s in drv.state)
    # Free rolling: no kick, robot contact or referee phase change in the last FREE_WINDOW s.
    stamps = np.array(recorded, dtype=np.int64)
    kicks = np.array(info["kicks"], dtype=np.int64)
    ball_xy_all = np.array([drv.truth_ball[s][:2] for s in recorded])
    robots_all = np.array([np.vstack([ty[s][:, :2], tb[s][:, :2]]) for s in recorded])  # (F, 10, 2)
    contact = np.min(np.linalg.norm(robots_all - ball_xy_all[:, None, :], axis=2), axis=1) < CONTACT_DIST
    running = np.array([info["phases"].get(s, referee.RUNNING) == referee.RUNNING for s in recorded])
    fw = round(FREE_WINDOW * NS)
    free = {}
    for i, s in enumerate(recorded):
        i0 = int(np.searchsorted(stamps, s - fw))
        free[s] = (not contact[i0:i + 1].any() and running[i0:i + 1].all()
                   and not np.any((kicks >= s - fw) & (kicks < s)))
    R["n_free"] = sum(free[s] for s in frames)
    R["ball_state_free"] = np.array([err(drv.state[s], s) for s in clean if s in drv.state and free[s]])
    R["ball_vis_free"] = np.array([err(drv.vis_ball[s], s) for s in clean if s in drv.state and free[s]])
    # --- ball velocity: frames with both estimates ---
    vf = [s for s in frames if s in drv.state and np.all(np.isfinite(fd_v[s]))]
    tv = lambda s: np.asarray(drv.truth_ball[s][2:])
    R["vel_ours"] = np.array([np.linalg.norm(np.asarray(drv.state[s][2:]) - tv(s)) for s in vf])
    R["vel_fd"] = np.array([np.linalg.norm(np.asarray(fd_v[s]) - tv(s)) for s in vf])
    R["vel_ours_free"] = np.array([np.linalg.norm(np.asarray(drv.state[s][2:]) - tv(s)) for s in vf if free[s]])
    R["vel_fd_free"] = np.array([np.linalg.norm(np.asarray(fd_v[s]) - tv(s)) for s in vf if free[s]])
    R["fd_v"] = fd_v
    # --- prediction at +0.5 s / +1.0 s ---
    R["contact_frac"] = float(contact[[not settling(s) for s in recorded]].mean())
    ms = NS // 1000
    for h in HORIZONS:
        hn = round(h * NS)
        ours, naive, clean_o, clean_n = [], [], [], []
        n_kick = n_tele = 0
        for i0, s in enumerate(recorded):
            if s not in drv.pred or s not in last_det or not np.all(np.isfinite(fd_v[s])):
                continue
            st, xy = drv.pred[s]
            k = np.flatnonzero(np.abs(st - (s + hn)) <= ms)
            j = int(np.searchsorted(stamps, s + hn - ms))
            if len(k) == 0 or j >= len(stamps) or abs(stamps[j] - (s + hn)) > ms:
                continue
            if np.any((kicks >= s) & (kicks < s + hn)):
                n_kick += 1
                continue
            if np.any((tele > s) & (tele <= s + hn)) or settling(s):
                n_tele += 1
                continue
            truth_xy = ball_xy_all[j]
            e_o = float(np.linalg.norm(xy[k[0]] - truth_xy))
            t_last, lx, ly = last_det[s]
            e_n = float(np.linalg.norm(np.array([lx, ly]) + np.asarray(fd_v[s]) * ((s + hn) / NS - t_last)
                                       - truth_xy))
            ours.append(e_o)
            naive.append(e_n)
            if free[s] and not contact[i0:j + 1].any() and running[i0:j + 1].all():
                clean_o.append(e_o)
                clean_n.append(e_n)
        R[f"pred{h}"] = dict(ours=np.array(ours), naive=np.array(naive), clean_ours=np.array(clean_o),
                             clean_naive=np.array(clean_n), kick=n_kick, tele=n_tele)
    R["frames"], R["recorded"], R["missing"] = frames, recorded, missing
    return R


# ------------------------------------------------------------------------------------------------
# Report
# ------------------------------------------------------------------------------------------------
def fmt(x, nd=1):
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{nd}f}"


def verdict(value, target):
    if target is None or not math.isfinite(value):
        return ""
    return "yes" if value <= target else "**no**"


def report(R, info, seconds):
    o, b, nf = R["ours"], R["ours_raw"], R["ours_nofit"]
    vm, rm = np.array(info["vision_ms"]), np.array(info["raw_ms"])
    rows = []
    mm, deg = 1e3, math.degrees(1.0)
    pct = lambda x, q: float(np.percentile(x, q)) if len(x) else math.nan
    med = lambda x: float(np.median(x)) if len(x) else math.nan

    def row(name, ours, base, target=None, nd=1):
        rows.append([name, fmt(ours, nd), fmt(base, nd), "" if target is None else f"<= {target:g}",
                     verdict(ours, target)])

    row("our robots: position RMSE, mm", mm * rmse(o["pos"]), mm * rmse(b["pos"]), 5.0, 2)
    row("our robots: position error p99 / max, mm", mm * pct(o["pos"], 99), mm * pct(b["pos"], 99), None, 2)
    rows[-1][1] += f" / {mm * o['pos'].max():.2f}"
    rows[-1][2] += f" / {mm * b['pos'].max():.2f}"
    row("our robots: heading RMSE, deg", deg * rmse(o["head"]), deg * rmse(b["head"]), 3.0, 2)
    row("our robots: heading error p99 / max, deg", deg * pct(np.abs(o["head"]), 99),
        deg * pct(np.abs(b["head"]), 99), None, 2)
    rows[-1][1] += f" / {deg * np.abs(o['head']).max():.2f}"
    rows[-1][2] += f" / {deg * np.abs(b['head']).max():.2f}"
    row("our robots: identity swaps", o["swaps"], b["swaps"], 0, 0)
    row("our robots: robot-frames unseen (NaN), %", 100 * o["unseen"] / o["n"], 100 * b["unseen"] / b["n"],
        None, 3)
    row("opponents: position RMSE (nearest match), mm", mm * rmse(R["opp"]["pos"]), mm * rmse(R["opp_raw"]["pos"]),
        None, 2)
    row("opponents: robot-frames not reported, %", 100 * R["opp"]["unseen"] / R["opp"]["n"],
        100 * R["opp_raw"]["unseen"] / R["opp_raw"]["n"], None, 3)
    row("ball: /vision/ball position RMSE, seen & not occluded, mm (naive: raw detect)",
        mm * rmse(R["ball_vis_clean"]), mm * rmse(R["ball_raw_clean"]), 5.0, 2)
    row("ball: /ball/state position RMSE, same frames, mm (naive: /vision/ball)",
        mm * rmse(R["ball_state_clean"]), mm * rmse(R["ball_vis_clean"]), 5.0, 2)
    row("ball: /ball/state position error median, same frames, mm", mm * med(R["ball_state_clean"]),
        mm * med(R["ball_vis_clean"]), None, 2)
    row("ball: /ball/state position RMSE, same frames, free rolling, mm (naive: /vision/ball)",
        mm * rmse(R["ball_state_free"]), mm * rmse(R["ball_vis_free"]), 5.0, 2)
    row("ball: /vision/ball RMSE, seen but occluded, mm", mm * rmse(R["ball_vis_occ"]), math.nan, None, 2)
    row("ball: position RMSE, every frame, mm (naive: last detection held)",
        mm * rmse(R["ball_all_state"]), mm * rmse(R["ball_all_naive"]), None, 1)
    row("ball: velocity RMSE, m/s (naive: finite difference)", rmse(R["vel_ours"]), rmse(R["vel_fd"]), None, 3)
    row("ball: velocity error median / p90, m/s", med(R["vel_ours"]), med(R["vel_fd"]), None, 3)
    rows[-1][1] += f" / {pct(R['vel_ours'], 90):.3f}"
    rows[-1][2] += f" / {pct(R['vel_fd'], 90):.3f}"
    row("ball: velocity RMSE, free rolling, m/s", rmse(R["vel_ours_free"]), rmse(R["vel_fd_free"]), None, 3)
    for h in HORIZONS:
        p = R[f"pred{h}"]
        row(f"ball: prediction error at +{h:g} s, RMSE, mm (naive: straight line)",
            mm * rmse(p["ours"]), mm * rmse(p["naive"]), None, 0)
        row(f"ball: prediction error at +{h:g} s, median, mm", mm * med(p["ours"]), mm * med(p["naive"]), None, 0)
        row(f"ball: prediction error at +{h:g} s, free rolling, RMSE / median, mm",
            mm * rmse(p["clean_ours"]), mm * rmse(p["clean_naive"]), None, 1)
        rows[-1][1] += f" / {mm * med(p['clean_ours']):.1f}"
        rows[-1][2] += f" / {mm * med(p['clean_naive']):.1f}"
    row("vision ms per frame, median (naive: bare detect)", med(vm), med(rm), 5.0, 2)
    row("vision ms per frame, p99", pct(vm, 99), pct(rm, 99), None, 2)

    n_frames = len(R["frames"])
    print(f"\nPerception vs truth: {seconds:g} sim s, {R['n_recorded']} camera frames at "
          f"{info['camera'][0]}x{info['camera'][1]} "
          f"({R['n_settling']} left out: {SETTLE:g} s after each of {len(info['teleports'])} referee resets), "
          f"{len(info['kicks'])} injected kicks, score {info['score']['yellow']}-{info['score']['blue']}\n")
    print(table(["figure", "ours", "naive baseline", "target", "met"], rows))
    print()
    p5, p1 = R["pred0.5"], R["pred1.0"]
    oa = R["ours_all"]
    extra = [
        ["frames missing (vision yellow, vision blue, raw detect)",
         f"{R['missing']['vision_yellow']}, {R['missing']['vision_blue']}, {R['missing']['raw']}"],
        ["lockstep timeouts, vision frames skipped", f"{info['lockstep_timeouts']}, {info['vision_skipped']}"],
        ["radio packets rejected / bad fields", f"{info['radio_rejected']} / {info['radio_bad_fields']}"],
        ["our robot-frames coasted by the tracker (raw detect missed them)", f"{R['coasted']}"],
        ["our robot-frames touching another robot (centres < 2 R + 5 mm)", f"{R['touch']} of {o['n']}"],
        ["identity-swap frames (ours); swaps on coasted poses", f"{o['swap_frames']}; {R['swaps_on_coast']}"],
        ["ours incl. referee-reset frames: position / heading RMSE, swaps",
         f"{mm * rmse(oa['pos']):.2f} mm / {deg * rmse(oa['head']):.2f} deg, {oa['swaps']}"],
        ["opponents incl. referee-reset frames: RMSE ours / naive",
         f"{mm * rmse(R['opp_all']['pos']):.1f} mm / {mm * rmse(R['opp_raw_all']['pos']):.1f} mm"],
        ["centroid-only detect (fit_markers=False): position / heading RMSE, swaps",
         f"{mm * rmse(nf['pos']):.2f} mm / {deg * rmse(nf['head']):.2f} deg, {nf['swaps']}"],
        ["ball frames: seen / occluded / seen & not occluded",
         f"{R['n_seen']} / {R['n_occ']} / {R['n_clean']} of {n_frames}"],
        ["ball unseen: while occluded / while not occluded", f"{R['n_occ_unseen']} / {R['n_unseen_unocc']}"],
        ["frames with the ball within contact distance of a robot", f"{100 * R['contact_frac']:.1f} %"],
        [f"free-rolling frames (no kick, contact or stop in the last {FREE_WINDOW:g} s)",
         f"{R['n_free']} of {n_frames}"],
        ["/ball/state published (track not lost)", f"{R['n_state']} of {n_frames}"],
        ["predictions at +0.5 s: used / excluded for a kick / for a referee reset / free rolling",
         f"{len(p5['ours'])} / {p5['kick']} / {p5['tele']} / {len(p5['clean_ours'])}"],
        ["predictions at +1.0 s: used / excluded for a kick / for a referee reset / free rolling",
         f"{len(p1['ours'])} / {p1['kick']} / {p1['tele']} / {len(p1['clean_ours'])}"],
        ["driver modes (robot-frames): pattern / ball / mate / wall",
         " / ".join(str(info["modes"][k]) for k in ("pattern", "ball", "mate", "wall"))],
        ["wall time, s (sim s per wall s)", f"{info['wall']:.0f} ({seconds / info['wall']:.2f})"],
        ["load average at the start / at the end (1, 5, 15 min)", f"{info['load0']} / {info['loadavg']}"],
    ]
    print(table(["run detail", "value"], extra))


def plot(drv, R, info):
    plt = pyplot()
    frames = R["frames"]
    t = np.array(frames) / NS
    fig = plt.figure(figsize=(13, 8.6))
    gs = fig.add_gridspec(2, 3, height_ratios=[1.0, 1.0])
    # (a) field to scale, ball truth vs filter vs raw over a window
    ax = fig.add_subplot(gs[0, 0:2])
    hl, hw = HALF_LENGTH, HALF_WIDTH
    ax.plot([-hl, hl, hl, -hl, -hl], [-hw, -hw, hw, hw, -hw], "k-", lw=1.2)
    for sx in (-1, 1):
        gx = sx * (hl + GOAL_DEPTH)
        ax.plot([sx * hl, gx, gx, sx * hl], [-GOAL_WIDTH / 2, -GOAL_WIDTH / 2, GOAL_WIDTH / 2, GOAL_WIDTH / 2],
                "k-", lw=1.0)
    ax.plot([0, 0], [-hw, hw], "k:", lw=0.6)
    t_end = frames[-1] / NS
    t0 = min(10.0, 0.2 * t_end)
    t1 = min(t0 + 15.0, t_end)
    sel = [s for s in frames if t0 <= s / NS <= t1]
    gap = np.r_[False, np.diff(np.array(sel)) > 1.5 * FRAME_NS]   # break the lines at left-out frames
    tr = np.array([drv.truth_ball[s][:2] for s in sel])
    st = np.array([drv.state[s][:2] if s in drv.state else (np.nan, np.nan) for s in sel])
    tr[gap] = np.nan
    st[gap] = np.nan
    vb = np.array([drv.vis_ball[s] for s in sel if s in drv.vis_ball]).reshape(-1, 2)
    ax.plot(tr[:, 0], tr[:, 1], "-", color="0.3", lw=2.5, alpha=0.5, label="truth")
    ax.plot(vb[:, 0], vb[:, 1], ".", color="tab:orange", ms=2.5, label="/vision/ball")
    ax.plot(st[:, 0], st[:, 1], "-", color="tab:blue", lw=1.0, label="/ball/state")
    for k in info["kicks"]:
        if t0 <= k / NS <= t1 and k in drv.truth_ball:
            ax.plot(*drv.truth_ball[k][:2], "rx", ms=8)
    ax.plot([], [], "rx", label="injected kick")
    ax.set_aspect("equal")
    ax.set_xlim(-hl - GOAL_DEPTH - 0.05, hl + GOAL_DEPTH + 0.05)
    ax.set_ylim(-hw - 0.05, hw + 0.05)
    ax.set_xlabel("x, m (field to scale)", labelpad=1)
    ax.set_ylabel("y, m")
    ax.set_title(f"Ball, sim t = {t0:g}-{t1:g} s: truth, detections, filter", fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=4, frameon=False)
    # (b) robot error histograms
    ax = fig.add_subplot(gs[0, 2])
    e_o = 1e3 * R["ours"]["pos"]
    e_n = 1e3 * R["ours_nofit"]["pos"]
    bins = np.linspace(0, max(3.0, np.percentile(e_o, 99.5)), 40)
    ax.hist(e_n, bins=bins, histtype="step", color="0.5", label="centroids only (no fit)")
    ax.hist(e_o, bins=bins, histtype="step", color="tab:blue", lw=1.5, label="ours (/vision/yellow)")
    ax.set_yscale("log")
    ax.set_xlabel("our robot position error, mm")
    ax.set_ylabel("robot-frames")
    h_o = np.degrees(np.abs(R["ours"]["head"]))
    ax.set_title(f"Robots: pos RMSE {1e3 * rmse(R['ours']['pos']):.2f} mm, "
                 f"heading RMSE {math.degrees(rmse(R['ours']['head'])):.2f} deg", fontsize=10)
    ax.legend(fontsize=8)
    ins = ax.inset_axes([0.5, 0.35, 0.45, 0.35])
    hb = np.linspace(0, max(3.0, np.percentile(h_o, 99.9)), 30)
    ins.hist(np.degrees(np.abs(R["ours_nofit"]["head"])), bins=hb, histtype="step", color="0.5")
    ins.hist(h_o, bins=hb, histtype="step", color="tab:blue", lw=1.5)
    ins.set_yscale("log")
    ins.set_xlabel("|heading error|, deg", fontsize=7)
    ins.tick_params(labelsize=7)
    # (c) ball speed over time
    ax = fig.add_subplot(gs[1, 0:2])
    sel_t = np.array(sel) / NS
    sp_t = np.hypot(*np.array([drv.truth_ball[s][2:] for s in sel]).T)
    sp_t[gap] = np.nan
    sp_o = np.array([math.hypot(*drv.state[s][2:]) if s in drv.state else np.nan for s in sel])
    sp_f = np.array([math.hypot(*R["fd_v"][s]) for s in sel])
    ax.plot(sel_t, sp_f, "-", color="tab:orange", lw=0.8, alpha=0.8, label="finite difference (naive)")
    ax.plot(sel_t, sp_t, "-", color="0.3", lw=2.5, alpha=0.5, label="truth")
    ax.plot(sel_t, sp_o, "-", color="tab:blue", lw=1.2, label="/ball/state")
    occ_t = [s / NS for s in sel if R["occ"][s]]
    ax.plot(occ_t, np.full(len(occ_t), -0.05), "|", color="tab:purple", ms=6, label="ball occluded")
    for k in info["kicks"]:
        if t0 <= k / NS <= t1:
            ax.axvline(k / NS, color="r", lw=0.6, ls="--")
    ax.set_xlabel("sim time, s (red dashes: injected kicks)")
    ax.set_ylabel("ball speed, m/s")
    ax.set_ylim(-0.1, max(1.2, 1.08 * np.nanmax(sp_t)))
    ax.set_title(f"Ball speed: velocity RMSE filter {rmse(R['vel_ours']):.3f} m/s, "
                 f"finite difference {rmse(R['vel_fd']):.3f} m/s (whole run)", fontsize=10)
    ax.legend(fontsize=8, ncol=4, loc="upper right")
    # (d) prediction error CDFs
    ax = fig.add_subplot(gs[1, 2])
    for h, ls in ((0.5, "-"), (1.0, "--")):
        p = R[f"pred{h}"]
        for key, col, lab in (("ours", "tab:blue", "filter + model"), ("naive", "tab:orange", "straight line")):
            e = np.sort(np.maximum(1e3 * p[key], 0.1))
            if len(e):
                ax.plot(e, np.arange(1, len(e) + 1) / len(e), ls, color=col, label=f"{lab}, +{h:g} s")
    ax.set_xscale("log")
    ax.set_xlim(0.1, 5000)
    ax.set_xlabel("predicted ball position error, mm (log; < 0.1 at 0.1)")
    ax.set_ylabel("fraction of predictions")
    ax.set_title(f"Prediction (kick windows excluded: {R['pred1.0']['kick']} at 1 s)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle("bench/perception.py: vision tracker + ball filter against the simulator's truth", fontsize=11)
    fig.tight_layout()
    out = IMG / "bench_perception.png"
    fig.savefig(out, dpi=110)
    progress(f"wrote {out}")


def _loadavg() -> str:
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0, help="sim seconds (lockstep), at least 60 for the report")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--camera", default="480x270",
                    help="the sim's image size WxH (default 480x270, the sim's own default)")
    ap.add_argument("--no-plot", action="store_true", help="do not write docs/img/bench_perception.png")
    args = ap.parse_args()
    camera = tuple(int(v) for v in args.camera.lower().split("x"))
    progress(f"perception: sim (lockstep, opponent mix) + vision + ball filter + driver, {args.seconds:g} sim s, "
             f"seed {args.seed}, camera {camera[0]}x{camera[1]}")
    load0 = _loadavg()
    drv, info = run(args.seconds, args.seed, camera)
    info["camera"] = camera
    info["load0"], info["loadavg"] = load0, _loadavg()
    progress(f"run done in {info['wall']:.0f} s wall; evaluating")
    R = evaluate(drv, info)
    report(R, info, args.seconds)
    if not args.no_plot:
        plot(drv, R, info)


if __name__ == "__main__":
    main()
