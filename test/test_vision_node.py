"""vision_tracker node on the simulator's real frames, and on bad input."""
from __future__ import annotations

import math

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image

from cmsoccer_control.vision_tracker_node import VisionTrackerNode
from cmsoccer_msgs_py import convert, topics
from cmsoccer_msgs_py.types import overhead_camera
from test_sim import Bridge, sim_params
from cmsoccer_sim.sim_node import SimNode

NS = convert.NS


class Listener(Node):
    def __init__(self, ctx):
        super().__init__("listener", context=ctx)
        self.ours, self.opp, self.ball = [], [], []
        for topic, sink in ((topics.vision_team("yellow"), self.ours), (topics.vision_team("blue"), self.opp),
                            (topics.VISION_BALL, self.ball)):
            self.create_subscription(topic.type, topic.name, sink.append, topic.qos)


def test_tracker_node_on_simulated_frames(executor, spin, ros_context):
    sim = SimNode(context=ros_context, parameter_overrides=sim_params(opponent="static"))
    bridge, vision, ear = Bridge(ros_context), VisionTrackerNode(context=ros_context), Listener(ros_context)
    for n in (sim, bridge, vision, ear):
        executor.add_node(n)
    assert spin(lambda: len(ear.ours) >= 20, timeout=60)
    frame_stamps = {convert.ns_from_stamp(m.header.stamp) for m in bridge.frames}
    truth = {convert.ns_from_stamp(m.header.stamp): m for m in bridge.truth}
    m = ear.ours[-1]
    ns = convert.ns_from_stamp(m.header.stamp)
    assert ns in frame_stamps and ns in truth          # the camera frame's stamp
    seen = convert.poses_from_array(m)
    real = convert.poses_from_array(truth[ns])
    assert len(seen) == 5
    for s, r in zip(seen, real):
        assert math.hypot(s.x - r.x, s.y - r.y) < 0.005
        assert abs(math.remainder(s.phi - r.phi, 2 * math.pi)) < math.radians(3)
    assert len(ear.opp[-1].poses) == 5
    b = ear.ball[-1].point
    assert math.hypot(b.x, b.y) < 0.005                 # kickoff: ball at the centre
    assert vision.skipped == 0


def test_bad_images_are_skipped_and_the_node_lives(executor, spin, ros_context):
    vision, ear = VisionTrackerNode(context=ros_context), Listener(ros_context)
    feeder = Node("feeder", context=ros_context)
    img_pub = feeder.create_publisher(Image, topics.CAMERA_IMAGE.name, topics.CAMERA_IMAGE.qos)
    info_pub = feeder.create_publisher(topics.CAMERA_INFO.type, topics.CAMERA_INFO.name, topics.CAMERA_INFO.qos)
    for n in (vision, ear, feeder):
        executor.add_node(n)
    assert spin(lambda: img_pub.get_subscription_count() >= 1 and info_pub.get_subscription_count() >= 1)
    white = np.full((270, 480, 3), 255, np.uint8)
    img_pub.publish(convert.image_from_rgb(1, white))          # no camera_info yet: held
    spin(lambda: vision._waiting is not None)
    img_pub.publish(convert.image_from_rgb(2, white))          # still none: skipped, the newest held
    assert spin(lambda: vision.skipped == 1)
    info_pub.publish(convert.camera_info_from_model(2, overhead_camera(480, 270, 26.0, 4.0)))
    assert spin(lambda: vision.camera is not None and len(ear.ours) == 1)   # the held frame, processed
    assert convert.ns_from_stamp(ear.ours[0].header.stamp) == 2
    bad = [Image(encoding="bgr8", width=480, height=270, step=1440, data=bytes(480 * 270 * 3)),
           Image(encoding="rgb8", width=480, height=270, step=1440, data=bytes(1000)),
           Image(encoding="rgb8", width=0, height=0, step=0, data=b""),
           convert.image_from_rgb(2, np.zeros((100, 100, 3), np.uint8))]
    for i, m in enumerate(bad):
        img_pub.publish(m)
        assert spin(lambda: vision.skipped == 2 + i), i
    img_pub.publish(convert.image_from_rgb(3, white))          # a good, empty frame
    assert spin(lambda: len(ear.ours) == 2 and len(ear.opp) == 2)
    assert all(math.isnan(p.position.x) for p in ear.ours[-1].poses)  # nobody seen: five NaN poses
    assert len(ear.ours[-1].poses) == 5 and ear.opp[-1].poses == [] and ear.ball == []
