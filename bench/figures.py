#!/usr/bin/env python3
"""The paper's motion-control figures, regenerated from simulator runs through the real nodes.

    python bench/figures.py [--proposal] [--ctrl k=v,...] [--obstacle-lead S] [--weights FILE] [--seed S]

  docs/img/fig3a_orientation.png  Fig. 3a: reaching the (still) ball with a specified
                                  orientation, to the right (theta* = 0), from three starts
  docs/img/fig3b_obstacles.png    Fig. 3b: a crossing that avoids five (static) robots,
                                  beside the same controller with no obstacle rule
  docs/img/fig5_moving_target.png Fig. 5a/5b: a rolling ball, (a) treated as a stationary
                                  target (its current position every frame) and (b) as a
                                  moving target f(t) (/ball/prediction) driven to at t*,
                                  drawn from t = 0 to the touch; t* is the intercept time
                                  computed at t = 0

Every trajectory comes from /sim/truth of a lockstep run of SimNode +
VisionTrackerNode + MotionControllerNode + RadioBridgeNode (+ BallFilterNode
for Fig. 5), as in bench/motion.py. The field is drawn to scale (walls,
goals, centre line), our robot's path with heading ticks every 0.1 s (and
its outline every 0.5 s), obstacles with their clearance circles, the ball
and its path. --proposal draws the proposed motion.py change instead
(bench/motion.py install_proposal; files get a _proposal suffix); --ctrl and
--obstacle-lead as in bench/motion.py.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

import motion as bench
from common import IMG, progress, pyplot

from cmsoccer_control.motion_controller_node import PARAMS as CTRL_PARAMS
from cmsoccer_control.weights import load_weights
from cmsoccer_msgs_py.field import (BALL_RADIUS, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS,
                                    WALL_THICKNESS)

CLEARANCE = next(p.default for p in CTRL_PARAMS if p.name == "obstacle_clearance")
WEIGHTS_FILE = bench.WEIGHTS_FILE
ROBOT_COLOURS = ("tab:red", "tab:purple", "tab:green")


class StillBallTrial(bench.Trial):
    """Drive to a ball at rest with theta*: the target is the ball's position (a stationary target)."""

    settle = 4
    limit = 5.0

    def __init__(self, robot, ball_xy, theta, after=0.4):
        super().__init__()
        self.robot, self.ball_xy, self.theta, self.after = robot, ball_xy, theta, after
        self.ball_traj = []
        self.t_touch = None

    def place(self, g, f, k):
        if k == 0:
            g.park_all()
            g.world.place_ball(*self.ball_xy)
        g.world.place_robot("yellow", 0, *self.robot)
        g.bench.target(f.ns, [self.robot])

    def begin(self, g, f):
        g.bench.target(f.ns, [(*self.ball_xy, self.theta)])

    def step(self, g, f, t):
        g.bench.target(f.ns, [(*self.ball_xy, self.theta)])
        me, ball = f.ours[0], f.ball
        self.ball_traj.append((t, *ball[:2]))
        if self.t_touch is None and math.hypot(me[0] - ball[0], me[1] - ball[1]) <= bench.TOUCH:
            self.t_touch = t
        return self.t_touch is not None and t >= self.t_touch + self.after


