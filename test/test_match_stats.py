"""Match statistics from synthetic truth."""
from __future__ import annotations

import numpy as np

from cmsoccer_sim.match_stats import match_stats, touches

FAR = np.array([[10.0, 10.0]] * 5)


def scene(n=90):
    t = np.arange(n) / 30
    ball = np.zeros((n, 2))
    yellow = np.tile(FAR, (n, 1, 1))
    blue = np.tile(FAR, (n, 1, 1))
    return t, ball, yellow, blue


def test_pass_completed_then_shot():
    t, ball, yellow, blue = scene()
    ball[:, 0] = np.linspace(-0.5, 1.5, len(t))       # ball rolls along x at ~0.67 m/s
    yellow[0:3, 1] = [-0.57, 0.0]                      # robot 1 touches at the start
    yellow[40:45, 2] = [ball[42, 0] + 0.07, 0.0]       # robot 2 receives, the ball goes on to the goal
    st = match_stats(t, ball, {"yellow": yellow, "blue": blue})
    assert st.passes["yellow"] == 1 and st.passes_completed["yellow"] == 1
    assert st.shots["yellow"] >= 1
    assert st.touches == {"yellow": 2, "blue": 0}
    assert abs(st.possession["yellow"] - (t[-1] - t[0]) / st.duration) < 0.05


def test_lost_pass_and_possession_split():
    t, ball, yellow, blue = scene()
    yellow[0:2, 0] = [0.07, 0.0]
    blue[45:47, 3] = [0.07, 0.0]
    st = match_stats(t, ball, {"yellow": yellow, "blue": blue})
    assert st.passes["yellow"] == 1 and st.passes_completed["yellow"] == 0
    assert 0.45 < st.possession["yellow"] < 0.55 and 0.45 < st.possession["blue"] < 0.55
    assert len(touches(t, ball, {"yellow": yellow, "blue": blue})) == 2


def test_at_rest_from_finds_the_first_stop():
    from cmsoccer_sim.match_stats import at_rest_from
    ms = 1_000_000
    truth = []
    for k in range(30):                      # robot 0 moves 1 cm a frame until k = 10, then stops
        x = 0.01 * min(k, 10)
        truth.append((k * 33 * ms, np.array([[x, 0.0, 0.0], [0.0, 0.0, 0.0]])))
    assert at_rest_from(truth, 0, 0, 29 * 33 * ms) == 10 * 33 * ms
    assert at_rest_from(truth, 1, 0, 29 * 33 * ms) == 0
    assert at_rest_from(truth, 0, 0, 5 * 33 * ms) is None      # still moving in the asked range
    assert at_rest_from(truth[:12], 0, 0, 29 * 33 * ms) is None   # the truth ends before the window
