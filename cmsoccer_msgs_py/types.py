"""Plain types the pure code uses (no ROS): poses, ball state, camera model."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

NAN = float("nan")


@dataclass(frozen=True)
class Pose2D:
    """A robot pose in the field frame: x, y (m), phi (rad, from +x, CCW)."""

    x: float
    y: float
    phi: float

    @property
    def valid(self) -> bool:
        return all(math.isfinite(v) for v in (self.x, self.y, self.phi))

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.phi)


UNSEEN = Pose2D(NAN, NAN, NAN)


@dataclass(frozen=True)
class BallState:
    """Ball position and velocity in the field frame (m, m/s)."""

    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0


@dataclass(frozen=True)
class CameraModel:
    """A pinhole camera: K (3x3) and the field-to-camera-optical extrinsics.

    A field point X maps to pixels by u ~ K (R X + t); pixel centres are at
    integer (u, v), u to the right, v down (the ROS camera convention).
    """

    width: int
    height: int
    K: np.ndarray  # 3x3
    R: np.ndarray  # 3x3, field -> optical
    t: np.ndarray  # 3, field -> optical

    @property
    def P(self) -> np.ndarray:
        """The 3x4 projection K [R | t] of field points to pixels."""
        return self.K @ np.hstack([self.R, self.t.reshape(3, 1)])

    def project(self, xyz: np.ndarray) -> np.ndarray:
        """(N,3) field points -> (N,2) pixels."""
        xyz = np.atleast_2d(np.asarray(xyz, dtype=float))
        h = (self.P @ np.hstack([xyz, np.ones((len(xyz), 1))]).T).T
        return h[:, :2] / h[:, 2:3]

    def plane_homography(self, z: float) -> np.ndarray:
        """3x3 H mapping field (x, y, 1) on the plane at height z to pixels."""
        P = self.P
        return np.column_stack([P[:, 0], P[:, 1], P[:, 2] * z + P[:, 3]])

    def pixels_to_plane(self, uv: np.ndarray, z: float) -> np.ndarray:
        """(N,2) pixels -> (N,2) field points on the plane at height z."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        Hinv = np.linalg.inv(self.plane_homography(z))
        h = (Hinv @ np.hstack([uv, np.ones((len(uv), 1))]).T).T
        return h[:, :2] / h[:, 2:3]

    @staticmethod
    def from_P(width: int, height: int, P: np.ndarray) -> "CameraModel":
        """Split P = K [R|t] (RQ decomposition of its left 3x3 block)."""
        P = np.asarray(P, dtype=float).reshape(3, 4)
        M = P[:, :3]
        # RQ via QR of the flipped transpose.
        flip = np.flipud(np.eye(3))
        q, r = np.linalg.qr((flip @ M).T)
        K = flip @ r.T @ flip
        R = flip @ q.T
        signs = np.diag(np.sign(np.diag(K)))
        K, R = K @ signs, signs @ R
        t = np.linalg.solve(K, P[:, 3])
        return CameraModel(width, height, K / K[2, 2], R, t)


def overhead_camera(width: int, height: int, fov_y_deg: float, cam_height: float,
                    principal_point: tuple[float, float] | None = None) -> CameraModel:
    """A camera at (0, 0, cam_height) looking straight down: image u along +x,
    image v along -y (so the field appears as on a map, +x to the right).

    principal_point defaults to the image centre ((w-1)/2, (h-1)/2)."""
    fy = (height / 2.0) / math.tan(math.radians(fov_y_deg) / 2.0)
    cx, cy = principal_point or ((width - 1) / 2.0, (height - 1) / 2.0)
    K = np.array([[fy, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    R = np.diag([1.0, -1.0, -1.0])
    t = np.array([0.0, 0.0, cam_height])
    return CameraModel(width, height, K, R, t)
