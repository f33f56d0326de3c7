"""Bad input, seeded random: the radio decoder and the sim's receiver, the vision tracker's
image handler, the motion controller's target handler.

Real nodes in an in-process executor with a private Context: an exception a
callback lets escape comes out of spin_once and fails the test. What the nodes
log is read back from /rosout: each kind of rejection must be logged once,
not once per message.
"""
from __future__ import annotations

import math
import random
import re

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import Log
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import UInt8MultiArray

from cmsoccer_control.vision_tracker_node import VisionTrackerNode
from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_msgs_py.field import ROBOTS_PER_TEAM
from cmsoccer_sim import referee
from cmsoccer_sim.sim_node import SimNode
from cmsoccer_sim.world import World, WorldParams
from test_motion_controller_node import ROBOT, start
from test_sim import sim_params

NS = convert.NS
FIRST = re.compile(r"\[first '([^']+)'; further ones are counted, not logged\]")


class Rosout(Node):
    """Everything the nodes of this context log (rosout is on by default)."""

    def __init__(self, ctx):
        super().__init__("rosout_ear", context=ctx)
        self.logs: list[Log] = []
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(Log, "/rosout", self.logs.append, qos)

    def of(self, name: str, level: int = Log.WARN) -> list[str]:
        return [m.msg for m in self.logs if m.name.endswith(name) and m.level >= level]


def assert_each_kind_logged_once(messages: list[str], counts) -> None:
    """Every problem message names its kind; each kind that occurred, exactly once."""
    kinds = [FIRST.search(m) for m in messages]
    assert all(kinds), [m for m, k in zip(messages, kinds) if not k]
    kinds = [k.group(1) for k in kinds]
    assert sorted(kinds) == sorted(set(kinds)), kinds
    assert set(kinds) == {k for k, n in counts.items() if n}, (kinds, counts)


# ------------------------------------------------------------------ radio

def random_packet(rng: random.Random) -> bytes:
    """Bytes of every sort: noise, broken or re-checksummed packets, valid ones with wild fields."""
    kind = rng.randrange(6)
    if kind == 0:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(48)))
    n = rng.randrange(6)
    speed = lambda: rng.randint(-32767, 32767) / 1000 if rng.random() < 0.3 else rng.randint(-1100, 1100) / 1000
    cmds = tuple(radio.WheelCommand(rng.randrange(8) if rng.random() < 0.7 else rng.randrange(256), speed(), speed())
                 for _ in range(n))
    ack = n == 0 and rng.random() < 0.5
    pkt = radio.RadioPacket(rng.choice(["yellow", "blue"]), rng.randrange(65536), rng.randrange(2 ** 64),
                            cmds, ack)
    good = bytearray(radio.encode(pkt))
    if kind == 1:
        return bytes(good)
    if kind == 2:  # flipped bytes, checksum left as it was
        for _ in range(rng.randint(1, 3)):
            good[rng.randrange(len(good))] ^= 1 << rng.randrange(8)
        return bytes(good)
    if kind == 3:  # truncated or padded
        return bytes(good[: rng.randrange(len(good))]) if rng.random() < 0.5 else bytes(good) + b"\x00"
    # Header fields changed and the checksum made right again: reaches the later checks.
    body = good[:-2]
    field = rng.choice([(0, rng.randrange(65536).to_bytes(2, "little")), (2, bytes([rng.randrange(256)])),
                        (3, bytes([rng.randrange(256)])), (14, bytes([rng.randrange(256)])),
                        (15, bytes([rng.randrange(256)]))])
    body[field[0]:field[0] + len(field[1])] = field[1]
    return bytes(body) + radio.crc16_ccitt(bytes(body)).to_bytes(2, "little")


