"""FrameGate: camera frames held until their other inputs are here, or for at most `wait` of wall time."""
from __future__ import annotations

from cmsoccer_msgs_py.frame_sync import FrameGate


def test_a_frame_is_held_until_its_inputs_are_here():
    g = FrameGate(wait=0.25)
    have = set()
    g.hold(10, "frame 10", wall=0.0)
    assert g.poll(lambda ns: ns in have, wall=0.1) == []
    have.add(10)
    assert g.poll(lambda ns: ns in have, wall=0.2) == [(10, "frame 10", False)]
    assert g.poll(lambda ns: True, wall=0.3) == []              # released once
    assert g.timeouts == 0


def test_after_wait_the_frame_goes_on_without_its_inputs_and_is_counted():
    g = FrameGate(wait=0.25)
    g.hold(10, "f", wall=1.0)
    assert g.poll(lambda ns: False, wall=1.24) == []
    assert g.poll(lambda ns: False, wall=1.25) == [(10, "f", True)]
    assert g.timeouts == 1


def test_frames_leave_in_order_a_newer_one_waits_behind_an_older_one():
    g = FrameGate(wait=0.25)
    g.hold(10, "old", wall=0.0)
    g.hold(20, "new", wall=0.01)
    assert g.poll(lambda ns: ns == 20, wall=0.02) == []          # 20 is ready, but 10 is not yet
    assert g.poll(lambda ns: True, wall=0.03) == [(10, "old", False), (20, "new", False)]
    g.hold(30, "a", wall=1.0)
    g.hold(40, "b", wall=1.1)
    assert g.poll(lambda ns: False, wall=1.26) == [(30, "a", True)]   # only the first has waited long enough
    assert g.timeouts == 1


def test_wait_zero_never_holds():
    g = FrameGate(wait=0.0)
    g.hold(10, "f", wall=0.0)
    assert g.poll(lambda ns: False, wall=0.0) == [(10, "f", False)]
    assert g.timeouts == 0


def test_at_or_before_takes_the_frames_own_input_not_a_newer_one():
    from cmsoccer_msgs_py.frame_sync import at_or_before
    frames = [(10, "a"), (20, "b"), (30, "c")]
    assert at_or_before(frames, 20) == "b"       # frame 20 held back while 30's input arrived
    assert at_or_before(frames, 25) == "b"
    assert at_or_before(frames, 99) == "c"
    assert at_or_before(frames, 5) == "a"        # further behind than the kept inputs: the oldest
    assert at_or_before([], 5, "none") == "none"
