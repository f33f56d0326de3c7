#!/usr/bin/env python3
"""CPU cost of the motion-control core: `python bench/motion_cpu.py`.

Prints microseconds per call (median over repeats of timeit batches) for
control_step with 9 obstacles and for intercept over a 3 s horizon at 1/30 s,
beside a naive pure-Python intercept loop (one time_estimate per sample,
stopping at the first sample that satisfies T_hat <= t). Targets:
control_step <= 50 us, intercept <= 500 us.
"""
from __future__ import annotations

import math
import os
import statistics
import sys
import timeit

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

from cmsoccer_control.motion import (  # noqa: E402
    ControlParams, TimeWeights, avoid_obstacles, control_step, intercept, time_estimate,
)

DT, HORIZON = 1.0 / 30.0, 3.0
K = int(round(HORIZON / DT))
POSE = (-0.9, -0.1, 0.3)
# nine other robots (four team-mates, five opponents); two sit on the path
OBSTACLES = np.array([(-0.5, -0.05), (-0.2, 0.05), (0.3, 0.5), (0.4, -0.5), (0.9, 0.2),
                      (-1.1, 0.6), (1.2, -0.3), (0.0, -0.6), (-0.6, 0.55)])
# the same robots moving (velocity_obstacles: velocity cones)
MOVING = np.hstack([OBSTACLES, np.random.default_rng(0).uniform(-0.5, 0.5, OBSTACLES.shape)])
STATIONARY = (0.8, 0.1, 0.0)


def rolling(p0, vel):
    return lambda t: (p0[0] + vel[0] * t, p0[1] + vel[1] * t, 0.0)


BALL_TOWARDS = rolling((0.9, 0.4), (-0.6, -0.1))   # t* found about mid-horizon
BALL_AWAY = rolling((0.9, 0.4), (1.4, 0.0))        # no t* within 3 s: full scan
ARR_TOWARDS = np.array([BALL_TOWARDS(k * DT) for k in range(K + 1)])
ARR_AWAY = np.array([BALL_AWAY(k * DT) for k in range(K + 1)])


def naive_intercept(pose, f, weights=TimeWeights(), dt=DT, horizon=HORIZON):
    """Pure-Python reference: step t, evaluate T_hat, stop at the first hit.

    f: a callable t -> (x, y, theta) or a sequence of samples at period dt.
    """
    k_max = int(math.floor(horizon / dt + 1e-9))
    if callable(f):
        samples = ((k, f(k * dt)) for k in range(1, k_max + 1))
    else:
        samples = enumerate(f[1: k_max + 1].tolist(), 1)
    target = None
    for k, target in samples:
        if time_estimate(pose, target, weights) <= k * dt:
            return k * dt, target
    return None, target


def per_call_us(stmt, repeat=11, min_time=0.02):
    """Median microseconds per call of `stmt` over `repeat` timeit batches."""
    timer = timeit.Timer(stmt)
    number, _ = timer.autorange()
    number = max(1, int(number * min_time / 0.2))
    return 1e6 * statistics.median(t / number for t in timer.repeat(repeat=repeat, number=number))


def main():
    p = ControlParams()
    t_tow = intercept(POSE, BALL_TOWARDS).t_star
    cases = [
        ("control_step  stationary, 9 obstacles",
         lambda: control_step(POSE, STATIONARY, OBSTACLES, p), 50),
        ("control_step  rolling ball (array), 9 obst",
         lambda: control_step(POSE, ARR_TOWARDS, OBSTACLES, p), 50),
        ("control_step  rolling ball (callable), 9 obst",
         lambda: control_step(POSE, BALL_TOWARDS, OBSTACLES, p), None),
        ("control_step  rolling ball, 9 moving (cones)",
         lambda: control_step(POSE, ARR_TOWARDS, MOVING, p), 50),
        ("avoid_obstacles  9 obstacles",
         lambda: avoid_obstacles(POSE, 0.1, OBSTACLES, 0.16, max_range=1.7), None),
        ("avoid_obstacles  9 moving (velocity cones)",
         lambda: avoid_obstacles(POSE, 0.1, MOVING, 0.16, max_range=1.7, speed=1.0), None),
        ("time_estimate  one target", lambda: time_estimate(POSE, STATIONARY), None),
        (f"intercept  array, t*={t_tow:.2f} s", lambda: intercept(POSE, ARR_TOWARDS), 500),
        ("intercept  array, no t* (full 3 s)", lambda: intercept(POSE, ARR_AWAY), 500),
        (f"intercept  callable, t*={t_tow:.2f} s", lambda: intercept(POSE, BALL_TOWARDS), 500),
        ("intercept  callable, no t* (full 3 s)", lambda: intercept(POSE, BALL_AWAY), 500),
        (f"naive loop  array, t*={t_tow:.2f} s", lambda: naive_intercept(POSE, ARR_TOWARDS), None),
        ("naive loop  array, no t* (full 3 s)", lambda: naive_intercept(POSE, ARR_AWAY), None),
        (f"naive loop  callable, t*={t_tow:.2f} s",
         lambda: naive_intercept(POSE, BALL_TOWARDS), None),
        ("naive loop  callable, no t* (full 3 s)", lambda: naive_intercept(POSE, BALL_AWAY), None),
    ]
    for f in (BALL_TOWARDS, ARR_TOWARDS):   # the baseline agrees with intercept
        assert abs(naive_intercept(POSE, f)[0] - t_tow) < 1e-9
    assert naive_intercept(POSE, ARR_AWAY)[0] is None and not intercept(POSE, ARR_AWAY).found
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}, horizon {HORIZON} s at "
          f"{DT:.4f} s ({K} samples)", file=sys.stderr)
    rows = []
    for i, (name, fn, target) in enumerate(cases, 1):
        print(f"[{i}/{len(cases)}] {name} ...", file=sys.stderr, flush=True)
        rows.append((name, per_call_us(fn), target))
    print(f"\n{'call':<48} {'us/call':>9} {'target':>8}  ok")
    for name, us, target in rows:
        ok = "" if target is None else ("yes" if us <= target else "NO")
        print(f"{name:<48} {us:9.1f} {'' if target is None else target:>8}  {ok}")
    us = dict((n, u) for n, u, _ in rows)
    for kind in ("array", "callable"):
        naive = us[f"naive loop  {kind}, no t* (full 3 s)"]
        ratio = naive / us[f"intercept  {kind}, no t* (full 3 s)"]
        print(f"full 3 s scan, {kind:<8}: vectorised intercept {ratio:.1f}x faster "
              "than the naive loop")


if __name__ == "__main__":
    main()
