"""The simulator node: pybullet field, overhead camera, radio receiver, referee, scripted opponents.

Clocks:
- realtime: sim time follows the wall clock (times real_time_factor). Each
  frame's physics and rendering start `lead` before its exposure moment and
  the finished frame is published at that moment (cmsoccer_sim/realtime.py);
  /clock, truth and /game/state leave when the physics is done. A radio
  command takes effect at its arrival (the callback) + radio_latency
  (+ camera_delay), mapped to sim time; one that arrives after that step was
  computed takes effect at the next step computed and is counted
  (`radio_late`), as is a frame published more than 2 ms after its exposure
  (`camera_late`) or more than a frame period after it (`realtime_overruns`),
  and each call of the frame timer before its moment, ignored (`timer_early`:
  rclpy's EventsExecutor runs a re-armed timer's queued events when it is busy;
  lockstep's timeout timer has the same guard and count);
- lockstep: after camera frame k the sim advances only when the radio packet
  answering frame k (its stamp) has arrived, or after lockstep_timeout of wall
  time, which is counted and reported in /game/state (a frame of the opening
  kickoff pause whose answer would act before play starts, when the robots
  are held still, missed before the radio's first packet is a start wait,
  counted apart: the graph is still connecting). While it waits it
  computes what the answer cannot change: the physics steps before frame k's
  time + radio_latency + camera_delay (4 of 8 with the ideal preset; with a
  delay of a frame period or more, the whole next frame and its image), the
  same run step for step. In lockstep the image leaves first, then
  camera_info, /clock, truth and /game/state.

Faults (`preset` ideal | realistic, or each parameter on its own; seeded by
`seed`, so lockstep runs stay reproducible): the pure parts are
cmsoccer_sim/faults.py.
- camera_noise_xy / camera_noise_phi: each frame is rendered with every robot
  (and the ball) displaced by Gaussian noise, on visual-only copies of the
  bodies: physics never moves.
- ball_missing: the fraction of frames rendered without the ball.
- camera_drop: the fraction of frames not published (no image, no
  camera_info; /clock, truth and /game/state still are). Lockstep does not
  wait for an answer to a frame nobody saw: it goes straight on to the next.
- radio_drop: the fraction of radio packets lost (ACK_ONLY packets, which are
  no transmission, are never lost).
- camera_delay: on the real system a frame exposed at t reaches vision at
  t + camera_delay; the command made from it reaches the wheels at
  t + camera_delay + processing + radio latency. Here every frame is
  published at its exposure time (stamp = exposure time = /clock) and the
  delay is added where a radio packet's wheel speeds take effect: at
  arrival + radio_latency + camera_delay. The loop delay from exposure to the
  wheels is then the real one in both clocks (realtime: processing takes the
  wall time it takes; lockstep: it takes no sim time, the sim waits). The
  other way, publishing each image camera_delay late (rendering a state that
  old), would stop lockstep mid-frame and make every stamp older than /clock;
  the only thing it adds is that age, seen by nodes that compare a frame's
  stamp with the clock.
"""
from __future__ import annotations

import collections
import math
import time

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import UInt8MultiArray

from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_msgs_py.field import ROBOTS_PER_TEAM, TEAMS, other_team
from cmsoccer_msgs_py.logonce import OncePerKind
from cmsoccer_msgs_py.params import Param, declare_all
from cmsoccer_msgs_py.runner import run
from cmsoccer_msgs_py.types import BallState, Pose2D
from cmsoccer_sim import faults, opponents, realtime, referee
from cmsoccer_sim.world import World, WorldParams

NS = convert.NS
EARLY_SLACK = 0.0005  # s: a real-time timer call this much before its due moment is ignored (re-armed)
ANSWER_WINDOW = 3.0  # sim s of camera frames whose answers' median age the sim reports (real time)

