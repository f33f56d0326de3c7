"""What becomes of the passes of quick matches, by their geometry (cmsoccer_control.pr_fit.fit_logistic).

    python bench/quick_match.py --minutes 5 --seeds 1-48 --jobs 2 --selectors paper --outcomes-csv runs/o.csv
    python bench/pass_outcomes.py runs/o.csv [more.csv ...] [--png docs/img/bench_pass_outcomes.png]

Reads every pass carried out (quick_match.OUTCOME_FEATURES: its length, the smallest lane gap of
an opponent between ball and receiver, how far back it goes, the nearest opponent's distance to
the ball and to the receiver) and what became of it (received, a team-mate's, lost, none), and:
1. prints the rates by band of each feature against the heuristic's mean Pr_pass there;
2. fits a logistic model of 'received' on the features on the odd seeds and scores the even ones
   (held out) against the heuristic Pr_pass of the same passes and a constant rate: features
   that do not raise the held-out log-likelihood do not tell a pass that arrives from one that
   does not;
3. prints the fit on all passes (slopes per unit of each clipped feature);
4. for CSVs that have them (since match_stats.flight), what the ball did after it left the
   passer, by pass length: how soon another robot touched it, how far it got, how far off the
   receiver it went;
5. for CSVs that have the receiver's time and the lane gaps (since they were recorded), fits
   pr_pass's own parameters (pr_fit.fit_pr_pass), held out as in 2, and prints them as
   `--prob k=v` overrides for quick_match, with predicted against received by band.
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from common import calibration_panel, progress, pyplot, table  # noqa: I001

from cmsoccer_control.pr_fit import PASS_GRID, fit_logistic, fit_pr_pass, log_likelihood, logistic
from cmsoccer_control.team_play import ProbabilityParams, pr_pass_from
from cmsoccer_sim.match_stats import calibration

# feature: (clip to [lo, hi] for the fit, band edges for the tables)
# (bands are [lo, hi); a feature that is inf, a lane with no opponent in it, gets a band of its own)
FEATURES = {
    "length": ((0.0, 3.0), (0.0, 0.3, 0.6, 1.0, 1.5, np.inf)),
    "lane_gap": ((0.0, 0.5), (0.0, 0.02, 0.1, 0.3, np.inf)),
    "back": ((-2.0, 2.0), (-np.inf, -0.5, -0.2, 0.0, 0.2, np.inf)),
    "ball_press": ((0.0, 1.0), (0.0, 0.15, 0.25, 0.4, 0.7, np.inf)),
    "receiver_press": ((0.0, 1.0), (0.0, 0.15, 0.25, 0.4, 0.7, np.inf)),
}


FLIGHT = ("after", "travel", "aim_error")   # what the ball did after the release (match_stats.flight)
PR_PASS = ("receiver_time",)                # with the lane gaps, pr_pass's own features


def read_passes(paths):
    """(seeds, matches, predicted Pr_pass, results, {feature: array}) of the passes in the CSV files;
    matches = the number of (selector, seed) pairs with a pass."""
    seeds, matches, pr, res, gaps = [], set(), [], [], []
    feats = {k: [] for k in (*FEATURES, *FLIGHT, *PR_PASS)}
    for path in paths:
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                if row["action"] != "pass":
                    continue
                if any(k not in row for k in FEATURES):
                    raise SystemExit(f"{path} has no pass features (made before they were recorded)")
                seeds.append(int(row["seed"]))
                matches.add((row["selector"], row["seed"]))
                pr.append(float(row["pr"]))
                res.append(row["result"])
                for k in (*FEATURES, *FLIGHT, *PR_PASS):
                    feats[k].append(float(row.get(k) or "nan"))
                gaps.append([float(g) for g in (row.get("lane_gaps") or "").split()])
    if not seeds:
        raise SystemExit(f"no passes in {', '.join(paths)} (made with --outcomes-csv?)")
    feats = {k: np.array(v) for k, v in feats.items()}
    feats["lane_gaps"] = np.full((len(gaps), max(map(len, gaps), default=0) or 1), np.inf)   # padded with inf
    for i, g in enumerate(gaps):
        feats["lane_gaps"][i, :len(g)] = g
    return np.array(seeds), len(matches), np.array(pr), np.array(res), feats


def goal_within(paths, horizon: float) -> list:
    """[(group, actions, followed by our goal within `horizon` s)] over the CSVs' actions, per
    selector: the shots, the passes, the passes forward and back (by `back`) and by length band."""
    groups: dict = {}
    for path in paths:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            if "next_goal" not in (reader.fieldnames or ()):
                raise SystemExit(f"{path} has no next_goal column (made before 6c3abd4)")
            for row in reader:
                hit = float(row["next_goal"]) <= horizon
                names = [row["action"]]
                if row["action"] == "pass":
                    names.append("pass back" if float(row["back"]) > 0.0 else "pass forward")
                    edges = FEATURES["length"][1]
                    band = [(lo, hi) for lo, hi in zip(edges, edges[1:]) if lo <= float(row["length"]) < hi]
                    names += [f"pass {lo:g}-{hi:g} m" for lo, hi in band]
                for name in (f"{row['selector']}: {n}" for n in names):
                    n, k = groups.get(name, (0, 0))
                    groups[name] = (n + 1, k + hit)
    return [(name, n, k) for name, (n, k) in groups.items()]


def print_flight(length_bands, feats, res) -> None:
    """What the ball did after it left the passer, by pass length (CSVs made since flight was recorded);
    length_bands: (label, mask) of the passes, as the feature table's."""
    after, travel, aim = feats["after"], feats["travel"], feats["aim_error"]
    have = np.isfinite(travel)
    if not have.all():
        print(f"\n({int((~have).sum())} passes from CSVs made before flight was recorded are left out below)")
    rows = []
    for label, band in length_bands:
        m = band & have
        if not m.any():
            continue
        moved = m & np.isfinite(aim)
        rows.append([label, int(m.sum()), f"{np.mean(after[m] == 0.0):.2f}",
                     f"{np.mean(after[m] <= 0.5):.2f}", f"{np.median(travel[m]):.2f}",
                     f"{np.mean(travel[m] < 0.2):.2f}", int(moved.sum()),
                     f"{np.median(aim[moved]):.0f}" if moved.any() else "-",
                     f"{np.mean(aim[moved] <= 20.0):.2f}" if moved.any() else "-",
                     f"{np.mean(res[m] == 'received'):.2f}"])
    print("\nafter the ball left the passer, by pass length (match_stats.flight: until the next touch by "
          "another robot, within 3 s, or the ball's placing)\n")
    print(table(["length (m)", "passes", "next touch before it left", "next touch within 0.5 s",
                 "median displacement (m)", "displacement under 0.2 m", "passes that moved the ball",
                 "their median aim error (deg)", "aim within 20 deg", "received"], rows))