def test_radio_decoder_never_raises_and_accepts_only_canonical_packets():
    rng = random.Random(20261214)
    kinds, accepted = set(), 0
    for _ in range(20000):
        data = random_packet(rng)
        pkt, why = radio.decode(data)
        assert (pkt is None) != (why is None)
        if pkt is None:
            assert isinstance(why, radio.Rejection) and why.kind in radio.REJECTION_KINDS and str(why)
            kinds.add(why.kind)
        else:
            accepted += 1
            assert radio.encode(pkt) == data  # nothing the encoder would not make
    assert kinds == set(radio.REJECTION_KINDS)  # every check was reached
    assert accepted > 3000
    for junk in ([1, 2, 300], "text", None, 5):  # not even bytes
        pkt, why = radio.decode(junk)
        assert pkt is None and why.kind == "truncated"


class FuzzRadio(Node):
    """Answers each camera frame, after a few random packets, with a valid packet for it."""

    def __init__(self, ctx, seed):
        super().__init__("fuzz_radio", context=ctx)
        self.rng = random.Random(seed)
        self.sent: list[tuple[int, bytes]] = []   # (frame stamp when sent, bytes)
        self.frames = 0
        self.quiet = False  # True: valid answers only
        self.pub = self.create_publisher(UInt8MultiArray, topics.RADIO_TX.name, topics.RADIO_TX.qos)
        self.create_subscription(topics.CAMERA_IMAGE.type, topics.CAMERA_IMAGE.name, self.on_image,
                                 topics.CAMERA_IMAGE.qos)
        self.create_subscription(topics.CAMERA_INFO.type, topics.CAMERA_INFO.name, lambda m: None,
                                 topics.CAMERA_INFO.qos)  # lockstep starts once the camera is heard

    def on_image(self, msg):
        ns = convert.ns_from_stamp(msg.header.stamp)
        self.frames += 1
        for _ in range(0 if self.quiet else self.rng.randrange(4)):
            data = random_packet(self.rng)
            self.sent.append((ns, data))
            self.pub.publish(UInt8MultiArray(data=data))
        pkt = radio.RadioPacket("yellow", self.frames, ns, (radio.WheelCommand(0, 0.2, 0.3),))
        self.pub.publish(UInt8MultiArray(data=radio.encode(pkt)))


def expected_sim_verdicts(sent, max_wheel_speed=1.0):
    """(number of packets rejected, entries ignored) the sim must count for these fuzz packets."""
    rejected, bad = 0, []
    for ns, data in sent:
        pkt, _ = radio.decode(data)
        if pkt is None or pkt.team != "yellow":
            rejected += 1
        elif not pkt.ack_only:
            bad += [c for c in pkt.commands if not 0 <= c.robot_id < ROBOTS_PER_TEAM
                    or max(abs(c.v_left), abs(c.v_right)) > max_wheel_speed + 1e-9]
    return rejected, bad


