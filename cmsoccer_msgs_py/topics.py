"""The topic contract: every topic's name, type and QoS, in one table.

Nodes create their publishers and subscriptions from `TOPICS` (or the helpers
below) and never spell a topic name or a QoS themselves. The README's topic
table is this table.
"""
from __future__ import annotations

from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseArray, TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile,
                       ReliabilityPolicy)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import UInt8MultiArray

from cmsoccer_msgs_py.field import ROBOTS_PER_TEAM, TEAMS

# Reliable, keep the last few: state that every subscriber must see in order.
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
# Camera frames: reliable but shallow. Lockstep must not lose a frame (a lost
# frame would cost a lockstep timeout), and a late frame is useless, so depth 2.
IMAGE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
# /clock as rclpy's TimeSource expects it (it subscribes best effort, depth 1);
# a reliable publisher serves both reliable and best-effort subscribers.
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
# The radio: every packet matters (lockstep waits for it).
RADIO_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)


@dataclass(frozen=True)
class Topic:
    name: str
    type: type
    qos: QoSProfile
    publisher: str
    notes: str


CLOCK = Topic("/clock", Clock, CLOCK_QOS, "sim", "every node runs with use_sim_time")
CAMERA_IMAGE = Topic("/camera/image_raw", Image, IMAGE_QOS, "sim",
                     "rgb8, 30 Hz of sim time; stamp = exposure time")
CAMERA_INFO = Topic("/camera/camera_info", CameraInfo, IMAGE_QOS, "sim",
                    "with each frame, same stamp; P = K [R|t] maps field points to pixels")
TRUTH_BALL = Topic("/sim/truth/ball", Odometry, STATE_QOS, "sim",
                   "ground-truth ball pose and velocity; evaluation only")
GAME_STATE = Topic("/game/state", DiagnosticStatus, STATE_QOS, "sim",
                   "score, phase (kickoff, running, goal), sim time, lockstep timeouts")
RADIO_TX = Topic("/radio/tx", UInt8MultiArray, RADIO_QOS, "radio bridge",
                 "one packet (cmsoccer_msgs_py.radio); the sim decodes it")
RADIO_TX_OPPONENT = Topic("/radio/opponent/tx", UInt8MultiArray, RADIO_QOS, "a second stack",
                          "drives the opponents when the sim's opponent is `radio`")
VISION_BALL = Topic("/vision/ball", PointStamped, STATE_QOS, "vision", "only when seen")
BALL_STATE = Topic("/ball/state", Odometry, STATE_QOS, "ball filter",
                   "twist = velocity in the field frame, covariances filled")
BALL_PREDICTION = Topic("/ball/prediction", Path, STATE_QOS, "ball filter",
                        "future positions, each with its future stamp; empty: no estimate for this frame")
TEAM_DECISION = Topic("/team/decision", DiagnosticArray, STATE_QOS, "team",
                      "every candidate with Pr_pass, Pr_shoot, T_hat, value; the one selected")


def truth_team(team: str) -> Topic:
    _check_team(team)
    return Topic(f"/sim/truth/{team}", PoseArray, STATE_QOS, "sim",
                 "ground truth, index = robot id; evaluation only, no controller may read it")


def vision_team(team: str) -> Topic:
    _check_team(team)
    return Topic(f"/vision/{team}", PoseArray, STATE_QOS, "vision",
                 "own team: 5 poses by id, an unseen robot as NaN; opponents: positions, order free")


def robot_target(team: str, robot_id: int) -> Topic:
    _check_robot(team, robot_id)
    return Topic(f"/{team}/robot_{robot_id}/target", Path, STATE_QOS, "team",
                 "one pose = stationary (x*, y*, theta*); several = f(t)")


def robot_cmd_vel(team: str, robot_id: int) -> Topic:
    _check_robot(team, robot_id)
    return Topic(f"/{team}/robot_{robot_id}/cmd_vel", TwistStamped, STATE_QOS, "motion controller",
                 "stamp = the camera frame it answers")


def _check_team(team: str) -> None:
    if team not in TEAMS:
        raise ValueError(f"team must be one of {TEAMS}, got {team!r}")


def _check_robot(team: str, robot_id: int) -> None:
    _check_team(team)
    if not 0 <= robot_id < ROBOTS_PER_TEAM:
        raise ValueError(f"robot id must be 0..{ROBOTS_PER_TEAM - 1}, got {robot_id}")


def all_topics(team: str = "yellow") -> list[Topic]:
    """Every contract topic, for recorders and the README table."""
    fixed = [CLOCK, CAMERA_IMAGE, CAMERA_INFO, truth_team("yellow"), truth_team("blue"),
             TRUTH_BALL, GAME_STATE, RADIO_TX, vision_team("yellow"), vision_team("blue"),
             VISION_BALL, BALL_STATE, BALL_PREDICTION]
    per_robot = [t for i in range(ROBOTS_PER_TEAM)
                 for t in (robot_target(team, i), robot_cmd_vel(team, i))]
    return fixed + per_robot + [TEAM_DECISION]


def latency_stages(team: str = "yellow") -> list[tuple[str, Topic]]:
    """(stage, the topic of its output) along the camera-to-radio path, as cmsoccer_sim.latency names
    them: every message on these carries its camera frame's stamp (the radio's inside its packet)."""
    stages = [("camera", CAMERA_INFO), ("vision", vision_team(team)), ("ball_filter", BALL_STATE),
              ("team", TEAM_DECISION)]
    stages += [(f"controller_{i}", robot_cmd_vel(team, i)) for i in range(ROBOTS_PER_TEAM)]
    return stages + [("radio", RADIO_TX)]
