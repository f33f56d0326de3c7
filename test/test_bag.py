"""Bags: rosbag2-compatible MCAP written by bag_recorder, read back, replayed by bag_player.

There is no rosbag2 here, so the format is checked against its conventions
with the mcap reader: profile ros2, cdr channels, complete ros2msg schemas,
offered_qos_profiles in each channel, statistics and summary, and every
message deserialises into its type. A recorder subprocess stopped by SIGINT
or SIGTERM leaves a whole file.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

import pytest
import rclpy
import yaml
from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image

from cmsoccer_control.bag_player_node import BagPlayerNode, add_bag_argument
from cmsoccer_control.bag_recorder_node import BagRecorderNode, select_topics, source_ns
from cmsoccer_msgs_py import bag, convert, runner, topics
from cmsoccer_msgs_py.field import TEAMS
from cmsoccer_sim.sim_node import SimNode
from conftest import spin_until
from test_sim import Bridge, sim_params

ROOT = Path(__file__).resolve().parents[1]
NS = convert.NS
SIM_SECONDS = 1.5
IMAGE_EVERY = 2
D = "=" * 80
SIM_TOPICS = {topics.CLOCK.name, topics.CAMERA_IMAGE.name, topics.CAMERA_INFO.name, topics.TRUTH_BALL.name,
              topics.GAME_STATE.name, topics.RADIO_TX.name} | {topics.truth_team(t).name for t in TEAMS}


# --- pure helpers ------------------------------------------------------------------------------
def test_schema_text_is_rosbag2s_format():
    msg = bag.msg_file_text
    expected = (msg("geometry_msgs/msg/PointStamped")
                + f"\n{D}\nMSG: geometry_msgs/Point\n" + msg("geometry_msgs/msg/Point")
                + f"\n{D}\nMSG: std_msgs/Header\n" + msg("std_msgs/msg/Header")
                + f"\n{D}\nMSG: builtin_interfaces/Time\n" + msg("builtin_interfaces/msg/Time"))
    assert bag.schema_text("geometry_msgs/msg/PointStamped") == expected
    # Depth first, each dependency once, children sorted: Twist's Vector3 comes right after Twist.
    names = list(bag.parse_schema(bag.schema_text("nav_msgs/msg/Odometry")))[1:]
    assert names == ["geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose", "geometry_msgs/Point",
                     "geometry_msgs/Quaternion", "geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist",
                     "geometry_msgs/Vector3", "std_msgs/Header", "builtin_interfaces/Time"]


def test_field_types_handle_arrays_bounds_constants_comments_and_relative_names():
    text = ("# a comment: int32 not_a_field\n"
            "int32 FOO=1\n"
            "string BAR = 'x'\n"
            "Point[] points   # relative, unbounded\n"
            "geometry_msgs/Pose[4] poses\n"
            "std_msgs/Header[<=3] headers\n"
            "string<=8 name\n"
            "string<=8[<=2] names\n"
            "wstring w\n"
            "  float64 x 0.5\n"
            "\n")
    assert bag.field_types(text) == ["Point", "geometry_msgs/Pose", "std_msgs/Header", "string", "string",
                                     "wstring", "float64"]
    assert bag.dependencies(text, "geometry_msgs") == {"geometry_msgs/Point", "geometry_msgs/Pose",
                                                       "std_msgs/Header"}


def test_qos_metadata_is_rosbag2_jazzys_yaml_and_parses_back():
    text = bag.qos_metadata(topics.STATE_QOS)
    assert text == "\n".join([
        "- history: keep_last", "  depth: 10", "  reliability: reliable", "  durability: volatile",
        "  deadline:", "    sec: 0", "    nsec: 0", "  lifespan:", "    sec: 0", "    nsec: 0",
        "  liveliness: system_default", "  liveliness_lease_duration:", "    sec: 0", "    nsec: 0",
        "  avoid_ros_namespace_conventions: false"])
    two = bag.qos_metadata([topics.IMAGE_QOS, QoSProfile(depth=1)])
    assert len(yaml.safe_load(two)) == 2
    back = bag.qos_from_metadata(text)[0]
    assert (back.history, back.depth, back.reliability, back.durability) == (
        topics.STATE_QOS.history, 10, topics.STATE_QOS.reliability, topics.STATE_QOS.durability)
    # Older bags (metadata version < 9) store the policies as integers.
    old = text.replace("keep_last", "1").replace("reliable", "1").replace("volatile", "2").replace(
        "system_default", "0")
    assert bag.qos_from_metadata(old)[0].reliability == topics.STATE_QOS.reliability


def test_writer_close_is_idempotent_and_the_file_is_whole(tmp_path):
    p = tmp_path / "x.mcap"
    w = bag.BagWriter(p)
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock", topics.CLOCK_QOS)
    assert w.add_topic("/clock", "rosgraph_msgs/msg/Clock", topics.CLOCK_QOS) == w.add_topic(
        "/clock", "rosgraph_msgs/msg/Clock", topics.CLOCK_QOS)
    data = serialize_message(Clock(clock=convert.stamp_from_ns(5)))
    w.write("/clock", data, 5, 5)
    w.close()
    w.close()
    with pytest.raises(ValueError):
        w.write("/clock", data, 6)
    assert list(bag.read_bag(p)) == [("/clock", "rosgraph_msgs/msg/Clock", data, 5)]
    assert bag.bag_summary(p).statistics.message_count == 1


def test_runner_accepts_a_positional_only_when_asked():
    argv = ["bag_player", "some.mcap", "--ros-args", "-p", "rate:=2.0"]
    assert runner.parse_help("bag_player", "d", [], argv, extra_args=add_bag_argument).bag == "some.mcap"
    with pytest.raises(SystemExit):
        runner.parse_help("sim", "d", [], argv)


def test_topic_selection():
    assert {t.name for t in select_topics("yellow", [])} == {t.name for t in topics.all_topics("yellow")}
    sel = select_topics("yellow", ["/clock", "/radio/opponent/tx", "/x:std_msgs/msg/String"])
    assert [t.name for t in sel] == ["/clock", "/radio/opponent/tx", "/x"]
    assert len(select_topics("blue", ["*", "/x:std_msgs/msg/String"])) == len(topics.all_topics("blue")) + 1
    for bad in (["/nope"], ["/x:no_pkg/msg/Nope"], ["clock"]):
        with pytest.raises(ValueError):
            select_topics("yellow", bad)


# --- a recorded lockstep run -------------------------------------------------------------------
@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """SimNode + the test Bridge + the recorder for SIM_SECONDS of lockstep; the closed bag."""
    folder = tmp_path_factory.mktemp("bags")
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    rec = BagRecorderNode(context=ctx, parameter_overrides=[
        Parameter("folder", value=str(folder)), Parameter("seed", value=7),
        Parameter("image_every", value=IMAGE_EVERY)])
    bridge = Bridge(ctx)
    sim = SimNode(context=ctx, parameter_overrides=sim_params(duration=SIM_SECONDS))
    for n in (rec, bridge, sim):
        ex.add_node(n)
    assert spin_until(ex, lambda: sim.done.done(), timeout=60.0), "sim stalled"
    last = bridge.frames[-1]
    every_frame = (topics.CLOCK.name, topics.GAME_STATE.name, topics.RADIO_TX.name)  # radio: the Bridge's answer
    assert spin_until(ex, lambda: all(rec.writer.counts()[t] >= sim.frame + 1 for t in every_frame), timeout=10.0)
    counts = rec.writer.counts()
    frames = [bytes(serialize_message(m)) for m in bridge.frames]
    for n in (sim, bridge, rec):
        ex.remove_node(n)
        n.destroy_node()
    ex.shutdown()
    rclpy.try_shutdown(context=ctx)
    assert rec.path.name.endswith("_7.mcap") and rec.path.parent == folder
    assert re.fullmatch(r"\d{8}T\d{6}Z_7\.mcap", rec.path.name)
    return {"path": rec.path, "counts": counts, "frames": frames, "last_stamp": convert.ns_from_stamp(
        last.header.stamp), "n_frames": sim.frame + 1}


def test_every_message_deserializes_into_its_type(recorded):
    seen = defaultdict(int)
    last = -1
    for topic, type_name, data, log_ns in bag.read_bag(recorded["path"]):
        msg = deserialize_message(data, bag.import_type(type_name))
        assert bag.type_name_of(type(msg)) == type_name
        assert log_ns >= last  # log-time order
        last = log_ns
        seen[topic] += 1
    assert set(seen) == SIM_TOPICS  # the graph's other nodes were not running
    assert dict(seen) == {k: v for k, v in recorded["counts"].items() if v}
    n = recorded["n_frames"]
    for t in SIM_TOPICS - {topics.CAMERA_IMAGE.name, topics.CAMERA_INFO.name}:
        assert seen[t] == n, t
    assert seen[topics.CAMERA_IMAGE.name] == seen[topics.CAMERA_INFO.name] == (n + IMAGE_EVERY - 1) // IMAGE_EVERY


def test_images_are_recorded_byte_for_byte_with_their_camera_info(recorded):
    images, infos, clock = {}, set(), {}
    with open(recorded["path"], "rb") as f:
        for _, channel, m in make_reader(f).iter_messages():
            if channel.topic == topics.CAMERA_IMAGE.name:
                images[bag.header_stamp_ns(m.data)] = (m.data, m.log_time)
            elif channel.topic == topics.CAMERA_INFO.name:
                infos.add(bag.header_stamp_ns(m.data))
            elif channel.topic == topics.CLOCK.name:
                assert m.log_time == bag.header_stamp_ns(m.data)  # a /clock is logged at its own value
                clock[m.log_time] = m
    assert set(images) == infos
    stamps = sorted(images)
    assert stamps[0] == 0 and all(abs(b - a - IMAGE_EVERY * NS / 30) <= 1 for a, b in zip(stamps, stamps[1:]))
    for stamp, (data, log_ns) in images.items():
        assert log_ns == stamp  # lockstep: received at the sim time it was taken
        assert stamp in clock
    # The recorded frames are the ones the sim published (the Bridge got the same); compared as
    # messages, since CDR padding bytes are unspecified and differ between serialisers.
    sent = {convert.ns_from_stamp(deserialize_message(b, Image).header.stamp): b for b in recorded["frames"]}
    assert all(deserialize_message(images[s][0], Image) == deserialize_message(sent[s], Image) for s in stamps)


def test_publish_time_is_the_moment_the_publisher_wrote_the_message(recorded):
    """publish_time is the DDS source timestamp (CLOCK_REALTIME), in publishing order per topic, and
    the rosbag2 metadata keeps the clock offset that maps it onto the camera's monotonic clock."""
    before = recorded["path"].stat().st_mtime_ns
    last = {}
    for topic, _, data, _, pub_ns in bag.read_bag(recorded["path"], publish_time=True):
        assert before - 600 * NS < pub_ns <= before, topic  # the wall clock of this run, not sim time
        assert pub_ns >= last.get(topic, 0), topic
        last[topic] = pub_ns
    offset = int(bag.bag_custom_data(recorded["path"])[bag.CLOCK_OFFSET_KEY])
    assert abs(offset - bag.realtime_minus_monotonic_ns()) < NS // 100  # the two clocks keep their offset


