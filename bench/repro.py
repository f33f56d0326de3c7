#!/usr/bin/env python3
"""Is the in-process lockstep graph reproducible? Scenario c's interception trials, played twice.

    python bench/repro.py [--n N] [--seed S] [--runs R] [--jobs J]

Each run is a separate process (its own ROS_DOMAIN_ID) that builds a fresh
bench/motion.py Graph (SimNode in lockstep, vision, the real BallFilterNode,
one MotionControllerNode, the radio bridge) and plays the same N seeded
moving-ball trials in intercept mode, as `python bench/motion.py --only c`
does. Per trial it keeps our robot's truth trajectory, exactly, and per frame
how many frames old the target was that the controller acted on (the target
is f(t) from /ball/prediction: the prediction built from camera frame k reaches the
controller only after it has answered frame k, through vision, the ball
filter and the bench node). It prints each run's successes, the trials whose
trajectories differ from run 1's and the first frame where they do, the
target ages, and each run's counters that depend on wall time (lockstep
timeouts, the radio bridge's deadline flushes) or on the order of callbacks
(bench frames handled after the sim had stepped on). Exit status 0 if every
trial is the same in every run, 1 if one differs (or on an error), 3 if a
run failed (its output is kept), 2 for bad arguments, 130 / 143 when
stopped by Ctrl-C / SIGTERM (the runs are stopped too).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from common import progress, table

HERE = Path(__file__).resolve().parent


def worker(n: int, seed: int, out: str, tag: str) -> None:
    """One run, in this process: the trials, then one JSON line per trial and the graph's stats."""
    import motion as MB   # imports rclpy: after the parent chose this process's ROS_DOMAIN_ID
    from cmsoccer_msgs_py import convert

    weights = MB.load_weights(MB.WEIGHTS_FILE)
    specs = MB.ball_trials(n, seed + 3)        # the trials bench/motion.py's scenario c plays for --seed
    g = MB.Graph(ball_filter=True, seed=seed, weights_file=MB.WEIGHTS_FILE)
    ages: list = []
    frame_ns = MB.NS // 30
    for sub in g.ctrl.subscriptions:   # wrap the controller's camera-frame callback to read its target's age
        if sub.topic_name.endswith("vision/yellow"):
            inner = sub.callback

            def on_frame(msg, inner=inner):
                tm = g.ctrl.target_msg
                if tm is not None:
                    d = convert.ns_from_stamp(msg.header.stamp) - convert.ns_from_stamp(tm.header.stamp)
                    ages.append(int(round(d / frame_ns)))
                inner(msg)
            sub.callback = on_frame
    prog = MB.Progress(f"run {tag}", n)
    with open(out, "w") as f:
        for i, (r, b, _) in enumerate(specs, 1):
            ages.clear()
            tr = g.run(MB.BallTrial(r, b, 0.0, "intercept", weights))
            f.write(json.dumps({"trial": i - 1, "success": tr.success, "traj": tr.traj,
                                "ages": dict(Counter(ages))}) + "\n")
            prog(i)
        f.write(json.dumps({"stats": g.close()}) + "\n")


def load(path: str):
    trials, stats = [], None
    with open(path) as f:
        for line in f:
            d = json.loads(line)
            if "stats" in d:
                stats = d["stats"]
            else:
                trials.append(d)
    return trials, stats


def first_difference(a, b):
    """The first frame (index, t) where two truth trajectories differ, or None."""
    for k, (p, q) in enumerate(zip(a, b)):
        if p != q:
            return k, p[0]
    if len(a) != len(b):
        k = min(len(a), len(b))
        return k, (a[k] if len(a) > k else b[k])[0]
    return None


