"""Tests of cmsoccer_control.ball_filter (the ball Kalman filter of paper section 2).

numpy + filterpy only. Synthetic tracks: a 30 Hz tracker with seeded Gaussian
noise of 2 mm std per axis; the ground truth is either closed form (rolling at
a constant deceleration) or a brute-force 0.1 ms integrator of the same
physics (for the walls), written independently of the module.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from cmsoccer_control.ball_filter import (
    STATUSES,
    BallEstimate,
    BallFilter,
    BallFilterParams,
    FieldGeometry,
    finite_difference_velocity,
    predict_trajectory,
)
from cmsoccer_msgs_py.field import BALL_RADIUS, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH

DT = 1.0 / 30.0
SIGMA = 0.002
DECEL = 0.4
XL = HALF_LENGTH - BALL_RADIUS            # ball centre at an end wall
YL = HALF_WIDTH - BALL_RADIUS             # ball centre at a side wall
XB = HALF_LENGTH + GOAL_DEPTH - BALL_RADIUS
CONFIG = Path(__file__).resolve().parent.parent / "config" / "ball_filter.yaml"


# --- ground truth ------------------------------------------------------------------------------
def rolling(t, p0, speed, heading, decel=DECEL):
    """Closed form: (x, y, vx, vy) of a ball rolling straight from p0 at t = 0."""
    ux, uy = math.cos(heading), math.sin(heading)
    tau = min(t, speed / decel)
    s = speed * tau - 0.5 * decel * tau * tau
    v = max(speed - decel * t, 0.0)
    return p0[0] + ux * s, p0[1] + uy * s, ux * v, uy * v


def brute_force(x, y, vx, vy, duration, decel=DECEL, e=0.36, h=1e-4):
    """Semi-implicit Euler at 10 kHz with mirror reflections; no goals. Rows at t = (i+1) h."""
    n = int(round(duration / h))
    out = np.empty((n, 4))
    for i in range(n):
        v = math.hypot(vx, vy)
        if v > 0.0:
            dv = min(decel * h, v)
            vx -= dv * vx / v
            vy -= dv * vy / v
        x += vx * h
        y += vy * h
        if abs(y) > YL:
            y = math.copysign(2 * YL - abs(y), y)
            vy = -e * vy
        if abs(x) > XL and abs(y) >= GOAL_WIDTH / 2:
            x = math.copysign(2 * XL - abs(x), x)
            vx = -e * vx
        out[i] = (x, y, vx, vy)
    return out


def at(ref, t, h=1e-4):
    return ref[int(round(t / h)) - 1]


def noisy(rng, x, y):
    return (x + rng.normal(0.0, SIGMA), y + rng.normal(0.0, SIGMA))


# --- the rolling ball: prediction accuracy -------------------------------------------------------
def test_rolling_ball_predicted_within_stated_error():
    """1.2 m/s, 0.4 m/s^2, 2 mm noise, tracked for 0.5 s (16 frames from t = 0),
    then predict_trajectory from the estimate. Over 40 seeds and headings
    (measured with the default params: worst 1.7 cm / 3.2 cm, RMS 0.9 / 1.5 cm)
    the error is asserted <= 2 cm at 0.5 s ahead and <= 4 cm at 1 s ahead
    (RMS <= 1 cm and <= 2 cm)."""
    e05, e10 = [], []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        heading = rng.uniform(-0.5, 0.5)
        p0 = (-1.0, rng.uniform(-0.25, 0.25))
        f = BallFilter()
        for k in range(16):
            t = k * DT
            est = f.update(t, noisy(rng, *rolling(t, p0, 1.2, heading)[:2]))
        assert est.status == "tracking"
        traj = f.trajectory()
        assert traj.shape == (60, 2)
        for ahead, acc in ((0.5, e05), (1.0, e10)):
            k = int(round(ahead / DT))
            tx, ty = rolling(est.t + ahead, p0, 1.2, heading)[:2]
            acc.append(math.hypot(traj[k - 1, 0] - tx, traj[k - 1, 1] - ty))
    e05, e10 = np.array(e05), np.array(e10)
    print(f"\nprediction error 0.5 s ahead: max {e05.max()*100:.2f} cm, rms {np.sqrt(np.mean(e05**2))*100:.2f} cm; "
          f"1 s ahead: max {e10.max()*100:.2f} cm, rms {np.sqrt(np.mean(e10**2))*100:.2f} cm")
    assert e05.max() <= 0.02 and e10.max() <= 0.04
    assert np.sqrt(np.mean(e05 ** 2)) <= 0.01 and np.sqrt(np.mean(e10 ** 2)) <= 0.02


def test_noise_free_rolling_ball_is_tracked_exactly():
    """The friction term is part of the model: no lag on a decelerating ball."""
    f = BallFilter()
    for k in range(40):
        t = k * DT
        x, y, vx, vy = rolling(t, (-1.0, 0.1), 1.2, 0.2)
        est = f.update(t, (x, y))
    assert est.status == "tracking"
    assert math.hypot(est.x - x, est.y - y) < 1e-6
    assert math.hypot(est.vx - vx, est.vy - vy) < 1e-5


def test_kalman_filter_beats_finite_differences():
    """Velocity RMSE over a 2.5 s noisy rolling track (after 10 frames of
    warm-up). Measured: KF 1.5 cm/s, finite differences 10.6 cm/s."""
    rng = np.random.default_rng(7)
    f = BallFilter()
    history, err_kf, err_fd = [], [], []
    for k in range(75):
        t = k * DT
        x, y, vx, vy = rolling(t, (-1.1, -0.3), 1.5, 0.3)
        z = noisy(rng, x, y)
        est = f.update(t, z)
        history.append((t, *z))
        if k >= 10:
            fvx, fvy = finite_difference_velocity(history)
            err_kf.append((est.vx - vx) ** 2 + (est.vy - vy) ** 2)
            err_fd.append((fvx - vx) ** 2 + (fvy - vy) ** 2)
    rmse_kf, rmse_fd = math.sqrt(np.mean(err_kf)), math.sqrt(np.mean(err_fd))
    print(f"\nvelocity RMSE: Kalman filter {rmse_kf*100:.2f} cm/s, finite difference {rmse_fd*100:.2f} cm/s")
    assert rmse_kf < 0.3 * rmse_fd
    assert rmse_kf < 0.03


def test_finite_difference_velocity_baseline():
    h = [(0.0, 0.0, 0.0), (0.1, 0.1, -0.2), (0.2, float("nan"), 0.0), None, (0.3, 0.3, -0.6)]
    vx, vy = finite_difference_velocity(h)
    assert vx == pytest.approx(1.0) and vy == pytest.approx(-2.0)
    assert all(math.isnan(v) for v in finite_difference_velocity([(0.0, 1.0, 1.0)]))
    assert all(math.isnan(v) for v in finite_difference_velocity([]))


# --- predict_trajectory: walls and goals ---------------------------------------------------------
def _bounce_analytic(p0, v0, wall_axis, wall, decel, e, t):
    """Closed form for one straight roll, one reflection off the plane
    coordinate[wall_axis] = wall, then a straight roll (t after the hit)."""
    speed = math.hypot(*v0)
    u = (v0[0] / speed, v0[1] / speed)
    d = (wall - p0[wall_axis]) / u[wall_axis]
    t_hit = (speed - math.sqrt(speed ** 2 - 2 * decel * d)) / decel
    p_hit = (p0[0] + u[0] * d, p0[1] + u[1] * d)
    vh = [u[0] * (speed - decel * t_hit), u[1] * (speed - decel * t_hit)]
    vh[wall_axis] *= -e
    s1 = math.hypot(*vh)
    u1 = (vh[0] / s1, vh[1] / s1)
    tau = min(t - t_hit, s1 / decel)
    s = s1 * tau - 0.5 * decel * tau * tau
    return t_hit, (p_hit[0] + u1[0] * s, p_hit[1] + u1[1] * s)


def test_side_wall_bounce_matches_analytic():
    """Predicted points after the bounce are asserted within 2 cm of the closed
    form (they agree to ~1e-12 m: the contact is solved exactly); the brute-force
    integrator agrees within 1 mm."""
    p0, v0, e = (0.0, 0.5), (0.6, 1.0), 0.6
    traj = predict_trajectory(*p0, *v0, 2.0, DT, DECEL, e)
    assert traj.shape == (60, 2)
    assert traj[:, 1].max() <= YL + 1e-12
    t_hit = _bounce_analytic(p0, v0, 1, YL, DECEL, e, 1.0)[0]
    after = [k for k in range(60) if (k + 1) * DT > t_hit]
    assert len(after) > 40
    worst = max(math.dist(traj[k], _bounce_analytic(p0, v0, 1, YL, DECEL, e, (k + 1) * DT)[1]) for k in after)
    print(f"\nside-wall bounce at t = {t_hit:.3f} s: max deviation from closed form {worst:.1e} m")
    assert worst <= 0.02
    assert worst <= 1e-9
    ref = brute_force(*p0, *v0, 2.0, e=e)
    dev = max(math.dist(traj[k], at(ref, (k + 1) * DT)[:2]) for k in range(60))
    assert dev <= 1e-3


def test_end_wall_bounce_outside_the_goal_mouth():
    p0, v0, e = (1.0, 0.5), (1.5, 0.1), 0.36
    traj = predict_trajectory(*p0, *v0, 2.0, DT, DECEL, e)
    assert traj[:, 0].max() <= XL + 1e-12                    # never through the wall
    t_hit = _bounce_analytic(p0, v0, 0, XL, DECEL, e, 1.0)[0]
    for k in range(60):
        if (k + 1) * DT > t_hit:
            assert math.dist(traj[k], _bounce_analytic(p0, v0, 0, XL, DECEL, e, (k + 1) * DT)[1]) <= 0.02
    assert traj[-1, 0] < traj[int(t_hit / DT) + 2, 0]        # comes back
    ref = brute_force(*p0, *v0, 2.0, e=e)
    assert max(math.dist(traj[k], at(ref, (k + 1) * DT)[:2]) for k in range(60)) <= 1e-3
    # The same at the other end (blue's goal side), mirrored.
    mirrored = predict_trajectory(-p0[0], p0[1], -v0[0], v0[1], 2.0, DT, DECEL, e)
    np.testing.assert_allclose(mirrored[:, 0], -traj[:, 0], atol=1e-12)
    np.testing.assert_allclose(mirrored[:, 1], traj[:, 1], atol=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_ball_rolls_into_the_goal_mouth_and_stops_at_the_back_wall(sign):
    traj = predict_trajectory(sign * 1.0, 0.0, sign * 1.5, 0.1, 2.0, DT, DECEL, 0.36)
    x = sign * traj[:, 0]
    assert np.all(np.diff(x) >= -1e-12)                      # no bounce at the goal line
    assert x.max() > HALF_LENGTH                             # behind the goal line
    assert x.max() == pytest.approx(XB, abs=1e-12)           # clamped at the back wall
    assert np.all(np.abs(traj[:, 1]) < GOAL_WIDTH / 2)
    k_in = int(np.argmax(x >= XB - 1e-12))
    np.testing.assert_allclose(traj[k_in:], np.repeat(traj[k_in:k_in + 1], 60 - k_in, axis=0))


def test_ball_entering_the_mouth_at_an_angle_stops_at_a_goal_wall():
    traj = predict_trajectory(0.9, 0.4, 1.2, -1.0, 2.0, DT, DECEL, 0.36)
    assert traj[:, 0].max() > HALF_LENGTH
    assert traj[:, 0].max() <= XB + 1e-12 and np.all(traj[:, 1] >= -GOAL_WIDTH / 2 - 1e-12)


def test_predict_trajectory_sampling_stop_and_edges():
    # Point k is at (k+1) dt; the ball stops (0.3 m/s stops after 0.75 s) and stays.
    traj = predict_trajectory(0.0, 0.0, 0.3, 0.0, 2.0, DT, DECEL, 0.36)
    assert traj.shape == (60, 2)
    assert traj[0, 0] == pytest.approx(0.3 * DT - 0.2 * DT ** 2)
    assert traj[-1, 0] == pytest.approx(0.3 ** 2 / (2 * DECEL))
    assert np.all(traj[30:, 0] == traj[-1, 0])
    assert predict_trajectory(0.0, 0.0, 1.0, 0.0, 1.0, 0.1, DECEL, 0.36).shape == (10, 2)
    assert predict_trajectory(0.0, 0.0, 1.0, 0.0, 0.0, DT, DECEL, 0.36).shape == (0, 2)
    # At rest: constant. No deceleration and e = 1: still inside the field.
    np.testing.assert_array_equal(predict_trajectory(0.1, 0.2, 0.0, 0.0), np.tile([0.1, 0.2], (60, 1)))
    free = predict_trajectory(0.0, 0.6, 3.0, 2.0, 2.0, DT, 0.0, 1.0)
    assert np.all(np.abs(free[:, 1]) <= YL + 1e-12)
    # A start a few mm beyond a wall (vision noise) is clamped onto it.
    out = predict_trajectory(0.0, YL + 0.004, 0.5, 0.0, 1.0, DT, DECEL, 0.36)
    assert np.all(out[:, 1] == YL)
    # Another field.
    small = FieldGeometry(half_length=0.5, half_width=0.3, goal_width=0.2, goal_depth=0.1, ball_radius=0.02)
    s = predict_trajectory(0.0, 0.0, 0.0, 1.5, 2.0, DT, DECEL, 0.5, small)
    assert 0.25 < s[:, 1].max() <= 0.28 + 1e-12


# --- the filter: kicks, walls, missed frames, bad input -------------------------------------------
def _kick_run(phase, seed, speed=1.5, heading=0.5):
    """Ball at rest at (0.1, -0.1) for 1 s, kicked at 1 s + phase * DT."""
    rng = np.random.default_rng(seed)
    f = BallFilter()
    t_kick = 30 * DT + phase * DT
    out = []
    for k in range(50):
        t = k * DT
        x, y = 0.1, -0.1
        vx = vy = 0.0
        if t > t_kick:
            dx, dy, vx, vy = rolling(t - t_kick, (0.0, 0.0), speed, heading)
            x, y = x + dx, y + dy
        est = f.update(t, noisy(rng, x, y))
        if t > t_kick:
            out.append((est, math.hypot(vx, vy), math.atan2(vy, vx)))
    return out


@pytest.mark.parametrize("phase", [0.0, 0.25, 0.5, 0.75, 0.95])
def test_kick_is_picked_up_within_three_frames(phase):
    """Kick from rest to 1.5 m/s. Measured (5 seeds): the third frame after the
    kick is a 'kick_reset' with the speed within 5 % (ratios 0.95-1.04) when
    the kick falls in the first 75 % of a frame interval; a kick later in the
    interval moves the ball less than the gate (~9 mm) by the next frame, that
    frame is fused, and the reset comes on the fourth (always at phase >= 0.9,
    for some seeds at 0.8-0.85). Asserted: speed within 20 % and heading within 10 deg from the
    pickup frame on (3, or 4 for phase > 0.8), for 5 seeds."""
    pickup = 3 if phase <= 0.8 else 4
    for seed in range(5):
        run = _kick_run(phase, seed)
        statuses = [e.status for e, _, _ in run]
        assert "kick_reset" in statuses[:pickup], statuses[:6]
        for est, true_speed, true_heading in run[pickup - 1:]:
            assert est.speed == pytest.approx(true_speed, rel=0.2)
            assert abs(math.remainder(math.atan2(est.vy, est.vx) - true_heading, 2 * math.pi)) < math.radians(10)
        assert all(s in ("tracking", "kick_reset") for s in statuses[pickup:])


def test_ball_placed_elsewhere_is_reacquired_by_a_kick_reset():
    """The referee moves the ball at rest: three gated frames at the new place
    lie on a (zero-speed) line, so the track jumps there."""
    rng = np.random.default_rng(0)
    f = BallFilter()
    statuses = [f.update(k * DT, noisy(rng, *((0.0, 0.0) if k < 20 else (0.5, 0.3)))).status
                for k in range(30)]
    assert statuses[20:23] == ["gated", "gated", "kick_reset"]
    est = f.estimate
    assert math.hypot(est.x - 0.5, est.y - 0.3) < 0.005 and est.speed < 0.1


def _bounce_track(model_walls, e_true, seed=1):
    ref = brute_force(0.0, 0.3, 0.5, 1.2, 1.5, e=e_true)
    rng = np.random.default_rng(seed)
    f = BallFilter(BallFilterParams(model_walls=model_walls))
    rows = []
    for k in range(44):
        t = (k + 0.3) * DT
        x, y, vx, vy = at(ref, t)
        rows.append((f.update(t, noisy(rng, x, y)), vx, vy))
    return rows


@pytest.mark.parametrize("e_true", [0.2, 0.36, 0.5])
def test_filter_tracks_a_side_wall_bounce(e_true):
    """With walls in the prediction the bounce (at frame 12) is never gated, for
    true restitutions 0.2-0.5 (the filter assumes 0.36 +- 0.1); without them the
    velocity jump is recovered by a kick reset on the third frame after it."""
    rows = _bounce_track(True, e_true)
    assert [r[0].status for r in rows[1:]] == ["tracking"] * 43
    assert all(r[0].y <= YL + 0.005 for r in rows)
    err = [math.hypot(r[0].vx - r[1], r[0].vy - r[2]) for r in rows]
    assert max(err[5:]) < 0.25                  # measured 18 / 9 / 2 cm/s on the bounce frame
    assert max(err[20:]) < 0.03                 # measured 1.7 cm/s from 8 frames after it
    rows = _bounce_track(False, e_true)
    statuses = [r[0].status for r in rows]
    first_gate = statuses.index("gated")
    assert "kick_reset" in statuses[first_gate:first_gate + 3]


def test_missed_detections_coast_with_growing_covariance_then_lost():
    p = BallFilterParams()
    rng = np.random.default_rng(3)
    f = BallFilter(p)
    for k in range(20):
        t = k * DT
        est = f.update(t, noisy(rng, *rolling(t, (-0.5, 0.0), 1.0, 0.1)[:2]))
    t_last = est.t
    traces, xs = [np.trace(est.P)], [est.x]
    k = 20
    while True:
        t = k * DT
        est = f.update(t, None)
        if est.status == "lost":
            break
        assert est.status == "coasting"
        traces.append(np.trace(est.P))
        xs.append(est.x)
        k += 1
    assert np.all(np.diff(traces) > 0)                          # covariance grows every frame
    assert np.all(np.diff(xs) > 0)                              # still moving along its prediction
    assert est.t - t_last > p.max_coast_time
    assert (est.t - DT) - t_last <= p.max_coast_time + 1e-9      # lost on the first frame past it
    assert not f.tracking and f.trajectory().shape == (0, 2)
    assert f.update(t + DT, None).status == "lost"
    assert f.update(t + 2 * DT, (0.3, 0.2)).status == "init"    # a new track
    assert f.estimate.x == pytest.approx(0.3)


def test_gated_frames_do_not_extend_the_track():
    """Detections that keep failing the gate (and never line up) count as coasting time."""
    f = BallFilter()
    for k in range(10):
        f.update(k * DT, (0.0, 0.0))
    rng = np.random.default_rng(0)
    statuses = [f.update((10 + k) * DT, tuple(rng.uniform(-0.6, 0.6, 2))).status for k in range(20)]
    assert "kick_reset" not in statuses
    assert statuses[0] == "gated" and "lost" in statuses


def test_coasting_into_a_wall_stays_on_the_field():
    f = BallFilter()
    for k in range(10):
        t = k * DT
        f.update(t, rolling(t, (0.0, 0.4), 1.5, math.pi / 2)[:2])
    for k in range(10, 22):
        est = f.update(k * DT, None)
    assert est.status == "coasting"
    assert est.y <= YL + 1e-9 and est.vy < 0.0                  # bounced


def test_nan_measurement_never_enters_the_filter():
    f = BallFilter()
    for k in range(10):
        before = f.update(k * DT, (0.01 * k, 0.0))
    state, P = f.state, f.P
    for bad in ((math.nan, 0.0), (0.1, math.inf), (-math.inf, math.nan), (0.1, None)):
        est = f.update(10 * DT, bad)
        assert est.status == "rejected_nan"
        np.testing.assert_array_equal(f.state, state)
        np.testing.assert_array_equal(f.P, P)
        assert (est.t, est.x, est.y, est.vx, est.vy) == (before.t, before.x, before.y, before.vx, before.vy)
    assert f.update(10 * DT, (0.1, 0.0)).status == "tracking"   # the same time is still free
    with pytest.raises(ValueError):
        f.update(11 * DT, (0.1, 0.0, 0.0))


def test_out_of_order_and_duplicate_times_are_rejected():
    f = BallFilter()
    f.update(0.0, (0.0, 0.0))
    f.update(DT, (0.001, 0.0))
    state, P = f.state, f.P
    for t in (DT, 0.5 * DT, math.nan, math.inf):
        est = f.update(t, (0.5, 0.5))
        assert est.status == "rejected_time"
        np.testing.assert_array_equal(f.state, state)
        np.testing.assert_array_equal(f.P, P)
    assert f.update(2 * DT, (0.002, 0.0)).status == "tracking"


def test_outlier_is_gated_and_barely_moves_the_estimate():
    """A detection 30 cm off is gated; the estimate after it differs from that
    of a twin filter given the true detection by < 3 mm (measured 0.2 mm, and
    0.2 cm/s: what one fused frame would have corrected)."""
    rng = np.random.default_rng(11)
    f, twin = BallFilter(), BallFilter()
    for k in range(30):
        t = k * DT
        x, y = rolling(t, (-1.0, 0.2), 1.2, -0.2)[:2]
        z = noisy(rng, x, y)
        if k == 20:
            est = f.update(t, (z[0], z[1] + 0.30))
            ref = twin.update(t, z)
            assert est.status == "gated"
            assert math.hypot(est.x - ref.x, est.y - ref.y) < 0.003
            assert math.hypot(est.vx - ref.vx, est.vy - ref.vy) < 0.05
        else:
            est = f.update(t, z)
            twin.update(t, z)
            assert est.status in ("init", "tracking")
    # Two, then (on a fresh filter) three outliers in a row at different places:
    # all gated, no kick reset, and the next good frame is fused again.
    track = lambda t: noisy(rng, *rolling(t, (-1.0, 0.2), 1.2, -0.2)[:2])
    for offsets in (((0.3, 0.0), (-0.2, 0.25)), ((0.3, 0.0), (0.0, -0.3), (-0.25, 0.1))):
        g = BallFilter()
        for k in range(30):
            g.update(k * DT, track(k * DT))
        for j, (ox, oy) in enumerate(offsets):
            t = (30 + j) * DT
            x, y = track(t)
            assert g.update(t, (x + ox, y + oy)).status == "gated"
        t = (30 + len(offsets)) * DT
        assert g.update(t, track(t)).status == "tracking"


def test_before_the_first_measurement_and_statuses():
    f = BallFilter()
    est = f.update(0.0, None)
    assert isinstance(est, BallEstimate) and est.status == "lost" and math.isnan(est.x)
    assert est.P.shape == (4, 4)
    est = f.update(DT, (0.2, -0.1))
    assert est.status == "init" and (est.x, est.y, est.vx, est.vy) == (0.2, -0.1, 0.0, 0.0)
    assert set(STATUSES) == {"init", "tracking", "coasting", "gated", "kick_reset", "push", "lost",
                             "rejected_nan", "rejected_time"}


# --- parameters and the config file ---------------------------------------------------------------
def test_config_yaml_equals_the_defaults():
    with CONFIG.open() as fh:
        doc = yaml.safe_load(fh)
    ros = dict(doc["/**/ball_filter"]["ros__parameters"])
    ros.pop("use_sim_time", None)
    assert ros.pop("team") == "yellow"   # the node's own parameter, not the filter's
    defaults = BallFilterParams()
    assert BallFilterParams.from_dict(ros) == defaults
    assert set(ros) == set(defaults.to_dict())                  # every parameter is listed
    for k, v in defaults.to_dict().items():
        assert type(ros[k]) is type(v), k                       # a ROS double is written as a float
        assert type(v) in (bool, int, float, str)
    assert BallFilterParams.from_dict({**ros, "use_sim_time": True}) == defaults


def test_params_from_dict_validation():
    with pytest.raises(ValueError, match="gate_chi3.*max_coast"):
        BallFilterParams.from_dict({"gate_chi3": 9.0, "max_coast": 1.0})
    p = BallFilterParams.from_dict({"rolling_decel": 1, "kick_frames": 4})
    assert p.rolling_decel == 1.0 and isinstance(p.rolling_decel, float) and p.kick_frames == 4
    assert BallFilterParams.from_dict(p.to_dict()) == p
    for bad in ({"kick_frames": 1}, {"kick_frames": 2.5}, {"measurement_noise_std": 0.0},
                {"wall_restitution": 1.5}, {"model_walls": 1}, {"gate_chi2": True},
                {"max_coast_time": math.nan}, {"accel_noise_psd": -1.0}):
        with pytest.raises(ValueError):
            BallFilterParams.from_dict(bad)


# --- a robot's push (beyond the paper) -----------------------------------------------------------
ROBOT = np.array([[-0.081, 0.0]])    # a robot centre touching a ball at the origin (R + r = 8.1 cm)
FAR = np.array([[1.0, 0.5]])


def test_robot_contact_is_a_distance_between_centres():
    from cmsoccer_control.ball_filter import robot_contact
    assert robot_contact([(0.0, 0.0)], ROBOT, 0.11)
    assert not robot_contact([(0.0, 0.0)], FAR, 0.11)
    assert robot_contact([(0.0, 0.0), (0.95, 0.5)], FAR, 0.11)     # any of the points
    assert not robot_contact([(0.0, 0.0)], np.zeros((0, 2)), 0.11)   # no robots seen
    assert robot_contact([(0.0, 0.0)], [(0.11, 0.0)], 0.11)          # the distance itself counts
    assert robot_contact([(0.0, 0.0)], [(2.0, 2.0, 0.0), (0.05, 0.0, 1.0)], 0.11)   # poses: x, y read
    with pytest.raises(ValueError):
        robot_contact([(0.0, 0.0)], [0.05, 0.0, 1.0, 2.0], 0.11)      # flat numbers are not centres


def test_a_detection_far_beyond_a_push_is_still_gated():
    """Beside a robot the gate widens by the push's spread (3.3 cm per axis at 1 m/s std), not
    without bound: a detection 30 cm off is gated, and the estimate stays."""
    rng = np.random.default_rng(7)
    f = BallFilter()
    for k in range(20):
        f.update(k * DT, noisy(rng, 0.0, 0.0), ROBOT)
    est = f.update(20 * DT, (0.3, 0.0), ROBOT)
    assert est.status == "gated" and abs(est.x) < 0.005
    g = BallFilter()       # the same frames without the robot: the same estimate and covariance
    rng = np.random.default_rng(7)
    for k in range(20):
        g.update(k * DT, noisy(rng, 0.0, 0.0))
    ref = g.update(20 * DT, (0.3, 0.0))
    assert (est.x, est.vx, est.status) == (ref.x, ref.vx, ref.status) and np.array_equal(est.P, ref.P)
    # a second such detection is gated too (no wider prediction left behind), the third resets
    assert f.update(21 * DT, (0.3, 0.0), ROBOT).status == "gated"
    assert f.update(22 * DT, (0.3, 0.0), ROBOT).status == "kick_reset"


def test_a_bounce_in_the_pushed_step_scales_the_push_noise_on_its_axis():
    """Ball 1 cm from the side wall rolling at it, a robot beside, no detection: the push noise on
    y (the bounced axis) is scaled by the restitution squared, on x it is whole."""
    f = BallFilter()
    y0 = YL - 0.01
    f.update(0.0, (0.0, y0))
    f.kf.x[:, 0] = [0.0, y0, 0.0, 0.6]
    robot = np.array([[0.0, y0 - 0.081]])
    f.update(DT, None, robot)
    g = BallFilter()
    g.update(0.0, (0.0, y0))
    g.kf.x[:, 0] = [0.0, y0, 0.0, 0.6]
    g.update(DT, None)
    e = BallFilterParams().wall_restitution
    added_x, added_y = f.P[2, 2] - g.P[2, 2], f.P[3, 3] - g.P[3, 3]
    assert added_x == pytest.approx(1.0, rel=1e-9)
    assert added_y == pytest.approx(e * e, rel=1e-9)


def _pushed(robots, params=BallFilterParams(), seed=4):
    """A ball at rest at the origin for 20 frames, then rolling at 1.2 m/s along +x (a robot's push
    at t = 19.5 frames); the robot (if any) stays beside it. Returns the estimates and the truth."""
    rng = np.random.default_rng(seed)
    f = BallFilter(params)
    rows = []
    for k in range(30):
        t = k * DT
        x, y, vx, vy = (0.0, 0.0, 0.0, 0.0) if k < 20 else rolling(t - 19.5 * DT, (0.0, 0.0), 1.2, 0.0)
        rob = None if robots is None else robots + np.array([[x, y]])
        rows.append((f.update(t, noisy(rng, x, y), rob), x, vx))
    return rows


def test_a_push_beside_a_robot_is_fused_at_once():
    """With the robot beside the ball the push's first detection is fused (status 'push'), and the
    estimate follows the ball from that frame; without robots it waits for the kick reset."""
    rows = _pushed(ROBOT)
    statuses = [r[0].status for r in rows]
    assert statuses[20] == "push" and "gated" not in statuses and "kick_reset" not in statuses
    err = [abs(r[0].x - r[1]) for r in rows]
    assert max(err[20:]) < 0.006                     # position within a few mm from the push on
    assert abs(rows[-1][0].vx - rows[-1][2]) < 0.15  # the velocity has caught up 10 frames later
    old = _pushed(None)
    assert [r[0].status for r in old][20:22] == ["gated", "gated"]
    assert max(abs(r[0].x - r[1]) for r in old[20:22]) > 0.015   # it lagged the push by cm
    far = _pushed(FAR - np.array([[0.0, 0.0]]))  # a robot 1.1 m away: no push model
    assert [r[0].status for r in far][20:22] == ["gated", "gated"]


def test_no_push_model_when_switched_off():
    rows = _pushed(ROBOT, BallFilterParams(contact_velocity_std=0.0))
    old = _pushed(None)
    assert [(r[0].x, r[0].vx, r[0].status) for r in rows] == [(r[0].x, r[0].vx, r[0].status) for r in old]


def test_a_ball_at_rest_against_a_robot_is_filtered_as_before():
    """Detections the model explains are fused as without robots: the same estimates, no 'push'."""
    rng = np.random.default_rng(5)
    zs = [noisy(rng, 0.0, 0.0) for _ in range(40)]
    with_robot, without = BallFilter(), BallFilter()
    a = [with_robot.update(k * DT, z, ROBOT) for k, z in enumerate(zs)]
    b = [without.update(k * DT, z) for k, z in enumerate(zs)]
    assert [e.status for e in a] == [e.status for e in b]
    assert [(e.x, e.y, e.vx, e.vy) for e in a] == [(e.x, e.y, e.vx, e.vy) for e in b]
    assert a[-1].speed < 0.02


def test_a_ball_hidden_beside_a_robot_is_taken_back_where_it_shows_again():
    """The robot hides the ball it pushes: the frames without a detection beside it widen the
    covariance, so the ball showing 4 cm further on is fused, not gated."""
    rng = np.random.default_rng(6)
    f = BallFilter()
    for k in range(20):
        f.update(k * DT, noisy(rng, 0.0, 0.0), ROBOT)
    for k in range(20, 24):
        f.update(k * DT, None, ROBOT)
    est = f.update(24 * DT, noisy(rng, 0.04, 0.0), ROBOT + np.array([[0.04, 0.0]]))
    assert est.status in ("tracking", "push") and abs(est.x - 0.04) < 0.005
    g = BallFilter()
    for k in range(20):
        g.update(k * DT, noisy(rng, 0.0, 0.0))
    for k in range(20, 24):
        g.update(k * DT, None)
    assert g.update(24 * DT, noisy(rng, 0.04, 0.0)).status == "gated"