def test_sim_survives_fuzzed_radio_and_logs_each_kind_once(executor, spin, ros_context):
    sim = SimNode(context=ros_context, parameter_overrides=sim_params(lockstep_timeout=5.0))
    fuzz, ear = FuzzRadio(ros_context, seed=3), Rosout(ros_context)
    for n in (ear, sim, fuzz):
        executor.add_node(n)
    assert spin(lambda: sim.sim_ns >= 2 * NS, timeout=60)
    # Lockstep goes on only after each frame's answer, which comes after that frame's
    # fuzz: two quiet frames later every fuzz packet was received and applied.
    fuzz.quiet, t = True, sim.sim_ns
    assert spin(lambda: sim.sim_ns >= t + 2 * NS // 30)
    executor.remove_node(sim)
    for _ in range(30):  # the logs still in flight
        executor.spin_once(timeout_sec=0.01)
    rejected, bad = expected_sim_verdicts(fuzz.sent)
    assert len(fuzz.sent) > 60 and rejected > 20 and len(bad) > 5
    assert sim.stats["radio_rejected"] == rejected
    assert sim.stats["radio_bad_fields"] == len(bad)
    assert sim.stats["lockstep_timeouts"] == 0
    assert sim.frame >= 60
    assert_each_kind_logged_once(ear.of("sim", Log.ERROR), sim.log_once.counts)
    assert sum(sim.log_once.counts.values()) == rejected + sim.stats["radio_bad_fields"]
    assert len(sim.log_once.counts) >= 8


# ------------------------------------------------------------------ vision tracker

class Feeder(Node):
    def __init__(self, ctx):
        super().__init__("feeder", context=ctx)
        self.img = self.create_publisher(Image, topics.CAMERA_IMAGE.name, topics.CAMERA_IMAGE.qos)
        self.info = self.create_publisher(CameraInfo, topics.CAMERA_INFO.name, topics.CAMERA_INFO.qos)
        self.out = {"ours": [], "opp": [], "ball": []}
        for key, t in (("ours", topics.vision_team("yellow")), ("opp", topics.vision_team("blue")),
                       ("ball", topics.VISION_BALL)):
            self.create_subscription(t.type, t.name, self.out[key].append, t.qos)


def random_image(rng: np.random.Generator, real: np.ndarray):
    """(Image, good?) : a real frame, or one broken in encoding, size, step, data, stamp or content."""
    h, w = real.shape[:2]
    m = convert.image_from_rgb(0, real)
    kind = rng.integers(9)
    good = True
    if kind == 1:
        m.encoding = str(rng.choice(["bgr8", "mono8", "", "RGB8", "rgb8 ", "16UC1", "rgb8\u00e9"]))
        good = False
    elif kind == 2:  # random sizes and steps with random amounts of data
        m.height, m.width = int(rng.integers(0, 2 ** 32)), int(rng.integers(0, 2 ** 32))
        m.step = int(rng.integers(0, 2 ** 32))
        m.data = bytes(int(rng.integers(0, 4096)))
        good = False
    elif kind == 3:  # truncated
        m.data = real.tobytes()[: int(rng.integers(0, real.size))]
        good = False
    elif kind == 4:  # step < 3 width, data to match
        m.step = int(rng.integers(0, 3 * w))
        m.data = bytes(m.step * h)
        good = False
    elif kind == 5:  # padded rows: a valid image
        pad = int(rng.integers(1, 16))
        buf = np.zeros((h, 3 * w + pad), np.uint8)
        buf[:, : 3 * w] = real.reshape(h, 3 * w)
        m.step, m.data = 3 * w + pad, buf.tobytes()
    elif kind == 6:  # valid, but not the size camera_info says
        sh, sw = int(rng.integers(1, 300)), int(rng.integers(1, 500))
        m = convert.image_from_rgb(0, np.ascontiguousarray(real[:sh, :sw]))
        good = (sh, sw) == (h, w)
    elif kind == 7 and rng.random() < 0.3:  # noise of the right size (slow to segment: seldom)
        m = convert.image_from_rgb(0, rng.integers(0, 256, real.shape, dtype=np.uint8))
    if good or rng.random() < 0.5:  # weird stamps: negative, huge, backwards
        m.header.stamp.sec = int(rng.choice([0, -1, -2 ** 31, 2 ** 31 - 1, int(rng.integers(-100, 100))]))
        m.header.stamp.nanosec = int(rng.integers(0, 2 ** 32))
    return m, good


def random_camera_info(rng: np.random.Generator, good: CameraInfo) -> CameraInfo:
    m = CameraInfo()
    m.width, m.height, m.k, m.r, m.d, m.distortion_model = good.width, good.height, good.k, good.r, good.d, "x"
    P = np.array(good.p, float)
    kind = rng.integers(4)
    if kind == 0:
        P[rng.integers(12)] = rng.choice([np.nan, np.inf, -np.inf])
    elif kind == 1:
        P[:] = 0.0
    elif kind == 2:
        P = P * 1e300
    else:
        m.width = 0
    m.p = [float(v) for v in P]
    return m


def test_vision_tracker_survives_fuzzed_images_and_logs_each_kind_once(executor, spin, ros_context):
    world = World(WorldParams())
    for team in ("yellow", "blue"):
        for i in range(5):
            world.place_robot(team, i, *referee.kickoff_pose(team, i))
    real = world.render()
    good_info = convert.camera_info_from_model(0, world.camera)
    world.close()
    vision, feeder, ear = VisionTrackerNode(context=ros_context), Feeder(ros_context), Rosout(ros_context)
    for n in (ear, vision, feeder):
        executor.add_node(n)
    assert spin(lambda: feeder.img.get_subscription_count() and feeder.info.get_subscription_count())
    feeder.img.publish(Image(encoding="rgb8", height=270, width=480, step=1440, data=real.tobytes()))
    assert spin(lambda: vision._waiting is not None)   # the first image waits for its camera_info
    feeder.img.publish(Image(encoding="rgb8", height=270, width=480, step=1440, data=real.tobytes()))
    assert spin(lambda: vision.skipped == 1)           # the second: no camera_info yet
    feeder.info.publish(good_info)
    assert spin(lambda: vision.frames == 1)
    rng = np.random.default_rng(20261214)
    n_good, n_bad, n_bad_info = 1, 1, 0
    for _ in range(150):
        if rng.random() < 0.1:  # a bad camera_info: rejected, the good one stays
            before = sum(vision.log_once.counts.values())
            feeder.info.publish(random_camera_info(rng, good_info))
            assert spin(lambda: sum(vision.log_once.counts.values()) == before + 1)
            n_bad_info += 1
        msg, good = random_image(rng, real)
        done = vision.frames + vision.skipped
        feeder.img.publish(msg)
        assert spin(lambda: vision.frames + vision.skipped == done + 1)  # one at a time: none lost
        n_good, n_bad = n_good + good, n_bad + (not good)
    assert spin(lambda: len(feeder.out["ours"]) == n_good)
    for _ in range(30):
        executor.spin_once(timeout_sec=0.01)
    assert (vision.frames, vision.skipped) == (n_good, n_bad)
    assert n_good > 40 and n_bad > 60 and n_bad_info > 5
    assert len(feeder.out["opp"]) == n_good
    for m in feeder.out["ours"]:   # five poses by id, finite or NaN throughout (the contract)
        assert len(m.poses) == 5
        for p in m.poses:
            v = [p.position.x, p.position.y, p.orientation.z, p.orientation.w]
            assert all(map(math.isfinite, v)) or all(map(math.isnan, v))
    for m in feeder.out["ball"]:
        assert math.isfinite(m.point.x) and math.isfinite(m.point.y)
    for m in feeder.out["opp"]:
        assert all(math.isfinite(p.position.x) and math.isfinite(p.position.y) for p in m.poses)
    assert_each_kind_logged_once(ear.of("vision_tracker", Log.WARN), vision.log_once.counts)
    assert len(vision.log_once.counts) >= 7


# ------------------------------------------------------------------ motion controller target

WILD = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, 1e-300, 0.3, -2.0, 40.0]
HUGE = [1e300, -1e300, 1.7e308, 1e30]