def print_pr_pass_fit(seeds, pr, got, feats, png: str = "", other: dict | None = None) -> None:
    """Step 5: pr_pass's parameters fitted to the passes with a recorded receiver time; with `png`,
    predicted against received by band and received by length, with the fit's curve. `other`:
    ProbabilityParams overrides (e.g. a fit made on other matches) scored on all these passes."""
    have = np.isfinite(feats["receiver_time"])
    if not have.any():
        if png or other:
            raise SystemExit("--fit-png/--params: no pass in these CSVs has a recorded receiver time "
                             "(made before 0475fe7)")
        return
    seeds, pr, got = seeds[have], pr[have], got[have]
    x = (feats["length"][have], feats["lane_gaps"][have], feats["receiver_time"][have], feats["back"][have])
    base = ProbabilityParams()
    p_base = pr_pass_from(*x, base)
    print(f"\npr_pass's own parameters fitted (pr_fit.fit_pr_pass) to the {int(have.sum())} passes with a recorded "
          f"receiver time; pr_pass_from with the defaults on the recorded features differs from the Pr_pass played "
          f"by at most {np.max(np.abs(p_base - pr)):.1g} (0 up to rounding when played with the defaults)\n")
    odd = seeds % 2 == 1
    progress(f"fitting pr_pass on the {int(odd.sum())} passes of odd seeds ...")
    half = fit_pr_pass(*(f[odd] for f in x), got[odd], base)
    progress("fitting pr_pass on all ...")
    fit = fit_pr_pass(*x, got, base)
    print(table(["pr_pass", f"log L of the {int((~odd).sum())} passes of even seeds"],
                [["defaults", f"{log_likelihood(p_base[~odd], got[~odd]):.1f}"],
                 ["as played (the CSV's Pr_pass)", f"{log_likelihood(pr[~odd], got[~odd]):.1f}"],
                 ["fit on odd seeds", f"{log_likelihood(pr_pass_from(*(f[~odd] for f in x), half.params), got[~odd]):.1f}"],
                 ["constant (odd seeds' rate)", f"{log_likelihood(np.full((~odd).sum(), got[odd].mean()), got[~odd]):.1f}"]]))
    if other:
        given = ProbabilityParams.from_dict(other)
        print(f"\n--params {' '.join(f'{k}={v:g}' for k, v in other.items())} on all {int(have.sum())} passes: "
              f"log L {log_likelihood(pr_pass_from(*x, given), got):.1f}, the defaults' "
              f"{log_likelihood(p_base, got):.1f}, a constant at their own rate {got.mean():.3f} "
              f"{log_likelihood(np.full(len(got), got.mean()), got):.1f} (a constant fitted to them)")
    print()
    print(table(["parameter", "default", "fit on odd seeds", "fit on all"],
                [[k, f"{getattr(base, k):.3g}", f"{getattr(half.params, k):.3g}", f"{getattr(fit.params, k):.3g}"]
                 for k in PASS_GRID]))
    print("\nquick_match: --prob " + " ".join(f"{k}={getattr(fit.params, k):.3g}" for k in PASS_GRID))
    p_fit = pr_pass_from(*x, fit.params)
    cal = {name: [c for c in calibration(list(zip(p, got))) if c[2]] for name, p in (("defaults", p_base), ("fit", p_fit))}
    print()
    print(table(["pr_pass", "band", "passes", "mean predicted", "received"],
                [[name, f"{lo:.1f}-{hi:.1f}", n, f"{m:.2f}", f"{o:.2f}"] for name, bands in cal.items()
                 for lo, hi, n, m, o in bands]))
    if not png:
        return
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.8))
    calibration_panel(axs[0], cal, "Pr_pass", "received", f"{int(have.sum())} passes, {int(got.sum())} received",
                      fit_label="fit on all (in-sample)")
    length = x[0]
    edges = (0.0, 0.15, 0.3, 0.45, 0.6, 0.8, 1.0, 1.5)
    for j, (lo, hi) in enumerate(zip(edges, edges[1:])):
        m = (length >= lo) & (length < hi)
        if m.any():
            axs[1].bar((lo + hi) / 2, got[m].mean(), width=0.9 * (hi - lo), color="lightsteelblue",
                       label="received" if j == 0 else None)
            axs[1].text((lo + hi) / 2, got[m].mean() + 0.02, str(int(m.sum())), ha="center", fontsize=7)
    ll = np.linspace(0.0, 1.5, 60)
    for name, prm, col in (("defaults", base, "grey"), ("fit", fit.params, "goldenrod")):
        axs[1].plot(ll, pr_pass_from(ll, np.full((len(ll), 1), np.inf), np.zeros_like(ll), np.zeros_like(ll), prm),
                    color=col, label=f"{name}, clear lane, receiver in place")
    axs[1].set(xlabel="pass length (m)", ylabel="Pr_pass / received", ylim=(0, 1))
    axs[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    progress(f"wrote {png}")


def design(feats) -> np.ndarray:
    return np.column_stack([np.clip(feats[k], *FEATURES[k][0]) for k in FEATURES])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--png", default="", help="rates by feature (e.g. docs/img/bench_pass_outcomes.png)")
    ap.add_argument("--params", nargs="*", default=[], help="pr_pass parameters k=v to score on these passes "
                    "(e.g. the --prob line of a fit made on other matches)")
    ap.add_argument("--fit-png", default="", help="pr_pass fitted against outcomes (e.g. docs/img/bench_pr_pass_fit.png)")
    ap.add_argument("--horizon", type=float, default=0.0, metavar="H",
                    help="also print how often our goal came within H s of each action's release")
    a = ap.parse_args()
    if a.horizon > 0.0:
        rows = sorted(goal_within(a.csv, a.horizon))
        print(f"followed by our goal within {a.horizon:g} s\n")
        print(table(["actions", "n", "followed by our goal", "share"], [[g, n, k, f"{k / n:.3f}"] for g, n, k in rows]))
        print()
    seeds, matches, pr, res, feats = read_passes(a.csv)
    got, kept = res == "received", np.isin(res, ("received", "team-mate"))
    lost = res == "lost"
    print(f"{len(res)} passes from {matches} matches: received {got.mean():.2f}, kept by the team "
          f"{kept.mean():.2f}, lost {lost.mean():.2f}; mean Pr_pass {pr.mean():.2f}\n")

    bands = {}
    for k, (_, edges) in FEATURES.items():
        x = feats[k]
        rows = [(f"{lo:g}-{hi:g}", (x >= lo) & (x < hi)) for lo, hi in zip(edges, edges[1:])]
        rows.append(("inf", np.isposinf(x)))
        bands[k] = [(label, m) for label, m in rows if m.any()]
    print(table(["feature", "band", "passes", "mean Pr_pass", "received", "kept", "lost"],
                [[k, label, int(m.sum()), f"{pr[m].mean():.2f}", f"{got[m].mean():.2f}",
                  f"{kept[m].mean():.2f}", f"{lost[m].mean():.2f}"] for k, rows in bands.items() for label, m in rows]))

    X = design(feats)
    odd = seeds % 2 == 1
    progress(f"fitting on the {int(odd.sum())} passes of odd seeds ...")
    half = fit_logistic(X[odd], got[odd])
    held = [["heuristic Pr_pass (as predicted in play)", f"{log_likelihood(pr[~odd], got[~odd]):.1f}"],
            ["logistic on the features, fit on odd seeds", f"{log_likelihood(logistic(X[~odd], half), got[~odd]):.1f}"],
            ["constant (odd seeds' rate)", f"{log_likelihood(np.full((~odd).sum(), got[odd].mean()), got[~odd]):.1f}"]]
    print(f"\nheld out: log-likelihood of 'received' for the {int((~odd).sum())} passes of even seeds\n")
    print(table(["model", "log L (higher is better)"], held))
    coef = fit_logistic(X, got)
    print("\nlogistic fit on all passes (log-odds of 'received' per unit, features clipped as given)\n")
    print(table(["term", "clip", "coefficient"],
                [["intercept", "", f"{coef[0]:+.2f}"]]
                + [[k, f"{lo:g}..{hi:g}", f"{c:+.2f}"] for (k, ((lo, hi), _)), c in zip(FEATURES.items(), coef[1:])]))

    if np.isfinite(feats["travel"]).any():
        print_flight(bands["length"], feats, res)
    bad = [kv for kv in a.params if "=" not in kv]
    if bad:
        raise SystemExit(f"--params takes k=v items (put the CSV files before it), got {bad}")
    other = {k: float(v) for k, v in (kv.split("=", 1) for kv in a.params)}
    print_pr_pass_fit(seeds, pr, got, feats, a.fit_png, other)

    if a.png:
        plt = pyplot()
        fig, axs = plt.subplots(1, len(FEATURES), figsize=(3.2 * len(FEATURES), 3.2), sharey=True)
        for ax, (k, rows) in zip(axs, bands.items()):
            xs = np.arange(len(rows))
            ax.bar(xs - 0.2, [got[m].mean() for _, m in rows], 0.4, color="goldenrod", label="received")
            ax.bar(xs + 0.2, [lost[m].mean() for _, m in rows], 0.4, color="royalblue", label="lost")
            ax.plot(xs, [pr[m].mean() for _, m in rows], "ko-", ms=3, label="mean Pr_pass")
            ax.set_xticks(xs, [label for label, _ in rows], rotation=45, fontsize=7)
            ax.set_title(f"{k} (m)", fontsize=9)
        axs[0].set_ylim(0, 1)
        axs[0].legend(fontsize=7)
        names = ", ".join(Path(p).name for p in a.csv)
        fig.suptitle(f"{len(res)} passes of {matches} quick matches ({names})", fontsize=9)
        fig.tight_layout()
        fig.savefig(a.png, dpi=100)
        progress(f"wrote {a.png}")


if __name__ == "__main__":
    main()
