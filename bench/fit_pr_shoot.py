"""Fit pr_shoot's parameters to the shots of quick matches (cmsoccer_control.pr_fit).

    python bench/quick_match.py --minutes 5 --seeds 1-48 --jobs 2 --selectors always_shoot \\
        --outcomes-csv runs/shots.csv
    python bench/fit_pr_shoot.py runs/shots.csv [more.csv ...] [--png docs/img/bench_pr_shoot_fit.png]

Reads every shot carried out (its open width w, distance D and whether it scored), and:
1. fits on the odd seeds and scores the even ones (held out), for the defaults and the fit:
   a fit that is no more likely than the defaults on unseen matches is not worth having;
2. fits on all the shots and prints the parameters as `--prob k=v` overrides for
   quick_match and as config/team.yaml lines;
3. prints (and plots) predicted against scored, by band of predicted Pr_shoot and by distance.

A shot counts as scored as quick_match --outcomes judges it (our goal within 5 s and before our next
touch). With --horizon H it counts as scored if our next goal came within H s of the release, whoever
touched the ball in between, and before the opponent's (the CSV's next_goal column): a Pr_shoot that
credits a push with the goal it leads to, which is what a "shot" from far out is in a world where the
ball is pushed, not kicked.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import time

import numpy as np

from common import calibration_panel, progress, pyplot, table  # noqa: I001

from cmsoccer_control.pr_fit import fit_pr_shoot, log_likelihood
from cmsoccer_control.team_play import ProbabilityParams, pr_shoot_from
from cmsoccer_sim.match_stats import calibration

SHOOT_KEYS = ("shoot_max", "shoot_width_ref", "shoot_dist_free", "shoot_dist_scale", "shoot_blocked")


def read_shots(paths, horizon: float = 0.0):
    """(seed, w, D, scored) arrays of the shots in the CSV files; rows without features are skipped.
    horizon > 0: scored means next_goal <= horizon (see the module docstring)."""
    seeds, w, d, y = [], [], [], []
    for path in paths:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            if horizon > 0.0 and "next_goal" not in (reader.fieldnames or ()):
                raise SystemExit(f"{path} has no next_goal column (made before --horizon existed)")
            for row in reader:
                if row["action"] != "shoot" or row["width"] in ("", "nan") or row["distance"] in ("", "nan"):
                    continue
                seeds.append(int(row["seed"]))
                w.append(float(row["width"]))
                d.append(float(row["distance"]))
                y.append(float(row["next_goal"]) <= horizon if horizon > 0.0 else row["result"] == "scored")
    if not seeds:
        raise SystemExit(f"no shots with features in {', '.join(paths)} (made with --outcomes-csv?)")
    return np.array(seeds), np.array(w), np.array(d), np.array(y)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--png", default="", help="calibration plot (e.g. docs/img/bench_pr_shoot_fit.png)")
    ap.add_argument("--horizon", type=float, default=0.0, metavar="H",
                    help="scored = our next goal within H s of the release, whoever touched the ball "
                         "(default 0: quick_match's own judgement, within 5 s and before our next touch)")
    a = ap.parse_args()
    if a.horizon < 0.0:
        ap.error("--horizon must be >= 0")
    seeds, w, d, y = read_shots(a.csv, a.horizon)
    label = f"goal within {a.horizon:g} s" if a.horizon > 0.0 else "scored within 5 s"
    base = ProbabilityParams()
    print(f"{len(y)} shots with features from {len(set(seeds))} matches, {int(y.sum())} scored "
          f"({y.mean():.3f}; {label})\n")

    t0 = time.monotonic()
    odd = seeds % 2 == 1
    progress(f"fitting on the {int(odd.sum())} shots of odd seeds ...")
    half = fit_pr_shoot(w[odd], d[odd], y[odd], base)
    held = [["defaults", f"{log_likelihood(pr_shoot_from(w[~odd], d[~odd], base), y[~odd]):.1f}"],
            ["fit on odd seeds", f"{log_likelihood(pr_shoot_from(w[~odd], d[~odd], half.params), y[~odd]):.1f}"],
            ["constant (odd seeds' rate)", f"{log_likelihood(np.full((~odd).sum(), y[odd].mean()), y[~odd]):.1f}"]]
    print(f"held out: log-likelihood of the {int((~odd).sum())} shots of even seeds\n")
    print(table(["Pr_shoot", "log L (higher is better)"], held))

    progress(f"fitting on all {len(y)} shots ...")
    fit = fit_pr_shoot(w, d, y, base)
    progress(f"fitted in {time.monotonic() - t0:.0f} s")
    print(f"\nfit on all: log L {fit.log_l:.1f} (defaults {fit.log_l_base:.1f})\n")
    print(table(["parameter", "default", "fit on odd seeds", "fit on all"],
                [[k, f"{getattr(base, k):.3g}", f"{getattr(half.params, k):.3g}", f"{getattr(fit.params, k):.3g}"]
                 for k in SHOOT_KEYS]))
    print("\nquick_match: --prob " + " ".join(f"{k}={getattr(fit.params, k):.3g}" for k in SHOOT_KEYS))

    p_base, p_fit = pr_shoot_from(w, d, base), pr_shoot_from(w, d, fit.params)
    edges = (0.0, 0.05, 0.1, 0.2, 0.4, 0.6, 1.0)
    cal = {name: [c for c in calibration(list(zip(p, y)), edges) if c[2]]   # non-empty bands, for table and plot
           for name, p in (("defaults", p_base), ("fit", p_fit))}
    print()
    print(table(["Pr_shoot", "band", "shots", "mean predicted", "scored"],
                [[name, f"{lo:.2f}-{hi:.2f}", n, f"{m:.3f}", f"{o:.3f}"]
                 for name, bands in cal.items() for lo, hi, n, m, o in bands]))
    d_edges = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 4.0)
    d_bins = [(lo, hi, (d >= lo) & (d < hi)) for lo, hi in zip(d_edges, d_edges[1:])]
    d_bins = [(lo, hi, m) for lo, hi, m in d_bins if m.any()]
    print()
    print(table(["D (m)", "shots", "scored", "defaults predict", "fit predicts"],
                [[f"{lo:.1f}-{hi:.1f}", int(m.sum()), f"{y[m].mean():.3f}", f"{p_base[m].mean():.3f}",
                  f"{p_fit[m].mean():.3f}"] for lo, hi, m in d_bins]))

    if a.png:
        plt = pyplot()
        fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
        calibration_panel(axs[0], cal, "Pr_shoot", label, f"{len(y)} shots, {int(y.sum())} scored")
        for j, (lo, hi, m) in enumerate(d_bins):
            axs[1].bar((lo + hi) / 2, y[m].mean(), width=0.4, color="lightsteelblue",
                       label="scored" if j == 0 else None)
        dd = np.linspace(0.0, 3.0, 60)
        for wv, ls in ((0.0, ":"), (0.1, "--"), (0.4, "-")):
            axs[1].plot(dd, pr_shoot_from(np.full_like(dd, wv), dd, fit.params), ls, color="goldenrod",
                        label=f"fit, w = {wv:g} rad")
        axs[1].set_xlabel("distance to goal centre D (m)")
        axs[1].set_ylabel("Pr_shoot")
        axs[1].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(a.png, dpi=110)
        progress(f"wrote {a.png}")


if __name__ == "__main__":
    main()
