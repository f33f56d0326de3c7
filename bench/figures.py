#!/usr/bin/env python3
"""The paper's motion-control figures: simulator runs through the real nodes, recorded, drawn from the bags.

    python bench/figures.py [--ctrl k=v,...] [--weights FILE] [--seed S]
                            [--only 3a,3b,5] [--bags DIR] [--img DIR]
    python bench/figures.py --from-bags DIR [--only 3a,3b,5] [--img DIR]

  docs/img/fig3a_orientation.png  Fig. 3a: reaching the (still) ball with a specified
                                  orientation, to the right (theta* = 0), from three starts
  docs/img/fig3b_obstacles.png    Fig. 3b: a crossing that avoids five (static) robots,
                                  beside the same controller with no obstacle rule
  docs/img/fig5_moving_target.png Fig. 5a/5b: a rolling ball, (a) treated as a stationary
                                  target (its current position every frame) and (b) as a
                                  moving target f(t) (/ball/prediction) driven to at t*,
                                  drawn from t = 0 to the touch; t* is the intercept time
                                  computed at t = 0

Every run is a lockstep trial of SimNode + VisionTrackerNode +
MotionControllerNode + RadioBridgeNode (+ BallFilterNode for Fig. 5), as in
bench/motion.py, with the real BagRecorderNode in the same executor (every
contract topic, no camera images) and a small node that publishes one
/figures/run marker per trial (its sim-time range, setup and outcome; see
bench/figure_bags.py). One bag per graph, in --bags (default bags/figures):
fig3a.mcap (three runs), fig3b_avoid.mcap, fig3b_straight.mcap,
fig5_chase.mcap, fig5_intercept.mcap. The PNGs are then drawn from those bags
only; --from-bags DIR redraws them without running the simulator.

The field is drawn to scale (walls, goals, centre line), our robot's path
with heading ticks every 0.1 s (and its outline every 0.5 s), obstacles with
their clearance circles, the ball and its path. --ctrl as in bench/motion.py.
"""
from __future__ import annotations

import argparse
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import motion as bench
from common import IMG, ROOT, progress
from figure_bags import FIGURE_BAGS, RUN_TOPIC, RUN_TYPE, bag_paths, draw_from_bags, run_message

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node
from rclpy.parameter import Parameter

from cmsoccer_control.bag_recorder_node import BagRecorderNode
from cmsoccer_control.motion_controller_node import PARAMS as CTRL_PARAMS
from cmsoccer_control.weights import load_weights
from cmsoccer_msgs_py import topics

NS = bench.NS
BAGS = ROOT / "bags" / "figures"
CLEARANCE = next(p.default for p in CTRL_PARAMS if p.name == "obstacle_clearance")
WEIGHTS_FILE = bench.WEIGHTS_FILE


class StillBallTrial(bench.Trial):
    """Drive to a ball at rest with theta*: the target is the ball's trajectory f(t), here constant.

    As the team node does for the ball: a ball is always a moving target
    (controller parameter c, not c_stationary), whether it rolls or not.
    """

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

    def _target(self, g, f):
        ball = (*self.ball_xy, self.theta)
        g.bench.target(f.ns, [ball, ball], [f.ns, f.ns + 3 * bench.NS])

    def begin(self, g, f):
        self._target(g, f)

    def step(self, g, f, t):
        self._target(g, f)
        me, ball = f.ours[0], f.ball
        self.ball_traj.append((t, *ball[:2]))
        if self.t_touch is None and math.hypot(me[0] - ball[0], me[1] - ball[1]) <= bench.TOUCH:
            self.t_touch = t
        return self.t_touch is not None and t >= self.t_touch + self.after


# ------------------------------------------------------------------ recording

class RunMarker(Node):
    """Publishes one /figures/run marker (figure_bags.run_message) per finished trial."""

    def __init__(self, ctx):
        super().__init__("figure_runs", context=ctx)
        self.pub = self.create_publisher(DiagnosticStatus, RUN_TOPIC, topics.STATE_QOS)


@dataclass
class RunSpec:
    """One run of a figure: its name in the bag, the trial, and what of it goes into the marker."""

    name: str
    trial: bench.Trial
    info: Callable[[Any], dict[str, Any]]


