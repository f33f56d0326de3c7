"""The radio bridge's logic, pure: clamping wheel speeds, the 20 Hz
rate limit, the watchdog, and which robots a camera frame still waits for.

The paper's radio carried "over twenty commands every second" for each of
five robots; one packet holds all five, so 20 packets/s is 20 commands/s per
robot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from cmsoccer_msgs_py.radio import WheelCommand


def sanitize_wheels(v_l: float, v_r: float, limit: float) -> tuple[float, float, str | None]:
    """Wheel speeds safe to send, and what was wrong with the input (None if nothing).

    Non-finite -> stop. Faster than `limit` -> both scaled by the same factor,
    so the robot keeps its curvature and only slows down.
    """
    if not (math.isfinite(v_l) and math.isfinite(v_r)):
        return 0.0, 0.0, f"non-finite wheel speeds ({v_l}, {v_r}): stop"
    peak = max(abs(v_l), abs(v_r))
    if peak > limit + 1e-9:
        k = limit / peak
        return v_l * k, v_r * k, f"wheel speeds ({v_l:.3f}, {v_r:.3f}) beyond {limit:g} m/s: scaled by {k:.3f}"
    return v_l, v_r, None


@dataclass
class RateLimiter:
    """At most `rate` sends per second: the generic cell rate algorithm.

    A send at t moves the theoretical next time to max(t, next) + 1/rate; a
    request more than `tolerance`/rate before that is refused. No credit
    builds up while idle (no bursts), the long-run rate never exceeds `rate`,
    and with tolerance 0.4 at 30 camera frames/s and rate 20 it lets exactly
    two frames of three through (strict spacing, tolerance 0, would give 15).
    """

    rate: float
    tolerance: float = 0.4
    next_t: float = -math.inf

    def allow(self, t: float) -> bool:
        if t < self.next_t - self.tolerance / self.rate:
            return False
        self.next_t = max(t, self.next_t) + 1.0 / self.rate
        return True


@dataclass
class Latest:
    """The newest command of one robot: its stamp (the camera frame) and wheel speeds."""

    stamp_ns: int
    v_l: float
    v_r: float


def live_robots(latest: dict[int, Latest], now_ns: int, watchdog_ns: int) -> set[int]:
    """Robots whose newest command is at most `watchdog_ns` older than `now_ns`."""
    return {i for i, c in latest.items() if now_ns - c.stamp_ns <= watchdog_ns}


def packet_commands(latest: dict[int, Latest], now_ns: int, watchdog_ns: int,
                    robot_ids) -> tuple[WheelCommand, ...]:
    """One command per robot: its newest, or a stop if that is stale or missing (the watchdog)."""
    live = live_robots(latest, now_ns, watchdog_ns)
    return tuple(WheelCommand(i, latest[i].v_l, latest[i].v_r) if i in live else WheelCommand(i, 0.0, 0.0)
                 for i in robot_ids)


@dataclass
class FrameCollector:
    """Which robots a camera frame (by stamp) still waits for.

    A frame opens when the first command or the frame tick with its stamp
    arrives, expecting the robots that were live then; it is complete when
    each of them has answered. Older open frames are superseded by newer ones.
    """

    open: dict[int, set[int]] = field(default_factory=dict)   # stamp -> robots still missing
    opened_at: dict[int, float] = field(default_factory=dict)  # stamp -> wall time opened

    def touch(self, stamp_ns: int, expected: set[int], wall: float) -> None:
        if stamp_ns not in self.open:
            self.open[stamp_ns] = set(expected)
            self.opened_at[stamp_ns] = wall

    def answer(self, stamp_ns: int, robot_id: int) -> bool:
        """Record an answer; True when this made the frame complete."""
        missing = self.open.get(stamp_ns)
        if missing is None:
            return False
        missing.discard(robot_id)
        return not missing

    def close(self, stamp_ns: int) -> list[int]:
        """Close this frame and every older one; returns the closed stamps, oldest first."""
        done = sorted(s for s in self.open if s <= stamp_ns)
        for s in done:
            del self.open[s]
            del self.opened_at[s]
        return done

    def overdue(self, wall: float, deadline: float) -> list[int]:
        return sorted(s for s, t0 in self.opened_at.items() if wall - t0 >= deadline)
