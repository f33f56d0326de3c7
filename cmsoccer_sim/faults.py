"""Measurement faults of the camera and the radio, pure (numpy only): the sim node's presets.

Our vision works on rendered pixels, so camera faults are made where they
physically arise, in the picture: each frame is rendered with every robot's
visual (and the ball's) displaced by Gaussian noise, the ball may be missing
from a frame, and a frame may not be delivered at all. Physics never sees any
of it (world.World renders visual-only copies of the bodies).

Every frame draws the same amount of randomness from its own generator
whatever the settings, so frame k's faults depend only on the seed and k:
lockstep runs stay reproducible, and a realtime run's camera faults do not
depend on when radio packets happened to arrive.

The camera delay is not made here: the sim adds it to the delay between a
radio packet's arrival and its wheels (see sim_node.py for why).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The fault parameters of the sim node and what each preset sets them to. The
# "realistic" preset follows ER-Force's simulator (their realistic setting):
# 1.5 mm and 0.01 rad of measurement noise, 5 % of ball detections missing,
# 3 % of radio packets lost, 35 ms of camera delay (plus processing).
IDEAL = {"camera_noise_xy": 0.0, "camera_noise_phi": 0.0, "ball_missing": 0.0, "camera_drop": 0.0,
         "camera_delay": 0.0, "radio_drop": 0.0}
PRESETS = {
    "ideal": dict(IDEAL),
    "realistic": dict(IDEAL, camera_noise_xy=0.0015, camera_noise_phi=0.01, ball_missing=0.05,
                      radio_drop=0.03, camera_delay=0.035),
}


def apply_preset(preset: str, given: dict) -> dict:
    """The fault parameters in effect: the preset's value for every one left at its ideal default.

    `given` holds the declared values (defaults or overrides). A value other
    than the ideal default was set on purpose and wins over the preset; one
    equal to it (including one from a params file that lists every default)
    takes the preset's. Hence "realistic but no delay" is not expressible
    through the preset: use preset ideal and set the others.
    """
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}: one of {tuple(PRESETS)}")
    out = {}
    for name, ideal in IDEAL.items():
        value = given.get(name, ideal)
        out[name] = PRESETS[preset][name] if value == ideal else value
    return out


@dataclass(frozen=True)
class CameraFaults:
    noise_xy: float = 0.0      # m, std of each rendered position coordinate (robots and ball)
    noise_phi: float = 0.0     # rad, std of each rendered robot heading
    ball_missing: float = 0.0  # fraction of frames without the ball
    drop: float = 0.0          # fraction of frames not delivered


@dataclass(frozen=True)
class FrameFaults:
    dropped: bool
    ball_hidden: bool
    robot_offsets: np.ndarray  # (n, 3): dx, dy (m), dphi (rad) per robot
    ball_offset: np.ndarray    # (2,): dx, dy (m)


def draw_frame(rng: np.random.Generator, n_robots: int, f: CameraFaults) -> FrameFaults:
    """One frame's faults; always draws 2 uniforms and 3 n + 2 normals from rng."""
    u = rng.random(2)
    z = rng.standard_normal(3 * n_robots + 2)
    offsets = z[: 3 * n_robots].reshape(n_robots, 3) * np.array([f.noise_xy, f.noise_xy, f.noise_phi])
    return FrameFaults(dropped=bool(u[0] < f.drop), ball_hidden=bool(u[1] < f.ball_missing),
                       robot_offsets=offsets, ball_offset=z[3 * n_robots:] * f.noise_xy)


def yaw_quaternion(dphi) -> np.ndarray:
    """(..., 4) quaternions (x, y, z, w) of rotations by dphi about the world z axis."""
    dphi = np.asarray(dphi, dtype=float)
    return np.stack([np.zeros_like(dphi), np.zeros_like(dphi), np.sin(dphi / 2), np.cos(dphi / 2)], axis=-1)


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a b of (..., 4) quaternions (x, y, z, w): b first, then a."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, float), -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def displace(poses: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Poses (n, 7) = (x, y, z, qx, qy, qz, qw) moved by (n, 2) or (n, 3) offsets (dx, dy[, dphi]).

    The heading offset turns each pose about the world z axis; z is kept.
    Zero offsets return the poses unchanged, bit for bit.
    """
    out = np.array(poses, dtype=float, copy=True).reshape(-1, 7)
    offsets = np.asarray(offsets, dtype=float).reshape(len(out), -1)
    out[:, 0:2] += offsets[:, 0:2]
    if offsets.shape[1] > 2:
        turn = offsets[:, 2] != 0.0
        if np.any(turn):
            out[turn, 3:7] = quaternion_multiply(yaw_quaternion(offsets[turn, 2]), out[turn, 3:7])
    return out
