"""Quick-match runs side by side: one group of bars per condition, one bar per selector.

    python bench/quick_match_groups.py --group "no kicker" A.txt B.txt --group "kicker" C.txt D.txt
                                       [--baseline "no kicker"] [--png docs/img/bench_quick_match_kick.png]
                                       [--title TEXT] [--confirm N_PLANNED [--earlier-look N] [--final]]

Each group is the saved output of one or more bench/quick_match.py runs played
under one condition (as --from-output reads them). Prints, per group and
selector, the matches, goals and mean goal difference per 10 minutes with its
standard error, and the paper's selection minus always-shoot on the seeds that
both played (paired by seed); --png draws the bars with the +3 target line.
Each paired row also gives its one-sided 95 % bounds (normal approximation,
mean -+ 1.645 standard errors): the true difference is at least the first and
at most the second, each with 95 % confidence.
--baseline LABEL also prints every other group's selectors minus each of that
group's selectors, paired by seed (a seed's match is reproducible while the play
is unchanged, so a condition played on seeds the defaults already played needs
no new baseline run; across a change of play the pairing is by seed only).
--confirm N_PLANNED reads the paired rows as a look at a confirmation run
planned for N_PLANNED paired seeds (bench/sequential.py): each gets its z
(mean / standard error), its information fraction t = n / N_PLANNED and the
O'Brien-Fleming boundary z must reach at this look, one-sided 0.05;
--earlier-look N says that the run was already looked at after N paired seeds
(the boundary then is the second look's); --final says this look ends the run
before N_PLANNED and spends all the alpha left. The column is printed on
every paired row; the statistic is the one row the run fixed in advance
(docs/team_play.md's: the option's paper minus the always-shoot group's
always_shoot, with --baseline naming that group).
"""
from __future__ import annotations

import argparse
import math
import textwrap

from common import finish_goal_chart, pyplot, table  # noqa: I001
from quick_match import mean_se, per_10_min, rows_from_output, selector_totals
from sequential import boundaries


def summarise(results: list) -> tuple[list, tuple | None]:
    """[(selector, n, goals for, against, mean, se)] and the paired paper - always_shoot (n, mean, se)."""
    sels = list(dict.fromkeys(r["selector"] for r in results))
    rows = [(t["selector"], t["n"], t["gf"], t["ga"], t["mean"], t["se"]) for t in selector_totals(results, sels)]
    by = by_seed(results)
    return rows, paired_difference(by.get("paper", {}), by.get("always_shoot", {}))


def by_seed(results: list) -> dict:
    """selector -> {seed: result}."""
    out: dict = {}
    for r in results:
        out.setdefault(r["selector"], {})[r["seed"]] = r
    return out


def paired_difference(a: dict, b: dict) -> tuple | None:
    """(n, mean, se) of a's goal difference per 10 minutes minus b's on the seeds both played
    ({seed: result} each); None with fewer than two such seeds."""
    seeds = sorted(set(a) & set(b))
    if len(seeds) < 2:
        return None
    return (len(seeds), *mean_se(per_10_min(a[s]) - per_10_min(b[s]) for s in seeds))


Z_95_ONE_SIDED = 1.645


def one_sided_bounds(mean: float, se: float, z: float = Z_95_ONE_SIDED) -> tuple[float, float]:
    """(lower, upper): the difference is at least `lower`, and at most `upper`, each at the one-sided
    confidence that z gives (1.645: 95 %), taking the paired mean as normal with standard error `se`."""
    return mean - z * se, mean + z * se


class LookError(ValueError):
    """A confirmation look that the plan does not allow (too many seeds, or an earlier look not earlier)."""


def confirmation_look(n: int, mean: float, se: float, planned: int, earlier: int = 0,
                      final: bool = False) -> tuple[float, float, float]:
    """(z, t, boundary) of a look after n paired seeds at a run planned for `planned`, already looked at
    after `earlier` seeds (0: this is the first look); one-sided 0.05, O'Brien-Fleming spending.
    `final`: this look ends the run short of the plan and spends all the alpha left (t = 1)."""
    if not 0 < n <= planned:
        raise LookError(f"a look needs 1 to {planned} paired seeds (the plan), got {n}")
    if not 0 <= earlier < n:
        raise LookError(f"an earlier look must come before this one: {earlier} seeds, now {n}")
    t = 1.0 if final else n / planned
    if earlier:
        c = boundaries([earlier / planned, t], rho=math.sqrt(earlier / n))[-1]
    else:
        c = boundaries([t])[-1]
    z = mean / se if se > 0 else math.copysign(math.inf, mean) if mean else 0.0
    return z, t, c


