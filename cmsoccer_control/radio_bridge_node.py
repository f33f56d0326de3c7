"""radio_bridge node: the five cmd_vel -> one radio packet per answered camera frame, at most 20 per second.

Subscribes /<team>/robot_<i>/cmd_vel (stamped with the camera frame they
answer) and /vision/<team> (the frame tick); publishes /radio/tx. A frame is
answered when every live controller has sent its command for it, or after
frame_deadline of wall time. The rate limiter passes two frames of three at
30 Hz; a skipped frame gets an ACK_ONLY packet so that lockstep knows it was
seen. Watchdog: a robot whose newest cmd_vel is older than `watchdog` - 1/rate
gets a stop in the next packet, so the stop leaves within `watchdog` of its
last command; ages are compared between stamps (the command's camera frame
against the frame being answered), never against /clock, which in real time
runs ahead of the frames by the whole vision + controller latency. With no
frames at all (no frame tick nor command received for `watchdog` - 1/rate of sim time), a
sim-time timer sends the stop; it also waits for that much wall time, so that
a burst of /clock (a real-time sim catching up several frames at once) does
not stop robots whose frames are merely still in the vision tracker.
"""
from __future__ import annotations

import collections
import time

from geometry_msgs.msg import TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import UInt8MultiArray

from cmsoccer_control.radio_link import (FrameCollector, Latest, RateLimiter, live_robots, packet_commands,
                                         sanitize_wheels)
from cmsoccer_control.motion import wheels_from_twist
from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_msgs_py.radio import WheelCommand
from cmsoccer_msgs_py.field import ROBOTS_PER_TEAM, TEAMS
from cmsoccer_msgs_py.params import Param, declare_all
from cmsoccer_msgs_py.runner import run

NS = convert.NS

PARAMS = [
    Param("team", "yellow", "our team", choices=TEAMS),
    Param("wheel_base", 0.10, "wheel base to turn cmd_vel into wheel speeds, m", 0.02, 0.5),
    Param("max_wheel_speed", 1.0, "wheel speeds are scaled down to this, m/s", 0.05, 5.0),
    Param("rate", 20.0, "radio packets per second at most (each carries all five robots)", 1.0, 100.0),
    Param("watchdog", 0.1, "a robot without a new cmd_vel is stopped by a packet within this many s of sim time",
          0.06, 5.0),
    Param("frame_deadline", 0.03, "wall s a frame waits for all live controllers before it is sent", 0.001, 1.0),
]
DESCRIPTION = "five cmd_vel -> one binary radio packet per camera frame, 20 per second, with a watchdog"


