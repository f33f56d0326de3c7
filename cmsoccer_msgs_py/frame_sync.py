"""Holding a camera frame until the other inputs derived from it have arrived (pure, no rclpy).

Part of the topic contract: every message derived from a camera frame keeps
that frame's stamp, and this is how a node puts a frame's messages together.

The team node and the motion controllers act once per camera frame, on its
tick (/vision/<team>), but also read what other processes make of the same
frame: the opponents' poses (/vision/<opponent>), the ball filter's answer,
the team's targets of the frame before. Between processes the order in which
these arrive is not fixed, so a node that acts on whatever has arrived acts
on different inputs from run to run, and a seeded lockstep match of
./launch.sh did not repeat (the team's targets differed from frame 2 on).

A FrameGate holds each tick until the node's predicate says that the
frame's inputs are all there, or until `wait` seconds of wall time have
passed (counted in `timeouts`: a node or a message is missing, and the node
acts on what it has, as it would without the gate). Frames are released in
the order they came, each once: a newer tick waits behind an older one (in
lockstep the team can be a frame behind at the start, when the controllers
do not yet wait for it; letting the newer tick push the older one out made
that first frame's plan depend on timing). With wait = 0 every tick is
released at once: the node acts on what has arrived (real time, where
waiting costs latency).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable


@dataclass
class FrameGate:
    wait: float                       # wall s a frame is held at most; 0 = never held
    held: deque = field(default_factory=deque)   # (stamp ns, frame, wall time it arrived), oldest first
    timeouts: int = 0

    def hold(self, ns: int, frame: Any, wall: float) -> None:
        """A new tick: it waits behind the frames still held (then poll)."""
        self.held.append((ns, frame, wall))

    def poll(self, ready: Callable[[int], bool], wall: float) -> list[tuple[int, Any, bool]]:
        """The held frames that may be acted on now, oldest first, as (ns, frame, timed out): each in
        turn if ready(ns) or held for `wait`; the first that may not stops the release."""
        out = []
        while self.held:
            ns, frame, t0 = self.held[0]
            late = self.wait > 0 and not ready(ns)
            if late and wall - t0 < self.wait:
                break
            self.timeouts += late
            self.held.popleft()
            out.append((ns, frame, late))
        return out


def at_or_before(frames, ns: int, default=None):
    """The value of the newest (stamp, value) pair at or before `ns` (pairs oldest first): the input a
    frame held back uses, not a newer one that arrived meanwhile. All newer (a node further behind
    than it keeps inputs): the oldest kept; none at all: `default`."""
    for stamp, value in reversed(frames):
        if stamp <= ns:
            return value
    return frames[0][1] if frames else default
