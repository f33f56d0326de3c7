"""Holding a camera frame until the other inputs derived from it have arrived (pure, no rclpy).

The team node and the motion controllers act once per camera frame, on its
tick (/vision/<team>), but also read what other processes make of the same
frame: the opponents' poses (/vision/<opponent>), the ball filter's answer,
the team's targets of the frame before. Between processes the order in which
these arrive is not fixed, so a node that acts on whatever has arrived acts
on different inputs from run to run, and a seeded lockstep match of
./launch.sh did not repeat (the team's targets differed from frame 2 on).

A FrameGate holds the newest tick until the node's predicate says that the
frame's inputs are all there, or until `wait` seconds of wall time have
passed (counted in `timeouts`: a node or a message is missing, and the node
acts on what it has, as it would without the gate). A newer tick releases
an older held one first (`superseded`). With wait = 0 every tick is
released at once: the node acts on what has arrived (real time, where
waiting costs latency).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable


@dataclass
class FrameGate:
    wait: float                       # wall s a frame is held at most; 0 = never held
    held: tuple[int, Any, float] | None = None   # (stamp ns, frame, wall time it arrived)
    timeouts: int = 0
    superseded: int = 0

    def hold(self, ns: int, frame: Any, wall: float) -> list[tuple[int, Any]]:
        """A new tick. Returns the frames to act on at once: an older one still held (then poll)."""
        out = []
        if self.held is not None:
            out.append(self.held[:2])
            self.superseded += 1
        self.held = (ns, frame, wall)
        return out

    def poll(self, ready: Callable[[int], bool], wall: float) -> tuple[int, Any] | None:
        """The held frame if it may be acted on now (ready(ns), or held for `wait`), else None."""
        if self.held is None:
            return None
        ns, frame, t0 = self.held
        if self.wait > 0 and not ready(ns):
            if wall - t0 < self.wait:
                return None
            self.timeouts += 1
        self.held = None
        return ns, frame
