"""The paper's figures drawn from recorded bags: runs read back from MCAP, then matplotlib.

No ROS node here: `load_runs` reads a bag made by bench/figures.py (the real
BagRecorderNode) with cmsoccer_msgs_py.bag.read_bag and rclpy
deserialization; `draw_fig3a`, `draw_fig3b` and `draw_fig5` take only those
runs and write a PNG.

Runs in a bag: the figure bench publishes one `RUN_TOPIC` message
(diagnostic_msgs/DiagnosticStatus, recorded with the rest) after each trial:
name `<figure>/<run>`, values `t0_ns` and `t_end_ns` (the sim-time range of
the trial, the frame stamps of its t = 0 and its last frame) and the trial's
setup and outcome as the bench measured them (JSON values: start pose,
theta*, t*, touch, collisions, ...). A run's trajectories are the
/sim/truth/* frames whose stamps lie in that range, so a bag can hold any
number of runs.
"""
from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Optional

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.serialization import deserialize_message

from cmsoccer_msgs_py import convert
from cmsoccer_msgs_py.bag import import_type, read_bag
from cmsoccer_msgs_py.field import (BALL_RADIUS, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS,
                                    WALL_THICKNESS)

NS = convert.NS
RUN_TOPIC = "/figures/run"
RUN_TYPE = "diagnostic_msgs/msg/DiagnosticStatus"
TRUTH = ("/sim/truth/yellow", "/sim/truth/blue", "/sim/truth/ball")
TARGET = "/yellow/robot_0/target"
ROBOT_COLOURS = ("tab:red", "tab:purple", "tab:green")
# The bags of each figure (one per graph; fig3b and fig5 compare two controllers in fresh graphs).
FIGURE_BAGS = {"fig3a": ("fig3a",), "fig3b": ("fig3b_avoid", "fig3b_straight"),
               "fig5": ("fig5_chase", "fig5_intercept")}
FIGURE_PNG = {"fig3a": "fig3a_orientation", "fig3b": "fig3b_obstacles", "fig5": "fig5_moving_target"}


# ------------------------------------------------------------------ the run marker

def run_message(figure: str, run: str, t0_ns: int, t_end_ns: int, info: dict[str, Any]) -> DiagnosticStatus:
    """The marker of one run: its sim-time range and the bench's setup and outcome (JSON values)."""
    values = {"figure": figure, "run": run, "t0_ns": int(t0_ns), "t_end_ns": int(t_end_ns), **info}
    return DiagnosticStatus(level=DiagnosticStatus.OK, name=f"{figure}/{run}", message="figure run",
                            values=[KeyValue(key=k, value=json.dumps(v)) for k, v in values.items()])


def parse_run_message(msg: DiagnosticStatus) -> dict[str, Any]:
    return {kv.key: json.loads(kv.value) for kv in msg.values}


# ------------------------------------------------------------------ reading

@dataclass(frozen=True)
class Run:
    """One trial as read from a bag: every array has one row per camera frame from t = 0 to the end."""

    figure: str
    name: str
    t0_ns: int
    t_end_ns: int
    info: dict[str, Any]     # setup and outcome recorded by the bench (see the module docstring)
    t: np.ndarray            # (N,) sim s since t0
    ours: np.ndarray         # (N, 5, 3) yellow robots x, y, phi (truth)
    theirs: np.ndarray       # (N, 5, 3) blue robots
    ball: np.ndarray         # (N, 4) x, y, vx, vy (truth)
    targets: np.ndarray      # (M, 4) t, x*, y*, theta*: first pose of each robot-0 target in the range

    @property
    def robot(self) -> np.ndarray:
        """(N, 4) t, x, y, phi of our robot 0: the path the figures draw."""
        return np.column_stack([self.t, self.ours[:, 0]])


def _poses(msg) -> list[tuple[float, float, float]]:
    return [convert.pose2d(p).as_tuple() for p in msg.poses]


