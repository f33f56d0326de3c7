"""Benchmark of ball_filter.predict_trajectory: microseconds for a 2 s, 60-step prediction.

    python bench/predict_speed.py [--repeat N]

Target: under 0.3 ms a call (the team node predicts once a frame). Baseline
in the same run: a straight line over the same 60 steps in numpy, no
friction and no walls (what the ball filter's prediction costs beyond it).
Four starts: still, slow, fast, and one that bounces off a wall.
Moved here from test/test_ball_filter.py, where a wall-clock assertion
failed on a host with heavy CPU steal (503 us).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from common import progress, table  # noqa: I001

from cmsoccer_control.ball_filter import predict_trajectory

HORIZON, DT = 2.0, 1.0 / 30.0  # the baseline's steps; predict_trajectory keeps its own physics defaults
CASES = {"still": (0.0, 0.0, 0.0, 0.0), "slow": (0.0, 0.3, 0.5, 0.2), "fast": (0.0, 0.0, 1.0, 0.5),
         "bounce": (0.5, 0.5, 3.0, 2.0)}
TARGET_US = 300.0


def straight_line(x, y, vx, vy, horizon=HORIZON, dt=DT):
    k = np.arange(1, round(horizon / dt) + 1)[:, None] * dt
    return np.array([x, y]) + k * np.array([vx, vy])


def best_us(fn, args, repeat: int) -> float:
    """Best of 5 runs of `repeat` calls, microseconds per call."""
    fn(*args)
    runs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn(*args)
        runs.append((time.perf_counter() - t0) / repeat * 1e6)
    return min(runs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=200, help="calls per timed run")
    a = ap.parse_args()
    rows = []
    for name, c in CASES.items():
        progress(f"timing {name}")
        ours = best_us(predict_trajectory, (*c, HORIZON, DT), a.repeat)
        base = best_us(straight_line, c, a.repeat)
        rows.append([name, f"{ours:.1f}", f"{base:.1f}", f"{ours / base:.1f}x",
                     "yes" if ours < TARGET_US else "NO"])
    print(table(["start", "predict_trajectory us", "straight line us", "ratio", f"< {TARGET_US:g} us"], rows))


if __name__ == "__main__":
    main()
