"""The physical field in pybullet: walls, goals, ten differential-drive robots,
the ball, and the overhead camera. No ROS here; the sim node drives it.

Robots are rigid cylinders. Each has two wheels (left, right) whose speeds
follow the commanded speeds through a first-order motor lag and an
acceleration limit; the wheels push the body with a traction force limited by
friction (mu m g), so robots accelerate realistically, collide and push each
other and the ball. There is no local feedback on the robot: a command holds
until the next one.

The camera never sees the physics bodies: every robot and the ball have a
visual-only copy (no collision shape, no mass) that render() places where the
sim says, by default exactly on its body. The sim's camera faults (noise, a
missing ball) move only these copies, so physics is never touched.
"""
from __future__ import annotations

import functools
import math
import sys
from dataclasses import dataclass, field

import numpy as np
import pybullet as p
from pybullet_utils import bullet_client

from cmsoccer_msgs_py.field import (BALL_MASS, BALL_RADIUS, GOAL_DEPTH, GOAL_WIDTH,
                                    HALF_LENGTH, HALF_WIDTH, ROBOT_HEIGHT, ROBOT_RADIUS,
                                    ROBOTS_PER_TEAM, TEAMS, WALL_HEIGHT, WALL_THICKNESS)
from cmsoccer_msgs_py.types import CameraModel, overhead_camera
from cmsoccer_sim import markers

GRAVITY = 9.81


@dataclass(frozen=True)
class WorldParams:
    physics_dt: float = 1.0 / 240.0
    robot_mass: float = 1.5           # kg
    wheel_base: float = 0.10          # m, distance between the wheels
    max_wheel_speed: float = 1.0      # m/s
    max_wheel_accel: float = 3.0      # m/s^2, motor acceleration limit
    motor_tau: float = 0.03           # s, first-order motor lag
    traction_mu: float = 0.8          # wheel-floor friction: force limit mu m g
    ball_rolling_decel: float = 0.4   # m/s^2, carpet rolling resistance
    ball_restitution: float = 0.6
    robot_restitution: float = 0.3
    camera_width: int = 480
    camera_height: int = 270
    camera_fov_y_deg: float = 26.0
    camera_z: float = 4.0             # m above the floor
    patterned_teams: tuple[str, ...] = ("yellow",)
    draw_floor: bool = False          # a green floor quad: 4x slower camera (bench/sim.py)


def yaw_of(quat) -> float:
    x, y, z, w = quat
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


@dataclass
class Robot:
    body: int
    team: str
    robot_id: int
    cmd: np.ndarray = field(default_factory=lambda: np.zeros(2))     # commanded (v_l, v_r)
    wheels: np.ndarray = field(default_factory=lambda: np.zeros(2))  # actual (v_l, v_r)
    visual: int = -1  # the visual-only copy the camera sees


def rgb_of_rgba(rgba: np.ndarray) -> np.ndarray:
    """(h, w, 3) of a C-contiguous (h, w, 4) uint8 image. On a little-endian machine by the bytes
    of each pixel's uint32 (0.15 ms at 480x270 against 0.5 ms for numpy's strided 3-of-4 copy)."""
    h, w, _ = rgba.shape
    if sys.byteorder != "little" or not rgba.flags.c_contiguous:
        return np.ascontiguousarray(rgba[:, :, :3])
    v = rgba.view(np.uint32).reshape(-1)
    out = np.empty((h * w, 3), np.uint8)
    out[:, 0] = v
    out[:, 1] = v >> 8
    out[:, 2] = v >> 16
    return out.reshape(h, w, 3)


def _rgba(rgb, a=1.0):
    return [c / 255.0 for c in rgb] + [a]


