"""How accurately does the active robot push a resting ball along theta*? The pure core, no ROS.

    python bench/push.py [--n 100] [--seed 1] [--variant NAME:k=v,k=v ...] [--png docs/img/bench_push.png]

A pass or a shot is a push: our robots have no kicker. The robot is a cylinder and the
contacts have no friction, so the ball leaves along the line from the robot's centre to
the ball's centre at contact, whatever the robot's heading. What decides where a pass
goes is therefore where the robot's centre is when it meets the ball, not which way it
faces; bench/motion.py's "touch facing within 20 deg" measures the heading.

Each trial (seeded, the same trials for every variant): a resting ball at a random point
of the middle of the field, one robot 0.3-0.9 m from it at a random bearing and heading
(within |x| <= 1.2 m, |y| <= 0.55 m),
and a random theta*; the other robots parked along the side walls. The robot is driven as
the team drives its active robot: `motion.control_step` on the ball's predicted path
(`ball_filter.predict_trajectory`) with theta*, its commands acting 17 ms after the
frame, two frames in three (as bench/quick_match.py). Recorded, 4 frames (0.13 s) after
the first contact: the angle between the ball's velocity and theta* (the push error), the
ball's speed; the time to the contact and the robot's heading error there. A trial with no
contact within 4 s counts as not touched (and as a miss in "within 10 / 20 deg"); the
medians are over the touched trials.

Every run plays the default ControlParams first (the baseline), then each --variant
(ControlParams overrides), and prints one table of all of them. (Commit 6e30319 had
extra approach knobs, tried with this benchmark and removed; docs/team_play.md, "Where a clean push sends the ball".)
"""
from __future__ import annotations

import argparse
import math
import shlex

import numpy as np

from common import parse_value, progress, pyplot, table  # noqa: I001
from quick_match import APPLY_STEP  # physics steps before a frame's commands act, as in the quick match

from cmsoccer_control.ball_filter import predict_trajectory
from cmsoccer_control.motion import ControlParams, control_step
from cmsoccer_control.team_plan import DT, TeamParams
from cmsoccer_control.weights import load_weights
from cmsoccer_msgs_py.field import HALF_LENGTH, HALF_WIDTH, wrap_angle
from cmsoccer_msgs_py.paths import config_file
from cmsoccer_sim.match_stats import touch_reach
from cmsoccer_sim.world import World, WorldParams

AFTER = 4             # frames after the first contact at which the ball's velocity is read
SECONDS = 4.0         # per trial
ROBOT = ("yellow", 1)


