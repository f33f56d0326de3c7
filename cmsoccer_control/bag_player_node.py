"""bag_player node: publish a recorded .mcap on its topics with the original timing.

    ros2 run cmsoccer bag_player bags/sample.mcap --ros-args -p rate:=2.0

Every message goes out as recorded, byte for byte (a raw publish of the
serialized CDR), in log-time order, message i at
    start + delay + (log_time_i - log_time_first) / rate
of the wall (steady) clock. Publishers use each channel's recorded
offered_qos_profiles (reliability, durability; depth at least 10).

/clock (parameter `clock`): `auto` replays the recorded /clock when the bag
has it (and the topics filter keeps it), else generates one; `generated`
publishes a Clock of each message's log time just before the message whenever
that time is newer; `none` publishes no /clock at all. The player itself
runs on the wall clock (use_sim_time is forced off: it is the clock source).

Done when the bag ends (the node's `done` future: the runner then exits 0),
after up to 2 s for reliable subscribers to acknowledge; with loop:=true it
starts over instead (sim time jumps back to the bag's start).
"""
from __future__ import annotations

import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg

from cmsoccer_control.bag_recorder_node import declare_string_list
from cmsoccer_msgs_py import bag, topics
from cmsoccer_msgs_py.params import Param, declare_all
from cmsoccer_msgs_py.runner import run

NS = 1_000_000_000
PARAMS = [
    Param("rate", 1.0, "playback speed factor (2 = twice as fast as recorded)", 0.01, 100.0),
    Param("start_offset", 0.0, "s of bag time to skip from the bag's first message", 0.0, 1e6),
    Param("topics", [], "topics to play (empty = every topic in the bag)"),
    Param("loop", False, "start over when the bag ends (else the node exits)"),
    Param("clock", "auto", "/clock: auto = recorded if in the bag, else generated from log times; "
          "generated; none", choices=("auto", "generated", "none")),
    Param("delay", 2.0, "wall s before the first message, for subscribers to discover the player "
          "(another process takes 1-2 s here)", 0.0, 60.0),
]
DESCRIPTION = "play a .mcap bag: every recorded message on its topic with the original timing, and /clock"


def add_bag_argument(ap) -> None:
    ap.add_argument("bag", help="the .mcap file to play")


def qos_for(topic: str, qos_text: str) -> QoSProfile:
    """The recorded offer (first profile), else the contract's QoS, else reliable keep-last 10."""
    try:
        recorded = bag.qos_from_metadata(qos_text) if qos_text else []
    except Exception:  # noqa: BLE001 - unreadable metadata: fall back
        recorded = []
    if recorded:
        q = recorded[0]
    else:
        contract = {t.name: t for team in ("yellow", "blue") for t in topics.all_topics(team)}
        q = contract[topic].qos if topic in contract else QoSProfile(depth=10)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(q.depth, 10), reliability=q.reliability,
                      durability=q.durability)