class World:
    """One pybullet world in DIRECT mode (several may live in one process)."""

    def __init__(self, params: WorldParams = WorldParams()):
        self.params = params
        self.pb = bullet_client.BulletClient(connection_mode=p.DIRECT)
        # The calls of every physics step and frame, bound once: BulletClient looks each call up
        # (getattr + inspect + a new partial) every time, 0.5 ms of a profiled frame.
        bound = lambda f: functools.partial(f, physicsClientId=self.pb._client)  # noqa: E731
        self._get_pose, self._get_velocity = bound(p.getBasePositionAndOrientation), bound(p.getBaseVelocity)
        self._force, self._torque = bound(p.applyExternalForce), bound(p.applyExternalTorque)
        self._step_sim, self._put = bound(p.stepSimulation), bound(p.resetBasePositionAndOrientation)
        self._camera_image = bound(p.getCameraImage)
        self.pb.setGravity(0, 0, -GRAVITY)
        self.pb.setTimeStep(params.physics_dt)
        self.pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        self.time = 0.0
        # A visual the camera cannot see (far beyond the far plane): a body without
        # a visual shape would be drawn from its collision shape.
        self._unseen = self.pb.createVisualShape(p.GEOM_BOX, halfExtents=[0.001] * 3,
                                                 visualFramePosition=[0, 0, -50])
        self._build_field()
        self.robots: dict[tuple[str, int], Robot] = {}
        for team in TEAMS:
            for i in range(ROBOTS_PER_TEAM):
                self.robots[(team, i)] = self._make_robot(team, i)
        self.ball = self._make_ball()
        # The visual-only copies, created after every physics body (whose ids stay as before).
        for r in self.robots.values():
            r.visual = self._robot_body(r.team, r.robot_id, visual_only=True)
        self.ball_visual = self._ball_body(visual_only=True)
        # TinyRenderer's principal point, measured on rendered frames (320x180,
        # 480x270, 481x271): (w/2, h/2 - 1), half a pixel off the image centre
        # in both axes. CameraInfo carries this, so vision maps pixels exactly.
        self.camera: CameraModel = overhead_camera(
            params.camera_width, params.camera_height, params.camera_fov_y_deg, params.camera_z,
            principal_point=(params.camera_width / 2.0, params.camera_height / 2.0 - 1.0))
        self._view = self.pb.computeViewMatrix([0, 0, params.camera_z], [0, 0, 0], [0, 1, 0])
        self._proj = self.pb.computeProjectionMatrixFOV(
            params.camera_fov_y_deg, params.camera_width / params.camera_height, 0.5, params.camera_z + 1)

    # --- construction -------------------------------------------------------------------------
    def _box(self, half, pos, rgb, mass=0.0, restitution=0.6):
        pb = self.pb
        col = pb.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        vis = pb.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=_rgba(rgb))
        body = pb.createMultiBody(mass, col, vis, pos)
        pb.changeDynamics(body, -1, restitution=restitution, lateralFriction=0.3)
        return body

    def _build_field(self):
        pb, t, h = self.pb, WALL_THICKNESS, WALL_HEIGHT
        # The floor has no visual shape: TinyRenderer's clear colour (white) is the
        # carpet. Drawing a floor quad under the whole image cost 8 of 10.4 ms
        # per frame at 320x180 (measured); without it the camera is 4x faster.
        # (A body without a visual shape is drawn from its collision shape, so the
        # plane gets a 1 mm visual box far below the camera's near plane instead.)
        if self.params.draw_floor:
            vis = pb.createVisualShape(p.GEOM_BOX, halfExtents=[HALF_LENGTH + 0.4, HALF_WIDTH + 0.4, 0.001],
                                       rgbaColor=_rgba((30, 100, 40)))
        else:
            vis = pb.createVisualShape(p.GEOM_BOX, halfExtents=[0.001] * 3, visualFramePosition=[0, 0, -50])
        self.floor = pb.createMultiBody(0, pb.createCollisionShape(p.GEOM_PLANE), vis, [0, 0, 0])
        pb.changeDynamics(self.floor, -1, lateralFriction=0.5, restitution=0.0)
        # Side walls along x.
        for s in (-1, 1):
            self._box([HALF_LENGTH + t, t / 2, h / 2], [0, s * (HALF_WIDTH + t / 2), h / 2],
                      markers.WALL_RGB, restitution=self.params.ball_restitution)
        # End walls beside the goal mouths, goal back and side walls.
        seg = (HALF_WIDTH - GOAL_WIDTH / 2) / 2
        for sx in (-1, 1):
            for sy in (-1, 1):
                self._box([t / 2, seg, h / 2], [sx * (HALF_LENGTH + t / 2), sy * (GOAL_WIDTH / 2 + seg), h / 2],
                          markers.WALL_RGB, restitution=self.params.ball_restitution)
                self._box([GOAL_DEPTH / 2, t / 2, h / 2],
                          [sx * (HALF_LENGTH + GOAL_DEPTH / 2), sy * (GOAL_WIDTH / 2 + t / 2), h / 2],
                          markers.GOAL_RGB, restitution=self.params.ball_restitution)
            self._box([t / 2, GOAL_WIDTH / 2 + t, h / 2], [sx * (HALF_LENGTH + GOAL_DEPTH + t / 2), 0, h / 2],
                      markers.GOAL_RGB, restitution=self.params.ball_restitution)

    def _robot_body(self, team: str, robot_id: int, visual_only: bool) -> int:
        """A robot's physics body (collision shape, mass, no visible parts) or its visual-only copy.

        Both have the same links (the markers), so that their poses mean the same.
        """
        pb, prm = self.pb, self.params
        body_h = ROBOT_HEIGHT - markers.MARKER_THICKNESS
        top_z = body_h / 2 + markers.MARKER_THICKNESS / 2  # marker centre, relative to the body centre
        link_pos = [[0, 0, top_z]]
        if team in prm.patterned_teams:
            link_pos.append([markers.BAR_OFFSET, 0, top_z])
        n = len(link_pos)
        if visual_only:
            col, mass = -1, 0.0
            vis = pb.createVisualShape(p.GEOM_CYLINDER, radius=ROBOT_RADIUS, length=body_h,
                                       rgbaColor=_rgba(markers.TOP_RGB))
            link_vis = [pb.createVisualShape(p.GEOM_CYLINDER, radius=markers.TEAM_DOT_RADIUS,
                                             length=markers.MARKER_THICKNESS,
                                             rgbaColor=_rgba(markers.TEAM_RGB[team]))]
            if n > 1:
                link_vis.append(pb.createVisualShape(
                    p.GEOM_BOX, halfExtents=[markers.BAR_WIDTH / 2, markers.BAR_LENGTH / 2,
                                             markers.MARKER_THICKNESS / 2],
                    rgbaColor=_rgba(markers.ID_RGB[robot_id])))
        else:
            col = pb.createCollisionShape(p.GEOM_CYLINDER, radius=ROBOT_RADIUS, height=body_h)
            vis, mass, link_vis = self._unseen, prm.robot_mass, [-1] * n
        return pb.createMultiBody(
            baseMass=mass, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
            basePosition=[0, 0, body_h / 2],
            linkMasses=[0.0] * n, linkCollisionShapeIndices=[-1] * n, linkVisualShapeIndices=link_vis,
            linkPositions=link_pos, linkOrientations=[[0, 0, 0, 1]] * n,
            linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=[0] * n, linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n)

    def _make_robot(self, team: str, robot_id: int) -> Robot:
        pb, prm = self.pb, self.params
        body = self._robot_body(team, robot_id, visual_only=False)
        izz = 0.5 * prm.robot_mass * ROBOT_RADIUS ** 2
        # Huge roll/pitch inertia: the robot slides and turns but never tips over.
        pb.changeDynamics(body, -1, lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0,
                          restitution=prm.robot_restitution, localInertiaDiagonal=[1e3, 1e3, izz],
                          linearDamping=0.0, angularDamping=0.0)
        return Robot(body, team, robot_id)

    def _ball_body(self, visual_only: bool) -> int:
        pb = self.pb
        if visual_only:
            vis = pb.createVisualShape(p.GEOM_SPHERE, radius=BALL_RADIUS, rgbaColor=_rgba(markers.BALL_RGB))
            return pb.createMultiBody(0.0, -1, vis, [0, 0, BALL_RADIUS])
        col = pb.createCollisionShape(p.GEOM_SPHERE, radius=BALL_RADIUS)
        return pb.createMultiBody(BALL_MASS, col, self._unseen, [0, 0, BALL_RADIUS])

    def _make_ball(self) -> int:
        pb = self.pb
        ball = self._ball_body(visual_only=False)
        # Rolling resistance is applied by hand in step() (a known constant deceleration);
        # bullet's own rolling friction is off so the two do not stack.
        pb.changeDynamics(ball, -1, restitution=self.params.ball_restitution, lateralFriction=0.0,
                          rollingFriction=0.0, spinningFriction=0.0, linearDamping=0.0, angularDamping=0.0)
        return ball

    # --- state ----------------------------------------------------------------------------------
    def place_robot(self, team: str, robot_id: int, x: float, y: float, phi: float) -> None:
        r = self.robots[(team, robot_id)]
        z = (ROBOT_HEIGHT - markers.MARKER_THICKNESS) / 2
        self.pb.resetBasePositionAndOrientation(r.body, [x, y, z], self.pb.getQuaternionFromEuler([0, 0, phi]))
        self.pb.resetBaseVelocity(r.body, [0, 0, 0], [0, 0, 0])
        r.cmd[:] = 0.0
        r.wheels[:] = 0.0

    def place_ball(self, x: float, y: float, vx: float = 0.0, vy: float = 0.0) -> None:
        self.pb.resetBasePositionAndOrientation(self.ball, [x, y, BALL_RADIUS], [0, 0, 0, 1])
        self.pb.resetBaseVelocity(self.ball, [vx, vy, 0], [0, 0, 0])

    def set_wheels(self, team: str, robot_id: int, v_left: float, v_right: float) -> None:
        """Command wheel speeds (m/s); clamped to the motor's limit."""
        lim = self.params.max_wheel_speed
        self.robots[(team, robot_id)].cmd[:] = np.clip([v_left, v_right], -lim, lim)

    def robot_pose(self, team: str, robot_id: int) -> tuple[float, float, float]:
        pos, quat = self._get_pose(self.robots[(team, robot_id)].body)
        return (pos[0], pos[1], yaw_of(quat))

    def robot_velocity(self, team: str, robot_id: int) -> tuple[float, float, float]:
        lin, ang = self._get_velocity(self.robots[(team, robot_id)].body)
        return (lin[0], lin[1], ang[2])

    def ball_state(self) -> tuple[float, float, float, float]:
        pos, _ = self._get_pose(self.ball)
        lin, _ = self._get_velocity(self.ball)
        return (pos[0], pos[1], lin[0], lin[1])

    # --- dynamics -------------------------------------------------------------------------------
    def _drive(self, r: Robot, dt: float) -> None:
        prm = self.params
        # Motor: first-order lag towards the command, with an acceleration limit (in floats: the
        # same arithmetic as on the 2-element arrays, without numpy's per-call cost).
        k, lim = min(1.0, dt / prm.motor_tau), prm.max_wheel_accel * dt
        (c0, c1), (w0, w1) = r.cmd.tolist(), r.wheels.tolist()
        w0 += min(max((c0 - w0) * k, -lim), lim)
        w1 += min(max((c1 - w1) * k, -lim), lim)
        r.wheels[0], r.wheels[1] = w0, w1
        v_des = 0.5 * (w0 + w1)
        w_des = (w1 - w0) / prm.wheel_base
        pos, quat = self._get_pose(r.body)
        lin, ang = self._get_velocity(r.body)
        phi = yaw_of(quat)
        c, s = math.cos(phi), math.sin(phi)
        v_fwd = lin[0] * c + lin[1] * s
        v_lat = -lin[0] * s + lin[1] * c
        # Traction: the wheels servo the body towards the wheel velocities, but
        # can push no harder than friction allows (shared by both directions).
        servo = prm.robot_mass / (2.0 * dt)
        f_max = prm.traction_mu * prm.robot_mass * GRAVITY
        f_fwd = servo * (v_des - v_fwd)
        f_lat = -servo * v_lat
        norm = math.hypot(f_fwd, f_lat)
        if norm > f_max:
            f_fwd, f_lat = f_fwd * f_max / norm, f_lat * f_max / norm
        izz = 0.5 * prm.robot_mass * ROBOT_RADIUS ** 2
        tau_max = f_max * prm.wheel_base / 2.0
        tau = max(-tau_max, min(tau_max, izz / (2.0 * dt) * (w_des - ang[2])))
        fx, fy = f_fwd * c - f_lat * s, f_fwd * s + f_lat * c
        self._force(r.body, -1, [fx, fy, 0.0], pos, p.WORLD_FRAME)
        self._torque(r.body, -1, [0.0, 0.0, tau], p.WORLD_FRAME)

    def _roll_ball(self) -> None:
        lin, _ = self._get_velocity(self.ball)
        speed = math.hypot(lin[0], lin[1])
        if speed < 1e-4:
            return
        # Constant rolling deceleration, but never enough to reverse the ball in one step.
        a = min(self.params.ball_rolling_decel, speed / self.params.physics_dt)
        f = BALL_MASS * a / speed
        pos, _ = self._get_pose(self.ball)
        self._force(self.ball, -1, [-f * lin[0], -f * lin[1], 0.0], pos, p.WORLD_FRAME)

    def step(self) -> None:
        """Advance one physics step (params.physics_dt)."""
        dt = self.params.physics_dt
        for r in self.robots.values():
            self._drive(r, dt)
        self._roll_ball()
        self._step_sim()
        self.time += dt

    # --- camera ---------------------------------------------------------------------------------
    def scene(self) -> tuple[np.ndarray, np.ndarray]:
        """The bodies' exact poses as the camera would draw them: robots (n, 7) in the order of
        self.robots and the ball (7,), each (x, y, z, qx, qy, qz, qw)."""
        get = self._get_pose
        robots = np.array([[*pos, *quat] for pos, quat in (get(r.body) for r in self.robots.values())])
        pos, quat = get(self.ball)
        return robots, np.array([*pos, *quat])

    def render(self, robots: np.ndarray | None = None, ball: np.ndarray | None = None,
               show_ball: bool = True) -> np.ndarray:
        """The overhead camera image, (height, width, 3) uint8 RGB, row 0 at the top.

        robots (n, 7) / ball (7,): where to draw them (see scene(); default: where
        they are); show_ball False leaves the ball out of the picture.
        """
        prm = self.params
        if robots is None or ball is None:
            scene_robots, scene_ball = self.scene()
            robots = scene_robots if robots is None else robots
            ball = scene_ball if ball is None else ball
        put = self._put
        for r, pose in zip(self.robots.values(), robots, strict=True):
            put(r.visual, pose[:3].tolist(), pose[3:].tolist())
        if show_ball:
            put(self.ball_visual, ball[:3].tolist(), ball[3:].tolist())
        else:  # below the floor, beyond the far plane
            put(self.ball_visual, [0.0, 0.0, -50.0], [0.0, 0.0, 0.0, 1.0])
        _, _, rgba, _, _ = self._camera_image(
            prm.camera_width, prm.camera_height, self._view, self._proj, shadow=0,
            lightDirection=[0, 0, 1], renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK)
        rgba = np.ascontiguousarray(rgba, dtype=np.uint8).reshape(prm.camera_height, prm.camera_width, 4)
        return rgb_of_rgba(rgba)

    def close(self) -> None:
        try:
            self.pb.disconnect()
        except p.error:
            pass