def trial_setups(n: int, seed: int) -> list[tuple]:
    """(ball x, y, robot x, y, phi, theta*) of n seeded trials."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        bx, by = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
        d, a = rng.uniform(0.3, 0.9), rng.uniform(-math.pi, math.pi)
        rx, ry = bx + d * math.cos(a), by + d * math.sin(a)
        phi, th_star = rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi)
        if abs(rx) <= 1.2 and abs(ry) <= 0.55:   # clear of the walls and of the parked robots
            out.append((bx, by, rx, ry, phi, th_star))
    return out


def play(setups, ctrl: ControlParams) -> list:
    """One result per setup: None (no contact) or (push error deg, ball speed, contact time, heading error deg
    at the contact)."""
    world = World(WorldParams())
    for team in ("yellow", "blue"):
        for i in range(5):
            world.place_robot(team, i, -1.2 + 0.3 * i, 0.68 if team == "blue" else -0.68, 0.0)
    steps = max(1, round(DT / world.params.physics_dt))
    reach = touch_reach(0.005)
    horizon = TeamParams().horizon   # the ball path the team hands its active robot
    results = []
    for bx, by, rx, ry, phi, th_star in setups:
        world.place_ball(bx, by)
        world.place_robot(*ROBOT, rx, ry, phi)
        world.step()
        pending, contact, res = None, None, None
        for k in range(int(SECONDS / DT)):
            pose = world.robot_pose(*ROBOT)
            x, y, vx, vy = world.ball_state()
            if contact is not None and k - contact == AFTER:
                res = (abs(math.degrees(wrap_angle(math.atan2(vy, vx) - th_star))), math.hypot(vx, vy),
                       contact * DT, abs(math.degrees(wrap_angle(contact_phi - th_star))))
                break
            if k % 3 != 2:   # the radio's 20 Hz
                path = np.vstack([[x, y], predict_trajectory(x, y, vx, vy, horizon, DT)])
                out = control_step(pose, np.column_stack([path, np.full(len(path), th_star)]), np.zeros((0, 2)),
                                   ctrl)
                pending = (out.v_l, out.v_r)
            for s in range(steps):
                if s == APPLY_STEP and pending is not None:
                    world.set_wheels(*ROBOT, *pending)
                world.step()
            if contact is None:
                x2, y2, _, _ = world.ball_state()
                p2 = world.robot_pose(*ROBOT)
                if math.hypot(p2[0] - x2, p2[1] - y2) < reach:
                    contact, contact_phi = k + 1, p2[2]   # the state after frame k's steps is frame k + 1's
        world.set_wheels(*ROBOT, 0.0, 0.0)
        world.place_robot(*ROBOT, 1.0, -0.68, 0.0)
        results.append(res)
    world.close()
    return results


def summarize(results) -> dict:
    ok = [r for r in results if r is not None]
    err = np.array([r[0] for r in ok])
    pct = lambda a, q: float(np.percentile(a, q)) if len(a) else math.nan
    # within 10 / 20 deg: of all trials (a trial with no contact is a miss), as the chart's curves
    return dict(touched=len(ok) / len(results), err_med=pct(err, 50), err_p75=pct(err, 75),
                within10=float(np.sum(err < 10.0)) / len(results),
                within20=float(np.sum(err < 20.0)) / len(results),
                speed=pct([r[1] for r in ok], 50), t=pct([r[2] for r in ok], 50),
                heading=pct([r[3] for r in ok], 50), errors=err)


def parse_variant(text: str) -> tuple[str, dict]:
    """'NAME:k=v,k=v' or 'k=v,k=v' (named by itself) -> (name, ControlParams overrides)."""
    name, _, spec = text.rpartition(":")
    kw = {k: parse_value(v) for k, v in (kv.split("=", 1) for kv in spec.split(",") if kv)}
    return (name or spec), kw


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100, help="trials per variant")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variant", nargs="*", default=[], help="NAME:k=v,k=v ControlParams overrides")
    ap.add_argument("--png", default=None, help="the push errors' distribution per variant")
    a = ap.parse_args()
    weights = load_weights(config_file("motion_weights.yaml"))
    setups = trial_setups(a.n, a.seed)
    variants = [("default (baseline)", {})] + [parse_variant(v) for v in a.variant]
    rows, sums = [], []
    for name, kw in variants:
        progress(f"{name}: {a.n} trials")
        s = summarize(play(setups, ControlParams(weights=weights, field=(HALF_LENGTH, HALF_WIDTH), **kw)))
        sums.append((name, s))
        rows.append([name, f"{100 * s['touched']:.0f} %", f"{s['t']:.2f}", f"{s['err_med']:.1f}", f"{s['err_p75']:.1f}",
                     f"{100 * s['within10']:.0f} %", f"{100 * s['within20']:.0f} %", f"{s['speed']:.2f}",
                     f"{s['heading']:.1f}"])
    variants_arg = " --variant " + " ".join(shlex.quote(v) for v in a.variant) if a.variant else ""
    print(f"# python bench/push.py --n {a.n} --seed {a.seed}{variants_arg}")
    print(table(["variant", "touched in 4 s", "median time to contact (s)", "push error median (deg)", "p75",
                 "within 10 deg (of all)", "within 20 deg (of all)", "ball speed median (m/s)",
                 "heading error at contact, median (deg)"], rows))
    if a.png:
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7, 4))
        for name, s in sums:
            e = np.sort(s["errors"])
            ax.step(e, np.arange(1, len(e) + 1) / a.n, where="post",
                    label=f"{name} ({100 * s['touched']:.0f} % touched)")
        ax.set_xlabel("push error: ball direction - theta* (deg), 0.13 s after contact")
        ax.set_ylabel("fraction of trials")
        ax.set_xlim(0, 90)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"pushing a resting ball along theta*, {a.n} trials")
        fig.tight_layout()
        fig.savefig(a.png, dpi=110)
        progress(f"wrote {a.png}")


if __name__ == "__main__":
    main()