def compare(runs):
    """Table rows (one per run) and {run: [(trial, (frame, t)), ...]} of the runs whose trials differ from run 1's
    ((trial, None): the first trial one of the two runs did not play).

    `runs` is a list of `load` results: (trials, stats).
    """
    ref = runs[0][0]
    rows, bad = [], {}
    for k, (trials, stats) in enumerate(runs):
        diff = [] if k == 0 else [(i, first_difference(a["traj"], b["traj"]))
                                  for i, (a, b) in enumerate(zip(ref, trials))]
        diff = [(i, d) for i, d in diff if d is not None]
        if k > 0 and len(trials) != len(ref):   # a run that played fewer or more trials differs there
            diff.append((min(len(trials), len(ref)), None))
        if diff:
            bad[k + 1] = diff
        ages = Counter()
        for tr in trials:
            ages.update({int(a): c for a, c in tr["ages"].items()})
        total = sum(ages.values())
        age_txt = ", ".join(f"{a}: {100.0 * c / total:.1f} %" for a, c in sorted(ages.items())) if total else "-"
        rows.append([k + 1, len(trials), sum(tr["success"] for tr in trials),
                     "-" if k == 0 else len(diff), age_txt, stats["lockstep_timeouts"],
                     stats["deadline_flushes"], stats["late_bench_frames"], stats["frames"],
                     f"{stats['wall_s']:.0f}"])
    return rows, bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=200, help="trials per run (default 200, as bench/motion.py)")
    ap.add_argument("--seed", type=int, default=1, help="bench/motion.py's --seed (default 1)")
    ap.add_argument("--runs", type=int, default=2, help="runs to compare (default 2)")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time (default 2)")
    ap.add_argument("--worker", nargs=2, metavar=("OUT", "TAG"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.n < 1 or args.runs < 2 or args.jobs < 1:
        ap.error("--n must be >= 1, --runs >= 2, --jobs >= 1")
    if args.worker:
        worker(args.n, args.seed, *args.worker)
        return 0
    t0 = time.perf_counter()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))   # a SIGTERM runs the cleanup below too
    print(f"bench/repro.py --n {args.n} --seed {args.seed} --runs {args.runs} --jobs {args.jobs}")
    base = int(os.environ["ROS_DOMAIN_ID"])   # common.py set one for this process if none was given
    tmp = tempfile.mkdtemp(prefix="cmsoccer_repro_")
    outs = [os.path.join(tmp, f"run{k + 1}.jsonl") for k in range(args.runs)]
    pending, running, failed = list(range(args.runs)), [], []
    try:
        while pending or running:
            while pending and len(running) < args.jobs:
                k = pending.pop(0)
                # domains 1-101 (the range safe on Linux), one per run, none the default 0
                env = dict(os.environ, ROS_DOMAIN_ID=str(1 + (base + k) % 101))
                cmd = [sys.executable, str(HERE / "repro.py"), "--n", str(args.n), "--seed", str(args.seed),
                       "--worker", outs[k], str(k + 1)]
                progress(f"run {k + 1}: starting (ROS_DOMAIN_ID {env['ROS_DOMAIN_ID']})")
                # the worker's stdout (pybullet's banner) goes to stderr: stdout keeps only the table
                running.append((k, subprocess.Popen(cmd, env=env, stdout=sys.stderr)))
            time.sleep(0.5)
            for k, proc in list(running):
                if proc.poll() is not None:
                    running.remove((k, proc))
                    if proc.returncode != 0:
                        failed.append(k + 1)
                    progress(f"run {k + 1}: exit {proc.returncode}")
        if failed:
            return 3
        rows, bad = compare([load(p) for p in outs])
    finally:   # Ctrl-C, SIGTERM or an error: no run is left behind, and the outputs only if one failed
        for _, proc in running:
            proc.terminate()
        for _, proc in running:
            proc.wait()
        if failed:
            print(f"runs {failed} failed; their output is in {tmp}", file=sys.stderr)
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print()
    print(table(["run", "trials", "successes", "trials differing from run 1",
                 "target age at the controller, frames: share of frames", "lockstep timeouts",
                 "deadline flushes", "late bench frames", "frames", "wall s"], rows))
    for k, diff in bad.items():
        i, where = diff[0]
        at = "which one of the two runs did not play" if where is None else \
            f"from frame {where[0]} (t = {where[1]:.3f} s)"
        print(f"\nrun {k}: {len(diff)} trials differ from run 1; the first is trial {i}, {at}")
    if not bad:
        print(f"\nevery trial's truth trajectory is identical in all {args.runs} runs")
    print(f"\ntotal wall time {time.perf_counter() - t0:.0f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
