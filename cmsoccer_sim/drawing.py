"""The field drawn to scale with matplotlib (for the report and the figures)."""
from __future__ import annotations

from cmsoccer_msgs_py.field import GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH


def draw_field(ax, margin: float = 0.05) -> None:
    """Walls, goal boxes and the centre line, in metres, equal aspect."""
    L, W, g, dpt = HALF_LENGTH, HALF_WIDTH, GOAL_WIDTH / 2, GOAL_DEPTH
    ax.plot([-L, L, L, -L, -L], [-W, -W, W, W, -W], color="0.3", lw=2)
    for s in (-1, 1):
        ax.plot([s * L, s * (L + dpt), s * (L + dpt), s * L], [-g, -g, g, g], color="0.3", lw=2)
        ax.plot([s * L, s * L], [-g, g], color="white", lw=2.5)  # the mouth is open
        ax.plot([s * L, s * L], [-g, g], color="0.6", lw=1, ls=":")
    ax.plot([0, 0], [-W, W], color="0.8", lw=1)
    ax.set_aspect("equal")
    ax.set_xlim(-L - dpt - margin, L + dpt + margin)
    ax.set_ylim(-W - margin, W + margin)
    ax.set_xlabel("x (m): yellow attacks +x")
    ax.set_ylabel("y (m)")
