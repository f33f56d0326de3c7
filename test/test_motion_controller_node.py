"""motion_controller node in an in-process executor."""
from __future__ import annotations

import math

import rclpy
from geometry_msgs.msg import PoseArray, TwistStamped
from nav_msgs.msg import Path
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from cmsoccer_control.motion_controller_node import MotionControllerNode
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.paths import share_dir
from cmsoccer_msgs_py.types import Pose2D

NS = convert.NS
ROBOT = "/yellow/robot_2"


class World(Node):
    """Plays vision and the team: publishes frames, a target, and collects cmd_vel."""

    def __init__(self, ctx):
        super().__init__("fake_world", context=ctx)
        self.clock = self.create_publisher(Clock, "/clock", topics.CLOCK_QOS)
        self.ours = self.create_publisher(PoseArray, "/vision/yellow", topics.STATE_QOS)
        self.theirs = self.create_publisher(PoseArray, "/vision/blue", topics.STATE_QOS)
        self.target = self.create_publisher(Path, f"{ROBOT}/target", topics.STATE_QOS)
        self.cmds = []
        self.create_subscription(TwistStamped, f"{ROBOT}/cmd_vel", self.cmds.append, topics.STATE_QOS)

    def frame(self, k, me=Pose2D(0.0, 0.0, 0.0), opponent=Pose2D(1.0, -0.5, 0.0)):
        ns = k * NS // 30
        self.clock.publish(Clock(clock=convert.stamp_from_ns(ns)))
        poses = [Pose2D(-1.0 + 0.1 * i, 0.5, 0.0) for i in range(5)]
        poses[2] = me
        self.theirs.publish(convert.pose_array(ns, [opponent]))
        self.ours.publish(convert.pose_array(ns, poses))
        return ns