class BagPlayerNode(Node):
    def __init__(self, bag_file, **kwargs):
        overrides = list(kwargs.pop("parameter_overrides", [])) + [Parameter("use_sim_time", value=False)]
        super().__init__("bag_player", parameter_overrides=overrides, **kwargs)
        self.p = declare_all(self, [p for p in PARAMS if p.name != "topics"])
        wanted = declare_string_list(self, next(p for p in PARAMS if p.name == "topics"))
        self.path = Path(getattr(bag_file, "bag", bag_file))
        if not self.path.is_file():
            raise ValueError(f"no bag file {self.path}")
        channels = bag.bag_channels(self.path)
        if not channels:
            raise ValueError(f"{self.path} is not an MCAP bag with channels")
        summary = bag.bag_summary(self.path)
        stats = summary.statistics if summary is not None else None
        self.first_ns = stats.message_start_time if stats else min(t for *_, t in bag.read_bag(self.path))
        self.duration_ns = (stats.message_end_time - stats.message_start_time) if stats else None
        self.play_topics = [t for t in channels if not wanted or t in wanted]
        missing = sorted(set(wanted) - set(channels))
        if missing:
            self.get_logger().warning(f"topics not in {self.path.name}: {', '.join(missing)}")
        mode = self.p.clock
        if mode == "auto":
            mode = "recorded" if topics.CLOCK.name in self.play_topics else "generated"
        self.clock_mode = mode
        if mode in ("generated", "none") and topics.CLOCK.name in self.play_topics:
            self.play_topics.remove(topics.CLOCK.name)
        self.pubs = {}
        for name in self.play_topics:
            type_name, qos_text = channels[name]
            try:
                msg_type = bag.import_type(type_name)
            except (ImportError, AttributeError, ValueError) as e:
                self.get_logger().warning(f"{name}: type {type_name!r} not available ({e}): not played")
                continue
            self.pubs[name] = self.create_publisher(msg_type, name, qos_for(name, qos_text))
        self.pub_clock = (self.create_publisher(ClockMsg, topics.CLOCK.name, topics.CLOCK.qos)
                          if mode == "generated" else None)
        self.done = Future()
        self.published = 0
        self.passes = 0
        self.max_lag_ns = 0  # latest a message went out after its due time
        self._it = None
        self._next = None
        self._clock_ns = -1
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._started = False
        self._timer = self.create_timer(max(self.p.delay, 1e-4), self._on_timer, clock=self.wall)
        span = f"{self.duration_ns / NS:.1f} s" if self.duration_ns is not None else "unknown length"
        self.get_logger().info(
            f"playing {self.path} ({span}, {len(self.pubs)} topics, rate {self.p.rate:g}, "
            f"from +{self.p.start_offset:g} s, /clock {mode}{', looping' if self.p.loop else ''})")

    # --- playback -----------------------------------------------------------------------------
    def _on_timer(self) -> None:
        self._timer.cancel()
        if not self._started:  # the delay is over
            self._started = True
            self._open_pass()
        self._tick()

    def _open_pass(self) -> None:
        if self._it is not None:
            self._it.close()
        start = self.first_ns + round(self.p.start_offset * NS)
        self._it = bag.read_bag(self.path, topics=list(self.pubs), start_ns=start)
        self._next = next(self._it, None)
        self._log0 = self._next[3] if self._next else start
        self._wall0 = time.monotonic_ns()
        self._clock_ns = -1
        self.passes += 1

    def _tick(self) -> None:
        if self.done.done():
            return
        now = time.monotonic_ns()
        while self._next is not None:
            topic, _, data, log_ns = self._next
            due = self._wall0 + bag.playback_offset_ns(log_ns, self._log0, self.p.rate)
            if due > now:  # at most 0.2 s per wait: Ctrl-C is seen even in a long gap (see bag_recorder)
                self._schedule(min(due - now, 200_000_000))
                return
            self._publish(topic, data, log_ns)
            self.max_lag_ns = max(self.max_lag_ns, time.monotonic_ns() - due)
            self._next = next(self._it, None)
        if self.p.loop and self.published:
            self._open_pass()
            self._schedule(1)
            return
        self._finish()

    def _publish(self, topic: str, data: bytes, log_ns: int) -> None:
        if self.pub_clock is not None and log_ns > self._clock_ns:
            self.pub_clock.publish(ClockMsg(clock=_stamp(log_ns)))
            self._clock_ns = log_ns
        self.pubs[topic].publish(data)
        self.published += 1

    def _schedule(self, delay_ns: int) -> None:
        self._timer.cancel()
        self._timer.timer_period_ns = max(int(delay_ns), 100_000)
        self._timer.reset()

    def _finish(self) -> None:
        played_s = (time.monotonic_ns() - self._wall0) / NS
        deadline = time.monotonic() + 2.0
        for pub in list(self.pubs.values()) + ([self.pub_clock] if self.pub_clock else []):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        self.get_logger().info(f"bag played: {self.published} messages in {played_s:.2f} s "
                               f"(latest {self.max_lag_ns / 1e6:.1f} ms behind schedule)")
        self.done.set_result(True)

    def destroy_node(self):
        if self._it is not None:
            self._it.close()
            self._it = None
        return super().destroy_node()


def _stamp(ns: int):
    from builtin_interfaces.msg import Time
    return Time(sec=ns // NS, nanosec=ns % NS)


def main(args=None):
    return run(BagPlayerNode, "bag_player", DESCRIPTION, PARAMS, args, extra_args=add_bag_argument)


if __name__ == "__main__":
    raise SystemExit(main())
