"""The topic contract's pure parts: radio packets, camera model, conversions, field helpers."""
from __future__ import annotations

import math
import random

import numpy as np
import pytest
from sensor_msgs.msg import Image

from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_msgs_py.field import goal_attacked_by, other_team, wrap_angle
from cmsoccer_msgs_py.types import CameraModel, Pose2D, overhead_camera


def test_crc_check_value():
    assert radio.crc16_ccitt(b"123456789") == 0x29B1


def test_radio_round_trip():
    pkt = radio.RadioPacket("blue", 65535, 12_345_678_901,
                            tuple(radio.WheelCommand(i, 0.001 * i - 0.5, 1.0 - 0.2 * i) for i in range(5)))
    back, why = radio.decode(radio.encode(pkt))
    assert why is None
    assert (back.team, back.seq, back.stamp_ns, back.ack_only) == ("blue", 65535, 12_345_678_901, False)
    for a, b in zip(back.commands, pkt.commands, strict=True):  # 1 mm/s resolution
        assert a.robot_id == b.robot_id
        assert abs(a.v_left - b.v_left) <= 5e-4 and abs(a.v_right - b.v_right) <= 5e-4
    ack, _ = radio.decode(radio.encode(radio.RadioPacket("yellow", 3, 99, ack_only=True)))
    assert ack.ack_only and ack.commands == ()


def test_radio_rejects_every_corruption_without_raising():
    good = radio.encode(radio.RadioPacket("yellow", 1, 2, (radio.WheelCommand(0, 0.5, 0.5),)))
    for i in range(len(good)):
        bad = bytearray(good)
        bad[i] ^= 0x5A
        pkt, why = radio.decode(bytes(bad))
        assert pkt is None and why
    for n in range(len(good)):
        assert radio.decode(good[:n])[0] is None
    rng = random.Random(1)
    for _ in range(2000):
        blob = bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
        radio.decode(blob)  # never raises


def test_radio_encode_refuses_what_it_cannot_carry():
    with pytest.raises(ValueError):
        radio.encode(radio.RadioPacket("yellow", 0, 0, (radio.WheelCommand(0, float("nan"), 0.0),)))
    with pytest.raises(ValueError):
        radio.encode(radio.RadioPacket("yellow", 0, 0, (radio.WheelCommand(0, 40.0, 0.0),)))
    with pytest.raises(ValueError):
        radio.encode(radio.RadioPacket("red", 0, 0))


def test_camera_model_round_trip_and_from_P():
    cam = overhead_camera(480, 270, 26.0, 4.0)
    pts = np.array([[0.0, 0.0, 0.1], [1.3, 0.7, 0.1], [-1.2, -0.5, 0.1]])
    uv = cam.project(pts)
    assert np.allclose(cam.pixels_to_plane(uv, 0.1), pts[:, :2])
    # +x to the right, +y up in the image.
    assert uv[1, 0] > uv[0, 0] and uv[1, 1] < uv[0, 1]
    back = CameraModel.from_P(480, 270, cam.P)
    assert np.allclose(back.K, cam.K) and np.allclose(back.R, cam.R) and np.allclose(back.t, cam.t)
    # Markers at 10 cm are magnified by H / (H - h): pixels on the wrong plane are off.
    assert not np.allclose(cam.pixels_to_plane(uv, 0.0), pts[:, :2], atol=0.01)


def test_camera_info_carries_the_model():
    cam = overhead_camera(480, 270, 26.0, 4.0)
    back = convert.model_from_camera_info(convert.camera_info_from_model(5, cam))
    assert np.allclose(back.P, cam.P)


def test_image_conversion_validates():
    rgb = np.random.default_rng(0).integers(0, 255, (27, 48, 3), dtype=np.uint8)
    msg = convert.image_from_rgb(7, rgb)
    assert np.array_equal(convert.rgb_from_image(msg), rgb)
    for bad in (Image(encoding="bgr8", width=2, height=2, step=6, data=bytes(12)),
                Image(encoding="rgb8", width=0, height=0, step=0, data=b""),
                Image(encoding="rgb8", width=4, height=2, step=12, data=bytes(23)),
                Image(encoding="rgb8", width=4, height=2, step=6, data=bytes(12))):
        with pytest.raises(ValueError):
            convert.rgb_from_image(bad)


def test_unseen_pose_is_nan_both_ways():
    m = convert.pose_msg(Pose2D(float("nan"), 0.0, 0.0))
    assert math.isnan(m.position.x) and not convert.pose2d(m).valid
    p = convert.pose2d(convert.pose_msg(Pose2D(0.3, -0.2, 2.5)))
    assert p.valid and math.isclose(p.phi, 2.5)


