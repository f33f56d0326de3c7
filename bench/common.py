"""Shared bits of the benchmarks: progress lines, tables, where figures go."""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMG = ROOT / "docs" / "img"

os.environ.setdefault("ROS_DOMAIN_ID", str(101 + os.getpid() % 100))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def progress(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def table(headers, rows) -> str:
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    line = lambda r: "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |"
    sep = "|" + "|".join("-" * (w + 2) for w in widths) + "|"
    return "\n".join([line(cells[0]), sep] + [line(r) for r in cells[1:]])


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    IMG.mkdir(parents=True, exist_ok=True)
    return plt


def parse_value(text: str):
    """A --ctrl / --sim value: true/false, an int, a float, else the string itself."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def calibration_panel(ax, cal, predicted: str, observed: str, title: str, fit_label: str = "fit") -> None:
    """Predicted against observed on `ax` for cal = {'defaults': bands, 'fit': bands}, bands as
    match_stats.calibration's non-empty rows (lo, hi, n, mean predicted, observed), with the diagonal."""
    for name, col in (("defaults", "grey"), ("fit", "goldenrod")):
        ax.plot([c[3] for c in cal[name]], [c[4] for c in cal[name]], "o-", color=col,
                label=fit_label if name == "fit" else name)
    ax.plot([0, 1], [0, 1], "k:", lw=1)
    ax.set(xlabel=f"predicted {predicted} (band mean)", ylabel=observed, xlim=(0, 1), ylim=(0, 1))
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)


def finish_goal_chart(fig, ax, ticks, labels, title: str, png, legend_size: int = 8, tick_size=None) -> None:
    """The goal-difference bar charts' common end: the +3 target and zero lines, the axis labels,
    the title and legend; saved to `png`."""
    ax.axhline(3.0, color="k", ls="--", lw=1, label="target +3")
    ax.axhline(0.0, color="grey", lw=0.8)
    ax.set_xticks(list(ticks), labels, fontsize=tick_size)
    ax.set_ylabel("goal difference / 10 min")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=legend_size)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    progress(f"wrote {png}")
