"""MCAP bags as rosbag2 Jazzy writes them, without rosbag2 (no node here).

What a bag holds, and where each convention comes from:

- Header profile ``ros2``; every channel ``message_encoding`` ``cdr``; every
  schema named ``pkg/msg/Type`` with encoding ``ros2msg`` (the MCAP ros2
  profile and well-known schema encodings; rosbag2_storage_mcap's
  create_topic).
- Schema data = `schema_text(type_name)`: rosbag2_cpp's
  LocalMessageDefinitionSource format (see there).
- Channel metadata ``offered_qos_profiles`` = `qos_metadata(...)` (rosbag2
  metadata version 9, Jazzy: policy names, not integers) and
  ``topic_type_hash`` (the RIHS01 hash from share/<pkg>/msg/<Type>.json).
- One ``rosbag2`` Metadata record with ``serialized_metadata`` (the
  metadata.yaml content, version 9), written at close as rosbag2's
  update_metadata does. Jazzy's reader needs it: without it, it parses
  ``offered_qos_profiles`` as version 8 (integers) and fails on the names.
- Chunked, zstd-compressed chunks, message indexes, statistics and the
  summary section (`BagWriter.close`).
"""
from __future__ import annotations

import importlib
import json
import os
import re
import time
from functools import lru_cache
from pathlib import Path
from typing import Iterator, Sequence

from ament_index_python.packages import get_package_share_directory
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rclpy.qos import QoSProfile

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9  # rosbag2_storage BagMetadata version of Jazzy (0.26)
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
DELIMITER = "=" * 80
BUILTIN_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"})
# Chunk size (uncompressed): 4 MiB, the chunk size of rosbag2's zstd_small
# preset. The writer keeps one chunk index (~2 KB: an offset per channel) per
# chunk until the summary is written; a match at image_every 3 fills 200 1-MiB
# chunks per sim minute, so with 1 MiB the recorder grew 0.35 MB per sim minute
# (+12 % RSS over a 30-minute soak), with 4 MiB a quarter of that. The price: a
# SIGKILLed recorder loses up to one chunk, about one second of a match.
CHUNK_SIZE = 4 * 1024 * 1024
# custom_data key of the rosbag2 metadata: CLOCK_REALTIME - CLOCK_MONOTONIC (ns) when recording
# began, to map the source timestamps (publish_time) onto the sim's monotonic camera clock.
CLOCK_OFFSET_KEY = "cmsoccer_realtime_minus_monotonic_ns"

_CONSTANT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*\s*=")
_NAME = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)/(?:([A-Za-z][A-Za-z0-9_]*)/)?([A-Za-z][A-Za-z0-9_]*)$")