def test_positions_of_poses():
    """Obstacle positions: finite x, y in order, one index left out, no heading needed."""
    nan = float("nan")
    msg = convert.pose_array(0, [Pose2D(0.1, 0.2, 0.3), Pose2D(nan, nan, nan), Pose2D(-1.0, 0.5, 2.0),
                                 Pose2D(0.7, -0.4, -1.0)])
    assert convert.positions(msg.poses).tolist() == [[0.1, 0.2], [-1.0, 0.5], [0.7, -0.4]]
    assert convert.positions(msg.poses, skip=2).tolist() == [[0.1, 0.2], [0.7, -0.4]]
    assert convert.positions([]).shape == (0, 2)
    assert convert.positions(msg.poses[1:2]).shape == (0, 2)


def test_stamps_round_trip():
    for ns in (0, 1, 999_999_999, 1_000_000_000, 123_456_789_012):
        assert convert.ns_from_stamp(convert.stamp_from_ns(ns)) == ns


def test_field_helpers():
    assert other_team("yellow") == "blue" and other_team("blue") == "yellow"
    assert goal_attacked_by("yellow").x > 0 > goal_attacked_by("blue").x
    for a in np.linspace(-10, 10, 101):
        w = wrap_angle(a)
        assert -math.pi < w <= math.pi and math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert wrap_angle(-math.pi) == math.pi


def test_topic_table_is_complete_and_unique():
    names = [t.name for t in topics.all_topics("yellow")]
    assert len(names) == len(set(names)) == 24
    assert "/yellow/robot_4/cmd_vel" in names and "/sim/truth/ball" in names
    with pytest.raises(ValueError):
        topics.robot_target("yellow", 5)


def _resampled(t, xyz, keep, grid):
    return np.column_stack([np.interp(grid, t[keep], xyz[keep, c]) for c in range(3)])


def test_trajectory_knots_reproduce_the_trajectory_within_the_tolerance():
    t = np.arange(61) / 30.0
    still = np.tile([0.3, -0.2, 1.0], (61, 1))
    assert list(convert.trajectory_knots(still, 1e-3)) == [0, 60]       # a ball at rest: two poses
    rolling = np.column_stack([0.5 * t - 0.25 * t ** 2 / 2, 0.1 * t, np.full(61, 0.4)])  # decelerating
    bounce = rolling.copy()
    bounce[30:, 1] = 2 * bounce[30, 1] - bounce[30:, 1]                    # off a wall at t = 1 s
    for xyz in (rolling, bounce):
        for tol in (1e-4, 1e-3, 1e-2):
            keep = convert.trajectory_knots(xyz, tol)
            assert keep[0] == 0 and keep[-1] == 60 and np.all(np.diff(keep) > 0)
            err = _resampled(t, xyz, keep, t) - xyz
            assert np.max(np.hypot(err[:, 0], err[:, 1])) <= tol + 1e-12
            assert np.max(np.abs(err[:, 2])) <= tol + 1e-12
    assert 30 in convert.trajectory_knots(bounce, 1e-3)                 # the corner is a knot
    assert len(convert.trajectory_knots(rolling, 1e-3)) <= 20     # 13: about one pose in five frames
    assert list(convert.trajectory_knots(rolling, 0.0)) == list(range(61))  # 0: every sample
    rng = np.random.default_rng(3)
    for _ in range(200):                                                   # any path: the bound holds
        xyz = np.cumsum(np.cumsum(rng.normal(0.0, 0.002, (61, 3)), axis=0), axis=0)
        keep = convert.trajectory_knots(xyz, 1e-3)
        err = _resampled(t, xyz, keep, t) - xyz
        assert max(np.max(np.hypot(err[:, 0], err[:, 1])), np.max(np.abs(err[:, 2]))) <= 1e-3 + 1e-12


def test_a_thinned_path_resamples_like_the_full_one():
    ns0, dt = 5 * convert.NS, 1.0 / 30.0
    stamps = ns0 + np.arange(61) * convert.NS // 30
    t = np.arange(61) / 30.0
    xyz = np.column_stack([0.6 * t - 0.15 * t ** 2, -0.3 + 0.2 * t, np.full(61, -2.0)])
    keep = convert.trajectory_knots(xyz, 1e-3)
    full = convert.target_from_path(convert.path_from_poses(ns0, xyz, stamps), ns0 + 2 * convert.NS // 30, dt, 2.0)
    thin = convert.target_from_path(convert.path_from_poses(ns0, xyz[keep], stamps[keep]),
                                    ns0 + 2 * convert.NS // 30, dt, 2.0)
    assert len(keep) < 61 and thin.shape == full.shape
    assert np.max(np.hypot(*(thin - full)[:, :2].T)) <= 1e-3 + 1e-9