def load_runs(path: Path | str) -> list[Run]:
    """Every run marked in the bag, in the order recorded."""
    types: dict[str, type] = {}
    truth: dict[int, dict[str, Any]] = defaultdict(dict)
    targets: list[tuple[int, float, float, float]] = []
    marks: list[dict[str, Any]] = []
    for topic, type_name, data, _ in read_bag(path, [*TRUTH, TARGET, RUN_TOPIC]):
        if topic not in types:
            types[topic] = import_type(type_name)
        msg = deserialize_message(data, types[topic])
        if topic == RUN_TOPIC:
            marks.append(parse_run_message(msg))
        elif topic == TARGET:
            if msg.poses:
                targets.append((convert.ns_from_stamp(msg.header.stamp), *convert.pose2d(msg.poses[0].pose)
                                .as_tuple()))
        else:
            truth[convert.ns_from_stamp(msg.header.stamp)][topic] = msg
    frames = sorted(ns for ns, parts in truth.items() if len(parts) == len(TRUTH))
    runs = []
    for m in marks:
        t0, t1 = int(m["t0_ns"]), int(m["t_end_ns"])
        sel = [ns for ns in frames if t0 <= ns <= t1]
        if not sel:
            raise ValueError(f"{path}: run {m['figure']}/{m['run']} has no /sim/truth frames in its range")
        ball = [convert.ball_from_odometry(truth[ns][TRUTH[2]]) for ns in sel]
        tg = [(ns, *p) for ns, *p in targets if t0 <= ns <= t1]
        info = {k: v for k, v in m.items() if k not in ("figure", "run", "t0_ns", "t_end_ns")}
        runs.append(Run(
            figure=m["figure"], name=m["run"], t0_ns=t0, t_end_ns=t1, info=info,
            t=(np.array(sel, dtype=np.int64) - t0) / NS,
            ours=np.array([_poses(truth[ns][TRUTH[0]]) for ns in sel], dtype=float),
            theirs=np.array([_poses(truth[ns][TRUTH[1]]) for ns in sel], dtype=float),
            ball=np.array([(b.x, b.y, b.vx, b.vy) for b in ball], dtype=float),
            targets=np.array([((ns - t0) / NS, x, y, th) for ns, x, y, th in tg], dtype=float).reshape(-1, 4)))
    return runs


def bag_paths(folder: Path | str, figure: str, suffix: str = "") -> list[Path]:
    return [Path(folder) / f"{name}{suffix}.mcap" for name in FIGURE_BAGS[figure]]


def load_figure(folder: Path | str, figure: str, suffix: str = "") -> list[Run]:
    """The runs of one figure from its bags in `folder`."""
    runs = [r for p in bag_paths(folder, figure, suffix) for r in load_runs(p)]
    return [r for r in runs if r.figure == figure]


# ------------------------------------------------------------------ drawing (to scale, metres)

def draw_field(ax, title: str) -> None:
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


def draw_robot_path(ax, traj: np.ndarray, colour: str, label: str, tick_every: int = 3, outline_every: int = 15,
                    t_end: Optional[float] = None) -> None:
    """Path of rows (t, x, y, phi), heading ticks (4.5 cm) every tick_every frames, outline every outline_every."""
    from matplotlib.patches import Circle
    tr = traj if t_end is None else traj[traj[:, 0] <= t_end + 1e-9]
    if not len(tr):
        return
    ax.plot(tr[:, 1], tr[:, 2], color=colour, lw=1.4, label=label, zorder=4)
    for i in range(0, len(tr), tick_every):
        _, x, y, phi = tr[i]
        ax.plot([x, x + 0.045 * math.cos(phi)], [y, y + 0.045 * math.sin(phi)], color=colour, lw=0.9, zorder=5)
    for i in list(range(0, len(tr), outline_every)) + [len(tr) - 1]:
        _, x, y, _ = tr[i]
        ax.add_patch(Circle((x, y), ROBOT_RADIUS, fill=False, edgecolor=colour, lw=0.6, alpha=0.6, zorder=4))
    ax.plot(*tr[0, 1:3], "o", color=colour, ms=4, zorder=6)


def draw_ball(ax, xy, t: Optional[np.ndarray] = None, path: Optional[np.ndarray] = None,
              label: Optional[str] = "ball", colour: str = "tab:orange", t_end: Optional[float] = None) -> None:
    """The ball at xy; its path (rows x, y at times t) dashed up to t_end."""
    from matplotlib.patches import Circle
    ax.add_patch(Circle(tuple(xy), BALL_RADIUS, facecolor=colour, edgecolor="k", lw=0.5, zorder=6))
    if path is not None and len(path):
        p = path if t_end is None else path[t <= t_end + 1e-9]
        if len(p):
            ax.plot(p[:, 0], p[:, 1], "--", color=colour, lw=1.0, label=label, zorder=3)


def _save(fig, out: Path) -> Path:
    import matplotlib.pyplot as plt
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def draw_fig3a(runs: Iterable[Run], out: Path) -> Path:
    """Fig. 3a: reaching the still ball with theta*, one path per run (start pose and touch from the marker)."""
    runs = list(runs)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 6))
    draw_field(ax, "Fig. 3a: reaching the ball with a specified orientation (theta* = 0, to the right); "
               "robot centre path, heading ticks every 0.1 s")
    for run, c in zip(runs, ROBOT_COLOURS):
        tr, t_touch = run.robot, run.info.get("t_touch")
        sx, sy, sphi = run.info["start"]
        if t_touch is not None:
            k = int(np.searchsorted(run.t, t_touch - 1e-9))
            tt = f"touch at {t_touch:.2f} s facing {math.degrees(tr[min(k, len(tr) - 1), 3]):+.0f} deg"
        else:
            tt = "no touch"
        draw_robot_path(ax, tr, c, f"start ({sx:.2f}, {sy:.2f}, {math.degrees(sphi):.0f} deg): {tt}")
        draw_ball(ax, run.ball[0, :2], run.t, run.ball[:, :2], label=None)
    if runs:
        bx, by = runs[0].ball[0, :2]
        th = runs[0].info.get("theta", 0.0)
        ax.annotate("", xy=(bx + 0.18 * math.cos(th), by + 0.18 * math.sin(th)),
                    xytext=(bx + 0.05 * math.cos(th), by + 0.05 * math.sin(th)),
                    arrowprops=dict(arrowstyle="->", color="k"))
    ax.legend(fontsize=7, loc="lower left")
    return _save(fig, out)