# --- message definitions -------------------------------------------------------------------------
def realtime_minus_monotonic_ns() -> int:
    """CLOCK_REALTIME - CLOCK_MONOTONIC now, ns: the tightest bracket of a realtime read between two
    monotonic reads out of 20."""
    best = None
    for _ in range(20):
        a = time.monotonic_ns()
        r = time.time_ns()
        b = time.monotonic_ns()
        if best is None or b - a < best[0]:
            best = (b - a, r - (a + b) // 2)
    return best[1]


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """'sensor_msgs/msg/Image' or 'sensor_msgs/Image' -> ('sensor_msgs', 'msg', 'Image')."""
    m = _NAME.match(type_name)
    if not m:
        raise ValueError(f"not a ROS type name: {type_name!r} (want pkg/msg/Type)")
    return m.group(1), m.group(2) or "msg", m.group(3)


def type_name_of(msg_type) -> str:
    """The class sensor_msgs.msg.Image -> 'sensor_msgs/msg/Image'."""
    pkg = msg_type.__module__.split(".")[0]
    return f"{pkg}/msg/{msg_type.__name__}"


def import_type(type_name: str):
    """'pkg/msg/Type' -> the Python message class (what rosidl_runtime_py.utilities.get_message does)."""
    pkg, ns, name = split_type_name(type_name)
    return getattr(importlib.import_module(f"{pkg}.{ns}"), name)


@lru_cache(maxsize=None)
def msg_file_text(type_name: str) -> str:
    """The installed .msg file, byte for byte (rosbag2 stores the file as it is)."""
    pkg, ns, name = split_type_name(type_name)
    path = Path(get_package_share_directory(pkg)) / ns / f"{name}.msg"
    return path.read_bytes().decode("utf-8")


def field_types(text: str) -> list[str]:
    """Field type tokens of a .msg text, in order, with array and string bounds removed.

    Comment lines and constants (`TYPE NAME=VALUE`) are skipped; `T[]`, `T[N]`,
    `T[<=N]`, `string<=N` all give their base type T / string.
    """
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split(None, 1)
        if len(parts) < 2:
            raise ValueError(f"not a field line: {line!r}")
        if _CONSTANT.match(parts[1]):  # NAME=VALUE (or NAME = VALUE): a constant
            continue
        base = parts[0].split("[", 1)[0].split("<=", 1)[0]
        out.append(base)
    return out


def dependencies(text: str, package: str) -> set[str]:
    """Non-builtin field types of one .msg as 'pkg/Type' (relative names in `package`)."""
    deps = set()
    for t in field_types(text):
        if t in BUILTIN_TYPES:
            continue
        if "/" in t:
            pkg, _, name = split_type_name(t)
            deps.add(f"{pkg}/{name}")
        else:
            deps.add(f"{package}/{t}")
    return deps


@lru_cache(maxsize=None)
def schema_text(type_name: str) -> str:
    """The complete 'ros2msg' definition rosbag2 Jazzy stores for `type_name`.

    As rosbag2_cpp's LocalMessageDefinitionSource::get_full_text: the type's
    own .msg text, then depth first, each dependency once (children of a
    definition in sorted order, std::set of 'pkg/Type'), every one preceded
    by "\\n", a line of 80 '=' and a line 'MSG: pkg/Type'.
    """
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f"definition of {type_name} nests too deep")
        text = msg_file_text(name)
        pkg, _, _ = split_type_name(name)
        for dep in sorted(dependencies(text, pkg)):
            if dep not in seen:
                seen.add(dep)
                text += f"\n{DELIMITER}\nMSG: {dep}\n" + append(dep, depth - 1)
        return text

    return append(type_name, 50)


