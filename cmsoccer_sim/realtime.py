"""The real-time clock's arithmetic: when a frame is exposed, when to start computing it.

In real time the camera frame of sim time t is exposed at the wall moment
wall_start + t / real_time_factor (CLOCK_MONOTONIC). Its physics and its
rendering take several milliseconds, so the sim starts them `lead` seconds
before that moment and releases the finished frame at the moment itself:
the frame's age when it leaves the sim is then the publish call, not the
simulator's own computing (which a real camera does not have; the camera's
real delay is `camera_delay`, modelled at the wheels).

The lead is the recent computing time (a high quantile) plus a margin,
clamped to a frame period: long enough that a frame is almost never late,
short enough that a radio command, applied at its arrival + radio_latency
(+ camera_delay), seldom falls into physics computed already (the sim counts
those as `radio_late`: they take effect at the next step computed).
Pure functions and a small class, no ROS: unit-tested without a clock.
"""
from __future__ import annotations

import collections

import numpy as np

NS = 1_000_000_000


def exposure_wall(wall_start: float, sim_ns: int, real_time_factor: float) -> float:
    """The CLOCK_MONOTONIC second at which the frame of sim time sim_ns is exposed."""
    return wall_start + sim_ns / NS / real_time_factor


def sim_ns_at(wall_start: float, wall: float, real_time_factor: float) -> int:
    """The sim time (ns) that corresponds to the CLOCK_MONOTONIC second `wall`."""
    return round((wall - wall_start) * real_time_factor * NS)


class LeadTime:
    """How long before a frame's exposure to start computing it (s), from the computing times seen.

    lead = quantile(recent durations) + margin, clamped to [margin, frame_period - margin];
    before `min_samples` durations it is `initial` (clamped the same way).
    """

    def __init__(self, frame_period: float, margin: float = 0.002, quantile: float = 0.9, window: int = 90,
                 initial: float = 0.02, min_samples: int = 10):
        if frame_period <= 2 * margin:
            raise ValueError(f"frame period {frame_period} s leaves no room for a margin of {margin} s")
        self.frame_period, self.margin, self.quantile = frame_period, margin, quantile
        self.initial, self.min_samples = initial, min_samples
        self.durations: collections.deque[float] = collections.deque(maxlen=window)

    def add(self, seconds: float) -> None:
        self.durations.append(max(0.0, float(seconds)))

    @property
    def lead(self) -> float:
        if len(self.durations) < self.min_samples:
            raw = self.initial
        else:
            raw = float(np.quantile(np.fromiter(self.durations, float), self.quantile)) + self.margin
        return min(max(raw, self.margin), self.frame_period - self.margin)


class AnswerAge:
    """How old camera frames are when the radio answers them (s): a real-time graph's health.

    An answer's age is its arrival's sim time minus the stamp of the frame it
    answers: the whole loop from exposure to the radio, as the sim sees it.
    `add` takes one age; every `window` ages it returns their median (else
    None), which the sim reports and compares with its warning threshold: a
    graph that needs more CPU than the machine has queues at every stage, and
    the ages grow far beyond a frame period.
    """

    def __init__(self, window: int = 90):
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        self.window = window
        self._ages: list[float] = []
        self.median: float | None = None  # of the last complete window

    def add(self, seconds: float) -> float | None:
        self._ages.append(float(seconds))
        if len(self._ages) < self.window:
            return None
        self.median = float(np.median(self._ages))
        self._ages.clear()
        return self.median
