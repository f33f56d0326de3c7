"""Matches against the default scripted opponent: the paper's selection and two simpler selectors.

    python bench/match.py [--minutes 10] [--seed 1] [--selectors paper,always_shoot,pass_nearest]
                          [--team k=v ...]

Each selector plays one lockstep match of the whole graph (./launch.sh, separate
processes, recorded), in the same run and with the same seed; the report
module reads each bag. Since 25 Dec a match repeats message for message on the
same seed and code (bench/match_repeat.py checks it), so a run plays again. Prints goals for and against, goal difference per 10
minutes, passes attempted and completed, shots, possession and lockstep
timeouts (and start waits: frames of the opening kickoff missed before the
radio's first packet, while the graph connects); writes docs/img/bench_match.png.
--team sets team node parameters for every selector's match (launch.sh --team k:=v),
as bench/quick_match.py's --team does for its matches, e.g. --team pressers=2 (the
two-pressers team of the figures before 19 Dec).
"""
from __future__ import annotations

import argparse
import re
import subprocess
import time

from common import ROOT, IMG, progress, pyplot, table  # noqa: I001

from cmsoccer_control.team_node import PARAMS
from cmsoccer_sim import report


def team_args(overrides: list[str], known: set[str]) -> list[str]:
    """--team k=v ... as launch.sh arguments (--team k:=v ...); SystemExit naming a key the
    team node does not declare (the node would ignore it), `selector` (--selectors) or `team`
    (the graph plays yellow), or a pair without a value."""
    out = []
    for kv in overrides:
        k, eq, v = kv.partition("=")
        if not eq or not v or v.startswith("="):
            raise SystemExit(f"--team takes k=v, got {kv!r}")
        if k not in known - {"selector", "team"}:
            raise SystemExit(f"--team {k}: not a team node parameter that may be set here (selector: use "
                             f"--selectors; team: the graph plays yellow); known {sorted(known - {'selector', 'team'})}")
        out += ["--team", f"{k}:={v}"]
    return out


def play(selector: str, seconds: float, seed: int, extra: list[str] = ()) -> dict:
    cmd = [str(ROOT / "launch.sh"), "--clock", "lockstep", "--duration", str(seconds), "--seed", str(seed),
           "--selector", selector, *extra]
    progress(f"{selector}: {' '.join(cmd[1:])}")
    t0 = time.monotonic()
    out = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    m = re.search(r"launch.sh: bag (\S+\.mcap)", out.stdout)
    if out.returncode != 0 or not m:
        raise SystemExit(f"{selector}: launch.sh failed ({out.returncode}):\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
    bag = m.group(1)
    s = report.summary(report.load(bag))
    report.plot(report.load(bag), s, IMG / f"match_{selector}.png")
    s.update(selector=selector, wall_s=wall, bag=bag)
    progress(f"{selector}: yellow {s['score']['yellow']} - blue {s['score']['blue']} in {wall:.0f} s wall")
    return s


def chart(results: list[dict], title: str) -> None:
    """Goals for and against per selector, as docs/img/bench_match.png."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    x = range(len(results))
    ax.bar([i - 0.2 for i in x], [s["score"]["yellow"] for s in results], 0.4, label="goals for", color="goldenrod")
    ax.bar([i + 0.2 for i in x], [s["score"]["blue"] for s in results], 0.4, label="goals against", color="royalblue")
    ax.set_xticks(list(x), [s["selector"] for s in results])
    ax.set_ylabel("goals")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(IMG / "bench_match.png", dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--selectors", default="paper,always_shoot,pass_nearest")
    ap.add_argument("--team", nargs="+", action="extend", default=[],
                    help="team node parameters k=v for every match (repeatable)")
    a = ap.parse_args()
    extra = team_args(a.team, {p.name for p in PARAMS})
    results = [play(sel, a.minutes * 60, a.seed, extra) for sel in a.selectors.split(",")]
    rows = []
    for s in results:
        gf, ga = s["score"]["yellow"], s["score"]["blue"]
        per10 = (gf - ga) * 600.0 / max(s["duration_s"], 1e-9)
        rows.append([s["selector"], gf, ga, f"{per10:+.1f}", s["passes"]["yellow"], s["passes_completed"]["yellow"],
                     s["shots"]["yellow"], s["shots"]["blue"], f"{s['possession']['yellow']:.0%}",
                     f"{s['possession']['blue']:.0%}", s["lockstep_timeouts"],
                     s.get("lockstep_start_waits", 0), f"{s['wall_s']:.0f}"])
    team = f", team {' '.join(a.team)}" if a.team else ""
    print(f"\n{a.minutes:g} sim minutes per selector, lockstep, seed {a.seed}, opponent 'mix'{team}\n")
    print(table(["selector", "goals for", "against", "diff / 10 min", "passes", "completed", "shots",
                 "shots against", "possession", "opp. possession", "lockstep timeouts", "start waits", "wall s"], rows))
    chart(results, f"{a.minutes:g} sim minutes against the scripted 'mix' opponent (seed {a.seed})"
          + (f"\nteam {' '.join(a.team)}" if a.team else ""))
    progress(f"wrote {IMG / 'bench_match.png'}")


if __name__ == "__main__":
    main()