def parse_schema(text: str) -> dict[str, str]:
    """A 'ros2msg' schema back into {type: .msg text}; the first key is '' (the top-level type)."""
    blocks = text.split(f"\n{DELIMITER}\n")
    out = {"": blocks[0]}
    for b in blocks[1:]:
        head, _, body = b.partition("\n")
        if not head.startswith("MSG: "):
            raise ValueError(f"schema block without 'MSG: ' line: {head!r}")
        out[head[5:].strip()] = body
    return out


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash (rosidl's share/<pkg>/msg/<Type>.json), '' if unknown."""
    pkg, ns, name = split_type_name(type_name)
    try:
        doc = json.loads((Path(get_package_share_directory(pkg)) / ns / f"{name}.json").read_text())
    except (OSError, ValueError, LookupError):
        return ""
    full = f"{pkg}/{ns}/{name}"
    for h in doc.get("type_hashes", []):
        if h.get("type_name") == full:
            return h.get("hash_string", "")
    return ""


def header_stamp_ns(data: bytes) -> int | None:
    """The stamp of a CDR message whose first field is a std_msgs/Header or builtin Time.

    4 bytes of encapsulation, then int32 sec and uint32 nanosec; None when the
    bytes are too short or the stamp is negative.
    """
    if len(data) < 12 or data[0] != 0:
        return None
    order = "little" if data[1] & 1 else "big"
    sec = int.from_bytes(data[4:8], order, signed=True)
    nsec = int.from_bytes(data[8:12], order)
    ns = sec * 1_000_000_000 + nsec
    return ns if sec >= 0 and nsec < 1_000_000_000 else None


@lru_cache(maxsize=None)
def stamped(type_name: str) -> bool:
    """True if the type's first field is a std_msgs/Header or a builtin_interfaces/Time."""
    try:
        first = field_types(msg_file_text(type_name))[:1]
    except (OSError, ValueError, LookupError):
        return False
    return bool(first) and first[0] in ("std_msgs/Header", "builtin_interfaces/Time")


# --- QoS -------------------------------------------------------------------------------------
def _duration(name: str, ns: int, indent: str) -> list[str]:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return [f"{indent}{name}:", f"{indent}  sec: {sec}", f"{indent}  nsec: {nsec}"]


def _profile_lines(q: QoSProfile) -> list[str]:
    lines = [f"history: {q.history.short_key}", f"depth: {q.depth}",
             f"reliability: {q.reliability.short_key}", f"durability: {q.durability.short_key}"]
    lines += _duration("deadline", q.deadline.nanoseconds, "")
    lines += _duration("lifespan", q.lifespan.nanoseconds, "")
    lines.append(f"liveliness: {q.liveliness.short_key}")
    lines += _duration("liveliness_lease_duration", q.liveliness_lease_duration.nanoseconds, "")
    lines.append(f"avoid_ros_namespace_conventions: {'true' if q.avoid_ros_namespace_conventions else 'false'}")
    return lines


def qos_metadata(qos_profile: QoSProfile | Sequence[QoSProfile]) -> str:
    """Channel metadata 'offered_qos_profiles' as rosbag2 Jazzy writes it.

    rosbag2_storage's serialize_rclcpp_qos_vector: YAML::Dump of a sequence of
    profiles, policies by rmw short name (metadata version 9; 'keep_last',
    'reliable', 'volatile', 'automatic'...), durations as {sec, nsec}, block
    style, no trailing newline. One profile per publisher; this project's
    publishers all offer the contract QoS, so one entry.
    """
    profiles = [qos_profile] if isinstance(qos_profile, QoSProfile) else list(qos_profile)
    if not profiles:
        return "[]"
    out = []
    for q in profiles:
        lines = _profile_lines(q)
        out += ["- " + lines[0]] + ["  " + line for line in lines[1:]]
    return "\n".join(out)


def qos_from_metadata(text: str) -> list[QoSProfile]:
    """Parse 'offered_qos_profiles' (names or the integers of older bags) back into profiles."""
    import yaml
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, ReliabilityPolicy

    def policy(enum, v):
        return enum(int(v)) if isinstance(v, int) else enum.get_from_short_key(str(v))

    def dur(d):
        return Duration(seconds=int(d["sec"]), nanoseconds=int(d["nsec"]))

    out = []
    for p in yaml.safe_load(text) or []:
        history = policy(HistoryPolicy, p["history"])
        if history == HistoryPolicy.UNKNOWN:
            history = HistoryPolicy.KEEP_LAST
        out.append(QoSProfile(
            history=history, depth=max(1, int(p.get("depth", 10))),
            reliability=policy(ReliabilityPolicy, p["reliability"]),
            durability=policy(DurabilityPolicy, p["durability"]),
            deadline=dur(p["deadline"]), lifespan=dur(p["lifespan"]),
            liveliness=policy(LivelinessPolicy, p["liveliness"]),
            liveliness_lease_duration=dur(p["liveliness_lease_duration"]),
            avoid_ros_namespace_conventions=bool(p["avoid_ros_namespace_conventions"])))
    return out


# --- writing ---------------------------------------------------------------------------------
class BagWriter:
    """One .mcap file in the rosbag2 Jazzy layout.

    Chunks are zstd-compressed (default level 3): a rendered 480x270 rgb8 frame
    (389 KB, a mostly flat field) shrinks to ~4.4 KB, against ~9.7 KB with lz4,
    at ~0.2 ms against ~0.1 ms per frame: both far inside a 33 ms camera
    period, so the smaller file wins. rosbag2's own default is uncompressed
    chunks; zstd is one of its presets (zstd_fast / zstd_small), so rosbag2
    and every MCAP reader read these chunks.
    Raises OSError at construction if the file cannot be created.
    """

    def __init__(self, path, profile: str = "ros2", compression: str = "zstd",
                 chunk_size: int = CHUNK_SIZE):
        self.path = Path(path)
        kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        self._file = open(self.path, "wb")
        try:
            self._mcap = Writer(self._file, chunk_size=chunk_size, compression=kinds[compression])
            self._mcap.start(profile=profile, library="cmsoccer bag.py (mcap python)")
        except BaseException:
            self._file.close()
            raise
        self.compression = compression
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, tuple[str, str, str]] = {}  # name -> (type, qos yaml, hash)
        self._counts: dict[str, int] = {}
        self.message_count = 0
        self.bytes_in = 0
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.closed = False
        self.custom_data: dict[str, str] = {}  # the rosbag2 metadata's custom_data (string -> string)

    def add_topic(self, name: str, type_name: str, qos) -> int:
        """Register a topic once (schema once per type); returns its channel id."""
        if name in self._channels:
            return self._channels[name]
        pkg, ns, tname = split_type_name(type_name)
        type_name = f"{pkg}/{ns}/{tname}"
        if type_name not in self._schemas:
            self._schemas[type_name] = self._mcap.register_schema(
                name=type_name, encoding=SCHEMA_ENCODING, data=schema_text(type_name).encode("utf-8"))
        qos_text = qos if isinstance(qos, str) else qos_metadata(qos)
        thash = type_hash(type_name)
        self._channels[name] = self._mcap.register_channel(
            topic=name, message_encoding=MESSAGE_ENCODING, schema_id=self._schemas[type_name],
            metadata={"offered_qos_profiles": qos_text, "topic_type_hash": thash})
        self._topics[name] = (type_name, qos_text, thash)
        self._counts[name] = 0
        return self._channels[name]

    def write(self, topic: str, serialized_bytes: bytes, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        if self.closed:
            raise ValueError(f"bag {self.path} is closed")
        channel = self._channels[topic]
        log_time_ns = int(log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        self._mcap.add_message(channel_id=channel, log_time=log_time_ns, data=serialized_bytes,
                               publish_time=publish_time_ns, sequence=self._counts[topic])
        self._counts[topic] += 1
        self.message_count += 1
        self.bytes_in += len(serialized_bytes)
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)

    def counts(self) -> dict[str, int]:
        return dict(self._counts)

    def rosbag2_metadata(self) -> str:
        """metadata.yaml's content (BagMetadata version 9) for the 'rosbag2' Metadata record."""
        import yaml
        start = self.start_ns or 0
        duration = (self.end_ns - start) if self.end_ns is not None else 0
        topics = []
        for name, (type_name, qos_text, thash) in self._topics.items():
            topics.append({"topic_metadata": {
                "name": name, "type": type_name, "serialization_format": MESSAGE_ENCODING,
                "offered_qos_profiles": yaml.safe_load(qos_text) or [], "type_description_hash": thash},
                "message_count": self._counts[name]})
        doc = {
            "version": METADATA_VERSION, "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration}, "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self.message_count, "topics_with_message_count": topics,
            "compression_format": "", "compression_mode": "",
            "relative_file_paths": [self.path.name],
            "files": [{"path": self.path.name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": self.message_count}],
            "custom_data": dict(self.custom_data) or None, "ros_distro": ROS_DISTRO}
        return yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)

    def close(self) -> None:
        """Finish the file: the rosbag2 metadata record, last chunk, statistics, summary. Idempotent."""
        if self.closed:
            return
        self.closed = True
        try:
            self._mcap.add_metadata("rosbag2", {"serialized_metadata": self.rosbag2_metadata()})
            self._mcap.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()

    def abandon(self) -> None:
        """Drop the file handle without finishing (after a write error); the file stays as it is."""
        self.closed = True
        try:
            self._file.close()
        except OSError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --- reading ---------------------------------------------------------------------------------
def playback_offset_ns(log_ns: int, log0_ns: int, rate: float) -> int:
    """When a message logged at `log_ns` is due in a replay at `rate` (2 = twice as fast), in ns
    after the replay's first message (logged at `log0_ns`): (log_ns - log0_ns) / rate, rounded."""
    if not rate > 0.0:
        raise ValueError(f"rate must be > 0, got {rate!r}")
    return round((log_ns - log0_ns) / rate)


def read_bag(path, topics: Sequence[str] | None = None, start_ns: int | None = None,
             publish_time: bool = False) -> Iterator[tuple]:
    """(topic, type_name, serialized_bytes, log_time_ns) in log-time order, with publish_time_ns
    appended when `publish_time` is true.

    topics: only these (None = all); start_ns: only messages logged at or
    after it. A file without a summary (a recorder killed with SIGKILL) is
    read linearly, in file order, as far as it is whole.
    """
    def row(channel, schema, message):
        out = (channel.topic, (schema.name if schema else ""), bytes(message.data), message.log_time)
        return out + (message.publish_time,) if publish_time else out

    with open(path, "rb") as f:
        reader = make_reader(f)
        try:
            summary = reader.get_summary()
        except Exception:  # noqa: BLE001 - no footer: the file was not finished
            summary = None
        if summary is None:
            f.seek(0)
            wanted = None if topics is None else set(topics)
            for channel, schema, message in _linear_records(f):
                if (wanted is None or channel.topic in wanted) and (start_ns is None or message.log_time >= start_ns):
                    yield row(channel, schema, message)
            return
        for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=True,
                                                             starting_at=start_ns):
            yield row(channel, schema, message)


def bag_custom_data(path) -> dict[str, str]:
    """The custom_data of the bag's rosbag2 metadata record ({} if it has none or is not finished)."""
    import yaml
    with open(path, "rb") as f:
        try:
            for record in make_reader(f).iter_metadata():
                if record.name == "rosbag2":
                    meta = yaml.safe_load(record.metadata.get("serialized_metadata", "")) or {}
                    return {str(k): str(v) for k, v in (meta.get("custom_data") or {}).items()}
        except Exception:  # noqa: BLE001 - not finished (no summary to find the record by)
            pass
    return {}


def _linear_records(f):
    """(channel, schema, message) of every whole message, in file order."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    schemas, channels = {}, {}
    try:
        for record in StreamReader(f).records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message) and record.channel_id in channels:
                ch = channels[record.channel_id]
                yield ch, schemas.get(ch.schema_id), record
    except Exception:  # noqa: BLE001 - a truncated tail: stop at the last whole record
        pass


def bag_summary(path):
    """The mcap Summary (channels, schemas, statistics, chunk indexes), or None if the file has none."""
    with open(path, "rb") as f:
        try:
            return make_reader(f).get_summary()
        except Exception:  # noqa: BLE001 - not finished (no footer)
            return None


def bag_channels(path) -> dict[str, tuple[str, str]]:
    """topic -> (type_name, offered_qos_profiles text), from the summary or a linear scan."""
    summary = bag_summary(path)
    if summary is not None:
        chans, schemas = list(summary.channels.values()), summary.schemas
    else:
        chans, schemas = {}, {}
        with open(path, "rb") as f:
            for channel, schema, _ in _linear_records(f):
                chans[channel.topic] = channel
                if schema is not None:
                    schemas[schema.id] = schema
        chans = list(chans.values())
    out = {}
    for c in chans:
        schema = schemas.get(c.schema_id)
        out[c.topic] = (schema.name if schema else "", c.metadata.get("offered_qos_profiles", ""))
    return out
