"""vision_tracker node: camera pixels -> /vision/<team>, /vision/<opponent>, /vision/ball.

Every output keeps the image's stamp. Our team: five poses by id, NaN for a
robot unseen longer than max_coast. Opponents: the positions seen (order
free; orientation unknown, identity quaternion). Ball: only when seen.
The segmentation, blobs, camera model and tracking are cmsoccer_control.vision.
A bad image or camera_info is skipped; each kind of problem is logged once
and counted (`log_once.counts`).
"""
from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import Point, Pose, PoseArray, PointStamped
from rclpy.node import Node

from cmsoccer_control.vision import Tracker, VisionParams, detect, refine_ours
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.field import TEAMS, other_team
from cmsoccer_msgs_py.logonce import OncePerKind
from cmsoccer_msgs_py.params import Param, declare_all
from cmsoccer_msgs_py.runner import run

NS = convert.NS


def _docs() -> list[Param]:
    named = {
        "min_saturation": ("prefilter: a pixel is a candidate if max(r,g,b) - min(r,g,b) >= this", 0, 255),
        "ball_max_elongation": ("max sqrt(major/minor second moment) of a ball blob", 1.0, 100.0),
        "colour_weighted_centroids": ("weight blob pixels by colour closeness", None, None),
        "robot_marker_height": ("height of the robot markers above the floor, m", 0.0, 1.0),
        "ball_height": ("height of the ball centre, m", 0.0, 1.0),
        "bar_offset": ("nominal centre-dot to id-bar distance, m", 0.0, 0.2),
        "dot_radius": ("effective rendered radius of the team dot, m", 0.0, 0.2),
        "bar_length": ("id bar length across the heading, m", 0.0, 0.3),
        "bar_width": ("id bar width along the heading, m", 0.0, 0.3),
        "fit_markers": ("refine our poses by fitting the marker model to the pixels", None, None),
        "fit_phi_range": ("marker fit: +- heading search range, deg", 0.0, 45.0),
        "fit_phi_step": ("marker fit: heading step, deg", 0.01, 10.0),
        "fit_shift_range": ("marker fit: +- position search range, m", 0.0, 0.05),
        "fit_shift_step": ("marker fit: position step, m", 1e-5, 0.01),
        "fit_beta": ("marker fit: posterior exp(-beta * mismatched pixels)", 0.0, 100.0),
        "fit_max_mismatch": ("reject a marker fit above this mismatched fraction", 0.0, 1.0),
        "bar_min_dist": ("min dot-to-bar distance for pairing, m", 0.0, 0.2),
        "bar_max_dist": ("max dot-to-bar distance for pairing, m", 0.0, 0.3),
        "heading_axis_weight": ("start heading: 0 dot->bar direction, 1 bar axis normal", 0.0, 1.0),
        "max_coast": ("s an unseen robot keeps its last pose before it is reported NaN", 0.0, 10.0),
        "opponent_gate": ("max jump of an opponent track between frames, m", 0.0, 5.0),
    }
    out = [Param("team", "yellow", "our team: its robots carry id bars", choices=TEAMS)]
    for name, value in VisionParams().to_dict().items():
        if name in named:
            desc, lo, hi = named[name]
        elif name.endswith("_rgb"):
            desc, lo, hi = f"reference colour of class '{name[:-4]}' (RGB, brightest channel 255)", None, None
        elif name.endswith("_max_dist"):
            desc, lo, hi = f"max colour distance to the '{name[:-9]}' reference", 0.0, 442.0
        elif name.endswith("_area"):
            desc, lo, hi = f"{name.replace('_', ' ')} of a blob, pixels", 0, 100000
        else:
            raise KeyError(f"vision parameter {name} has no description")
        out.append(Param(name, value, desc, lo, hi))
    return out


PARAMS = _docs()
DESCRIPTION = "colour-segmentation vision: robots (id, heading) and ball from /camera/image_raw"


class VisionTrackerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("vision_tracker", **kwargs)
        p = declare_all(self, PARAMS)
        self.team, self.opp = p.team, other_team(p.team)
        self.params = VisionParams.from_dict({k: v for k, v in vars(p).items() if k != "team"})
        self.tracker = Tracker(self.params)
        self.camera = None
        self._camera_p = None
        self._waiting = None
        self.frames = 0
        self.skipped = 0
        self.log_once = OncePerKind(self.get_logger())
        self.ms = []
        self.pub_ball = self.create_publisher(PointStamped, topics.VISION_BALL.name, topics.VISION_BALL.qos)
        t_ours, t_opp = topics.vision_team(self.team), topics.vision_team(self.opp)
        self.pub_ours = self.create_publisher(PoseArray, t_ours.name, t_ours.qos)
        self.pub_opp = self.create_publisher(PoseArray, t_opp.name, t_opp.qos)
        self.create_subscription(topics.CAMERA_INFO.type, topics.CAMERA_INFO.name, self.on_info,
                                 topics.CAMERA_INFO.qos)
        self.create_subscription(topics.CAMERA_IMAGE.type, topics.CAMERA_IMAGE.name, self.on_image,
                                 topics.CAMERA_IMAGE.qos)

    def on_info(self, msg) -> None:
        key = (msg.width, msg.height, tuple(msg.p))
        if self._camera_p != key:
            try:
                self.camera = convert.model_from_camera_info(msg)
                self._camera_p = key
            except ValueError as e:
                self.log_once(f"camera_info_{getattr(e, 'kind', 'invalid')}", f"camera_info rejected: {e}")
        if self._waiting is not None and self.camera is not None:  # the first image came before its info
            image, self._waiting = self._waiting, None
            self.on_image(image)

    def on_image(self, msg) -> None:
        if self.camera is None:
            if self._waiting is None:  # keep the very first image until its camera_info arrives
                self._waiting = msg
                return
            self._waiting = msg
            return self._skip("no_camera_info", "no camera_info received yet: cannot map pixels to the field")
        try:
            rgb = convert.rgb_from_image(msg)
        except ValueError as e:
            return self._skip(f"image_{getattr(e, 'kind', 'invalid')}", f"image rejected: {e}")
        if (rgb.shape[1], rgb.shape[0]) != (self.camera.width, self.camera.height):
            return self._skip("size_mismatch", f"image {rgb.shape[1]}x{rgb.shape[0]} does not match camera_info "
                              f"{self.camera.width}x{self.camera.height}")
        t0 = time.perf_counter()
        ns = convert.ns_from_stamp(msg.header.stamp)
        t = ns / NS
        # Ball and opponents first, before our robots' marker fit (two thirds of the time): the ball
        # filter and the controllers' obstacle tracks work on them while the fit runs.
        det = detect(rgb, self.camera, self.params, self.team, refine=False)
        ball = det.ball
        if ball is not None and np.all(np.isfinite(ball)):
            out = PointStamped(header=msg.header)
            out.point = Point(x=float(ball[0]), y=float(ball[1]), z=0.0)
            self.pub_ball.publish(out)
        opp = PoseArray(header=msg.header)
        for x, y in self.tracker.update_opponents(det, t)[0]:
            if np.isfinite(x) and np.isfinite(y):
                pose = Pose()
                pose.position.x, pose.position.y = float(x), float(y)
                pose.orientation.w = 1.0
                opp.poses.append(pose)
        self.pub_opp.publish(opp)
        # Our team last: it is the frame tick of the ball filter and the controllers.
        ours_now = self.tracker.update_ours(refine_ours(det, self.params), t)[0]
        ours = convert.pose_array(ns, [ours_now[i] for i in sorted(ours_now)])
        ours.header = msg.header
        self.pub_ours.publish(ours)
        self.ms.append((time.perf_counter() - t0) * 1e3)
        self.frames += 1
        if self.frames % 300 == 0:
            self.get_logger().info(f"{self.frames} frames, vision {np.median(self.ms[-300:]):.2f} ms median "
                                   "(detect, track, publish)")

    def _skip(self, kind: str, why: str) -> None:
        self.skipped += 1
        self.log_once(kind, f"frame skipped: {why}")


def main(args=None):
    return run(VisionTrackerNode, "vision_tracker", DESCRIPTION, PARAMS, args)


if __name__ == "__main__":
    raise SystemExit(main())
