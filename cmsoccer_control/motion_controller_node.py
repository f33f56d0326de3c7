"""motion_controller node: one robot's target -> cmd_vel, once per camera frame.

    ros2 run cmsoccer motion_controller --ros-args -r __ns:=/yellow/robot_0 -p robot_id:=0

Subscribes /vision/<team> (its own pose and teammates), /vision/<opponent>
(obstacles) and its own `target` (nav_msgs/Path: one pose = stationary, several
= f(t)); publishes `cmd_vel` stamped with the camera frame it answers. The
control law is cmsoccer_control.motion.control_step.

With `sync_wait` > 0 (./launch.sh --clock lockstep) a frame k is acted on
only once the opponents' frame k and the team's target for frame k-1 are
here (or after sync_wait of wall time, counted), and with those: the
opponents of frame k and the newest target planned before frame k (none
yet: it stops, as without a target). Between
processes they can arrive before or after the tick, and acting on whichever
came first made a seeded lockstep match differ from run to run. A robot
unseen in frame k-1 got no target for it, so then only the opponents are
waited for.
"""
from __future__ import annotations

import collections

import numpy as np
from geometry_msgs.msg import TwistStamped
from rclpy.node import Node

from cmsoccer_control.motion import (ControlParams, control_step, obstacle_input, obstacle_velocities,
                                     twist_from_wheels)
from cmsoccer_control.weights import load_weights
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.field import HALF_LENGTH, HALF_WIDTH, ROBOT_RADIUS, TEAMS, other_team
from cmsoccer_msgs_py.frame_sync import at_or_before
from cmsoccer_msgs_py.logonce import OncePerKind
from cmsoccer_msgs_py.params import Param, declare_all
from cmsoccer_msgs_py.paths import config_file
from cmsoccer_msgs_py.runner import run
from cmsoccer_msgs_py.synced import SyncedFrames

NS = convert.NS

PARAMS = [
    Param("team", "yellow", "our team", choices=TEAMS),
    Param("robot_id", 0, "which of our robots this controller drives", 0, 4),
    Param("v_max", 1.0, "top wheel speed, m/s", 0.05, 5.0),
    Param("c", 0.50, "clearance c of the theta' rule (paper 3.1) for moving targets f(t) "
          "(0.5 measured best for a rolling ball), m", 0.0, 1.0),
    Param("c_stationary", 0.10, "clearance c for stationary targets (positions to take up), m", 0.0, 1.0),
    Param("obstacle_clearance", 2.0 * ROBOT_RADIUS + 0.10, "clearance circle radius around obstacles, m",
          0.0, 1.0),
    Param("final_align", True, "turn in place to theta* at the point (beyond the paper)"),
    Param("arrive_radius", 0.01, "position error accepted as arrived, m", 0.001, 0.5),
    Param("turn_gain", 4.0, "turn rate cap: at most turn_gain |alpha| rad/s (beyond the paper; "
          "0 = eq. 1 as is), 1/s", 0.0, 100.0),
    Param("decel", 1.5, "braking the stationary approach allows for (beyond the paper; 0 = none), m/s^2",
          0.0, 20.0),
    Param("latency", 0.1, "loop delay the stopping distance allows for, s", 0.0, 1.0),
    Param("weights_file", "", "YAML with w_d, w_alpha, w_gamma ('' = share/cmsoccer/config/motion_weights.yaml)"),
    Param("wheel_base", 0.10, "wheel base L: turn rate cap and wheel speeds -> cmd_vel, m", 0.02, 0.5),
    Param("target_timeout", 0.5, "s of sim time without a new target before stopping (0 = never)", 0.0, 60.0),
    Param("vision_timeout", 0.2, "s without seeing itself before stopping", 0.0, 10.0),
    Param("approach_width", 0.08, "moving target lined up within this of the theta* line: drive along theta* "
          "(beyond the paper; 0 = off), m", 0.0, 0.5),
    Param("approach_reach", 0.6, "... and at most this far ahead, m", 0.0, 2.0),
    Param("wall_room", True, "limit c to the room between the target and the wall behind it (beyond the paper)"),
    Param("obstacle_lead", 0.5, "s: steer round where other robots will be, up to this far ahead "
          "(beyond the paper; 0 = still obstacles as in 3.2)", 0.0, 5.0),
    Param("velocity_obstacles", False, "steer round other robots' motion relative to this robot (velocity "
          "cones at the commanded speed, beyond the paper) instead of leading them by obstacle_lead"),
    Param("ahead_penalty", 0.0, "with velocity_obstacles: each moving robot a way passes close in front of "
          "counts as this much more turn, rad (0 = the smaller turn, whichever side)", 0.0, 6.3),
    Param("horizon", 3.0, "horizon of the t* search, s", 0.1, 10.0),
    Param("sync_wait", 0.0, "wall s a camera frame waits for the opponents' frame and the team's target of "
          "the frame before (0 = act at once on what has arrived; ./launch.sh --clock lockstep: 0.75, so that "
          "a seeded match repeats)", 0.0, 5.0),
]
DESCRIPTION = "CMUnited-98 motion control for one robot: target (x*, y*, theta*) or f(t) -> cmd_vel"


