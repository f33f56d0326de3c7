"""Conversions between ROS messages and the plain types of the pure code.

Every function that reads a message validates it and raises ValueError with a
one-line reason, so that a node can log that line and skip the message.
"""
from __future__ import annotations

import array
import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, PoseArray, Quaternion
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header

from cmsoccer_msgs_py.field import FRAME_ID, HALF_LENGTH, HALF_WIDTH
from cmsoccer_msgs_py.types import BallState, CameraModel, Pose2D

NS = 1_000_000_000
TARGET_MARGIN = 1.0   # m beyond the field's half-length / half-width that a target may lie


class Rejected(ValueError):
    """A ValueError that also names the check that failed (`kind`), so that a node can log each kind once."""

    def __init__(self, kind: str, text: str):
        super().__init__(text)
        self.kind = kind


def stamp_from_ns(ns: int) -> Time:
    return Time(sec=int(ns // NS), nanosec=int(ns % NS))


def ns_from_stamp(stamp: Time) -> int:
    return int(stamp.sec) * NS + int(stamp.nanosec)


def header(ns: int, frame_id: str = FRAME_ID) -> Header:
    return Header(stamp=stamp_from_ns(ns), frame_id=frame_id)


def quaternion_from_yaw(phi: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(phi / 2.0), w=math.cos(phi / 2.0))


def yaw_from_quaternion(q: Quaternion) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose_msg(p: Pose2D) -> Pose:
    if not p.valid:  # an unseen robot: NaN position and orientation, by the contract
        nan = float("nan")
        return Pose(position=Point(x=nan, y=nan, z=nan), orientation=Quaternion(x=nan, y=nan, z=nan, w=nan))
    return Pose(position=Point(x=float(p.x), y=float(p.y), z=0.0), orientation=quaternion_from_yaw(p.phi))


def pose2d(msg: Pose) -> Pose2D:
    q = msg.orientation
    if not all(math.isfinite(v) for v in (msg.position.x, msg.position.y, q.x, q.y, q.z, q.w)):
        return Pose2D(float("nan"), float("nan"), float("nan"))
    return Pose2D(msg.position.x, msg.position.y, yaw_from_quaternion(q))


def pose_array(ns: int, poses) -> PoseArray:
    return PoseArray(header=header(ns), poses=[pose_msg(p) for p in poses])


def poses_from_array(msg: PoseArray) -> list[Pose2D]:
    return [pose2d(p) for p in msg.poses]


def positions(poses, skip: int | None = None) -> np.ndarray:
    """(N, 2) positions of the poses (geometry_msgs/Pose) with a finite x and y, in order,
    leaving out index `skip`: obstacles need no heading, so no quaternion is converted."""
    pts = [(q.position.x, q.position.y) for i, q in enumerate(poses) if i != skip]
    return np.array([q for q in pts if math.isfinite(q[0]) and math.isfinite(q[1])], dtype=float).reshape(-1, 2)


def odometry_from_ball(ns: int, b: BallState, child_frame_id: str = "ball") -> Odometry:
    m = Odometry(header=header(ns), child_frame_id=child_frame_id)
    m.pose.pose.position = Point(x=float(b.x), y=float(b.y), z=0.0)
    m.pose.pose.orientation.w = 1.0
    m.twist.twist.linear.x = float(b.vx)
    m.twist.twist.linear.y = float(b.vy)
    return m


def ball_from_odometry(m: Odometry) -> BallState:
    p, v = m.pose.pose.position, m.twist.twist.linear
    vals = (p.x, p.y, v.x, v.y)
    if not all(math.isfinite(x) for x in vals):
        raise ValueError("ball odometry has a non-finite position or velocity")
    return BallState(*vals)


def image_from_rgb(ns: int, rgb: np.ndarray, frame_id: str = FRAME_ID) -> Image:
    h, w, c = rgb.shape
    if c != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected (h, w, 3) uint8, got {rgb.shape} {rgb.dtype}")
    # bytes, never a numpy array: rclpy's array path is far slower for large images.
    return Image(header=header(ns, frame_id), height=h, width=w, encoding="rgb8",
                 is_bigendian=0, step=w * 3, data=rgb.tobytes())


def rgb_from_image(msg: Image) -> np.ndarray:
    """An (h, w, 3) uint8 view of an rgb8 image. ValueError for anything else."""
    if msg.encoding != "rgb8":
        raise Rejected("encoding", f"image encoding {msg.encoding!r}, expected 'rgb8'")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if h <= 0 or w <= 0:
        raise Rejected("empty", f"empty image ({w}x{h})")
    if step < 3 * w:
        raise Rejected("step", f"step {step} < 3 * width {w}")
    data = msg.data
    if len(data) != step * h:
        raise Rejected("data_size", f"image data has {len(data)} bytes, expected step * height = {step * h}")
    # rclpy hands uint8[] over as an array.array: a buffer numpy reads in place (bytes() of it
    # copied all 389 KB of a 480x270 frame again); a plain list still needs the copy.
    buf = np.frombuffer(data if isinstance(data, (bytes, bytearray, memoryview, array.array)) else bytes(data),
                        dtype=np.uint8)
    buf.flags.writeable = False  # a view of the message: read only, like a view of bytes
    return buf.reshape(h, step)[:, : 3 * w].reshape(h, w, 3)


def camera_info_from_model(ns: int, cam: CameraModel) -> CameraInfo:
    """CameraInfo whose P = K [R|t] projects field-frame points to pixels (frame_id 'field').

    K holds the intrinsics; R is the identity (no rectification); there is no
    distortion. The camera is fixed above the field, so its pose lives in P.
    """
    m = CameraInfo(header=header(ns), height=cam.height, width=cam.width, distortion_model="plumb_bob")
    m.d = [0.0] * 5
    m.k = [float(v) for v in cam.K.reshape(-1)]
    m.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    m.p = [float(v) for v in cam.P.reshape(-1)]
    return m


def model_from_camera_info(m: CameraInfo) -> CameraModel:
    P = np.asarray(m.p, dtype=float)
    if P.shape != (12,) or not np.all(np.isfinite(P)) or m.width <= 0 or m.height <= 0:
        raise Rejected("invalid", "camera_info has no valid projection matrix P or size")
    with np.errstate(all="ignore"):
        det = np.linalg.det(P.reshape(3, 4)[:, :3])
        if not (math.isfinite(det) and abs(det) >= 1e-12):
            raise Rejected("singular", "camera_info P is singular (or beyond floating point)")
        cam = CameraModel.from_P(int(m.width), int(m.height), P)
    if not (np.all(np.isfinite(cam.K)) and np.all(np.isfinite(cam.R)) and np.all(np.isfinite(cam.t))):
        raise Rejected("singular", "camera_info P does not split into finite K [R|t]")
    return cam


def diagnostic_status(name: str, message: str, values: dict, level=DiagnosticStatus.OK,
                      hardware_id: str = "") -> DiagnosticStatus:
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()])