def draw_field(ax, title):
    """Walls, goals and centre line of the field, to scale (metres)."""
    from matplotlib.patches import Circle, Rectangle
    t = WALL_THICKNESS
    ax.add_patch(Rectangle((-HALF_LENGTH, -HALF_WIDTH), 2 * HALF_LENGTH, 2 * HALF_WIDTH, facecolor="#e8f3e8",
                           edgecolor="none", zorder=0))
    wall = dict(facecolor="0.35", edgecolor="none", zorder=1)
    for s in (-1, 1):
        ax.add_patch(Rectangle((-HALF_LENGTH - t, s * HALF_WIDTH if s > 0 else -HALF_WIDTH - t),
                               2 * (HALF_LENGTH + t), t, **wall))
        seg = HALF_WIDTH - GOAL_WIDTH / 2
        x0 = HALF_LENGTH if s > 0 else -HALF_LENGTH - t
        ax.add_patch(Rectangle((x0, GOAL_WIDTH / 2), t, seg, **wall))
        ax.add_patch(Rectangle((x0, -HALF_WIDTH), t, seg, **wall))
        gx = HALF_LENGTH if s > 0 else -HALF_LENGTH - GOAL_DEPTH
        ax.add_patch(Rectangle((gx, -GOAL_WIDTH / 2), GOAL_DEPTH, GOAL_WIDTH, facecolor="#ffffff",
                               edgecolor="0.35", lw=1.5, zorder=1))
    ax.plot([0, 0], [-HALF_WIDTH, HALF_WIDTH], color="0.7", lw=0.8, zorder=1)
    ax.add_patch(Circle((0, 0), 0.25, fill=False, edgecolor="0.7", lw=0.8, zorder=1))
    ax.set_xlim(-HALF_LENGTH - GOAL_DEPTH - 0.05, HALF_LENGTH + GOAL_DEPTH + 0.05)
    ax.set_ylim(-HALF_WIDTH - 0.08, HALF_WIDTH + 0.08)
    ax.set_aspect("equal")
    ax.set_xlabel("x, m")
    ax.set_ylabel("y, m")
    ax.set_title(title, fontsize=9)


def draw_robot_path(ax, traj, colour, label, tick_every=3, outline_every=15, t_end=None):
    """Path, heading ticks (4 cm) every tick_every frames, outline (radius R) every outline_every frames."""
    from matplotlib.patches import Circle
    tr = np.array([r for r in traj if t_end is None or r[0] <= t_end + 1e-9])
    if not len(tr):
        return
    ax.plot(tr[:, 1], tr[:, 2], color=colour, lw=1.4, label=label, zorder=4)
    for i in range(0, len(tr), tick_every):
        _, x, y, phi = tr[i]
        ax.plot([x, x + 0.045 * math.cos(phi)], [y, y + 0.045 * math.sin(phi)], color=colour, lw=0.9, zorder=5)
    for i in list(range(0, len(tr), outline_every)) + [len(tr) - 1]:
        _, x, y, phi = tr[i]
        ax.add_patch(Circle((x, y), ROBOT_RADIUS, fill=False, edgecolor=colour, lw=0.6, alpha=0.6, zorder=4))
    ax.plot(*tr[0, 1:3], "o", color=colour, ms=4, zorder=6)


def draw_ball(ax, xy, path=None, label="ball", colour="tab:orange", t_end=None):
    from matplotlib.patches import Circle
    ax.add_patch(Circle(xy, BALL_RADIUS, facecolor=colour, edgecolor="k", lw=0.5, zorder=6))
    if path is not None and len(path):
        p = np.array([r for r in path if t_end is None or r[0] <= t_end + 1e-9])
        if len(p):
            ax.plot(p[:, 1], p[:, 2], "--", color=colour, lw=1.0, label=label, zorder=3)