def test_a_missing_source_timestamp_falls_back_to_log_time():
    assert source_ns({"source_timestamp": 123}) == 123
    assert source_ns({"source_timestamp": 0}) is None  # the RMW gave none: BagWriter then uses log_time
    assert source_ns(None) is None                     # source_times false: no message info


def test_schemas_are_complete_ros2msg_definitions(recorded):
    with open(recorded["path"], "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.schemas
    for schema in summary.schemas.values():
        assert schema.encoding == "ros2msg"
        assert re.fullmatch(r"\w+/msg/\w+", schema.name), schema.name
        blocks = bag.parse_schema(schema.data.decode())
        assert blocks[""] == bag.msg_file_text(schema.name)
        pkg = schema.name.split("/")[0]
        # Every non-builtin field type of every block has its block, and nothing more is there.
        needed, todo = set(), [("", pkg)]
        while todo:
            name, context = todo.pop()
            for dep in bag.dependencies(blocks[name], context):
                assert dep in blocks, f"{schema.name}: no MSG block for {dep}"
                if dep not in needed:
                    needed.add(dep)
                    todo.append((dep, dep.split("/")[0]))
        assert set(blocks) - {""} == needed
        for name in needed:
            assert blocks[name] == bag.msg_file_text(name), name


def test_profile_channels_metadata_statistics_and_summary(recorded):
    with open(recorded["path"], "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = list(reader.iter_metadata())
    assert header.profile == "ros2"
    assert summary is not None and summary.statistics is not None
    contract = {t.name: t for t in topics.all_topics("yellow")}
    assert {c.topic for c in summary.channels.values()} == set(contract)  # every contract topic has a channel
    for c in summary.channels.values():
        assert c.message_encoding == "cdr"
        assert summary.schemas[c.schema_id].name == bag.type_name_of(contract[c.topic].type)
        assert c.metadata["offered_qos_profiles"] == bag.qos_metadata(contract[c.topic].qos)
        assert c.metadata["topic_type_hash"].startswith("RIHS01_")
    stats = summary.statistics
    assert stats.message_count == sum(recorded["counts"].values())
    assert stats.message_start_time == 0 and stats.message_end_time >= round(SIM_SECONDS * NS)
    assert {summary.channels[i].topic: n for i, n in stats.channel_message_counts.items()} == {
        k: v for k, v in recorded["counts"].items() if v}
    assert summary.chunk_indexes and all(ci.compression == "zstd" for ci in summary.chunk_indexes)
    assert all(ci.message_index_length > 0 for ci in summary.chunk_indexes)
    # rosbag2's own metadata record (metadata.yaml, version 9) that `ros2 bag info` reads.
    (rosbag2,) = [m for m in metadata if m.name == "rosbag2"]
    meta = yaml.safe_load(rosbag2.metadata["serialized_metadata"])
    assert (meta["version"], meta["storage_identifier"], meta["ros_distro"]) == (9, "mcap", "jazzy")
    assert meta["message_count"] == stats.message_count
    assert meta["relative_file_paths"] == [recorded["path"].name]
    by_topic = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert by_topic[topics.CLOCK.name]["message_count"] == recorded["n_frames"]
    assert by_topic[topics.CLOCK.name]["topic_metadata"]["offered_qos_profiles"][0]["reliability"] == "reliable"


# --- replay ------------------------------------------------------------------------------------
class RawSink(Node):
    def __init__(self, ctx, names_types):
        super().__init__("raw_sink", context=ctx)
        self.got = defaultdict(list)
        for name, msg_type in names_types:
            self.create_subscription(msg_type, name, lambda d, n=name: self.got[n].append(d), QoSProfile(depth=200),
                                     raw=True)


def test_replay_publishes_byte_identical_messages_with_the_recorded_clock(recorded, executor, spin, ros_context):
    path = recorded["path"]
    expected = defaultdict(list)
    for topic, _, data, _ in bag.read_bag(path):
        expected[topic].append(data)
    contract = {t.name: t for t in topics.all_topics("yellow")}
    sink = RawSink(ros_context, [(t, contract[t].type) for t in expected])
    executor.add_node(sink)
    player = BagPlayerNode(str(path), context=ros_context, parameter_overrides=[
        Parameter("rate", value=4.0), Parameter("delay", value=1.0)])
    executor.add_node(player)
    t0 = time.monotonic()
    assert spin(lambda: player.done.done(), timeout=30.0)
    wall = time.monotonic() - t0
    assert spin(lambda: all(len(sink.got[t]) == len(v) for t, v in expected.items()), timeout=5.0), {
        t: (len(sink.got[t]), len(v)) for t, v in expected.items()}
    for t, v in expected.items():
        assert sink.got[t] == v, t
    assert player.clock_mode == "recorded"
    # Never early: the 1 s delay, then the recorded span at 4x. The schedule itself is tested
    # exactly below; how late a replay runs depends on the host, so it is not bounded here.
    assert wall > 1.0 + SIM_SECONDS / 4.0 - 0.05


def test_playback_schedule_keeps_the_recorded_spacing_scaled_by_rate():
    log0 = 1_700_000_000_123_456_789
    logs = [log0, log0 + 33_333_333, log0 + 66_666_667, log0 + 10 * NS]
    assert [bag.playback_offset_ns(t, log0, 1.0) for t in logs] == [0, 33_333_333, 66_666_667, 10 * NS]
    assert [bag.playback_offset_ns(t, log0, 4.0) for t in logs] == [0, 8_333_333, 16_666_667, 2_500_000_000]
    assert bag.playback_offset_ns(log0 + NS, log0, 0.5) == 2 * NS
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="rate"):
            bag.playback_offset_ns(log0, log0, bad)


def test_replay_filter_generated_clock_and_loop(recorded, executor, spin, ros_context):
    path = recorded["path"]
    states = [d for t, _, d, _ in bag.read_bag(path) if t == topics.GAME_STATE.name]
    sink = RawSink(ros_context, [(topics.GAME_STATE.name, topics.GAME_STATE.type),
                                 (topics.CLOCK.name, topics.CLOCK.type),
                                 (topics.TRUTH_BALL.name, topics.TRUTH_BALL.type)])
    executor.add_node(sink)
    player = BagPlayerNode(str(path), context=ros_context, parameter_overrides=[
        Parameter("rate", value=20.0), Parameter("delay", value=1.0), Parameter("loop", value=True),
        Parameter("clock", value="generated"), Parameter("topics", value=[topics.GAME_STATE.name])])
    executor.add_node(player)
    assert spin(lambda: len(sink.got[topics.GAME_STATE.name]) >= 2 * len(states) + 1, timeout=30.0)
    assert not player.done.done() and player.passes >= 2
    assert sink.got[topics.GAME_STATE.name][:len(states)] == states
    assert not sink.got[topics.TRUTH_BALL.name]
    clocks = [deserialize_message(d, Clock).clock for d in sink.got[topics.CLOCK.name]]
    first_pass = [convert.ns_from_stamp(c) for c in clocks[:len(states)]]
    assert first_pass == sorted(first_pass) and first_pass[0] == 0


def test_player_refuses_a_missing_file(ros_context, tmp_path):
    with pytest.raises(ValueError, match="no bag file"):
        BagPlayerNode(str(tmp_path / "nope.mcap"), context=ros_context)


def test_player_as_a_process_takes_the_bag_as_its_argument(recorded, tmp_path):
    cmd = [sys.executable, "-m", "cmsoccer_control.bag_player_node"]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    out = subprocess.run(cmd + [str(recorded["path"]), "--ros-args", "-p", "rate:=10.0", "-p", "delay:=0.0"],
                         env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    total = sum(recorded["counts"].values())
    assert f"bag played: {total} messages" in out.stderr
    missing = subprocess.run(cmd + [str(tmp_path / "nope.mcap")], env=env, capture_output=True, text=True,
                             timeout=60)
    assert missing.returncode == 2 and "no bag file" in missing.stderr


def test_a_file_cut_short_is_read_as_far_as_it_is_whole(recorded, tmp_path):
    data = recorded["path"].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    assert bag.bag_summary(cut) is None
    messages = list(bag.read_bag(cut))
    assert 0 < len(messages) < sum(recorded["counts"].values())
    assert all(deserialize_message(d, bag.import_type(t)) is not None for _, t, d, _ in messages)
    assert topics.CLOCK.name in bag.bag_channels(cut)


# --- failures ----------------------------------------------------------------------------------
class Talker(Node):
    def __init__(self, ctx):
        super().__init__("bag_test_talker", context=ctx)
        self.clock = self.create_publisher(Clock, topics.CLOCK.name, topics.CLOCK.qos)
        self.image = self.create_publisher(Image, topics.CAMERA_IMAGE.name, topics.IMAGE_QOS)

    def frame(self, ns: int, size: int = 200_000, gap: float = 0.0) -> None:
        self.clock.publish(Clock(clock=convert.stamp_from_ns(ns)))
        time.sleep(gap)  # the /clock reaches the recorder before the frame it times
        img = Image(header=convert.header(ns), height=1, width=size, encoding="mono8", step=size)
        img.data = os.urandom(size)  # incompressible: the first chunk goes to the disk at once
        self.image.publish(img)


def test_disk_full_is_one_error_and_the_node_lives(executor, spin, ros_context, tmp_path):
    rec = BagRecorderNode(context=ros_context, parameter_overrides=[
        Parameter("folder", value=str(tmp_path)), Parameter("image_every", value=1)])
    good = rec.writer
    full = bag.BagWriter("/dev/full")  # every write fails with ENOSPC
    for t in rec.topics:
        full.add_topic(t.name, bag.type_name_of(t.type), t.qos)
    rec.writer = full
    good.close()
    talker = Talker(ros_context)
    executor.add_node(rec)
    executor.add_node(talker)
    assert spin(lambda: talker.image.get_subscription_count() > 0, timeout=10.0)
    k = 0

    def step():
        nonlocal k
        talker.frame(k * NS // 30)
        k += 1
        return rec.error is not None

    assert spin(step, timeout=20.0)
    assert "No space left" in rec.error and rec.writer is None
    for _ in range(5):  # later messages are ignored quietly; the node keeps spinning
        talker.frame(k * NS // 30)
        k += 1
        executor.spin_once(timeout_sec=0.05)
    rec.destroy_node()
    executor.remove_node(rec)


# --- the recorder as a process: SIGINT, SIGTERM, an unwritable folder ---------------------------
def start_recorder(folder, seed):
    cmd = [sys.executable, "-m", "cmsoccer_control.bag_recorder_node", "--ros-args", "-p", f"folder:={folder}",
           "-p", f"seed:={seed}", "-p", "image_every:=1"]
    return subprocess.Popen(cmd, cwd=ROOT, env=dict(os.environ, PYTHONUNBUFFERED="1"), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def test_sigint_and_sigterm_leave_whole_files_and_a_bad_folder_leaves_a_live_node(
        executor, spin, ros_context, tmp_path):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file where the bag folder should be")
    procs = {"INT": start_recorder(tmp_path / "int", 1), "TERM": start_recorder(tmp_path / "term", 2),
             "BAD": start_recorder(blocker / "bags", 3)}
    try:
        talker = Talker(ros_context)
        executor.add_node(talker)
        # Both good recorders subscribed (the bad one records nothing, so it does not subscribe).
        assert spin(lambda: talker.clock.get_subscription_count() >= 2 and
                    talker.image.get_subscription_count() >= 2, timeout=20.0)
        # Matching is seen from each side on its own: give the recorders' readers time to match our writers.
        spin_until(executor, lambda: False, timeout=1.0)
        frames = 10
        for k in range(frames):
            talker.frame(k * NS // 30, size=50_000, gap=0.02)
            spin_until(executor, lambda: False, timeout=0.02)
        time.sleep(1.0)  # reliable delivery to both processes
        assert all(p.poll() is None for p in procs.values()), "a recorder died"
        procs["INT"].send_signal(signal.SIGINT)
        procs["TERM"].send_signal(signal.SIGTERM)
        outs = {k: procs[k].communicate(timeout=20)[0] for k in ("INT", "TERM")}
        assert procs["BAD"].poll() is None  # still alive after the error
        procs["BAD"].send_signal(signal.SIGINT)
        outs["BAD"] = procs["BAD"].communicate(timeout=20)[0]
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    for key, folder in (("INT", tmp_path / "int"), ("TERM", tmp_path / "term")):
        assert procs[key].returncode == 0, outs[key]
        (path,) = folder.glob("*.mcap")
        assert "bag closed" in outs[key]
        summary = bag.bag_summary(path)
        assert summary is not None and summary.statistics is not None, key
        assert summary.statistics.message_count == 2 * frames, (key, summary.statistics)
        # Every message of each topic, in its publish order (the order across the two topics is
        # the recorder's arrival order, which DDS does not fix).
        stamps = defaultdict(list)
        for t, type_name, data, _ in bag.read_bag(path):
            msg = deserialize_message(data, bag.import_type(type_name))
            stamps[t].append(convert.ns_from_stamp(msg.clock if t == topics.CLOCK.name else msg.header.stamp))
        sent = [k * NS // 30 for k in range(frames)]
        assert dict(stamps) == {topics.CLOCK.name: sent, topics.CAMERA_IMAGE.name: sent}, key
    assert procs["BAD"].returncode == 0, outs["BAD"]
    assert "[ERROR]" in outs["BAD"] and "cannot write a bag in folder" in outs["BAD"]
    assert "recording stopped" in outs["BAD"]

