"""bag_recorder node: every contract topic, raw, into one rosbag2-compatible .mcap file.

    ros2 run cmsoccer bag_recorder --ros-args -p seed:=3 -p image_every:=3

Writes <folder>/<UTC date-time>_<seed>.mcap (cmsoccer_msgs_py.bag: the
layout rosbag2 Jazzy's mcap storage writes, so `ros2 bag info/play` read it).

Time: the node runs on sim time (use_sim_time defaults to true here; an
explicit -p use_sim_time:=false records on the wall clock). log_time is the
receive time in sim time: the latest /clock value this node has seen (a /clock
message itself is logged at its own value). Until the first /clock arrives
there is no sim time: a stamped message is then logged at its stamp (in
lockstep exactly the sim time it was published at), an unstamped one is
dropped (counted, one log line). publish_time is the DDS source timestamp:
the moment the publisher wrote the message (CLOCK_REALTIME ns, whatever the
node's clock); with CLOCK_REALTIME - CLOCK_MONOTONIC at the start, kept in the
rosbag2 metadata's custom_data (written when the file is finished), the report
turns these into each stage's latency from the camera frame
(cmsoccer_sim.latency). With -p source_times:=false publish_time = log_time.
What is published before the recorder has discovered its publisher is not in
the bag (volatile topics): start the recorder first.

Camera: image_raw and camera_info are kept for every `image_every`-th camera
frame, decided per frame stamp, so a kept image always has its camera_info.

Stopping: Ctrl-C or SIGTERM ends the spin in the shared runner, whose
shutdown path calls destroy_node, which finishes the file (last chunk,
statistics, summary); a signal while the node is still starting finishes the
file too (at interpreter exit if the runner never got the node), and further
signals while it finishes are ignored (the runner's shutdown path). A 5 Hz wall-clock timer keeps every executor wait short, because
rclpy's wake-up on a signal is sometimes lost (an idle recorder hung once in 72
SIGINTs without it, never in 200 with it). SIGKILL leaves a file without a
summary, still readable linearly (bag.read_bag) up to its last whole chunk.

Errors: a folder that cannot be created or written, or a write that fails
(disk full), is one clear error line; recording then stops for good (no retry:
a half-written file would not get better and retrying would flood the log),
the node keeps running and never takes the graph down. Restart it to record
again.
"""
from __future__ import annotations

import atexit
import datetime as dt
import sys
import time
from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from cmsoccer_msgs_py import bag, topics
from cmsoccer_msgs_py.field import TEAMS
from cmsoccer_msgs_py.params import Param, declare_all
from cmsoccer_msgs_py.runner import run

NS = 1_000_000_000
# 1 in 3 frames (10 Hz of sim time). Measured, a 60 s lockstep match of the
# whole graph (./launch.sh --clock lockstep): image_every 0: 2.9 MB, 10: 3.6 MB,
# 3: 5.1 MB, 1: 9.4 MB; the sim alone with an answering node
# (bench/make_sample_bag.py --measure): 0.9, 1.6, 3.2, 7.3 MB. zstd chunks.
# The default keeps a 60 s match near 5 MB, under 10 MB.
IMAGE_EVERY = 3

PARAMS = [
    Param("folder", "bags", "folder for the .mcap files (created if missing; relative to the working directory)"),
    Param("seed", 0, "the run's seed: the file is <folder>/<UTC date-time>_<seed>.mcap", 0, 2**31 - 1),
    Param("team", "yellow", "our team: whose /<team>/robot_<i>/* topics are recorded", choices=TEAMS),
    Param("image_every", IMAGE_EVERY, "record camera image_raw + camera_info of every Nth frame "
          "(1 = all 30 Hz, 0 = none); 3: a 60 s match is ~5 MB (1: ~9.4 MB, 0: ~2.9 MB)", 0, 100000),
    Param("source_times", True, "publish_time = each message's DDS source timestamp, for the latency "
          "report (needs rclpy's SingleThreadedExecutor: ~11 % of a core for a match against ~5 % on the "
          "EventsExecutor, which passes no message info); false: publish_time = log_time"),
    Param("topics", [], "topics to record instead of all contract topics: contract names, "
          "'/name:pkg/msg/Type' for others, '*' = all contract topics (e.g. ['*', '/x:std_msgs/msg/String'])"),
]
DESCRIPTION = "record every contract topic (raw CDR) into one rosbag2-compatible .mcap file"
CAMERA = (topics.CAMERA_IMAGE.name, topics.CAMERA_INFO.name)
HEARTBEAT_S = 0.2
EXTRA_QOS = QoSProfile(depth=10)  # reliable, volatile, keep last 10: like the contract's STATE_QOS


def source_ns(info: dict | None) -> int | None:
    """The DDS source timestamp of a message's info, None without info or when the RMW gave none (0)."""
    return (info or {}).get("source_timestamp") or None


