#!/usr/bin/env python3
"""Calibrate the weights of T_hat = w_d d + w_alpha alpha + w_gamma gamma in the simulator, through the real nodes.

    python bench/calibrate.py [--n 200] [--seed 11] [--limit 8] [--fit point|pose] [--dry-run]
                              [--ctrl k=v,...] [--out FILE]

Drives yellow robot 0 (SimNode lockstep + VisionTrackerNode +
MotionControllerNode with its default parameters + RadioBridgeNode, one
in-process executor; see bench/motion.py) from a standstill at a random pose
to --n random targets (x*, y*, theta*), measures from /sim/truth the time T
until it is within 2 cm of the point (and, separately, until it is also
within 10 deg of theta*), computes the features (d, alpha-cost, gamma) from
the true start pose exactly as cmsoccer_control.motion.time_estimate does
(it is called with unit weights), and fits the three weights by non-negative
least squares (scipy.optimize.nnls) on the trials that arrived within
--limit s. Prints the fit and the median |T_hat - T| / T with the weights in
the file before and with the new ones (in-sample and 2-fold cross-validated),
then writes config/motion_weights.yaml (unless --dry-run; --out elsewhere)
with a comment line stating the fit, N, date and command.

Which time is fitted (--fit, default point): the time to reach the POINT.
T_hat is what interception (paper 3.3) uses to find t*, the first time the
robot can be at f(t); the moving-target controller then drives through the
point at speed with no final turn, and the paper's w_gamma gamma term already
prices lining up with theta* on the way in (the theta' rule). The in-place
turn that final_align adds after arriving (beyond the paper) is not a term of
T_hat; fitting it into w_gamma would make t* late for every intercept. The
pose-time fit is printed beside it for comparison.

Writes docs/img/calibration.png (T_hat against T, before and after).
"""
from __future__ import annotations

import argparse
import datetime
import shlex
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

import motion as bench  # bench/motion.py: the graph and the trials
from common import IMG, progress, pyplot, table  # noqa: I001

from cmsoccer_control.motion import TimeWeights
from cmsoccer_control.weights import KEYS, load_weights, save_weights


def predict(w, X):
    return X @ np.array([w.w_d, w.w_alpha, w.w_gamma])


def median_rel(w, X, T):
    return float(np.median(np.abs(predict(w, X) - T) / T)) if len(T) else float("nan")


def fit(X, T):
    coef, _ = nnls(X, T)
    return TimeWeights(*map(float, coef))


