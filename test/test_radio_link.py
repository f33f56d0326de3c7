"""The radio bridge's pure logic."""
from __future__ import annotations

import math

from cmsoccer_control.radio_link import (FrameCollector, Latest, RateLimiter, live_robots, packet_commands,
                                         sanitize_wheels)
from cmsoccer_control.motion import twist_from_wheels, wheels_from_twist

MS = 1_000_000


def test_twist_wheels_round_trip():
    for vl, vr in ((0.3, 0.5), (-1.0, 1.0), (0.0, 0.0)):
        v, w = twist_from_wheels(vl, vr, 0.1)
        assert all(math.isclose(a, b, abs_tol=1e-12) for a, b in zip(wheels_from_twist(v, w, 0.1), (vl, vr)))


def test_sanitize_clamps_keeping_curvature_and_stops_nan():
    assert sanitize_wheels(0.5, 0.7, 1.0) == (0.5, 0.7, None)
    vl, vr, why = sanitize_wheels(1.0, 2.0, 1.0)
    assert (vl, vr) == (0.5, 1.0) and "scaled" in why
    assert sanitize_wheels(float("nan"), 0.2, 1.0)[:2] == (0.0, 0.0)
    assert sanitize_wheels(float("inf"), 0.2, 1.0)[2].startswith("non-finite")


def test_rate_limit_is_twenty_per_second_at_thirty_frames():
    limiter = RateLimiter(rate=20.0)
    seq = [limiter.allow(k / 30) for k in range(300)]      # 10 s of frames
    assert sum(seq) == 200
    assert all(seq[k] or seq[k + 1] for k in range(299))   # never two skips in a row
    for start in range(0, 270):                             # no 1 s window holds more than 20
        assert sum(seq[start:start + 30]) <= 20
    idle = RateLimiter(20.0)
    assert idle.allow(0.0) and idle.allow(5.0) and not idle.allow(5.02) and not idle.allow(5.025)   # no burst after idling


def test_watchdog_stops_stale_and_missing_robots():
    latest = {0: Latest(1000 * MS, 0.4, 0.4), 1: Latest(850 * MS, 0.2, 0.3)}
    cmds = packet_commands(latest, 1000 * MS, 100 * MS, range(3))
    assert [(c.robot_id, c.v_left, c.v_right) for c in cmds] == [(0, 0.4, 0.4), (1, 0.0, 0.0), (2, 0.0, 0.0)]
    assert live_robots(latest, 1000 * MS, 100 * MS) == {0}


def test_frame_collector_completes_and_supersedes():
    fc = FrameCollector()
    fc.touch(33, {0, 1}, wall=0.0)
    assert not fc.answer(33, 0)
    assert fc.answer(33, 1)
    fc.touch(66, {0, 1}, wall=0.01)
    fc.touch(99, {0}, wall=0.02)
    assert fc.overdue(0.035, 0.03) == [33]
    assert fc.close(66) == [33, 66]
    assert list(fc.open) == [99]