def controller(ctx, **params):
    overrides = [Parameter("robot_id", value=2), Parameter("use_sim_time", value=True)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return MotionControllerNode(context=ctx, namespace=ROBOT, parameter_overrides=overrides)


def start(executor, spin, ctx, **params):
    node, world = controller(ctx, **params), World(ctx)
    executor.add_node(node)
    executor.add_node(world)
    assert spin(lambda: world.count_subscribers(f"{ROBOT}/target") >= 1 and
                world.count_subscribers("/vision/yellow") >= 1 and world.count_publishers(f"{ROBOT}/cmd_vel") >= 1)
    return node, world


def test_target_makes_cmd_vel_with_the_frame_stamp(executor, spin, ros_context):
    node, world = start(executor, spin, ros_context)
    world.frame(1)
    assert spin(lambda: len(world.cmds) >= 1)
    assert world.cmds[-1].twist.linear.x == 0.0   # no target yet: stop
    world.target.publish(convert.path_from_poses(0, [(0.5, 0.0, 0.0)]))
    spin(lambda: node.target_msg is not None)
    for k in range(2, 6):
        ns = world.frame(k)
        assert spin(lambda: convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    cmd = world.cmds[-1]
    assert cmd.twist.linear.x > 0.5 and abs(cmd.twist.angular.z) < 1e-6  # straight ahead at the point


def test_nan_target_stops_the_robot_and_node_lives(executor, spin, ros_context):
    node, world = start(executor, spin, ros_context)
    world.target.publish(convert.path_from_poses(0, [(0.5, 0.3, 0.0)]))
    spin(lambda: node.target_msg is not None)
    ns = world.frame(1)
    assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    assert world.cmds[-1].twist.linear.x != 0.0
    world.target.publish(convert.path_from_poses(0, [(float("nan"), 0.3, 0.0)]))
    assert spin(lambda: node.target_msg is not None and math.isnan(node.target_msg.poses[0].pose.position.x))
    ns = world.frame(2)
    assert spin(lambda: convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    assert world.cmds[-1].twist.linear.x == 0.0 and world.cmds[-1].twist.angular.z == 0.0
    assert node.stop_reason == "bad target"
    # A good target again: it moves.
    world.target.publish(convert.path_from_poses(ns, [(0.5, 0.3, 0.0)]))
    spin(lambda: node.target_msg is not None and not math.isnan(node.target_msg.poses[0].pose.position.x))
    ns = world.frame(3)
    assert spin(lambda: convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    assert world.cmds[-1].twist.linear.x != 0.0


def test_stale_target_and_lost_vision_stop(executor, spin, ros_context):
    node, world = start(executor, spin, ros_context, target_timeout=0.2, vision_timeout=0.1)
    world.frame(0)
    world.target.publish(convert.path_from_poses(0, [(0.5, 0.3, 0.0)]))
    spin(lambda: node.target_msg is not None)
    ns = world.frame(1)
    assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    assert world.cmds[-1].twist.linear.x != 0.0
    for k in range(2, 12):  # 0.37 s with no new target
        ns = world.frame(k)
        spin(lambda: convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    assert node.stop_reason.startswith("target older")
    assert world.cmds[-1].twist.linear.x == 0.0
    world.target.publish(convert.path_from_poses(ns, [(0.5, 0.3, 0.0)]))
    spin(lambda: node.target_rx_ns is not None and node.target_rx_ns >= ns)
    nan = Pose2D(float("nan"), float("nan"), float("nan"))
    for k in range(12, 18):
        ns = world.frame(k, me=nan)
        spin(lambda: convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    assert node.stop_reason == "lost vision of itself"


def test_moving_target_is_intercepted(executor, spin, ros_context):
    node, world = start(executor, spin, ros_context)
    ns = world.frame(1)
    # A ball rolling towards -y past x = 0.6: f(t) over 2 s.
    stamps = [ns + k * NS // 30 for k in range(60)]
    poses = [(0.6, 0.8 - 0.5 * k / 30, 0.0) for k in range(60)]
    world.target.publish(convert.path_from_poses(ns, poses, stamps))
    spin(lambda: node.target_msg is not None)
    ns = world.frame(2)
    assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    assert world.cmds[-1].twist.linear.x != 0.0


def _turn_past_a_crossing_opponent(executor, spin, ctx, **params):
    """Angular speed commanded with an opponent crossing the robot's way from the right at 0.5 m/s."""
    node, world = start(executor, spin, ctx, **params)
    world.frame(1)
    world.target.publish(convert.path_from_poses(0, [(1.0, 0.0, 0.0)]))
    spin(lambda: node.target_msg is not None)
    for k in range(2, 9):
        ns = world.frame(k, opponent=Pose2D(0.5, -0.47 + 0.5 * k / 30, 0.0))
        assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns)
    return world.cmds[-1].twist.angular.z


def test_velocity_obstacles_cross_behind_a_moving_opponent(executor, spin, ros_context):
    assert _turn_past_a_crossing_opponent(executor, spin, ros_context, velocity_obstacles=True,
                                          ahead_penalty=1.0) < 0.0   # turns right: behind it


def test_velocity_obstacles_without_penalty_take_the_smaller_turn(executor, spin, ros_context):
    assert _turn_past_a_crossing_opponent(executor, spin, ros_context, velocity_obstacles=True) > 0.0   # ahead


def test_params_file_loads_for_a_namespaced_controller():
    ctx = rclpy.Context()
    cfg = share_dir() / "config" / "motion_controller.yaml"
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(cfg), "-p", "v_max:=0.7"])
    try:
        node = MotionControllerNode(context=ctx, namespace=ROBOT)
        assert node.p.v_max == 0.7 and node.p.c == 0.50
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def _held(node, ns) -> bool:
    return any(h[0] == ns for h in node.sync.gate.held)


def test_sync_wait_holds_a_frame_for_the_opponents_and_the_teams_previous_target(executor, spin, ros_context):
    """Lockstep (sync_wait > 0): frame k is answered only with the opponents' frame k and, once the robot
    was seen in frame k-1, the team's target for k-1, whichever order they arrive in. sync_wait is far
    longer than the test, so nothing here is released by the wall clock."""
    node, world = start(executor, spin, ros_context, sync_wait=5.0)
    world.target.publish(convert.path_from_poses(0, [(0.5, 0.0, 0.0)]))
    assert spin(lambda: node.target_msg is not None)
    poses = [Pose2D(-1.0 + 0.1 * i, 0.5, 0.0) for i in range(5)]
    poses[2] = Pose2D(0.0, 0.0, 0.0)
    ns1 = NS // 30
    world.ours.publish(convert.pose_array(ns1, poses))            # the tick before the opponents' frame
    assert spin(lambda: _held(node, ns1))
    assert not world.cmds
    world.theirs.publish(convert.pose_array(ns1, [Pose2D(1.0, -0.5, 0.0)]))
    assert spin(lambda: world.cmds and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns1)
    assert world.cmds[-1].twist.linear.x > 0.0                    # first frame: no earlier target to wait for
    ns2 = world.frame(2)                                           # opponents and tick, but no target for frame 1
    assert spin(lambda: _held(node, ns2) and node.opponents[0] == ns2)
    assert len(world.cmds) == 1
    world.target.publish(convert.path_from_poses(ns1, [(0.0, 0.5, 0.0)]))  # frame 1's target: turn left
    assert spin(lambda: len(world.cmds) == 2)
    cmd = world.cmds[-1]
    assert convert.ns_from_stamp(cmd.header.stamp) == ns2 and cmd.twist.angular.z > 0.0  # acted on the new target
    assert node.sync.gate.timeouts == 0


def test_sync_wait_does_not_wait_for_a_target_the_team_could_not_plan(executor, spin, ros_context):
    """Unseen in frame k-1, the robot had no target planned for it then: frame k waits only for the
    opponents' frame."""
    nan = Pose2D(math.nan, math.nan, math.nan)
    node, world = start(executor, spin, ros_context, sync_wait=5.0)
    world.target.publish(convert.path_from_poses(0, [(0.5, 0.0, 0.0)]))
    assert spin(lambda: node.target_msg is not None)
    ns1 = world.frame(1)
    assert spin(lambda: len(world.cmds) == 1)
    world.target.publish(convert.path_from_poses(ns1, [(0.5, 0.0, 0.0)]))  # the team's plan for frame 1
    ns2 = world.frame(2, me=nan)                 # unseen: holds its command, and the team plans nothing for it
    assert spin(lambda: len(world.cmds) == 2 and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns2)
    ns3 = world.frame(3)                         # no target for frame 2 will come: not waited for
    assert spin(lambda: len(world.cmds) == 3 and convert.ns_from_stamp(world.cmds[-1].header.stamp) == ns3)
    assert node.sync.gate.timeouts == 0 and node.target_ns == ns1 < ns2


def test_sync_wait_acts_on_the_plan_for_the_frame_before_even_if_its_own_is_here(executor, spin, ros_context):
    """With sync_wait, frame k acts on the newest target planned before k: a target already planned for
    frame k (possible when the frame waited) is left for frame k+1, so timing cannot choose."""
    node, world = start(executor, spin, ros_context, sync_wait=5.0)
    ns1 = world.frame(1)
    assert spin(lambda: len(world.cmds) == 1)                      # no target yet: stop
    world.target.publish(convert.path_from_poses(ns1, [(0.5, 0.0, 0.0)]))        # frame 1's plan: ahead
    world.target.publish(convert.path_from_poses(2 * NS // 30, [(0.0, 0.5, 0.0)]))  # frame 2's: to the left
    assert spin(lambda: len(node.targets) == 2)
    world.frame(2)
    assert spin(lambda: len(world.cmds) == 2)
    assert world.cmds[-1].twist.linear.x > 0.5 and abs(world.cmds[-1].twist.angular.z) < 1e-6
    world.frame(3)
    assert spin(lambda: len(world.cmds) == 3)
    assert world.cmds[-1].twist.angular.z > 0.0


def test_sync_wait_answers_a_frame_whose_inputs_never_come_and_counts_it(executor, spin, ros_context):
    """No opponents' frame ever: each frame is still answered once sync_wait has passed, counted."""
    node, world = start(executor, spin, ros_context, sync_wait=0.02)
    world.target.publish(convert.path_from_poses(0, [(0.5, 0.0, 0.0)]))
    assert spin(lambda: node.target_msg is not None)
    poses = [Pose2D(-1.0 + 0.1 * i, 0.5, 0.0) for i in range(5)]
    poses[2] = Pose2D(0.0, 0.0, 0.0)
    for k in (1, 2):
        world.ours.publish(convert.pose_array(k * NS // 30, poses))
        assert spin(lambda: len(world.cmds) == k)
    assert node.sync.gate.timeouts == 2 and not node.sync.gate.held and node.sync.timer.is_canceled()