def fig3a(seed, weights, suffix):
    ball = (0.0, 0.0)
    starts = [(0.55, 0.35, math.radians(-150.0)), (0.45, -0.40, math.radians(90.0)),
              (-0.15, 0.50, math.radians(0.0))]
    trials = [StillBallTrial(s, ball, 0.0) for s in starts]
    bench.with_graph("fig3a", lambda g: [g.run(tr) for tr in trials], seed=seed, weights_file=WEIGHTS_FILE)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 6))
    draw_field(ax, "Fig. 3a: reaching the ball with a specified orientation (theta* = 0, to the right); "
               "robot centre path, heading ticks every 0.1 s")
    for tr, c in zip(trials, ROBOT_COLOURS):
        tt = f"touch at {tr.t_touch:.2f} s, heading {math.degrees(tr.traj[-1][3]):+.0f} deg at the end" \
            if tr.t_touch is not None else "no touch"
        idx = next((i for i, r in enumerate(tr.traj) if tr.t_touch is not None and r[0] >= tr.t_touch), None)
        if idx is not None:
            tt = f"touch at {tr.t_touch:.2f} s facing {math.degrees(tr.traj[idx][3]):+.0f} deg"
        draw_robot_path(ax, tr.traj, c, f"start ({tr.robot[0]:.2f}, {tr.robot[1]:.2f}, "
                                        f"{math.degrees(tr.robot[2]):.0f} deg): {tt}")
        draw_ball(ax, ball, tr.ball_traj, label=None)
    ax.annotate("", xy=(0.18, 0.0), xytext=(0.05, 0.0), arrowprops=dict(arrowstyle="->", color="k"))
    ax.legend(fontsize=7, loc="lower left")
    out = IMG / f"fig3a_orientation{suffix}.png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    progress(f"wrote {out}")


def fig3b(seed, weights, suffix):
    start, goal = (-1.15, -0.05, 0.0), (1.15, 0.1, 0.0)
    obstacles = [(-0.65, -0.02), (-0.25, 0.12), (-0.2, -0.18), (0.25, 0.05), (0.7, 0.12)]
    avoid = bench.CrossTrial(start, goal, obstacles)
    straight = bench.CrossTrial(start, goal, obstacles)
    bench.with_graph("fig3b/avoid", lambda g: g.run(avoid), seed=seed, weights_file=WEIGHTS_FILE)
    bench.with_graph("fig3b/straight", lambda g: g.run(straight), seed=seed, weights_file=WEIGHTS_FILE,
                     ctrl={"obstacle_clearance": 0.0})
    from matplotlib.patches import Circle
    clearance = bench.EXTRA_CTRL.get("obstacle_clearance", CLEARANCE)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 6))
    draw_field(ax, f"Fig. 3b: avoiding obstacles (five still robots, clearance circles r = {clearance:.2f} m "
               "dashed); heading ticks every 0.1 s")
    for i, (x, y) in enumerate(obstacles):
        ax.add_patch(Circle((x, y), ROBOT_RADIUS, facecolor="tab:blue", edgecolor="k", lw=0.5, zorder=3))
        ax.add_patch(Circle((x, y), clearance, fill=False, edgecolor="tab:blue", ls="--", lw=0.7, zorder=3))
    for tr, c, name in [(avoid, "tab:red", "with obstacle avoidance (paper 3.2)"),
                        (straight, "0.45", "baseline: no obstacle rule (obstacle_clearance 0)")]:
        gap = (tr.min_dist - 2 * ROBOT_RADIUS) * 100
        t = f"{tr.t_point:.2f} s" if tr.t_point is not None else "not reached"
        draw_robot_path(ax, tr.traj, c, f"{name}: {t}, {tr.collisions} collisions, min gap {gap:.1f} cm")
    ax.plot(goal[0], goal[1], "x", color="k", ms=8, label="target (x*, y*)")
    ax.legend(fontsize=7, loc="lower left")
    out = IMG / f"fig3b_obstacles{suffix}.png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    progress(f"wrote {out}")