def declare_string_list(node: Node, p: Param) -> list[str]:
    """A string-list parameter (declare_all knows no string arrays; [] in YAML means unset)."""
    d = ParameterDescriptor(name=p.name, type=ParameterType.PARAMETER_STRING_ARRAY, description=p.description,
                            read_only=p.read_only)
    try:
        value = node.declare_parameter(p.name, Parameter.Type.STRING_ARRAY, d).value
    except Exception as e:  # noqa: BLE001 - a wrong type from the command line
        raise ValueError(f"parameter {p.name}: {e}") from e
    return list(value or p.default)


def select_topics(team: str, entries: list[str]) -> list[topics.Topic]:
    """The topics to record: all contract topics of `team`, or those `entries` name."""
    contract = {t.name: t for t in topics.all_topics(team)}
    if not entries:
        return list(contract.values())
    known = {t.name: t for other in TEAMS for t in topics.all_topics(other)}
    known[topics.RADIO_TX_OPPONENT.name] = topics.RADIO_TX_OPPONENT
    known.update(contract)
    out: dict[str, topics.Topic] = {}
    for e in entries:
        if e == "*":
            out.update(contract)
            continue
        name, _, type_name = (s.strip() for s in e.partition(":"))
        if not name.startswith("/"):
            raise ValueError(f"topics: {e!r} is not an absolute topic name")
        if type_name:
            try:
                msg_type = bag.import_type(type_name)
            except (ImportError, AttributeError, ValueError) as err:
                raise ValueError(f"topics: {e!r}: no message type {type_name!r} ({err})") from err
            out[name] = topics.Topic(name, msg_type, EXTRA_QOS, "?", "extra topic")
        elif name in known:
            out[name] = known[name]
        else:
            raise ValueError(f"topics: {name} is not a contract topic; give its type as '{name}:pkg/msg/Type'")
    return list(out.values())


def bag_path(folder: Path, seed: int, now: dt.datetime | None = None) -> Path:
    stamp = (now or dt.datetime.now(dt.timezone.utc)).strftime("%Y%m%dT%H%M%SZ")
    path = folder / f"{stamp}_{seed}.mcap"
    n = 1
    while path.exists():
        path = folder / f"{stamp}_{seed}_{n}.mcap"
        n += 1
    return path


class BagRecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__("bag_recorder", **kwargs)
        if "use_sim_time" not in self._parameter_overrides:  # sim time unless told otherwise
            self.set_parameters([Parameter("use_sim_time", value=True)])
        self.sim_time = self.get_parameter("use_sim_time").value
        self.p = declare_all(self, [p for p in PARAMS if p.name != "topics"])
        self.needs_message_info = self.p.source_times  # the runner's executor choice (runner.run)
        self.topics = select_topics(self.p.team, declare_string_list(self, PARAMS[-1]))
        if self.p.image_every == 0:
            self.topics = [t for t in self.topics if t.name not in CAMERA]
        self.writer: bag.BagWriter | None = None
        self.path: Path | None = None
        self.error: str | None = None
        self.dropped_before_clock = 0
        self._clock_ns: int | None = None
        self._camera_frames = 0
        self._camera_keep: dict[int, bool] = {}
        # Bounds every executor wait: Ctrl-C / SIGTERM wake the executor through a guard condition,
        # and that wake-up is sometimes lost (seen once in 72 stops of an idle recorder, rclpy 7.1.6
        # with Fast DDS); with nothing else arriving the spin would never end and the bag never be
        # finished. A wall-clock tick lets the pending KeyboardInterrupt / shutdown through.
        self._tick = self.create_timer(HEARTBEAT_S, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
        try:  # the folder and file; then the subscriptions
            folder = Path(self.p.folder)
            folder.mkdir(parents=True, exist_ok=True)
            self.path = bag_path(folder, self.p.seed)
            self.writer = bag.BagWriter(self.path)
            if self.p.source_times:
                self.writer.custom_data[bag.CLOCK_OFFSET_KEY] = str(bag.realtime_minus_monotonic_ns())
            # A stop signal can also land where no handler sees the node: at the very end of this
            # __init__, before the runner holds the node (its destroy_node would never run). The
            # interpreter's exit still finishes the file then.
            atexit.register(self.close)
            for t in self.topics:
                self.writer.add_topic(t.name, bag.type_name_of(t.type), t.qos)
            self._subscribe()
        except OSError as e:
            self._fail(f"cannot write a bag in folder '{self.p.folder}': {e}", close=True)
            return
        except BaseException:  # e.g. Ctrl-C / SIGTERM while starting: the file is still finished
            self.close()
            raise
        self.get_logger().info(
            f"recording {len(self.topics)} topics to {self.path} "
            f"({'no camera' if self.p.image_every == 0 else f'camera frames 1 in {self.p.image_every}'}; "
            f"{'sim' if self.sim_time else 'wall'} time)")

    def _subscribe(self) -> None:
        # Our own /clock subscription gives the time base (and records /clock when selected).
        self.create_subscription(topics.CLOCK.type, topics.CLOCK.name, self._callback(self._on_clock),
                                 topics.CLOCK.qos, raw=True)
        for t in self.topics:
            if t.name == topics.CLOCK.name:
                continue
            # A deeper queue than the contract's: a slow chunk write must not cost a message.
            qos = QoSProfile(history=t.qos.history, depth=max(t.qos.depth, 30), reliability=t.qos.reliability,
                             durability=t.qos.durability)
            stamped = bag.stamped(bag.type_name_of(t.type))
            cb = self._callback(lambda data, info, n=t.name, s=stamped: self._on_message(n, data, s, info))
            self.create_subscription(t.type, t.name, cb, qos, raw=True)

    def _callback(self, fn):
        """fn(data, info) as a subscription callback: rclpy passes message info to a two-argument one
        (source_times; the SingleThreadedExecutor), and info is None without it."""
        return fn if self.p.source_times else (lambda data: fn(data, None))

    # --- time ---------------------------------------------------------------------------------
    def _now_ns(self) -> int | None:
        if not self.sim_time:
            return self.get_clock().now().nanoseconds
        if self._clock_ns is None:
            return None
        return max(self._clock_ns, self.get_clock().now().nanoseconds)

    def _on_clock(self, data: bytes, info: dict | None) -> None:
        ns = bag.header_stamp_ns(data)
        if ns is not None and (self._clock_ns is None or ns > self._clock_ns):
            self._clock_ns = ns
        if any(t.name == topics.CLOCK.name for t in self.topics):
            log = ns if (self.sim_time and ns is not None) else self._now_ns()
            self._write(topics.CLOCK.name, data, log, source_ns(info))

    # --- recording ----------------------------------------------------------------------------
    def _keep_camera(self, stamp: int | None) -> bool:
        if stamp is None:
            return True
        keep = self._camera_keep.get(stamp)
        if keep is None:
            keep = self._camera_frames % self.p.image_every == 0
            self._camera_frames += 1
            self._camera_keep[stamp] = keep
            while len(self._camera_keep) > 64:
                del self._camera_keep[next(iter(self._camera_keep))]
        return keep

    def _on_message(self, name: str, data: bytes, stamped: bool, info: dict | None) -> None:
        if self.writer is None:
            return
        stamp = bag.header_stamp_ns(data) if stamped else None
        if name in CAMERA and not self._keep_camera(stamp):
            return
        now = self._now_ns()
        if now is None:  # no /clock yet: a stamp is the best sim time there is
            if stamp is None:
                if self.dropped_before_clock == 0:
                    self.get_logger().info("no /clock yet: unstamped messages before the first /clock are "
                                           "not recorded")
                self.dropped_before_clock += 1
                return
            now = stamp
        self._write(name, data, now, source_ns(info))

    def _write(self, name: str, data: bytes, log_ns: int | None, publish_ns: int | None) -> None:
        if self.writer is None or log_ns is None:
            return
        try:
            self.writer.write(name, data, log_ns, publish_ns if publish_ns is not None else log_ns)
        except Exception as e:  # noqa: BLE001 - disk full, I/O error: never crash the graph
            self._fail(f"writing {self.path} failed: {e}", close=True)

    def _fail(self, why: str, close: bool = False) -> None:
        self.error = why
        self.get_logger().error(f"{why}; recording stopped (the node keeps running; restart it to record again)")
        w, self.writer = self.writer, None
        atexit.unregister(self.close)
        if w is not None and close:
            try:
                w.close()
            except Exception:  # noqa: BLE001 - the disk is still full: leave the file as it is
                w.abandon()

    def close(self) -> None:
        """Finish the bag (idempotent)."""
        w, self.writer = self.writer, None
        if w is None:
            return
        atexit.unregister(self.close)
        try:
            w.close()
        except Exception as e:  # noqa: BLE001
            self._log("ERROR", f"finishing {self.path} failed: {e}")
            w.abandon()
            return
        size = self.path.stat().st_size / 1e6
        span = ((w.end_ns or 0) - (w.start_ns or 0)) / NS
        self._log("INFO", f"bag closed: {self.path}, {w.message_count} messages over {span:.1f} s, "
                          f"{size:.2f} MB ({w.bytes_in / 1e6:.1f} MB raw)")

    def _log(self, level: str, text: str) -> None:
        """Log, also after Ctrl-C / SIGTERM shut the context down (rosout is gone then)."""
        if self.context.ok():
            (self.get_logger().error if level == "ERROR" else self.get_logger().info)(text)
        else:
            print(f"[{level}] [{time.time():.9f}] [{self.get_name()}]: {text}", file=sys.stderr, flush=True)

    def destroy_node(self):
        self.close()
        return super().destroy_node()


def main(args=None):
    return run(BagRecorderNode, "bag_recorder", DESCRIPTION, PARAMS, args)


if __name__ == "__main__":
    raise SystemExit(main())