PARAMS = [
    Param("seed", 0, "random seed (radio drops, camera faults; same seed and inputs give the same lockstep run)",
          0, 2**31 - 1),
    Param("clock", "realtime", "realtime: sim time follows the wall clock; lockstep: wait for the radio",
          choices=("realtime", "lockstep")),
    Param("real_time_factor", 1.0, "sim seconds per wall second in realtime mode", 0.1, 10.0),
    Param("answer_warn", 0.033, "real time: warn when the median age of the camera frames the radio answers, over "
          f"{ANSWER_WINDOW:g} s, exceeds this many s (the graph is short of CPU and queues)", 0.001, 10.0),
    Param("lockstep_timeout", 0.5, "wall seconds lockstep waits for the packet answering a frame (may be set "
          "while running: it applies from the next frame's wait)", 0.01, 10.0, read_only=False),
    Param("duration", 0.0, "sim seconds to run, then exit (0 = until stopped)", 0.0, 1e6),
    Param("frame_rate", 30.0, "camera frames per sim second", 1.0, 120.0),
    Param("camera_width", 480, "image width in pixels (480x270 rgb8 = 389 KB fits Fast DDS)", 32, 1920),
    Param("camera_height", 270, "image height in pixels", 18, 1080),
    Param("camera_fov_y_deg", 26.0, "vertical field of view, degrees", 5.0, 120.0),
    Param("camera_z", 4.0, "camera height above the floor, m", 1.0, 20.0),
    Param("team", "yellow", "our team: its robots carry id/heading markers, /radio/tx drives it",
          choices=TEAMS),
    Param("opponent", "mix", "scripted opponent policy, or radio (/radio/opponent/tx drives them)",
          choices=opponents.POLICIES),
    Param("opponent_speed", 0.6, "top wheel speed of scripted opponents, m/s", 0.0, 2.0),
    Param("radio_latency", 0.015, "s from packet arrival to wheels", 0.0, 0.5),
    Param("radio_drop", 0.0, "fraction of radio packets lost (0 = the preset's)", 0.0, 1.0),
    Param("preset", "ideal", "fault preset: ideal (none), or realistic (ER-Force's: noise 1.5 mm and 0.01 rad, "
          "ball missing 5 %, radio_drop 3 %, camera_delay 35 ms); it sets each fault parameter left at 0",
          choices=tuple(faults.PRESETS)),
    Param("camera_noise_xy", 0.0, "std of the Gaussian displacement of each rendered robot and ball per axis, "
          "m (0 = the preset's)", 0.0, 0.05),
    Param("camera_noise_phi", 0.0, "std of the Gaussian heading displacement of each rendered robot, rad "
          "(0 = the preset's)", 0.0, 0.5),
    Param("ball_missing", 0.0, "fraction of frames rendered without the ball (0 = the preset's)", 0.0, 1.0),
    Param("camera_drop", 0.0, "fraction of camera frames not published; lockstep does not wait for them "
          "(0 = the preset's)", 0.0, 0.9),
    Param("camera_delay", 0.0, "s from a frame's exposure to its arrival at vision, added to the delay of every "
          "radio command (0 = the preset's)", 0.0, 0.5),
    Param("wheel_base", 0.10, "distance between the wheels, m", 0.02, 0.3),
    Param("max_wheel_speed", 1.0, "wheel speed limit, m/s; faster commands are rejected", 0.1, 5.0),
    Param("max_wheel_accel", 3.0, "wheel acceleration limit, m/s^2", 0.1, 50.0),
    Param("motor_tau", 0.03, "motor lag time constant, s", 0.001, 1.0),
    Param("traction_mu", 0.8, "wheel friction; traction force limit mu m g", 0.05, 2.0),
    Param("ball_rolling_decel", 0.4, "ball rolling deceleration, m/s^2", 0.0, 5.0),
    Param("goal_pause", 1.0, "s between a goal and the kickoff", 0.0, 10.0),
    Param("stuck_time", 10.0, "s a still ball waits before it is moved to a free point", 0.5, 600.0),
    Param("publish_truth", True, "publish /sim/truth/* (evaluation only)"),
    Param("start_delay", 0.2, "wall s between the graph being matched (radio publisher, camera subscribers; at most 10 s "
          "of waiting) and the first frame", 0.0, 60.0),
    Param("start_links", "", "more of the graph to wait for before the first frame: 'topic:n ...', each topic with a "
          "publisher and at least n subscribers (./launch.sh lists the graph's links, so that in lockstep no node "
          "misses a first message and the same seed plays the same match; '' = only radio and camera)"),
]

def parse_links(text: str) -> list[tuple[str, int]]:
    """start_links 'topic:n topic:n ...' (commas also separate) as [(topic, n)]; ValueError naming a
    bad entry."""
    out = []
    for item in text.replace(",", " ").split():
        topic, sep, n = item.rpartition(":")
        if not sep or not topic.startswith("/") or not n.isdigit():
            raise ValueError(f"start_links: {item!r} is not topic:subscribers (e.g. /ball/state:1)")
        out.append((topic, int(n)))
    return out