def fig5(seed, weights, suffix):
    robot = (0.55, -0.45, math.radians(100.0))
    # the ball at t = 0: (-0.35, 0.45) rolling at 0.9 m/s towards -50 deg (placed 0.4 s earlier, see BallTrial)
    speed, head, settle = 0.9, math.radians(-40.0), 12 * bench.FRAME
    u = np.array([math.cos(head), math.sin(head)])
    v0 = speed + 0.4 * settle
    p0 = np.array([-0.45, 0.45]) - u * (v0 * settle - 0.2 * settle ** 2)
    ball0 = (float(p0[0]), float(p0[1]), float(u[0] * v0), float(u[1] * v0))
    trials = {mode: bench.BallTrial(robot, ball0, 0.0, mode, weights) for mode in ("chase", "intercept")}
    for mode, tr in trials.items():
        bench.with_graph(f"fig5/{mode}", lambda g, tr=tr: g.run(tr), seed=seed, ball_filter=True,
                         weights_file=WEIGHTS_FILE)
    plt = pyplot()
    fig, axs = plt.subplots(2, 1, figsize=(10, 11))
    t_star = trials["intercept"].t_star0
    for ax, (mode, tr), letter in zip(axs, trials.items(), "ab"):
        t_end = tr.contact[0] if tr.contact else tr.traj[-1][0]
        if mode == "chase":
            kind = "stationary target: the ball's current position every frame"
        elif t_star is not None:
            kind = f"moving target f(t) from /ball/prediction, driven to f(t*) (t* = {t_star:.2f} s at t = 0)"
        else:
            kind = "moving target f(t) from /ball/prediction (no t* within 3 s at t = 0: last predicted point)"
        res = (f"touch at {tr.contact[0]:.2f} s facing {math.degrees(tr.contact[2]):.0f} deg off theta*"
               if tr.contact else "no touch")
        draw_field(ax, f"Fig. 5{letter}: {kind}; t = 0 to the touch ({res})")
        draw_robot_path(ax, tr.traj, "tab:red", "robot", t_end=t_end)
        bt = np.array(tr.ball_traj)
        draw_ball(ax, tuple(bt[0, 1:3]), tr.ball_traj, label="ball path", t_end=t_end)
        k = int(np.argmin(np.abs(bt[:, 0] - t_end)))
        draw_ball(ax, tuple(bt[k, 1:3]), colour="gold")
        ax.annotate("ball at t = 0", bt[0, 1:3], xytext=(5, 8), textcoords="offset points", fontsize=7)
        if t_star is not None:
            ks = int(np.argmin(np.abs(bt[:, 0] - t_star)))
            ax.plot(*bt[ks, 1:3], "+", color="k", ms=10,
                    label=f"ball at t* = {t_star:.2f} s (true)")
            if mode == "intercept" and tr.target0 is not None:
                ax.plot(tr.target0[0], tr.target0[1], "x", color="tab:green", ms=9,
                        label="f(t*) predicted at t = 0 (intercept target)")
        ax.legend(fontsize=7, loc="lower left")
    out = IMG / f"fig5_moving_target{suffix}.png"
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    progress(f"wrote {out}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--proposal", action="store_true", help="draw the proposed motion.py change")
    ap.add_argument("--weights", default=str(bench.WEIGHTS_FILE))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", default="3a,3b,5")
    ap.add_argument("--ctrl", default="", help="extra MotionControllerNode parameters, e.g. obstacle_clearance=0.22")
    ap.add_argument("--obstacle-lead", type=float, default=0.0, help="s, see bench/motion.py")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if args.proposal:
        bench.install_proposal(**bench.PROPOSAL)
    for item in filter(None, args.ctrl.split(",")):
        k, _, v = item.partition("=")
        bench.EXTRA_CTRL[k] = v.lower() == "true" if v.lower() in ("true", "false") else float(v)
    if args.obstacle_lead > 0:
        bench.install_obstacle_lead(args.obstacle_lead)
    global WEIGHTS_FILE
    WEIGHTS_FILE = args.weights
    weights = load_weights(args.weights)
    suffix = "_proposal" if args.proposal else ""
    only = set(args.only.split(","))
    for name, fn in (("3a", fig3a), ("3b", fig3b), ("5", fig5)):
        if name in only:
            progress(f"figure {name}")
            fn(args.seed, weights, suffix)
    bad = [(n, s["lockstep_timeouts"]) for n, s in bench.GRAPH_STATS if s["lockstep_timeouts"]]
    print(f"figures done in {time.perf_counter() - t0:.0f} s; lockstep timeouts: "
          f"{sum(s['lockstep_timeouts'] for _, s in bench.GRAPH_STATS)} {bad if bad else ''}")


if __name__ == "__main__":
    main()