def draw_fig3b(runs: Iterable[Run], out: Path) -> Path:
    """Fig. 3b: crossings through still obstacles (their truth at t = 0), with and without the obstacle rule."""
    from matplotlib.patches import Circle
    runs = list(runs)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 6))
    avoid = next((r for r in runs if r.info["obstacle_clearance"] > 0), runs[0])
    clearance = avoid.info["obstacle_clearance"]
    draw_field(ax, f"Fig. 3b: avoiding obstacles (five still robots, clearance circles r = {clearance:.2f} m "
               "dashed); heading ticks every 0.1 s")
    n = int(avoid.info["n_obstacles"])
    for x, y, _ in avoid.theirs[0, :n]:
        ax.add_patch(Circle((x, y), ROBOT_RADIUS, facecolor="tab:blue", edgecolor="k", lw=0.5, zorder=3))
        ax.add_patch(Circle((x, y), clearance, fill=False, edgecolor="tab:blue", ls="--", lw=0.7, zorder=3))
    for run in runs:
        colour = "tab:red" if run is avoid else "0.45"
        gap = (run.info["min_dist"] - 2 * ROBOT_RADIUS) * 100
        t = f"{run.info['t_point']:.2f} s" if run.info["t_point"] is not None else "not reached"
        draw_robot_path(ax, run.robot, colour, f"{run.info['label']}: {t}, {run.info['collisions']} collisions, "
                                               f"min gap {gap:.1f} cm")
    if len(avoid.targets):
        ax.plot(avoid.targets[-1, 1], avoid.targets[-1, 2], "x", color="k", ms=8, label="target (x*, y*)")
    ax.legend(fontsize=7, loc="lower left")
    return _save(fig, out)


def draw_fig5(runs: Iterable[Run], out: Path) -> Path:
    """Fig. 5a/5b: the rolling ball as a stationary target (chase) and as a moving target f(t) (intercept)."""
    by_mode = {r.info["mode"]: r for r in runs}
    panels = [by_mode[m] for m in ("chase", "intercept") if m in by_mode]
    plt = _pyplot()
    fig, axs = plt.subplots(len(panels), 1, figsize=(10, 5.5 * len(panels)), squeeze=False)
    inter = by_mode.get("intercept")
    t_star = inter.info["t_star0"] if inter is not None else None
    for ax, run, letter in zip(axs[:, 0], panels, "ab"):
        contact = run.info["contact"]   # [t, how, heading error] or None
        t_end = contact[0] if contact else float(run.t[-1])
        if run.info["mode"] == "chase":
            kind = "stationary target: the ball's current position every frame"
        elif t_star is not None:
            kind = f"moving target f(t) from /ball/prediction, driven to f(t*) (t* = {t_star:.2f} s at t = 0)"
        else:
            kind = "moving target f(t) from /ball/prediction (no t* within 3 s at t = 0: last predicted point)"
        res = (f"touch at {contact[0]:.2f} s facing {math.degrees(contact[2]):.0f} deg off theta*"
               if contact else "no touch")
        draw_field(ax, f"Fig. 5{letter}: {kind}; t = 0 to the touch ({res})")
        draw_robot_path(ax, run.robot, "tab:red", "robot", t_end=t_end)
        bt = run.ball[:, :2]
        draw_ball(ax, bt[0], run.t, bt, label="ball path", t_end=t_end)
        draw_ball(ax, bt[int(np.argmin(np.abs(run.t - t_end)))], colour="gold")
        ax.annotate("ball at t = 0", bt[0], xytext=(5, 8), textcoords="offset points", fontsize=7)
        if t_star is not None and t_star <= run.t[-1] + 1e-9:   # the run's truth reaches t*
            ax.plot(*bt[int(np.argmin(np.abs(run.t - t_star)))], "+", color="k", ms=10,
                    label=f"ball at t* = {t_star:.2f} s (true)")
        if run is inter and t_star is not None and run.info.get("target0") is not None:
            ax.plot(run.info["target0"][0], run.info["target0"][1], "x", color="tab:green", ms=9,
                    label="f(t*) predicted at t = 0 (intercept target)")
        ax.legend(fontsize=7, loc="lower left")
    return _save(fig, out)


DRAW = {"fig3a": draw_fig3a, "fig3b": draw_fig3b, "fig5": draw_fig5}


def draw_from_bags(folder: Path | str, img: Path, figures: Iterable[str] = tuple(FIGURE_BAGS),
                   suffix: str = "") -> list[Path]:
    """Every figure's PNG (docs/img names, + suffix) from its bags in `folder`."""
    return [DRAW[f](load_figure(folder, f, suffix), img / f"{FIGURE_PNG[f]}{suffix}.png") for f in figures]