def cross_validated(X, T, seed=0):
    """Median relative error of 2-fold cross-validation (each half predicted by the other half's fit)."""
    idx = np.random.default_rng(seed).permutation(len(T))
    halves = (idx[: len(T) // 2], idx[len(T) // 2:])
    errs = []
    for a, b in (halves, halves[::-1]):
        w = fit(X[a], T[a])
        errs.extend(np.abs(predict(w, X[b]) - T[b]) / T[b])
    return float(np.median(errs))


HEADER = ("T_hat = w_d d + w_alpha alpha + w_gamma gamma (paper section 3.1), loaded by the motion\n"
          "controllers and the team node. Written by bench/calibrate.py, which measures the weights in the\n"
          "simulator through the real nodes (before the first calibration they were the theoretical 1.0,\n"
          "0.05, 0.1 for a 1 m/s robot with a 0.10 m wheel base, see cmsoccer_control/motion.py).")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=200, help="random targets (>= 100 for a calibration)")
    ap.add_argument("--seed", type=int, default=11, help="trial seed (bench/motion.py evaluates on seed 1)")
    ap.add_argument("--limit", type=float, default=8.0, help="s of sim time per target")
    ap.add_argument("--fit", choices=("point", "pose"), default="point", help="which time the weights fit")
    ap.add_argument("--out", default=str(bench.WEIGHTS_FILE), help="weights file to write")
    ap.add_argument("--dry-run", action="store_true", help="print the fit, write nothing")
    ap.add_argument("--ctrl", default="", help="MotionControllerNode parameters to calibrate with, e.g. c=0.25 "
                    "(the default: the node's defaults)")
    args = ap.parse_args()
    t_wall = time.perf_counter()
    for item in filter(None, args.ctrl.split(",")):
        k, _, v = item.partition("=")
        bench.EXTRA_CTRL[k] = bench.parse_value(v)
    before = load_weights(bench.WEIGHTS_FILE)
    pairs = bench.pose_pairs(args.n, args.seed)
    trials = [bench.PoseTrial(s, t, before, args.limit) for s, t in pairs]
    bench.with_graph("calibrate", lambda g: bench.run_trials(g, trials, "calibrate"), seed=args.seed)
    name, stats = bench.GRAPH_STATS[-1]
    valid = [tr for tr in trials if tr.void is None]
    X_all = np.array([tr.features() for tr in valid])
    times = {"point": np.array([tr.t_point if tr.t_point is not None else np.nan for tr in valid]),
             "pose": np.array([tr.t_pose if tr.t_pose is not None else np.nan for tr in valid])}
    rows, fits = [], {}
    for kind in ("point", "pose"):
        ok = np.isfinite(times[kind]) & (times[kind] > 0)
        X, T = X_all[ok], times[kind][ok]
        w = fit(X, T)
        fits[kind] = (w, X, T)
        # beyond the paper, for comparison only: a constant term (latency, start-up, slow-down)
        Xc = np.column_stack([X, np.ones(len(T))])
        coef_c, _ = nnls(Xc, T)
        err_c = float(np.median(np.abs(Xc @ coef_c - T) / T))
        rows.append([f"time to reach the {kind}" + (" (written)" if kind == args.fit else ""), f"{ok.sum()}/{len(valid)}",
                     f"{w.w_d:.3f}", f"{w.w_alpha:.3f}", f"{w.w_gamma:.3f}",
                     f"{median_rel(before, X, T):.1%}", f"{median_rel(w, X, T):.1%}", f"{cross_validated(X, T):.1%}",
                     f"{coef_c[3]:.2f} s + ({coef_c[0]:.2f}, {coef_c[1]:.2f}, {coef_c[2]:.2f}): {err_c:.1%}"])
    w, X, T = fits[args.fit]
    err_before, err_after = median_rel(before, X, T), median_rel(w, X, T)
    print(f"bench/calibrate.py: {args.n} random targets, seed {args.seed}, limit {args.limit:g} s, "
          f"controller parameters {bench.EXTRA_CTRL or 'the defaults'}, "
          f"weights before ({bench.WEIGHTS_FILE.name}): w_d={before.w_d:g} w_alpha={before.w_alpha:g} "
          f"w_gamma={before.w_gamma:g}\n")
    print(table(["fitted time", "trials used", "w_d s/m", "w_alpha s/rad", "w_gamma s/rad",
                 "median |T_hat-T|/T before", "after (in-sample)", "after (2-fold CV)",
                 "with a constant term (not in the paper)"], rows))
    ks = [(k, v) for k, v in stats.items() if k in ("lockstep_timeouts", "deadline_flushes", "late_bench_frames")]
    print("\n" + ", ".join(f"{k} {v}" for k, v in ks) + f"; {stats['sim_s']:.0f} sim s in {stats['wall_s']:.0f} wall s")
    cmd = "python bench/calibrate.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    line = (f"fit {date}: w_d={w.w_d:.4g} w_alpha={w.w_alpha:.4g} w_gamma={w.w_gamma:.4g} by non-negative least "
            f"squares of the time to reach the {args.fit} ({'2 cm' if args.fit == 'point' else '2 cm, 10 deg'}) "
            f"on N={len(T)} of {args.n} random targets (seed {args.seed}; the rest did not arrive within "
            f"{args.limit:g} s); median |T_hat-T|/T {err_before:.1%} with the previous weights, {err_after:.1%} "
            f"with these; command: {cmd.strip()}"
            )
    print(f"\n{line}")
    if args.dry_run:
        print("--dry-run: nothing written")
    else:
        out = Path(args.out)
        save_weights(out, w, HEADER + "\n" + line)
        assert load_weights(out) == TimeWeights(**{k: float(f"{getattr(w, k):.6g}") for k in KEYS})
        print(f"wrote {out}")
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(9, 4), sharey=False)
    for ax, (wt, title) in zip(axs, [(before, f"before: w = ({before.w_d:.2f}, {before.w_alpha:.3f}, "
                                               f"{before.w_gamma:.3f}), median err {err_before:.0%}"),
                                     (w, f"after: w = ({w.w_d:.2f}, {w.w_alpha:.3f}, {w.w_gamma:.3f}), "
                                         f"median err {err_after:.0%}")]):
        ax.scatter(T, predict(wt, X), s=8)
        mx = float(max(T.max(), predict(wt, X).max(), 1.0))
        ax.plot([0, mx], [0, mx], "k--", lw=0.8)
        ax.set_xlabel(f"measured time to reach the {args.fit}, s")
        ax.set_ylabel("T_hat, s")
        ax.set_title(title, fontsize=8)
    fig.suptitle(f"T_hat calibration in the simulator (N = {len(T)})", fontsize=10)
    fig.tight_layout()
    img = IMG / "calibration.png"
    fig.savefig(img, dpi=110)
    progress(f"wrote {img}; wall {time.perf_counter() - t_wall:.0f} s")


if __name__ == "__main__":
    main()
