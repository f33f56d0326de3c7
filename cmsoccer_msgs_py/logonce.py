"""Logging bad input once per kind, counting every occurrence.

A node that receives the same kind of bad message every frame must not log
every frame, and rclpy's throttle (per call site) would also hide a second,
different kind arriving within the throttle period. `OncePerKind` logs the
first occurrence of each kind and counts them all; the counts are the place
to look for how often (nodes put them in their statistics).
"""
from __future__ import annotations

import collections


class OncePerKind:
    def __init__(self, logger, level: str = "error"):
        self.logger = logger
        self.level = level
        self.counts: collections.Counter = collections.Counter()

    def __call__(self, kind: str, text: str) -> bool:
        """Count one `kind`; log `text` if it is the first. True if it was logged."""
        self.counts[kind] += 1
        if self.counts[kind] > 1:
            return False
        getattr(self.logger, self.level)(f"{text} [first '{kind}'; further ones are counted, not logged]")
        return True