class MotionControllerNode(Node):
    def __init__(self, **kwargs):
        super().__init__("motion_controller", **kwargs)
        p = self.p = declare_all(self, PARAMS)
        weights = load_weights(p.weights_file or config_file("motion_weights.yaml"))
        self.params = ControlParams(v_max=p.v_max, c=p.c, c_stationary=p.c_stationary,
                                    obstacle_clearance=p.obstacle_clearance,
                                    weights=weights, final_align=p.final_align, arrive_radius=p.arrive_radius,
                                    turn_gain=p.turn_gain, wheel_base=p.wheel_base, decel=p.decel,
                                    latency=p.latency, approach_width=p.approach_width,
                                    approach_reach=p.approach_reach, horizon=p.horizon,
                                    ahead_penalty=p.ahead_penalty,
                                    field=(HALF_LENGTH, HALF_WIDTH) if p.wall_room else None)
        self.target_msg = None
        # the newest few targets, (stamp ns, convert.parse_target of it or its Rejected error, clock ns
        # when received), oldest first
        self.targets = collections.deque(maxlen=8)
        self.last_seen_ns = None
        # a team's track: (stamp ns, (N, 2) points, (N, 2) velocities); the mates' newest, and the newest
        # few of the opponents' as (stamp ns, track), oldest first
        self.mates = (None, np.zeros((0, 2)), np.zeros((0, 2)))
        self.opponent_frames = collections.deque(maxlen=8)
        self.stop_reason = None
        self.last_output = None
        self.rejections = OncePerKind(self.get_logger())
        self.frame_rx_ns = None    # clock time the newest /vision frame arrived
        self.prev_frame = None     # (stamp ns, seen itself) of the frame acted on last
        self.pub = self.create_publisher(TwistStamped, "cmd_vel", topics.STATE_QOS)
        self._cmd = TwistStamped(header=convert.header(0, "base_link"))
        self.create_subscription(topics.robot_target(p.team, p.robot_id).type, "target", self.on_target,
                                 topics.STATE_QOS)
        ours, theirs = topics.vision_team(p.team), topics.vision_team(other_team(p.team))
        self.create_subscription(theirs.type, theirs.name, self.on_opponents, theirs.qos)
        self.create_subscription(ours.type, ours.name, self.on_frame, ours.qos)
        self.sync = SyncedFrames(self, p.sync_wait, self._inputs_here, self._act,
                                 "the opponents' frame or the team's target")
        if p.vision_timeout > 0:  # frames stop coming (tracker dead): stop without waiting for one
            self.create_timer(min(0.05, p.vision_timeout / 2), self.on_watchdog)
        self.get_logger().info(f"robot {p.team} {p.robot_id}: w_d={weights.w_d:g} w_alpha={weights.w_alpha:g} "
                               f"w_gamma={weights.w_gamma:g}, publishing {self.pub.topic_name}")

    def on_target(self, msg) -> None:
        """Read the target once, here, off the camera-to-radio path; a bad one is kept as its error."""
        self.target_msg = msg
        try:
            target = convert.parse_target(msg)
        except ValueError as e:
            target = e
        self.targets.append((convert.ns_from_stamp(msg.header.stamp), target, self.get_clock().now().nanoseconds))
        self.sync.release()

    @property
    def target_ns(self) -> int | None:
        """Header stamp of the newest target (the team's frame), None before the first."""
        return self.targets[-1][0] if self.targets else None

    @property
    def target_rx_ns(self) -> int | None:
        """Clock time the newest target arrived, None before the first."""
        return self.targets[-1][2] if self.targets else None

    @property
    def opponents(self):
        """The opponents' newest track (before any frame: none, no points)."""
        return self.opponent_frames[-1][1] if self.opponent_frames else (None, np.zeros((0, 2)), np.zeros((0, 2)))

    def _target_for(self, ns: int):
        """(target, clock ns received) to act on in frame `ns`, or None: the newest; with sync_wait, the
        newest planned for an earlier frame, or none (a frame may meet its own plan already here, at
        the first frame depending on timing alone)."""
        if self.p.sync_wait <= 0:
            return self.targets[-1][1:] if self.targets else None
        for stamp, target, rx in reversed(self.targets):
            if stamp < ns:
                return target, rx
        return None

    @staticmethod
    def _track(prev, ns: int, pts: np.ndarray):
        """The next (ns, points, velocities) of a team from its previous one."""
        dt = (ns - prev[0]) / NS if prev[0] is not None else 0.0
        return ns, pts, obstacle_velocities(prev[1], prev[2], pts, dt)

    def on_opponents(self, msg) -> None:
        track = self._track(self.opponents, convert.ns_from_stamp(msg.header.stamp), convert.positions(msg.poses))
        self.opponent_frames.append((track[0], track))
        self.sync.release()

    def _inputs_here(self, ns: int) -> bool:
        """sync_wait: the opponents' frame `ns` and (if this robot was seen in the frame before,
        so that the team planned for it) the team's target for that frame have arrived."""
        if self.opponents[0] is None or self.opponents[0] < ns:
            return False
        prev = self.prev_frame
        return prev is None or not prev[1] or (self.target_ns is not None and self.target_ns >= prev[0])

    def on_watchdog(self) -> None:
        """No /vision frame for vision_timeout: publish one stop (stamped with the clock)."""
        now = self.get_clock().now().nanoseconds
        if (self.frame_rx_ns is not None and self.last_output is not None
                and now - self.frame_rx_ns > self.p.vision_timeout * NS):
            self._stop(now, "no /vision frames")

    def on_frame(self, msg) -> None:
        """One camera frame: act on it now, or once its other inputs are here (sync_wait)."""
        self.frame_rx_ns = self.get_clock().now().nanoseconds
        self.sync.tick(msg)

    def _act(self, msg) -> None:
        """Compute and publish this robot's command, stamped with the frame."""
        ns = convert.ns_from_stamp(msg.header.stamp)
        poses, rid = msg.poses, self.p.robot_id
        self.prev_frame = (ns, len(poses) > rid and convert.pose2d(poses[rid]).valid)
        if len(poses) <= rid:
            self._stop(ns, f"/vision/{self.p.team} has {len(poses)} poses, no robot {rid}")
            return
        me = convert.pose2d(poses[rid])  # only this robot's heading is needed: teammates are obstacles
        self.mates = self._track(self.mates, ns, convert.positions(poses, skip=rid))
        if me.valid:
            self.last_seen_ns = ns
        elif self.last_seen_ns is None or ns - self.last_seen_ns > self.p.vision_timeout * NS:
            self._stop(ns, "lost vision of itself")
            return
        else:  # briefly unseen: hold the last command (still one cmd_vel per frame)
            self._publish(ns, *(self.last_output or (0.0, 0.0)))
            return
        chosen = self._target_for(ns)
        if chosen is None:
            self._stop(ns, "no target yet")
            return
        target, target_rx_ns = chosen
        now = self.get_clock().now().nanoseconds
        if self.p.target_timeout > 0 and now - target_rx_ns > self.p.target_timeout * NS:
            self._stop(ns, f"target older than {self.p.target_timeout:g} s")
            return
        if isinstance(target, ValueError):  # a steady bad target stops every frame, logged once per kind
            self.rejections(f"target_{getattr(target, 'kind', 'invalid')}", f"bad target: {target}; stopping")
            self._stop(ns, "bad target")
            return
        target = convert.resample_target(target, ns, self.params.dt, self.params.horizon)
        pose = me.as_tuple()
        obstacles = np.vstack([obstacle_input(pose, pts, vel, self.params.v_max, self.p.obstacle_lead,
                                              self.p.velocity_obstacles)
                               for _, pts, vel in (self.mates, at_or_before(self.opponent_frames, ns, self.opponents))])
        try:
            out = control_step(pose, target, obstacles, self.params)
        except (ArithmeticError, ValueError) as e:
            self.rejections(f"control_{type(e).__name__}", f"control_step failed: {e!r}; stopping")
            self._stop(ns, "control error")
            return
        if self.stop_reason is not None:
            self.get_logger().info(f"moving again ({out.reason})")
            self.stop_reason = None
        self.last_output = (out.v_l, out.v_r)
        self._publish(ns, out.v_l, out.v_r)

    def destroy_node(self):
        self.sync.log_counts()  # bench/match_repeat.py reads it: a timeout may change the run
        return super().destroy_node()

    def _publish(self, ns: int, v_l: float, v_r: float) -> None:
        # One message object, refilled: publish() serialises it at once, and building a new
        # TwistStamped (five message objects) was a tenth of the callback.
        v, w = twist_from_wheels(v_l, v_r, self.p.wheel_base)
        msg = self._cmd
        msg.header.stamp = convert.stamp_from_ns(ns)
        msg.twist.linear.x, msg.twist.angular.z = float(v), float(w)
        self.pub.publish(msg)

    def _stop(self, ns: int, why: str) -> None:
        if why != self.stop_reason:
            self.get_logger().warning(f"stopping robot {self.p.robot_id}: {why}")
            self.stop_reason = why
        self.last_output = None
        self._publish(ns, 0.0, 0.0)


def main(args=None):
    return run(MotionControllerNode, "motion_controller", DESCRIPTION, PARAMS, args)


if __name__ == "__main__":
    raise SystemExit(main())
