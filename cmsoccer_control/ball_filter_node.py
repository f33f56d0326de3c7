"""ball_filter node: /vision/ball -> /ball/state and /ball/prediction (filterpy Kalman filter).

Every camera frame arrives as /vision/<team> (always published); a frame
without a /vision/ball message is a missed detection and the filter coasts.
Both outputs carry the camera frame's stamp; prediction poses carry their
future stamps. A frame the filter has no estimate for (no track yet, or
lost) gets an empty /ball/prediction with its stamp, so that every frame is
answered: the team node waits for that answer in lockstep. The robots of both
/vision/<team> topics tell the filter when a robot may have pushed the ball:
those of the newest frame before the one being filtered (the ball is taken
first, before its frame's robots arrive; and whichever of a frame's messages
comes first, the filter uses the same robots, so lockstep runs repeat). It
does not wait for anything: frame k-1's robots left the tracker a frame
before frame k's ball, and the ball leaves before its own frame's robots,
which is the order the filter needs (a ball arriving after its own tick
would be skipped as not newer, and logged).
"""
from __future__ import annotations

import collections
import math

import numpy as np
from nav_msgs.msg import Path
from rclpy.node import Node

from cmsoccer_control.ball_filter import BallFilter, BallFilterParams
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.field import TEAMS, other_team
from cmsoccer_msgs_py.params import Param, dataclass_params, declare_all
from cmsoccer_msgs_py.runner import run
from cmsoccer_msgs_py.types import BallState

DOCS = {
    "accel_noise_psd": ("white-noise acceleration spectral density q, m^2/s^3", 0.0, 100.0),
    "measurement_noise_std": ("std of one detection per axis, m", 1e-5, 1.0),
    "init_velocity_std": ("velocity std of a new track, m/s", 1e-3, 100.0),
    "gate_chi2": ("squared Mahalanobis distance above which a detection is not fused", 0.1, 1000.0),
    "kick_frames": ("consecutive gated detections on a line that reset the track (a kick)", 2, 30),
    "kick_residual_tol": ("RMS residual of that line fit, m", 1e-5, 1.0),
    "kick_max_speed": ("fastest plausible kick, m/s", 0.1, 100.0),
    "contact_distance": ("a robot centre this near the ball may push it within a frame, m", 0.0, 1.0),
    "contact_velocity_std": ("std of such a push's velocity change, m/s (0: no push model)", 0.0, 10.0),
    "max_coast_time": ("s without a fused detection before the track is lost", 0.01, 60.0),
    "rolling_decel": ("ball rolling deceleration used in prediction, m/s^2", 0.0, 10.0),
    "wall_restitution": ("effective wall restitution", 0.0, 1.0),
    "restitution_std": ("uncertainty of the restitution", 0.0, 1.0),
    "model_walls": ("wall bounces in the filter's prediction step", None, None),
    "prediction_horizon": ("horizon of /ball/prediction, s", 0.01, 30.0),
    "prediction_step": ("step of /ball/prediction, s", 0.001, 1.0),
}
PARAMS = [Param("team", "yellow", "our team (its /vision/<team> marks every camera frame)", choices=TEAMS)] \
    + dataclass_params(BallFilterParams(), DOCS)
DESCRIPTION = "Kalman filter of the ball: velocity, covariances and the predicted trajectory"
NS = convert.NS