def diagnostic_values(msg: DiagnosticStatus) -> dict:
    return {kv.key: kv.value for kv in msg.values}


def path_from_poses(ns: int, poses, stamps_ns=None):
    """nav_msgs/Path of (x, y, theta) poses; one pose is a stationary target,
    several are f(t) with each pose at its own future stamp (stamps_ns)."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    path = Path(header=header(ns))
    out = path.poses
    # Filled in place, field by field: a message equal to one built from each Header, Time and Quaternion
    # constructor, in about half the time (a 40-pose path 0.64 -> 0.36 ms; the team sends several a frame).
    for i, (x, y, th) in enumerate(poses):
        ps = PoseStamped()
        stamp = ps.header.stamp
        stamp.sec, stamp.nanosec = divmod(int(ns if stamps_ns is None else stamps_ns[i]), NS)
        ps.header.frame_id = FRAME_ID
        pose = ps.pose
        pose.position.x, pose.position.y = float(x), float(y)
        half = 0.5 * float(th)
        pose.orientation.z, pose.orientation.w = math.sin(half), math.cos(half)
        out.append(ps)
    return path


def trajectory_knots(xyz, tol: float) -> np.ndarray:
    """Indices of few samples of f(t) that linear interpolation in t reproduces within `tol`.

    xyz: (N, 3) samples at equally spaced times, x, y (m) and unwrapped theta (rad). Between
    two kept samples i < j, linear interpolation misses a sample by at most (j - i)^2 / 8 times the
    largest second difference inside (in x-y distance, m, and in theta, rad, each on its own; the
    bound of the discrete Green's function), so a greedy pass keeps a sample whenever a longer
    segment would break that bound: one pass over the samples, no search. The first and the last
    sample are always kept (a trajectory stays at least two poses: one pose means a stationary
    target); a corner (a wall bounce) is kept as soon as its second difference exceeds 2 tol.
    tol <= 0 keeps every sample. This is what a trajectory target sends (the motion controller
    interpolates linearly between the poses it gets, `resample_target`): a ball lying still needs
    2 poses, one rolling and slowing down about one every five frames.
    """
    xyz = np.asarray(xyz, dtype=float)
    n = len(xyz)
    if n <= 2 or tol <= 0.0:
        return np.arange(n)
    d2 = xyz[2:] - 2.0 * xyz[1:-1] + xyz[:-2]          # d2[k - 1]: at sample k
    c = np.maximum(np.hypot(d2[:, 0], d2[:, 1]), np.abs(d2[:, 2])).tolist()
    limit = 8.0 * tol
    keep, i, worst = [0], 0, 0.0
    for j in range(1, n - 1):                          # may segment (i, j + 1) have j inside it?
        w = max(worst, c[j - 1])
        if w * (j + 1 - i) ** 2 > limit:
            keep.append(j)
            i, worst = j, 0.0
        else:
            worst = w
    keep.append(n - 1)
    return np.array(keep)


def parse_target(msg):
    """A nav_msgs/Path target checked and read once: the stationary tuple (x*, y*, theta*)
    for one pose, else (stamps ns as an int64 array, (N, 3) array of x, y and unwrapped theta) for f(t).

    `Rejected` (a ValueError naming its kind) for an empty path, a frame other
    than 'field' (the path's, or a pose's unless empty), a non-finite value, a
    point more than TARGET_MARGIN outside the field, or stamps that do not
    increase. The motion controller parses each target when it arrives and only
    resamples it (`resample_target`) when a camera frame comes: the Python loop
    over the poses is then off the camera-to-radio path.
    """
    n = len(msg.poses)
    if n == 0:
        raise Rejected("empty", "empty target path")
    frames = {msg.header.frame_id} | {p.header.frame_id for p in msg.poses if p.header.frame_id}
    if frames != {FRAME_ID}:
        raise Rejected("frame", f"target in frame(s) {sorted(frames)}, not '{FRAME_ID}'")
    xyz = np.array([(p.pose.position.x, p.pose.position.y, yaw_from_quaternion(p.pose.orientation))
                    for p in msg.poses], dtype=float)
    if not np.all(np.isfinite(xyz)):
        raise Rejected("non_finite", "target path has a non-finite pose")
    if np.any(np.abs(xyz[:, 0]) > HALF_LENGTH + TARGET_MARGIN) or np.any(np.abs(xyz[:, 1]) > HALF_WIDTH + TARGET_MARGIN):
        raise Rejected("outside", f"target more than {TARGET_MARGIN:g} m outside the field")
    if n == 1:
        return tuple(float(v) for v in xyz[0])
    stamps = np.array([ns_from_stamp(p.header.stamp) for p in msg.poses], dtype=np.int64)
    if np.any(np.diff(stamps) <= 0):
        raise Rejected("stamps", "target path stamps are not increasing")
    xyz[:, 2] = np.unwrap(xyz[:, 2])
    return stamps, xyz


def resample_target(parsed, now_ns: int, dt: float, horizon: float):
    """A parsed target (`parse_target`) for the motion core at `now_ns`: the stationary tuple as
    it is; f(t) resampled on t = k dt, k = 0..round(horizon/dt), t relative to `now_ns` (linear
    in x, y and unwrapped theta; held constant beyond the ends), as an (N, 3) array."""
    if isinstance(parsed, tuple) and len(parsed) == 3:
        return parsed
    stamps, xyz = parsed
    t = (stamps - now_ns) / NS
    grid = np.arange(round(horizon / dt) + 1) * dt
    out = np.column_stack([np.interp(grid, t, xyz[:, 0]), np.interp(grid, t, xyz[:, 1]),
                           np.interp(grid, t, xyz[:, 2])])
    out[:, 2] = (out[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return out


def target_from_path(msg, now_ns: int, dt: float, horizon: float):
    """A target for the motion core from a nav_msgs/Path: `parse_target` then `resample_target`."""
    return resample_target(parse_target(msg), now_ns, dt, horizon)
