"""The simulator node with real rclpy in an in-process executor.

A small `Bridge` node stands in for the radio bridge: it answers every camera
frame with one radio packet stamped with that frame, so lockstep never waits.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import UInt8MultiArray

from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_sim import referee
from cmsoccer_sim.sim_node import SimNode

NS = convert.NS


def sim_params(**kw):
    base = dict(clock="lockstep", opponent="none", seed=7, lockstep_timeout=2.0)
    base.update(kw)
    return [Parameter(k, value=v) for k, v in base.items()]


class Bridge(Node):
    """Answers each frame with `command(t) -> {robot_id: (v_l, v_r)}`, or an ACK_ONLY packet."""

    def __init__(self, context, command=None, garbage=None, stale=0, silent=()):
        super().__init__("test_bridge", context=context)
        self.command, self.garbage, self.stale, self.silent = command, garbage or {}, stale, set(silent)
        self.frames, self.infos, self.truth, self.game = [], [], [], []
        self.seq = 0
        self.pub = self.create_publisher(UInt8MultiArray, topics.RADIO_TX.name, topics.RADIO_TX.qos)
        self.create_subscription(topics.CAMERA_IMAGE.type, topics.CAMERA_IMAGE.name, self.on_image,
                                 topics.CAMERA_IMAGE.qos)
        self.create_subscription(topics.CAMERA_INFO.type, topics.CAMERA_INFO.name, self.infos.append,
                                 topics.CAMERA_INFO.qos)
        t = topics.truth_team("yellow")
        self.create_subscription(t.type, t.name, self.truth.append, t.qos)
        self.create_subscription(topics.GAME_STATE.type, topics.GAME_STATE.name, self.game.append,
                                 topics.GAME_STATE.qos)

    def on_image(self, msg):
        self.frames.append(msg)
        k = len(self.frames) - 1
        ns = convert.ns_from_stamp(self.frames[max(0, k - self.stale)].header.stamp)  # stale: an older frame's
        if k in self.silent:  # no answer to this frame
            return
        if k in self.garbage:  # malformed bytes first; the sim must shrug them off
            self.pub.publish(UInt8MultiArray(data=self.garbage[k]))
        cmds = self.command(ns / NS) if self.command else None
        if cmds:
            pkt = radio.RadioPacket("yellow", self.seq, ns,
                                    tuple(radio.WheelCommand(i, vl, vr) for i, (vl, vr) in cmds.items()))
        else:
            pkt = radio.RadioPacket("yellow", self.seq, ns, ack_only=True)
        self.seq += 1
        self.pub.publish(UInt8MultiArray(data=radio.encode(pkt)))

    def sim_time(self):
        """The latest sim time for which a frame, its camera_info and the truth have all arrived."""
        if not (self.frames and self.infos and self.truth):
            return -1.0
        return min(convert.ns_from_stamp(m[-1].header.stamp) for m in (self.frames, self.infos, self.truth)) / NS

    def pose_at(self, t, robot_id=0):
        """Truth pose of our robot at sim time t (the first truth message at or after t)."""
        for m in self.truth:
            if convert.ns_from_stamp(m.header.stamp) >= round(t * NS):
                p = convert.pose2d(m.poses[robot_id])
                return np.array([p.x, p.y, p.phi])
        raise AssertionError(f"no truth at t={t}")


def run_sim(executor, spin, ctx, until, command=None, garbage=None, stale=0, silent=(), **params):
    sim = SimNode(context=ctx, parameter_overrides=sim_params(**params))
    bridge = Bridge(ctx, command, garbage, stale, silent)
    executor.add_node(sim)
    executor.add_node(bridge)
    assert spin(lambda: bridge.sim_time() >= until, timeout=60.0), f"sim stalled at {bridge.sim_time()}"
    return sim, bridge


def test_thirty_frames_per_sim_second_of_the_right_size(executor, spin, ros_context):
    sim, bridge = run_sim(executor, spin, ros_context, until=1.0)
    stamps = [convert.ns_from_stamp(m.header.stamp) for m in bridge.frames]
    in_first_second = [s for s in stamps if s < NS]
    assert len(in_first_second) == 30
    assert np.allclose(np.diff(stamps), NS / 30, atol=1e3)
    img = bridge.frames[-1]
    assert (img.encoding, img.width, img.height, img.step) == ("rgb8", 480, 270, 480 * 3)
    assert len(img.data) == 480 * 270 * 3
    assert img.header.frame_id == "field"
    info_stamps = {convert.ns_from_stamp(m.header.stamp) for m in bridge.infos}
    assert set(stamps) <= info_stamps  # camera_info with every frame, same stamp
    # CameraInfo's P maps the field centre to the renderer's principal point.
    cam = convert.model_from_camera_info(bridge.infos[-1])
    assert np.allclose(cam.project([[0.0, 0.0, 0.0]])[0], [480 / 2, 270 / 2 - 1])
    assert sim.stats["lockstep_timeouts"] == 0


def test_both_wheels_forward_drives_forward(executor, spin, ros_context):
    sim, bridge = run_sim(executor, spin, ros_context, until=2.0, command=lambda t: {0: (0.5, 0.5)})
    a, b = bridge.pose_at(1.0), bridge.pose_at(2.0)
    heading = a[2]
    d = b[:2] - a[:2]
    forward = d @ [math.cos(heading), math.sin(heading)]
    lateral = d @ [-math.sin(heading), math.cos(heading)]
    assert 0.4 < forward < 0.55, forward   # 0.5 m/s for 1 s once up to speed
    assert abs(lateral) < 0.01
    assert abs(convert_wrap(b[2] - a[2])) < math.radians(2)
    # Robot 1 got no command and stands where the kickoff put it.
    assert np.allclose(bridge.pose_at(2.0, 1)[:2], referee.kickoff_pose("yellow", 1)[:2], atol=0.005)


def test_opposite_wheels_turn_in_place(executor, spin, ros_context):
    sim, bridge = run_sim(executor, spin, ros_context, until=2.0, command=lambda t: {0: (-0.3, 0.3)})
    a, b = bridge.pose_at(1.0), bridge.pose_at(1.5)
    assert np.linalg.norm(b[:2] - a[:2]) < 0.01
    # 0.6 m/s wheel difference over a 0.10 m wheel base: 6 rad/s counter-clockwise.
    turned = np.unwrap([bridge.pose_at(t)[2] for t in np.arange(1.0, 1.51, 1 / 30)])
    rate = (turned[-1] - turned[0]) / 0.5
    assert 5.0 < rate < 6.5, rate


def convert_wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def test_goal_is_counted_and_kickoff_restores_positions(executor, spin, ros_context):
    sim, bridge = run_sim(executor, spin, ros_context, until=1.0, command=lambda t: {2: (0.4, 0.4)})
    assert sim.ref.phase == referee.RUNNING
    sim.world.place_ball(1.30, 0.05, vx=1.0)  # rolling into the blue goal (yellow attacks +x)
    assert spin(lambda: int(convert.diagnostic_values(bridge.game[-1])["score_yellow"]) == 1, timeout=60)
    assert convert.diagnostic_values(bridge.game[-1])["phase"] == referee.GOAL
    assert spin(lambda: bridge.game and convert.diagnostic_values(bridge.game[-1])["phase"] == referee.KICKOFF)
    t = bridge.sim_time()
    for i in range(5):
        assert np.allclose(bridge.pose_at(t, i), referee.kickoff_pose("yellow", i), atol=1e-3)
    bx, by, _, _ = sim.world.ball_state()
    assert math.hypot(bx, by) < 1e-3
    assert convert.diagnostic_values(bridge.game[-1])["score_blue"] == "0"


def truth_run(executor, spin, ctx, seed):
    cmd = lambda t: {i: (0.6 * math.sin(t * (i + 1)), 0.6 * math.cos(t * (i + 2))) for i in range(5)}
    sim, bridge = run_sim(executor, spin, ctx, until=3.0, command=cmd, seed=seed, opponent="mix",
                          radio_drop=0.2)
    traj = [(convert.ns_from_stamp(m.header.stamp), [(p.position.x, p.position.y) for p in m.poses])
            for m in bridge.truth]
    executor.remove_node(sim)
    executor.remove_node(bridge)
    sim.destroy_node()
    bridge.destroy_node()
    return traj


def test_two_lockstep_runs_with_one_seed_are_identical(executor, spin, ros_context):
    a = truth_run(executor, spin, ros_context, seed=3)
    b = truth_run(executor, spin, ros_context, seed=3)
    n = min(len(a), len(b))
    assert n >= 90
    assert a[:n] == b[:n]
    c = truth_run(executor, spin, ros_context, seed=4)  # radio drops differ with the seed
    assert a[:n] != c[:n]


def test_malformed_packets_leave_the_sim_running(executor, spin, ros_context):
    good = radio.encode(radio.RadioPacket("yellow", 1, 0, (radio.WheelCommand(0, 0.1, 0.1),)))
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    raw = bytearray(good[:-2])
    raw[16] = 9  # robot id 9 does not exist
    unknown_id = bytes(raw) + radio.crc16_ccitt(bytes(raw)).to_bytes(2, "little")
    raw = bytearray(good[:-2])
    raw[17:19] = (3000).to_bytes(2, "little", signed=True)  # 3 m/s: beyond the wheel limit
    too_fast = bytes(raw) + radio.crc16_ccitt(bytes(raw)).to_bytes(2, "little")
    blue = radio.encode(radio.RadioPacket("blue", 1, 0, (radio.WheelCommand(0, 0.1, 0.1),)))
    garbage = {30: b"", 31: b"\x00" * 3, 32: b"hello world, not a packet", 33: good[:-1], 34: bytes(bad_crc),
               35: unknown_id, 36: too_fast, 37: blue, 38: bytes(range(256))}
    sim, bridge = run_sim(executor, spin, ros_context, until=2.0, garbage=garbage)
    assert sim.stats["radio_rejected"] == 7          # empty, short, text, truncated, crc, wrong team, junk
    assert sim.stats["radio_bad_fields"] == 2        # unknown id, too fast
    assert sim.stats["lockstep_timeouts"] == 0
    assert bridge.sim_time() >= 2.0


def test_real_time_reports_how_old_the_answered_frames_are(executor, spin, ros_context):
    # The bridge answers each frame with the stamp of the frame 10 before it (1 s of sim time at
    # 10 frames/s): whatever the machine's speed, every answer is at least 1 s old, far beyond
    # answer_warn, so every complete 3-s window counts as slow and /game/state says how old.
    sim, bridge = run_sim(executor, spin, ros_context, until=5.0, stale=10, clock="realtime",
                          frame_rate=10.0, real_time_factor=2.0, start_delay=0.2)
    assert sim.stats["answer_windows"] >= 1
    assert sim.stats["answer_windows_slow"] == sim.stats["answer_windows"]
    assert sim.answer_age.median >= 1.0

    def ages_ms():
        return [float(v["answer_age_ms"]) for v in map(convert.diagnostic_values, bridge.game) if "answer_age_ms" in v]
    assert spin(lambda: ages_ms(), timeout=10.0)
    assert ages_ms()[-1] >= 1000.0
    assert "3-s windows slower than answer_warn" in sim._answer_summary()


def test_real_time_timer_calls_before_their_moment_change_nothing(executor, spin, ros_context):
    # rclpy's EventsExecutor can run a re-armed timer's callback again for events queued while it
    # was busy. Such calls (here made directly, 40 in a row) must neither compute nor publish
    # frames ahead of real time: the sim stays within its lead and one frame of the wall clock.
    # At a tenth of real time a frame is due 0.33 s of wall time after the last, so the 40 calls all come
    # before it even on a slow host (at real time, one with heavy CPU steal made none of them early).
    sim, bridge = run_sim(executor, spin, ros_context, until=0.2, clock="realtime", start_delay=0.2,
                          real_time_factor=0.1)
    for _ in range(40):
        sim._on_realtime_timer()
    ahead = (sim.sim_ns - sim._sim_now_ns()) / NS                    # sim s
    assert ahead <= sim.lead.lead * sim.p.real_time_factor + sim.frame_dt_ns / NS  # lead is wall s
    assert sim.stats["timer_early"] >= 30


def test_lockstep_timeout_calls_before_their_moment_change_nothing(executor, spin, ros_context):
    # The same EventsExecutor behaviour for lockstep's answer timeout: a call left over from an
    # earlier frame's wait (here made directly, 40 in a row, 2 s before any wait can time out)
    # must neither count a timeout nor advance a frame without its answer.
    sim, bridge = run_sim(executor, spin, ros_context, until=0.5)
    frame = sim.frame
    for _ in range(40):
        sim._on_lockstep_timeout()
    assert sim.frame == frame
    assert sim.stats["lockstep_timeouts"] == 0
    assert sim.stats["timer_early"] == 40
    until = bridge.sim_time() + 0.5
    assert spin(lambda: bridge.sim_time() >= until, timeout=20.0)
    assert sim.stats["lockstep_timeouts"] == 0


def test_lockstep_timeout_is_settable_while_running_and_only_within_its_range(executor, spin, ros_context):
    # `ros2 param set /sim lockstep_timeout 0.2`: the one run-time parameter. The other parameters stay
    # read-only and an out-of-range value is refused; the sim plays on after both refusals.
    sim, bridge = run_sim(executor, spin, ros_context, until=0.6, lockstep_timeout=10.0)
    client = bridge.create_client(SetParameters, "/sim/set_parameters")   # the service `ros2 param set` calls
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(SetParameters.Request(parameters=[Parameter("lockstep_timeout", value=0.2)
                                                                  .to_parameter_msg()]))
    assert spin(future.done, timeout=60.0)
    assert future.result().results[0].successful
    assert sim.p.lockstep_timeout == 0.2 and sim.get_parameter("lockstep_timeout").value == 0.2
    assert sim._timeout_timer.timer_period_ns == 200_000_000
    assert not sim.set_parameters([Parameter("lockstep_timeout", value=20.0)])[0].successful
    assert not sim.set_parameters([Parameter("seed", value=8)])[0].successful
    assert (sim.p.lockstep_timeout, sim.p.seed) == (0.2, 7)
    assert not sim.describe_parameters(["lockstep_timeout"])[0].read_only
    silent = len(bridge.frames) + 3
    bridge.silent.add(silent)                        # a frame no one answers: it times out, play goes on
    until = bridge.sim_time() + 0.5
    assert spin(lambda: bridge.sim_time() >= until, timeout=60.0)
    assert sim.stats["lockstep_timeouts"] == 1


def test_opening_kickoff_frames_before_the_first_packet_are_start_waits_not_timeouts(executor, spin, ros_context):
    # A graph still connecting misses the first frames; the referee holds every robot still for the
    # opening kickoff_pause (0.5 s = frames 0-14) and drops their commands, so those misses cost no
    # play: start waits. Once the radio has been heard, or once play runs, a missed frame is a
    # lockstep timeout. (A timeout long enough that no ordinary answer on a busy machine takes it.)
    sim, bridge = run_sim(executor, spin, ros_context, until=1.0, lockstep_timeout=0.2,
                          silent={0, 1, 2, 6, 20})
    assert sim.stats["lockstep_start_waits"] == 3    # frames 0-2: nothing heard yet
    assert sim.stats["lockstep_timeouts"] == 2       # frame 6 (heard since frame 3) and frame 20 (in play)
    game = {kv.key: kv.value for kv in bridge.game[-1].values}
    assert (game["lockstep_start_waits"], game["lockstep_timeouts"]) == ("3", "2")


@pytest.mark.parametrize("camera_delay, start_waits", [(0.0, 15), (0.1, 12)])
def test_a_radio_silent_past_the_opening_kickoff_times_out_in_play(executor, spin, ros_context, camera_delay,
                                                                   start_waits):
    # Silent for frames 0-19. With the default 15 ms radio latency every answer to frames 0-14 would act
    # before play starts at 0.5 s; with 0.1 s more of camera delay only frame k <= 11's would
    # (k / 30 + 0.115 s + one 1/240 s physics step <= 0.5 s): the answer to frame 12 would drive the
    # robots in play, so missing it is a timeout.
    sim, bridge = run_sim(executor, spin, ros_context, until=0.8, lockstep_timeout=0.2,
                          silent=set(range(20)), camera_delay=camera_delay)
    assert sim.stats["lockstep_start_waits"] == start_waits
    assert sim.stats["lockstep_timeouts"] == 20 - start_waits


def test_with_two_radios_a_silent_one_makes_start_waits_then_timeouts(executor, spin, ros_context):
    # opponent 'radio': the sim waits for both teams' answers. Ours answers every frame; the other
    # team's radio never sends: its misses in the opening kickoff are start waits, then timeouts.
    sim, bridge = run_sim(executor, spin, ros_context, until=0.6, lockstep_timeout=0.2, opponent="radio")
    assert sim.stats["lockstep_start_waits"] == 15
    assert sim.stats["lockstep_timeouts"] >= 3       # frames 15-17 at least (until 0.6 s)


def test_lockstep_waits_for_the_start_links_before_the_first_frame(executor, spin, ros_context):
    """start_links: no frame until each listed topic has a publisher and enough subscribers (then one
    check more, for the two ends to match each other)."""
    from std_msgs.msg import Empty
    sim = SimNode(context=ros_context, parameter_overrides=sim_params(start_delay=0.01,
                                                                      start_links="/probe_link:2"))
    bridge = Bridge(ros_context)
    executor.add_node(sim)
    executor.add_node(bridge)
    assert spin(lambda: getattr(sim, "_start_checks", 0) >= 5)
    assert not bridge.frames and sim.frame == 0                     # radio and camera matched, the link not
    probe = Node("probe", context=ros_context)
    executor.add_node(probe)
    probe.create_publisher(Empty, "/probe_link", 10)
    probe.create_subscription(Empty, "/probe_link", lambda m: None, 10)
    assert spin(lambda: getattr(sim, "_start_checks", 0) >= 10)
    assert not bridge.frames                                          # one subscriber of the two
    probe.create_subscription(Empty, "/probe_link", lambda m: None, 10)
    assert spin(lambda: bridge.sim_time() >= 0.2)


def test_start_links_are_parsed_and_a_bad_entry_is_named():
    from cmsoccer_sim.sim_node import parse_links
    assert parse_links("/a:1 /b/c:12,/d:0") == [("/a", 1), ("/b/c", 12), ("/d", 0)]
    assert parse_links("") == []
    with pytest.raises(ValueError, match="'/a'"):
        parse_links("/a")
    with pytest.raises(ValueError, match="'b:1'"):
        parse_links("b:1")