def _connected(rec: BagRecorderNode, marker: RunMarker) -> bool:
    """The recorder matched every publisher of its topics in the graph, the marker's too, and truth arrives."""
    subs = all(s.get_publisher_count() >= rec.count_publishers(s.topic_name) for s in rec.subscriptions)
    return (subs and marker.pub.get_subscription_count() >= 1 and rec.writer is not None
            and rec.writer.counts()[topics.TRUTH_BALL.name] > 0)


def record(bag: Path, figure: str, runs: list[RunSpec], **graph_kw) -> Path:
    """The runs one after another in one graph (bench.with_graph), recorded by BagRecorderNode into `bag`.

    The recorder and a RunMarker join the graph's executor once the sim is
    running; the trials start when the recorder has matched every publisher.
    After each trial its marker carries [t0, last frame] in sim ns. The
    recorder names its file by date and seed: it records into a temporary
    folder beside `bag`, and the closed file is moved to `bag`.
    """
    bag.parent.mkdir(parents=True, exist_ok=True)
    made: list[BagRecorderNode] = []

    def fn(g: bench.Graph) -> None:
        rec = BagRecorderNode(context=g.ctx, parameter_overrides=[
            Parameter("folder", value=tmp), Parameter("image_every", value=0),
            Parameter("seed", value=int(graph_kw.get("seed", 0))),
            Parameter("topics", value=["*", f"{RUN_TOPIC}:{RUN_TYPE}"])])
        made.append(rec)
        marker = RunMarker(g.ctx)
        for n in (rec, marker):
            g.nodes.append(n)   # Graph.close destroys it, which finishes the bag
            g.ex.add_node(n)
        if rec.error:
            raise RuntimeError(rec.error)
        g.spin_until(lambda: _connected(rec, marker), 30.0)
        for i, spec in enumerate(runs, 1):
            tr = g.run(spec.trial)
            if not tr.traj:
                raise RuntimeError(f"{figure}/{spec.name}: void before t = 0 ({tr.void})")
            t0 = round(tr.t0 * NS)
            marker.pub.publish(run_message(figure, spec.name, t0, round((tr.t0 + tr.traj[-1][0]) * NS),
                                           {"void": tr.void, **spec.info(tr)}))
            g.spin_until(lambda: rec.writer is None or rec.writer.counts()[RUN_TOPIC] >= i, 30.0)
            if rec.error:
                raise RuntimeError(rec.error)

    with tempfile.TemporaryDirectory(prefix=".recording-", dir=bag.parent) as tmp:
        bench.with_graph(f"{figure}/{bag.stem}", fn, **graph_kw)
        rec = made[0]
        if rec.error or rec.path is None:
            raise RuntimeError(f"recording {bag} failed: {rec.error}")
        rec.path.replace(bag)
    progress(f"recorded {bag} ({bag.stat().st_size / 1e6:.2f} MB)")
    return bag


def fl(xs) -> list[float] | None:
    return None if xs is None else [float(x) for x in xs]


def still_ball_info(tr: StillBallTrial) -> dict[str, Any]:
    return {"start": fl(tr.robot), "ball": fl(tr.ball_xy), "theta": float(tr.theta), "t_touch": tr.t_touch}


def cross_info(label: str, clearance: float) -> Callable[[bench.CrossTrial], dict[str, Any]]:
    return lambda tr: {"label": label, "obstacle_clearance": float(clearance), "n_obstacles": len(tr.obstacles),
                       "goal": fl(tr.goal), "t_point": tr.t_point, "collisions": tr.collisions,
                       "min_dist": float(tr.min_dist)}


def ball_info(tr: bench.BallTrial) -> dict[str, Any]:
    c = tr.contact
    return {"mode": tr.mode, "theta": float(tr.theta), "ball0": fl(tr.ball0),
            "t_star0": None if tr.t_star0 is None else float(tr.t_star0), "target0": fl(tr.target0),
            "contact": None if c is None else [float(c[0]), c[1], float(c[2])]}


def record_fig3a(folder: Path, suffix: str, seed: int) -> None:
    ball = (0.0, 0.0)
    starts = [(0.55, 0.35, math.radians(-150.0)), (0.45, -0.40, math.radians(90.0)),
              (-0.15, 0.50, math.radians(0.0))]
    runs = [RunSpec(f"start{i}", StillBallTrial(s, ball, 0.0), still_ball_info) for i, s in enumerate(starts)]
    record(folder / f"fig3a{suffix}.mcap", "fig3a", runs, seed=seed, weights_file=WEIGHTS_FILE)