class BallFilterNode(Node):
    def __init__(self, **kwargs):
        super().__init__("ball_filter", **kwargs)
        p = declare_all(self, PARAMS)
        core = {k: v for k, v in vars(p).items() if k != "team"}
        self.params = BallFilterParams.from_dict(core)
        self.filter = BallFilter(self.params)
        self.last_ns = -1
        self.status = None
        self.team = p.team
        # per team, the robot centres of the newest few frames seen: [(stamp ns, (N, 2))], oldest first
        self.robots = {team: collections.deque(maxlen=8) for team in TEAMS}
        self.pub_state = self.create_publisher(topics.BALL_STATE.type, topics.BALL_STATE.name, topics.BALL_STATE.qos)
        self.pub_pred = self.create_publisher(topics.BALL_PREDICTION.type, topics.BALL_PREDICTION.name,
                                              topics.BALL_PREDICTION.qos)
        # The ball subscription first: when a frame's ball and team messages are
        # both waiting, the executor takes the ball first.
        self.create_subscription(topics.VISION_BALL.type, topics.VISION_BALL.name, self.on_ball,
                                 topics.VISION_BALL.qos)
        tick = topics.vision_team(p.team)
        self.create_subscription(tick.type, tick.name, self.on_frame, tick.qos)
        other = other_team(p.team)
        theirs = topics.vision_team(other)
        self.create_subscription(theirs.type, theirs.name, lambda m: self._robots(other, m), theirs.qos)

    def _robots(self, team: str, msg) -> None:
        self.robots[team].append((convert.ns_from_stamp(msg.header.stamp), convert.positions(msg.poses)))

    def robots_before(self, ns: int) -> np.ndarray:
        """Both teams' robot centres of the newest frame before `ns` (none seen: no rows)."""
        parts = [next((pts for t, pts in reversed(frames) if t < ns), np.zeros((0, 2)))
                 for frames in self.robots.values()]
        return np.vstack(parts)

    def on_ball(self, msg) -> None:
        self._step(convert.ns_from_stamp(msg.header.stamp), (msg.point.x, msg.point.y))

    def on_frame(self, msg) -> None:
        ns = convert.ns_from_stamp(msg.header.stamp)
        self._robots(self.team, msg)
        if ns > self.last_ns:  # no ball in this frame: coast
            self._step(ns, None)

    def _step(self, ns: int, z) -> None:
        if z is not None and not all(math.isfinite(v) for v in z):
            self.get_logger().error(f"/vision/ball with a non-finite point {z}: skipped",
                                    throttle_duration_sec=2.0)
            return
        if ns <= self.last_ns:
            self.get_logger().warning(f"ball measurement at {ns / NS:.3f} s is not newer than "
                                      f"{self.last_ns / NS:.3f} s: skipped", throttle_duration_sec=2.0)
            return
        self.last_ns = ns
        est = self.filter.update(ns / NS, z, self.robots_before(ns))
        if est.status != self.status:
            # Tracking, coasting, gating, pushes and kick resets alternate all the time: debug
            # level. Losing and starting a track are worth a line at info.
            log = self.get_logger().info if est.status in ("lost", "init") else self.get_logger().debug
            log(f"ball track: {est.status}")
            self.status = est.status
        if not est.valid or est.status == "lost":
            self.pub_pred.publish(convert.path_from_poses(ns, []))  # answered: no estimate
            return
        odom = convert.odometry_from_ball(ns, BallState(est.x, est.y, est.vx, est.vy))
        P = est.P
        cov = [0.0] * 36
        cov[0], cov[1], cov[6], cov[7] = P[0, 0], P[0, 1], P[1, 0], P[1, 1]
        odom.pose.covariance = cov
        tcov = [0.0] * 36
        tcov[0], tcov[1], tcov[6], tcov[7] = P[2, 2], P[2, 3], P[3, 2], P[3, 3]
        odom.twist.covariance = tcov
        self.pub_state.publish(odom)
        self.pub_pred.publish(self.prediction(ns))

    def prediction(self, ns: int) -> Path:
        step = self.params.prediction_step
        traj = self.filter.trajectory()
        stamps = [ns + round((k + 1) * step * NS) for k in range(len(traj))]
        return convert.path_from_poses(ns, [(x, y, 0.0) for x, y in traj], stamps)


def main(args=None):
    return run(BallFilterNode, "ball_filter", DESCRIPTION, PARAMS, args)


if __name__ == "__main__":
    raise SystemExit(main())