DESCRIPTION = "pybullet field, 10 differential-drive robots, ball, 30 Hz overhead camera, radio receiver, referee"


class SimNode(Node):
    def __init__(self, **kwargs):
        # The sim is the clock: it never runs on sim time itself.
        overrides = list(kwargs.pop("parameter_overrides", [])) + [Parameter("use_sim_time", value=False)]
        super().__init__("sim", parameter_overrides=overrides, **kwargs)
        self._apply_preset()
        self.p = declare_all(self, PARAMS)
        p = self.p
        self.start_links = parse_links(p.start_links)
        self.rng = np.random.default_rng(p.seed)  # radio drops
        self.camera_rng = np.random.default_rng([p.seed, 1])  # camera faults: a stream of their own
        self.camera_faults = faults.CameraFaults(noise_xy=p.camera_noise_xy, noise_phi=p.camera_noise_phi,
                                                 ball_missing=p.ball_missing, drop=p.camera_drop)
        self.command_delay_ns = round((p.radio_latency + p.camera_delay) * NS)
        self.team, self.opp = p.team, other_team(p.team)
        patterned = (p.team,) if p.opponent != "radio" else TEAMS
        self.world = World(WorldParams(
            camera_width=p.camera_width, camera_height=p.camera_height, camera_fov_y_deg=p.camera_fov_y_deg,
            camera_z=p.camera_z, wheel_base=p.wheel_base, max_wheel_speed=p.max_wheel_speed,
            max_wheel_accel=p.max_wheel_accel, motor_tau=p.motor_tau, traction_mu=p.traction_mu,
            ball_rolling_decel=p.ball_rolling_decel, patterned_teams=patterned))
        self.steps_per_frame = max(1, round(1.0 / (p.frame_rate * self.world.params.physics_dt)))
        self.physics_hz = round(1.0 / self.world.params.physics_dt)
        self.frame_dt_ns = self.steps_per_frame * NS // self.physics_hz
        self.ref = referee.Referee(referee.RefereeParams(goal_pause=p.goal_pause, stuck_time=p.stuck_time))
        self.frame = 0
        self.sim_ns = 0
        self.pending = collections.deque()  # (apply_ns, team, commands)
        self.stats = collections.Counter()
        self.log_once = OncePerKind(self.get_logger())  # bad radio input: each kind logged once
        self.awaiting: dict[str, int] = {}  # team -> stamp_ns of the frame waiting for an answer
        self._step = 0              # physics steps done of the frame in progress
        self._state_ns = 0          # stamp of the last frame whose /clock is out
        self._precomputed = None    # lockstep: the next frame, computed while waiting for an answer
        self._timeout_due = 0.0     # lockstep: CLOCK_MONOTONIC second the wait for an answer times out
        self._heard: set[str] = set()  # teams whose radio has sent a valid packet
        self._answer_moot = False   # lockstep: the awaited frame's answer would act before play starts
        self.done = Future()
        self._started = False
        self._kickoff()

        self.pub_clock = self._pub(topics.CLOCK)
        self.pub_image = self._pub(topics.CAMERA_IMAGE)
        self.pub_info = self._pub(topics.CAMERA_INFO)
        self.pub_game = self._pub(topics.GAME_STATE)
        self.pub_truth = {t: self._pub(topics.truth_team(t)) for t in TEAMS}
        self.pub_ball = self._pub(topics.TRUTH_BALL)
        self.create_subscription(UInt8MultiArray, topics.RADIO_TX.name,
                                 lambda m: self._on_radio(m, self.team), topics.RADIO_TX.qos)
        self.radio_teams = [self.team]
        if p.opponent == "radio":
            self.create_subscription(UInt8MultiArray, topics.RADIO_TX_OPPONENT.name,
                                     lambda m: self._on_radio(m, self.opp), topics.RADIO_TX_OPPONENT.qos)
            self.radio_teams.append(self.opp)

        self.wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.add_post_set_parameters_callback(self._on_parameters_set)
        if p.clock == "lockstep":
            self._timeout_timer = self.create_timer(p.lockstep_timeout, self._on_lockstep_timeout, clock=self.wall)
            self._timeout_timer.cancel()
            self._start_timer = self.create_timer(p.start_delay or 0.01, self._lockstep_start, clock=self.wall)
        else:
            self._wall_start = None  # CLOCK_MONOTONIC second of sim time 0, once the graph is matched
            self.lead = realtime.LeadTime(self.frame_dt_ns / NS / p.real_time_factor)
            self.answer_age = realtime.AnswerAge(window=round(ANSWER_WINDOW * p.frame_rate))
            self._ready = None  # (stamp ns, (image, camera_info) or None if dropped): computed, not yet released
            self._due = 0.0     # CLOCK_MONOTONIC second the real-time timer was last armed for
            self._rt_timer = self.create_timer(1.0, self._on_realtime_timer, clock=self.wall)
            self._rt_timer.cancel()
            self._start_timer = self.create_timer(0.05, self._realtime_start, clock=self.wall)
        self.get_logger().info(
            f"{p.clock} clock, {p.camera_width}x{p.camera_height} camera at {p.frame_rate:g} Hz, "
            f"our team {self.team}, opponent '{p.opponent}', seed {p.seed}")
        active = {k: getattr(p, k) for k in faults.IDEAL if getattr(p, k) != faults.IDEAL[k]}
        if active:
            self.get_logger().info(f"faults (preset {p.preset}): "
                                   + ", ".join(f"{k} {v:g}" for k, v in active.items()))

    def _apply_preset(self) -> None:
        """Give each fault parameter left at its ideal default the preset's value, before declaring them.

        Done on the overrides, so that the declared (read-only) parameters show
        the values in effect. A bad preset name is left for declare_all to refuse.
        """
        over = self._parameter_overrides
        preset = over["preset"].value if "preset" in over else "ideal"
        if preset not in faults.PRESETS:
            return
        given = {k: over[k].value for k in faults.IDEAL if k in over}
        for k, v in faults.apply_preset(preset, given).items():
            if k not in given or v != given[k]:
                over[k] = Parameter(k, value=float(v))

    def _pub(self, topic):
        return self.create_publisher(topic.type, topic.name, topic.qos)

    # --- the game -------------------------------------------------------------------------------
    def _kickoff(self) -> None:
        for team in TEAMS:
            for i in range(ROBOTS_PER_TEAM):
                if team == self.opp and self.p.opponent == "none":
                    self.world.place_robot(team, i, (2.5 + 0.2 * i) * (1 if team == "blue" else -1), 1.5, 0.0)
                else:
                    self.world.place_robot(team, i, *referee.kickoff_pose(team, i))
        self.world.place_ball(0.0, 0.0)

    def _referee(self, t: float) -> None:
        bx, by, _, _ = self.world.ball_state()
        for action in self.ref.update(t, bx, by):
            if action == "goal":
                self.get_logger().info(f"GOAL for {self.ref.last_scorer} at t={t:.1f} s: "
                                       f"yellow {self.ref.score['yellow']} - blue {self.ref.score['blue']}")
            elif action == "kickoff":
                self._kickoff()
            elif action == "unstick":
                robots = [self.world.robot_pose(*k)[:2] for k in self.world.robots]
                fx, fy = referee.free_point((bx, by), robots)
                self.world.place_ball(fx, fy)
                self.stats["unsticks"] += 1
                self.get_logger().info(f"ball within {self.ref.params.stuck_radius:g} m of one spot for "
                                       f"{self.ref.params.stuck_time:g} s: moved to ({fx:.2f}, {fy:.2f})")

    def _opponent_commands(self) -> None:
        if self.p.opponent in ("none", "radio"):
            return
        frozen = self.ref.phase != referee.RUNNING
        poses = {i: self.world.robot_pose(self.opp, i) for i in range(ROBOTS_PER_TEAM)}
        bx, by, _, _ = self.world.ball_state()
        home = {i: referee.kickoff_pose(self.opp, i) for i in range(ROBOTS_PER_TEAM)}
        cmds = opponents.policy_commands(self.p.opponent, self.opp, poses, (bx, by), self.p.opponent_speed,
                                         self.p.wheel_base, home)
        for i, (vl, vr) in cmds.items():
            self.world.set_wheels(self.opp, i, 0.0 if frozen else vl, 0.0 if frozen else vr)

    # --- radio ----------------------------------------------------------------------------------
    def _on_radio(self, msg: UInt8MultiArray, team: str) -> None:
        pkt, why = radio.decode(msg.data)
        if pkt is None or pkt.team != team:
            kind = why.kind if why else "wrong_team"
            why = why or f"packet for team {pkt.team} on {team}'s radio"
            self.stats["radio_rejected"] += 1
            self.log_once(f"radio_{kind}", f"radio packet rejected: {why}")
            return
        self._heard.add(team)
        if pkt.ack_only:
            self.stats["radio_acks"] += 1
        elif self.rng.random() < self.p.radio_drop:
            self.stats["radio_dropped"] += 1
        else:
            self.stats["radio_packets"] += 1
            self.pending.append((self._apply_ns(), team, pkt.commands))
        if self.p.clock == "realtime" and self._wall_start is not None:
            self._answer_age(pkt.stamp_ns)
        if self.awaiting.get(team) == pkt.stamp_ns:
            del self.awaiting[team]
            if not self.awaiting and self.p.clock == "lockstep":
                self._timeout_timer.cancel()
                self._lockstep_next()

    def _answer_age(self, stamp_ns: int) -> None:
        """Real time: how old the answered frame is; a warning when the graph falls behind."""
        median = self.answer_age.add((self._sim_now_ns() - stamp_ns) / NS)
        if median is None:
            return
        self.stats["answer_windows"] += 1
        if median > self.p.answer_warn:
            self.stats["answer_windows_slow"] += 1
            self.get_logger().warning(
                f"real time: the radio answers camera frames {median * 1e3:.0f} ms after their exposure "
                f"(median over {ANSWER_WINDOW:g} s; answer_warn {self.p.answer_warn:g} s): the graph "
                "needs more CPU than this machine has, so every stage queues and play suffers; "
                "./launch.sh --clock lockstep runs the same graph as fast as the machine allows",
                throttle_duration_sec=10.0)

    def _sim_now_ns(self) -> int:
        """Real time: the sim time of this moment."""
        return realtime.sim_ns_at(self._wall_start, time.monotonic(), self.p.real_time_factor)

    def _apply_ns(self) -> int:
        """Sim time at which a radio command arriving now drives the wheels.

        Lockstep: the time of the last frame out + the delay (processing took no sim time).
        Real time: now (the callback: rclpy's EventsExecutor, which the nodes
        run on, has no message info with DDS's received timestamp), mapped to
        sim time, + the delay.
        """
        if self.p.clock != "realtime" or self._wall_start is None:
            return self._state_ns + self.command_delay_ns  # (lockstep may have computed steps beyond it)
        ns = self._sim_now_ns() + self.command_delay_ns
        if ns < self.sim_ns:  # physics up to sim_ns is computed already: it acts from the next step
            self.stats["radio_late"] += 1
        return ns

    def _apply_due(self) -> None:
        while self.pending and self.pending[0][0] <= self.sim_ns:
            _, team, commands = self.pending.popleft()
            for c in commands:
                if not 0 <= c.robot_id < ROBOTS_PER_TEAM:
                    self.stats["radio_bad_fields"] += 1
                    self.log_once("radio_unknown_id", f"radio: unknown robot id {c.robot_id} ignored")
                elif max(abs(c.v_left), abs(c.v_right)) > self.p.max_wheel_speed + 1e-9:
                    self.stats["radio_bad_fields"] += 1
                    self.log_once("radio_too_fast",
                                  f"radio: robot {c.robot_id} wheel speeds ({c.v_left:.3f}, {c.v_right:.3f}) "
                                  f"beyond +-{self.p.max_wheel_speed} m/s ignored")
                elif self.ref.phase == referee.RUNNING:
                    self.world.set_wheels(team, c.robot_id, c.v_left, c.v_right)

    # --- stepping -------------------------------------------------------------------------------
    def _physics(self, until_ns: int | None = None) -> bool:
        """Physics of the frame in progress: its start (opponent commands, robots frozen outside
        play) before the first step, then the steps that begin before until_ns (all if None), the
        referee after the last. True when the frame is complete; else it resumes where it stopped."""
        if self._step == 0:
            self._opponent_commands()
            if self.ref.phase != referee.RUNNING:
                for team, i in self.world.robots:
                    self.world.set_wheels(team, i, 0.0, 0.0)
        first = self.frame * self.steps_per_frame
        while self._step < self.steps_per_frame:
            if until_ns is not None and self.sim_ns >= until_ns:
                return False
            self._apply_due()
            self.world.step()
            self._step += 1
            self.sim_ns = (first + self._step) * NS // self.physics_hz  # exact, no drift
        self._step = 0
        self.frame += 1
        self._referee(self.sim_ns / NS)
        return True

    def _duration_reached(self) -> bool:
        if self.p.duration > 0 and self.sim_ns >= self.p.duration * NS:
            self.get_logger().info(
                f"duration {self.p.duration:g} s reached: final score yellow {self.ref.score['yellow']} - "
                f"blue {self.ref.score['blue']}; lockstep timeouts {self.stats['lockstep_timeouts']}"
                + (f" (and {w} start waits)" if (w := self.stats["lockstep_start_waits"]) else "")
                + self._answer_summary())
            self.done.set_result(True)
            return True
        return False

    def _answer_summary(self) -> str:
        if not self.stats["answer_windows"]:  # lockstep, or real time shorter than a window
            return ""
        return (f"; radio answers {self.answer_age.median * 1e3:.1f} ms after exposure (median of the last "
                f"{ANSWER_WINDOW:g} s), {self.stats['answer_windows_slow']} of {self.stats['answer_windows']} "
                f"{ANSWER_WINDOW:g}-s windows slower "
                f"than answer_warn {self.p.answer_warn:g} s")

    def _compose(self):
        """The frame of the present sim time, not yet published: (stamp ns, truth, camera), truth = the
        faults drawn and the truth messages, camera = the (image, camera_info) messages, or None if the
        camera drops the frame."""
        ns = self.sim_ns
        f = faults.draw_frame(self.camera_rng, len(self.world.robots), self.camera_faults)
        truth = [f]
        if self.p.publish_truth:
            for team in TEAMS:
                poses = [Pose2D(*self.world.robot_pose(team, i)) for i in range(ROBOTS_PER_TEAM)]
                truth.append((self.pub_truth[team], convert.pose_array(ns, poses)))
            truth.append((self.pub_ball, convert.odometry_from_ball(ns, BallState(*self.world.ball_state()))))
        if f.dropped:
            return ns, truth, None
        robots, ball = self.world.scene()
        robots = faults.displace(robots, f.robot_offsets)
        ball = faults.displace(ball, f.ball_offset)[0]
        image = convert.image_from_rgb(ns, self.world.render(robots, ball, show_ball=not f.ball_hidden))
        return ns, truth, (image, convert.camera_info_from_model(ns, self.world.camera))

    def _publish_state(self, ns: int, truth) -> None:
        """/clock, truth and /game/state of frame ns (and its camera faults counted)."""
        f = truth[0]
        self.stats["camera_dropped" if f.dropped else "camera_frames"] += 1
        self.stats["ball_hidden"] += f.ball_hidden and not f.dropped
        self.pub_clock.publish(ClockMsg(clock=convert.stamp_from_ns(ns)))
        for pub, msg in truth[1:]:
            pub.publish(msg)
        self.pub_game.publish(self.game_state())
        self._state_ns = ns

    def _publish_camera(self, camera) -> None:
        # The image first: it is what the vision waits for (it keeps the camera model
        # of the previous camera_info, and holds a first image until its info arrives).
        image, info = camera
        self.pub_image.publish(image)
        self.pub_info.publish(info)

    # --- lockstep -------------------------------------------------------------------------------
    def _lockstep_publish(self, frame) -> bool:
        """Frame (from _compose) out: the image first (it is on the path to the answer that lockstep
        waits for), then camera_info, /clock, truth and /game/state. True if it had a camera frame."""
        ns, truth, camera = frame
        if camera is not None:
            self.pub_image.publish(camera[0])
        self._publish_state(ns, truth)
        if camera is not None:
            self.pub_info.publish(camera[1])
        return camera is not None

    def _lockstep_next(self) -> None:
        """Advance to the next published frame and wait for its answer (a dropped frame has none)."""
        while not self.done.done():
            frame, self._precomputed = self._precomputed, None
            if frame is None:
                self._physics()
                frame = self._compose()
            published = self._lockstep_publish(frame)
            if self._duration_reached():
                return
            if published:
                self._await_answer()
                self._precompute()
                return

    def _precompute(self) -> None:
        """While the graph works on the frame just published: the physics steps that its answer
        cannot change (they begin before the frame's time + radio_latency + camera_delay, when the
        answer's commands take effect at the earliest), and, when that is all of the next frame (a
        delay of a frame period or more), its rendering too. The same run, step for step, as
        computing it all after the answer."""
        if self._physics(until_ns=self._state_ns + self.command_delay_ns):
            self._precomputed = self._compose()

    def _await_answer(self) -> None:
        self._answer_moot = self._acts_before_play()  # before _precompute runs the referee on
        self.awaiting = {t: self.sim_ns for t in self.radio_teams}
        self._timeout_due = time.monotonic() + self.p.lockstep_timeout
        self._timeout_timer.reset()

    def game_state(self):
        values = {"phase": self.ref.phase, "score_yellow": self.ref.score["yellow"],
                  "score_blue": self.ref.score["blue"], "sim_time": f"{self.sim_ns / NS:.4f}",
                  "frame": self.frame, "clock": self.p.clock,
                  "lockstep_timeouts": self.stats["lockstep_timeouts"],
                  "lockstep_start_waits": self.stats["lockstep_start_waits"]}
        for k in ("radio_packets", "radio_acks", "radio_dropped", "radio_rejected", "radio_bad_fields",
                  "unsticks", "realtime_overruns", "camera_late", "radio_late", "camera_frames", "camera_dropped",
                  "ball_hidden", "timer_early"):
            values[k] = self.stats[k]
        if self.p.clock == "realtime" and self._wall_start is not None:  # maps stamps to CLOCK_MONOTONIC
            values["monotonic_at_sim_zero"] = f"{self._wall_start:.6f}"
            values["real_time_factor"] = self.p.real_time_factor
            values["lead_ms"] = f"{self.lead.lead * 1e3:.2f}"
            if self.answer_age.median is not None:
                values["answer_age_ms"] = f"{self.answer_age.median * 1e3:.2f}"
                values["answer_windows_slow"] = self.stats["answer_windows_slow"]
        return convert.diagnostic_status("cmsoccer/game", self.ref.phase, values, hardware_id="sim")

    def _graph_matched(self) -> bool:
        return (self.count_publishers(topics.RADIO_TX.name) > 0 and self.pub_image.get_subscription_count() > 0
                and self.pub_info.get_subscription_count() > 0
                and all(self.count_publishers(t) > 0 and self.count_subscribers(t) >= n for t, n in self.start_links))

    def _lockstep_start(self) -> None:
        # Wait (up to 10 s) until a radio publisher and the camera's subscribers (and start_links)
        # are matched: frames sent before discovery would only time out. With start_links, one
        # check more: this node seeing both ends of a link does not yet mean they have matched
        # each other (at the start of one lockstep run the team missed the ball filter's first answer).
        self._start_checks = getattr(self, "_start_checks", 0) + 1
        matched = self._graph_matched()
        if matched and self.start_links and not getattr(self, "_matched_once", False):
            self._matched_once = True
            return
        if not matched and self._start_checks * max(self.p.start_delay, 0.01) < 10.0:
            return
        if not matched:
            self.get_logger().warning("lockstep: starting without a radio publisher or camera subscriber")
        self._start_timer.cancel()
        if self._lockstep_publish(self._compose()):  # frame 0 at t = 0
            self._await_answer()
            self._precompute()
        else:
            self._lockstep_next()

    def _on_parameters_set(self, parameters: list[Parameter]) -> None:
        """The one parameter settable while running (`ros2 param set /sim lockstep_timeout 0.05`);
        rclpy has already checked its range and refused the read-only ones."""
        for param in parameters:
            if param.name == "lockstep_timeout":
                self.p.lockstep_timeout = param.value
                if self.p.clock == "lockstep":
                    self._timeout_timer.timer_period_ns = round(param.value * NS)
                self.get_logger().info(f"lockstep_timeout now {param.value:g} s, from the next frame's wait")

    def _on_lockstep_timeout(self) -> None:
        if self._called_early(self._timeout_due):  # this frame's wait has not timed out: no count, no advance
            return
        self._timeout_timer.cancel()
        if self.awaiting and self._opening_wait():
            self.stats["lockstep_start_waits"] += 1
            self.get_logger().info(
                f"lockstep: frame {self.frame} of the opening kickoff unanswered by {sorted(self.awaiting)}, "
                "whose radio has sent nothing yet (the graph is still connecting; every robot stands "
                f"still until play starts at {self.ref.params.kickoff_pause:g} s): not a timeout in play",
                throttle_duration_sec=5.0)
            self.awaiting = {}
        elif self.awaiting:
            self.stats["lockstep_timeouts"] += 1
            self.get_logger().warning(
                f"lockstep: no radio answer for frame {self.frame} from {sorted(self.awaiting)} within "
                f"{self.p.lockstep_timeout:g} s (timeouts so far {self.stats['lockstep_timeouts']})",
                throttle_duration_sec=5.0)
            self.awaiting = {}
        self._lockstep_next()

    def _acts_before_play(self) -> bool:
        """The frame just published is in the opening kickoff pause and its answer's commands would
        take effect (its time + radio_latency + camera_delay, then the next physics step) before
        play starts: the sim drops commands while the referee holds the robots still, so that
        answer cannot change the match. A command delay of several frames can reach past the
        pause: then False. Play starts at the first frame at or after kickoff_pause; comparing
        with kickoff_pause itself, and a step early, errs towards counting a timeout."""
        if self.ref.phase != referee.KICKOFF or self.ref.phase_since != 0.0:
            return False
        acts_ns = self._state_ns + self.command_delay_ns + NS // self.physics_hz
        return acts_ns <= round(self.ref.params.kickoff_pause * NS)

    def _opening_wait(self) -> bool:
        """A missed frame whose answer could not have acted (`_acts_before_play`), from teams none
        of which has sent a packet yet: the other nodes are still discovering each other (each hop
        of the camera-to-radio path on its own). Counted as a start wait, not a lockstep timeout.
        Any other miss is a timeout."""
        return self._answer_moot and not self._heard & set(self.awaiting)

    # --- real time ----------------------------------------------------------------------------
    def _realtime_start(self) -> None:
        """Sim time 0 is start_delay after a radio publisher and the camera's subscribers are matched
        (at most 10 s of waiting): a clock started while the other nodes are still starting up (11
        Python processes importing on 2 cores) began the match seconds behind real time."""
        self._start_checks = getattr(self, "_start_checks", 0) + 1
        matched = self._graph_matched()
        if not matched and self._start_checks * 0.05 < 10.0:
            return
        if not matched:
            self.get_logger().warning("realtime: starting without a radio publisher or camera subscriber")
        self._start_timer.cancel()
        self._wall_start = time.monotonic() + self.p.start_delay
        self._at(self._wall_start - self.lead.lead)

    def _at(self, wall: float) -> None:
        """Run _on_realtime_timer once at CLOCK_MONOTONIC second `wall` (at once if it has passed)."""
        self._due = wall
        self._rt_timer.timer_period_ns = max(1000, round((wall - time.monotonic()) * NS))
        self._rt_timer.reset()

    def _called_early(self, due: float) -> bool:
        """A timer callback before its CLOCK_MONOTONIC moment `due` (counted in `timer_early`): a
        call left over from before the timer was re-armed. rclpy's EventsExecutor queues a timer's
        events while the node is busy and then runs them all, one after another."""
        if time.monotonic() < due - EARLY_SLACK:
            self.stats["timer_early"] += 1
            return True
        return False

    def _exposure(self, ns: int) -> float:
        return realtime.exposure_wall(self._wall_start, ns, self.p.real_time_factor)

    def _on_realtime_timer(self) -> None:
        """Compute the next frame `lead` before its exposure; publish it at the exposure moment."""
        if self.done.done():
            self._rt_timer.cancel()
            return
        if self._called_early(self._due):
            # When the graph was short of CPU the callback ran several times in a row and,
            # without this check, published frames up to 0.55 s before their exposure.
            self._at(self._due)
            return
        if self._ready is None:
            t0 = time.monotonic()
            if self._started:
                self._physics()
            self._started = True  # frame 0 at t = 0 has no physics before it
            ns, truth, camera = self._compose()
            self._publish_state(ns, truth)
            self._ready = (ns, camera)
            self.lead.add(time.monotonic() - t0)
            due = self._exposure(self.sim_ns)
            if time.monotonic() < due:
                self._at(due)
                return
        ns, camera = self._ready
        self._ready = None
        if camera is not None:
            self._publish_camera(camera)
            late = time.monotonic() - self._exposure(ns)
            self.stats["camera_late"] += late > 0.002
            self.stats["realtime_overruns"] += late > self.frame_dt_ns / NS / self.p.real_time_factor
        if self._duration_reached():
            self._rt_timer.cancel()
            return
        self._at(self._exposure(ns + self.frame_dt_ns) - self.lead.lead)

    def destroy_node(self):
        self.world.close()
        return super().destroy_node()


def main(args=None):
    return run(SimNode, "sim", DESCRIPTION, PARAMS, args)


if __name__ == "__main__":
    raise SystemExit(main())