def record_fig3b(folder: Path, suffix: str, seed: int) -> None:
    start, goal = (-1.15, -0.05, 0.0), (1.15, 0.1, 0.0)
    obstacles = [(-0.65, -0.02), (-0.25, 0.12), (-0.2, -0.18), (0.25, 0.05), (0.7, 0.12)]
    clearance = float(bench.EXTRA_CTRL.get("obstacle_clearance", CLEARANCE))
    record(folder / f"fig3b_avoid{suffix}.mcap", "fig3b",
           [RunSpec("avoid", bench.CrossTrial(start, goal, obstacles),
                    cross_info("with obstacle avoidance (paper 3.2)", clearance))],
           seed=seed, weights_file=WEIGHTS_FILE)
    record(folder / f"fig3b_straight{suffix}.mcap", "fig3b",
           [RunSpec("straight", bench.CrossTrial(start, goal, obstacles),
                    cross_info("baseline: no obstacle rule (obstacle_clearance 0)", 0.0))],
           seed=seed, weights_file=WEIGHTS_FILE, ctrl={"obstacle_clearance": 0.0})


def fig5_ball0() -> tuple[float, float, float, float]:
    """The ball at t = 0: (-0.45, 0.45) rolling at 0.9 m/s towards -40 deg; placed settle frames earlier."""
    speed, head, settle = 0.9, math.radians(-40.0), 12 * bench.FRAME
    u = (math.cos(head), math.sin(head))
    v0 = speed + 0.4 * settle
    back = v0 * settle - 0.2 * settle ** 2
    return (-0.45 - u[0] * back, 0.45 - u[1] * back, u[0] * v0, u[1] * v0)


def record_fig5(folder: Path, suffix: str, seed: int, weights) -> None:
    robot = (0.55, -0.45, math.radians(100.0))
    for mode in ("chase", "intercept"):
        record(folder / f"fig5_{mode}{suffix}.mcap", "fig5",
               [RunSpec(mode, bench.BallTrial(robot, fig5_ball0(), 0.0, mode, weights), ball_info)],
               seed=seed, ball_filter=True, weights_file=WEIGHTS_FILE)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--from-bags", metavar="DIR", help="only redraw the PNGs from the bags in DIR (no simulator)")
    ap.add_argument("--bags", default=str(BAGS), help="folder the runs are recorded to (default bags/figures)")
    ap.add_argument("--img", default=str(IMG), help="folder for the PNGs (default docs/img)")
    ap.add_argument("--weights", default=str(bench.WEIGHTS_FILE))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", default="3a,3b,5")
    ap.add_argument("--ctrl", default="", help="extra MotionControllerNode parameters, e.g. obstacle_clearance=0.22")
    args = ap.parse_args()
    t0 = time.perf_counter()
    suffix = ""
    figures = [f"fig{n}" for n in args.only.split(",") if n]
    unknown = [f for f in figures if f not in FIGURE_BAGS]
    if unknown:
        ap.error(f"--only: unknown figure(s) {unknown}; choose from 3a, 3b, 5")
    folder = Path(args.from_bags or args.bags)
    if not args.from_bags:
        for item in filter(None, args.ctrl.split(",")):
            k, _, v = item.partition("=")
            bench.EXTRA_CTRL[k] = bench.parse_value(v)
        global WEIGHTS_FILE
        WEIGHTS_FILE = args.weights
        weights = load_weights(args.weights)
        for f in figures:
            progress(f"figure {f}")
            if f == "fig3a":
                record_fig3a(folder, suffix, args.seed)
            elif f == "fig3b":
                record_fig3b(folder, suffix, args.seed)
            else:
                record_fig5(folder, suffix, args.seed, weights)
    missing = [str(p) for f in figures for p in bag_paths(folder, f, suffix) if not p.exists()]
    if missing:
        ap.error(f"no bag {', '.join(missing)} (record them with python bench/figures.py --bags {folder})")
    for out in draw_from_bags(folder, Path(args.img), figures, suffix):
        progress(f"wrote {out} from the bags in {folder}")
    if not args.from_bags:
        stats = bench.GRAPH_STATS
        bad = [(n, s["lockstep_timeouts"]) for n, s in stats if s["lockstep_timeouts"]]
        print(f"figures done in {time.perf_counter() - t0:.0f} s; lockstep timeouts: "
              f"{sum(s['lockstep_timeouts'] for _, s in stats)} {bad if bad else ''}")


if __name__ == "__main__":
    main()