def random_path(rng: random.Random, ns: int, huge: bool) -> Path:
    """Empty, NaN, inf, huge, denormal; mismatched frames; stamps equal, backwards, far, with wild nanosec."""
    values = WILD + (HUGE if huge else [])
    val = lambda: rng.choice(values) if rng.random() < 0.25 else rng.uniform(-1.5, 1.5)
    path = Path()
    path.header.frame_id = rng.choice(["field", "field", "map", "", "base_link", "field/"])
    for i in range(rng.choice([0, 1, 1, 2, 3, 30, 300])):
        ps = PoseStamped()
        ps.header.frame_id = rng.choice(["field", "field", "map", ""])
        kind = rng.randrange(5)
        t = {0: ns + i * NS // 30, 1: ns, 2: ns - i * NS // 10, 3: rng.randrange(2 ** 62),
             4: rng.randrange(-2 ** 31, 2 ** 31) * NS}[kind]
        ps.header.stamp.sec = max(-2 ** 31, min(2 ** 31 - 1, t // NS))
        ps.header.stamp.nanosec = t % NS if rng.random() < 0.9 else rng.randrange(2 ** 32)
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = val(), val(), val()
        if rng.random() < 0.3:
            q = (val(), val(), val(), val())
        else:
            a = rng.uniform(-10, 10)
            q = (0.0, 0.0, math.sin(a / 2), math.cos(a / 2))
        ps.pose.orientation.x, ps.pose.orientation.y, ps.pose.orientation.z, ps.pose.orientation.w = q
        path.poses.append(ps)
    return path


def drive_fuzz(executor, spin, ctx, n, huge, seed):
    """Per frame: a random target, then the frame; the controller must answer each frame."""
    node, world = start(executor, spin, ctx)
    ear = Rosout(ctx)
    executor.add_node(ear)
    rng = random.Random(seed)
    for k in range(1, n + 1):
        ns = k * NS // 30
        path = random_path(rng, ns, huge)
        path.header.stamp = convert.stamp_from_ns(k)   # a tag: which target the node holds
        world.target.publish(path)
        assert spin(lambda: node.target_msg is not None and node.target_msg.header.stamp.nanosec == k)
        assert world.frame(k) == ns
        assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    for _ in range(30):
        executor.spin_once(timeout_sec=0.01)
    return node, world, ear


def test_motion_controller_survives_fuzzed_targets(executor, spin, ros_context):
    node, world, _ = drive_fuzz(executor, spin, ros_context, n=300, huge=True, seed=1)
    assert len(world.cmds) >= 300
    assert all(math.isfinite(c.twist.linear.x) and math.isfinite(c.twist.angular.z) for c in world.cmds)


def test_motion_controller_survives_fuzzed_finite_sized_targets(executor, spin, ros_context):
    """The same fuzz without huge values: no exception, finite commands, one per frame."""
    node, world, _ = drive_fuzz(executor, spin, ros_context, n=300, huge=False, seed=2)
    assert len(world.cmds) >= 300
    assert all(math.isfinite(c.twist.linear.x) and math.isfinite(c.twist.angular.z) for c in world.cmds)


def test_motion_controller_logs_each_kind_of_bad_target_once(executor, spin, ros_context):
    node, world, ear = drive_fuzz(executor, spin, ros_context, n=120, huge=False, seed=3)
    errors = ear.of("motion_controller", Log.ERROR)
    kinds = {re.sub(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?|nan|inf", "#", m) for m in errors}
    assert 0 < len(kinds) <= 5
    assert len(errors) == len(kinds), f"{len(errors)} error lines for {len(kinds)} kinds of bad target"
    # The same bad target every frame: not a line per frame.
    before = len(ear.of("motion_controller", Log.WARN))
    for k in range(121, 181):
        path = convert.path_from_poses(0, [(math.nan, 0.0, 0.0)])
        path.header.stamp = convert.stamp_from_ns(k)
        world.target.publish(path)
        assert spin(lambda: node.target_msg is not None and node.target_msg.header.stamp.nanosec == k)
        ns = world.frame(k)
        assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    for _ in range(30):
        executor.spin_once(timeout_sec=0.01)
    lines = len(ear.of("motion_controller", Log.WARN)) - before
    assert lines <= 3, f"{lines} warning/error lines for 60 frames of the same NaN target"


def test_motion_controller_rejects_a_target_in_another_frame(executor, spin, ros_context):
    node, world = start(executor, spin, ros_context)
    for k, frame in enumerate(["map", "base_link"], start=1):
        path = convert.path_from_poses(0, [(0.8, 0.0, 0.0)])
        path.header.frame_id = frame
        path.poses[0].header.frame_id = frame
        path.header.stamp = convert.stamp_from_ns(k)
        world.target.publish(path)
        assert spin(lambda: node.target_msg is not None and node.target_msg.header.stamp.nanosec == k)
        ns = world.frame(k)
        assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
        assert world.cmds[-1].twist.linear.x == 0.0 and world.cmds[-1].twist.angular.z == 0.0, frame