def _paired_cells(n: int, m: float, se: float, confirm: tuple = ()) -> list:
    lo, hi = one_sided_bounds(m, se)
    cells = [n, "", "", f"{m:+.2f} +- {se:.2f}", f"{lo:+.2f} .. {hi:+.2f}"]
    if confirm:
        z, t, c = confirmation_look(n, m, se, *confirm)
        cells.append(f"z {z:+.2f}, t {t:.2f}: needs {c:.2f}, {'crossed' if z >= c else 'not crossed'}")
    return cells


def paired_against(results: list, baseline: list) -> list:
    """[(selector, baseline selector, n, mean, se)]: each selector of `results` minus each of
    `baseline`'s, goal difference per 10 minutes, on the seeds both played (pairs of one seed left out)."""
    ours, base = by_seed(results), by_seed(baseline)
    return [(sel, bsel, *d) for sel, mine in ours.items() for bsel, theirs in base.items()
            if (d := paired_difference(mine, theirs)) is not None]


def _rows(groups: list, played: dict, baseline: str, confirm: tuple) -> list:
    """The printed table's rows: each group's selectors, then its paired differences."""
    out = []
    for label, rows, paired in groups:
        for sel, n, gf, ga, m, se in rows:
            out.append([label, sel, n, gf, ga, f"{m:+.2f} +- {se:.2f}", ""])
        if paired:
            n, m, se = paired
            out.append([label, "paper - always_shoot (paired)", *_paired_cells(n, m, se, confirm)])
        if baseline and label != baseline:
            for sel, bsel, n, m, se in paired_against(played[label], played[baseline]):
                out.append([label, f"{sel} - {baseline} {bsel} (paired)", *_paired_cells(n, m, se, confirm)])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--group", nargs="+", action="append", required=True, metavar=("LABEL", "FILE"),
                    help="a label, then the saved quick_match outputs played under it")
    ap.add_argument("--baseline", default="", metavar="LABEL", help="pair every other group with this one, by seed")
    ap.add_argument("--png", default="")
    ap.add_argument("--title", default="quick matches, goal difference per 10 min (mean +- s.e.)")
    ap.add_argument("--confirm", type=int, default=None, metavar="N_PLANNED",
                    help="read each paired row as a look at a confirmation run planned for this many seeds")
    ap.add_argument("--earlier-look", type=int, default=0, metavar="N",
                    help="with --confirm: the run was looked at before, after N paired seeds")
    ap.add_argument("--final", action="store_true",
                    help="with --confirm: this look ends the run short of the plan (spends all the alpha left)")
    a = ap.parse_args()
    if a.confirm is None and (a.earlier_look or a.final):
        ap.error("--earlier-look and --final need --confirm")
    if a.confirm is not None and (a.confirm <= 0 or not 0 <= a.earlier_look < a.confirm):
        ap.error("--confirm takes a positive number of planned seeds, and --earlier-look fewer than that")
    confirm = (a.confirm, a.earlier_look, a.final) if a.confirm else ()
    groups, played = [], {}
    for label, *files in a.group:
        if not files:
            ap.error(f"--group {label!r} names no files")
        _, results, _ = rows_from_output(files)
        played[label] = results
        groups.append((label, *summarise(results)))
    if a.baseline and a.baseline not in played:
        ap.error(f"--baseline {a.baseline!r} is not a --group label")
    try:
        out = _rows(groups, played, a.baseline, confirm)
    except LookError as e:
        ap.error(f"--confirm: {e}")
    head = ["condition", "selector", "matches", "goals for", "against", "diff / 10 min",
            "paired, one-sided 95 % bounds"]
    if confirm:
        head.append(f"confirmation look (planned {a.confirm})")
        out = [row + [""] * (len(head) - len(row)) for row in out]
    print(table(head, out))
    if a.png:
        plt = pyplot()
        sels = list(dict.fromkeys(row[0] for _, rows, _ in groups for row in rows))
        fig, ax = plt.subplots(figsize=(1.2 + 1.6 * len(groups), 3.4))
        width = 0.8 / len(sels)
        colours = ["goldenrod", "tab:blue", "tab:grey"]
        for j, sel in enumerate(sels):
            xs, ms, ses = [], [], []
            for g, (_, rows, _) in enumerate(groups):
                for row in rows:
                    if row[0] == sel:
                        xs.append(g + (j - (len(sels) - 1) / 2) * width)
                        ms.append(row[4])
                        ses.append(row[5])
            ax.bar(xs, ms, width, yerr=ses, capsize=4, color=colours[j % len(colours)], label=sel)
        finish_goal_chart(fig, ax, range(len(groups)), [textwrap.fill(g[0], 22) for g in groups], a.title, a.png,
                          legend_size=7, tick_size=8)


if __name__ == "__main__":
    main()
