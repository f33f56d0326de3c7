"""ball_filter node in an in-process executor: stamps, coasting, bad input."""
from __future__ import annotations

import math

from geometry_msgs.msg import PointStamped, PoseArray
from rclpy.node import Node

from cmsoccer_control.ball_filter_node import BallFilterNode
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.types import Pose2D

NS = convert.NS


class Feeder(Node):
    def __init__(self, ctx):
        super().__init__("feeder", context=ctx)
        self.ball = self.create_publisher(PointStamped, topics.VISION_BALL.name, topics.VISION_BALL.qos)
        t = topics.vision_team("yellow")
        self.tick = self.create_publisher(PoseArray, t.name, t.qos)
        self.states, self.preds = [], []
        self.create_subscription(topics.BALL_STATE.type, topics.BALL_STATE.name, self.states.append,
                                 topics.BALL_STATE.qos)
        self.create_subscription(topics.BALL_PREDICTION.type, topics.BALL_PREDICTION.name, self.preds.append,
                                 topics.BALL_PREDICTION.qos)

    def frame(self, k, xy):
        ns = k * NS // 30
        if xy is not None:
            m = PointStamped(header=convert.header(ns))
            m.point.x, m.point.y = xy
            self.ball.publish(m)
        self.tick.publish(PoseArray(header=convert.header(ns)))


def with_blue(executor, spin, ctx):
    """The filter, a feeder and a /vision/blue publisher of the feeder's, connected."""
    node, feed = BallFilterNode(context=ctx), Feeder(ctx)
    t = topics.vision_team("blue")
    blue = feed.create_publisher(PoseArray, t.name, t.qos)
    executor.add_node(node)
    executor.add_node(feed)
    assert spin(lambda: feed.count_subscribers(topics.VISION_BALL.name) >= 1 and
                feed.count_subscribers(t.name) >= 1)
    return node, feed, blue


def rolling(k, v0=1.0, a=0.4):
    t = k / 30
    return (-0.5 + v0 * t - 0.5 * a * t * t, 0.1)


def test_states_keep_the_frame_stamp_and_coast_through_gaps(executor, spin, ros_context):
    node, feed = BallFilterNode(context=ros_context), Feeder(ros_context)
    executor.add_node(node)
    executor.add_node(feed)
    assert spin(lambda: node.count_subscribers(topics.BALL_STATE.name) >= 1 and
                feed.count_subscribers(topics.VISION_BALL.name) >= 1)
    for k in range(40):
        feed.frame(k, None if 20 <= k < 24 else rolling(k))  # 4 frames unseen
        assert spin(lambda: feed.states and convert.ns_from_stamp(feed.states[-1].header.stamp) == k * NS // 30,
                    timeout=10), k
    stamps = [convert.ns_from_stamp(s.header.stamp) for s in feed.states]
    assert stamps == sorted(set(stamps))
    last = feed.states[-1]
    t = 39 / 30
    assert math.isclose(last.twist.twist.linear.x, 1.0 - 0.4 * t, abs_tol=0.05)
    assert last.pose.covariance[0] > 0
    # Coasting frames grow the position variance.
    var = {convert.ns_from_stamp(s.header.stamp): s.pose.covariance[0] for s in feed.states}
    assert var[23 * NS // 30] > var[20 * NS // 30] > var[19 * NS // 30]
    assert spin(lambda: convert.ns_from_stamp(feed.preds[-1].header.stamp) == stamps[-1])
    pred = feed.preds[-1]
    assert len(pred.poses) == 60
    assert convert.ns_from_stamp(pred.poses[0].header.stamp) == stamps[-1] + round(NS / 30)
    pred_ns = [convert.ns_from_stamp(ps.header.stamp) for ps in pred.poses]
    assert pred_ns == [stamps[-1] + round((k + 1) * NS / 30) for k in range(60)]
    assert {ps.header.frame_id for ps in pred.poses} == {"field"}
    assert all((ps.pose.orientation.z, ps.pose.orientation.w) == (0.0, 1.0) for ps in pred.poses)
    xs = [ps.pose.position.x for ps in pred.poses]
    assert last.pose.pose.position.x < xs[0] and xs == sorted(xs)  # rolling on along +x, slowing down


def test_nan_measurement_is_skipped_and_node_lives(executor, spin, ros_context):
    node, feed = BallFilterNode(context=ros_context), Feeder(ros_context)
    executor.add_node(node)
    executor.add_node(feed)
    assert spin(lambda: feed.count_subscribers(topics.VISION_BALL.name) >= 1)
    for k in range(10):
        feed.frame(k, rolling(k))
    assert spin(lambda: len(feed.states) >= 10)
    before = node.filter.state.copy()
    feed.frame(10, (float("nan"), 0.0))
    feed.frame(11, rolling(11))
    assert spin(lambda: convert.ns_from_stamp(feed.states[-1].header.stamp) == 11 * NS // 30)
    assert all(math.isfinite(s.pose.pose.position.x) for s in feed.states)
    assert not (node.filter.state == before).all()  # still filtering


def test_an_opponent_beside_the_ball_lets_its_push_through_at_once(executor, spin, ros_context):
    """The robots of /vision/blue reach the filter: a ball at rest beside a blue robot that jumps
    into a 1.2 m/s roll is followed from the first frame of the roll (no kick-reset lag)."""
    node, feed, blue = with_blue(executor, spin, ros_context)
    ball = [(0.0, 0.1)] * 20 + [(0.02 + 0.04 * k, 0.1) for k in range(6)]
    for k, xy in enumerate(ball):
        blue.publish(convert.pose_array(k * NS // 30, [Pose2D(-0.081, 0.1, 0.0)]))
        assert spin(lambda: node.robots["blue"] and node.robots["blue"][-1][0] == k * NS // 30, timeout=10)
        feed.frame(k, xy)
        assert spin(lambda: feed.states and convert.ns_from_stamp(feed.states[-1].header.stamp) == k * NS // 30,
                    timeout=10), k
    xs = [s.pose.pose.position.x for s in feed.states[20:]]
    assert max(abs(x - xy[0]) for x, xy in zip(xs, ball[20:])) < 0.01


def test_every_frame_is_answered_and_the_robots_are_the_frame_befores(executor, spin, ros_context):
    """A frame without an estimate gets an empty /ball/prediction with its stamp (the team waits for the
    answer in lockstep). The filter uses the robots of the frame before the one it filters, also when
    that frame's own robots arrived first: the same result whichever order the messages come in."""
    node, feed, blue = with_blue(executor, spin, ros_context)
    feed.frame(0, None)                                   # no ball yet: no track, no state
    assert spin(lambda: feed.preds, timeout=10)
    assert feed.preds[-1].poses == [] and convert.ns_from_stamp(feed.preds[-1].header.stamp) == 0
    assert not feed.states
    for k in (1, 2):
        blue.publish(convert.pose_array(k * NS // 30, [Pose2D(0.5 * k, 0.0, 0.0)]))
        assert spin(lambda: node.robots["blue"] and node.robots["blue"][-1][0] == k * NS // 30, timeout=10)
        assert node.robots_before(k * NS // 30).tolist() == ([] if k == 1 else [[0.5, 0.0]])
        feed.frame(k, (0.0, 0.1))
        assert spin(lambda: len(feed.preds) == k + 1, timeout=10)
    assert all(len(p.poses) > 1 for p in feed.preds[1:]) and len(feed.states) == 2