class RadioBridgeNode(Node):
    def __init__(self, **kwargs):
        super().__init__("radio_bridge", **kwargs)
        p = self.p = declare_all(self, PARAMS)
        # Stale once older than watchdog - 1/rate: the next packet allowed by the
        # rate limit then still leaves within `watchdog` of the last command.
        self.watchdog_ns = max(0, round((p.watchdog - 1.0 / p.rate) * NS))
        self.latest: dict[int, Latest] = {}
        self.frames = FrameCollector()
        self.limiter = RateLimiter(p.rate)
        self.seq = 0
        self.last_finished_ns = -1
        self.last_tick_rx_ns: int | None = None  # sim time (/clock) when the newest frame tick arrived
        self.last_tick_rx_wall = 0.0              # and CLOCK_MONOTONIC then
        self.sent: dict[int, tuple[float, float]] = {}
        self.stats = collections.Counter()
        self.packets: list[radio.RadioPacket] = []  # the last few, for tests and diagnostics
        self.pub = self.create_publisher(UInt8MultiArray, topics.RADIO_TX.name, topics.RADIO_TX.qos)
        for i in range(ROBOTS_PER_TEAM):
            t = topics.robot_cmd_vel(p.team, i)
            self.create_subscription(TwistStamped, t.name, lambda m, i=i: self.on_cmd(i, m), t.qos)
        tick = topics.vision_team(p.team)
        self.create_subscription(tick.type, tick.name, self.on_tick, tick.qos)
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.005, self.on_deadline_timer, clock=self.wall)
        # Sim time; as short as this, it runs at every /clock message (30 Hz), so the stop leaves at most one
        # frame after the staleness limit.
        self.create_timer(p.watchdog / 10.0, self.on_watchdog_timer)

    # --- frames ---------------------------------------------------------------------------------
    def on_cmd(self, robot_id: int, msg: TwistStamped) -> None:
        ns = convert.ns_from_stamp(msg.header.stamp)
        v_l, v_r = wheels_from_twist(msg.twist.linear.x, msg.twist.angular.z, self.p.wheel_base)
        v_l, v_r, problem = sanitize_wheels(v_l, v_r, self.p.max_wheel_speed)
        if problem:
            self.stats["sanitized"] += 1
            self.get_logger().error(f"robot {robot_id}: {problem}", throttle_duration_sec=2.0)
        prev = self.latest.get(robot_id)
        if prev is not None and ns < prev.stamp_ns:
            self.stats["out_of_order"] += 1
            return
        self.latest[robot_id] = Latest(ns, v_l, v_r)
        self._frames_seen()  # a command answers a frame: frames flow even if the tick is not here (yet)
        if ns <= self.last_finished_ns:  # its frame was already answered: used from the next one
            self.stats["late"] += 1
            return
        self.frames.touch(ns, live_robots(self.latest, ns, self.watchdog_ns), time.monotonic())
        if self.frames.answer(ns, robot_id):
            self.finish(ns)

    def on_tick(self, msg) -> None:
        ns = convert.ns_from_stamp(msg.header.stamp)
        self._frames_seen()
        if ns <= self.last_finished_ns:
            return
        expected = live_robots(self.latest, ns, self.watchdog_ns)
        self.frames.touch(ns, expected, time.monotonic())
        if not self.frames.open.get(ns, {None}):  # nobody live (or all answered already): send now
            self.finish(ns)

    def on_deadline_timer(self) -> None:
        for ns in self.frames.overdue(time.monotonic(), self.p.frame_deadline):
            if ns in self.frames.open:
                self.stats["deadline_flushes"] += 1
                self.finish(ns)

    def finish(self, ns: int) -> None:
        self.last_finished_ns = max(self.last_finished_ns, ns)
        closed = self.frames.close(ns)
        self.stats["superseded"] += len(closed) - 1 if closed else 0
        if self.limiter.allow(ns / NS):
            self.send(ns, packet_commands(self.latest, ns, self.watchdog_ns, range(ROBOTS_PER_TEAM)))
        else:
            self.send(ns, (), ack_only=True)

    # --- watchdog without frames ----------------------------------------------------------------
    def _frames_seen(self) -> None:
        # A frame tick or a controller's command. Commands count too: a restarted vision tracker's
        # publisher is discovered by each subscriber on its own, and the bridge's tick subscription may
        # match it frames after the controllers', which then already drive again (the no-frames stop
        # stopped all five robots then, 1 run in 3 of test_faults' vision restart).
        self.last_tick_rx_ns = self.get_clock().now().nanoseconds
        self.last_tick_rx_wall = time.monotonic()

    def on_watchdog_timer(self) -> None:
        # Only when the frames stopped: while they flow, each packet's own frame stamp judges the
        # commands (comparing them with /clock instead stopped healthy robots in real time, where the
        # clock leads the commands by the pipeline latency, and spent the rate limit on those stops).
        now = self.get_clock().now().nanoseconds
        if self.last_tick_rx_ns is not None and (now - self.last_tick_rx_ns <= self.watchdog_ns or
                                                 (time.monotonic() - self.last_tick_rx_wall) * NS <= self.watchdog_ns):
            return
        moving = [i for i, v in self.sent.items() if v != (0.0, 0.0)]
        if moving and self.limiter.allow(now / NS):
            self.stats["watchdog_stops"] += 1
            self.get_logger().warning(f"watchdog: no camera frame for {self.p.watchdog:g} s: stop robots {moving}")
            self.send(now, tuple(WheelCommand(i, 0.0, 0.0) for i in range(ROBOTS_PER_TEAM)))

    def send(self, ns: int, commands, ack_only: bool = False) -> None:
        pkt = radio.RadioPacket(self.p.team, self.seq, ns, tuple(commands), ack_only)
        self.seq = (self.seq + 1) & 0xFFFF
        self.pub.publish(UInt8MultiArray(data=radio.encode(pkt)))
        self.stats["acks" if ack_only else "packets"] += 1
        for c in pkt.commands:
            self.sent[c.robot_id] = (c.v_left, c.v_right)
        self.packets = (self.packets + [pkt])[-100:]

    def destroy_node(self):
        # bench/match_repeat.py reads this line (a deadline flush may change a lockstep run)
        self.get_logger().info("stats: " + ", ".join(f"{k} {v}" for k, v in sorted(self.stats.items())))
        return super().destroy_node()


def main(args=None):
    return run(RadioBridgeNode, "radio_bridge", DESCRIPTION, PARAMS, args)


if __name__ == "__main__":
    raise SystemExit(main())
