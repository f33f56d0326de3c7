"""SyncedFrames: a node's camera-frame ticks through a FrameGate (cmsoccer_msgs_py/frame_sync.py).

The plumbing the team node and the motion controllers share around the pure
gate: a wall-clock timer that runs only while a frame is held (so that a
frame whose inputs never come is still acted on after `wait`), a throttled
warning for each frame acted on without its inputs, and the line logged when
the node stops ("sync_wait W s: timeouts N", which bench/match_repeat.py reads).
"""
from __future__ import annotations

import time
from typing import Any, Callable

from rclpy.clock import Clock, ClockType

from cmsoccer_msgs_py.frame_sync import FrameGate
from cmsoccer_msgs_py.convert import NS, ns_from_stamp


class SyncedFrames:
    def __init__(self, node, wait: float, ready: Callable[[int], bool], act: Callable[[Any], None],
                 missing: str, poll_period: float = 0.005):
        """ready(ns): the frame's other inputs are here; act(msg): what the node does with a frame;
        missing: what a frame acted on without its inputs lacks, for the warning."""
        self.node, self.ready, self.act, self.missing = node, ready, act, missing
        self.gate = FrameGate(wait)
        self.timer = None
        if wait > 0:
            self.timer = node.create_timer(poll_period, self.release, clock=Clock(clock_type=ClockType.STEADY_TIME))
            self.timer.cancel()

    def tick(self, msg) -> None:
        """A camera frame (its header stamp is the frame's): acted on now or once released."""
        self.gate.hold(ns_from_stamp(msg.header.stamp), msg, time.monotonic())
        self.release()

    def release(self) -> None:
        """Act on the held frames whose inputs are here (or that waited `wait`), oldest first; call it
        whenever an input arrives."""
        for ns, msg, late in self.gate.poll(self.ready, time.monotonic()):
            if late:
                self.node.get_logger().warning(
                    f"frame {ns / NS:.3f} s: acting without {self.missing} after sync_wait {self.gate.wait:g} s "
                    f"({self.gate.timeouts} so far)", throttle_duration_sec=5.0)
            self.act(msg)
        if self.timer is not None:
            if not self.gate.held:
                self.timer.cancel()
            elif self.timer.is_canceled():
                self.timer.reset()

    def log_counts(self) -> None:
        """The line for bench/match_repeat.py, when sync_wait is on (call from destroy_node)."""
        if self.gate.wait > 0:
            self.node.get_logger().info(f"sync_wait {self.gate.wait:g} s: timeouts {self.gate.timeouts}")
