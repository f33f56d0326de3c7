"""bench/match_repeat.py's comparison of two bags: decoded messages by stamp, NaN equal to NaN."""
import math
import sys
from pathlib import Path

from geometry_msgs.msg import PoseArray
from rclpy.serialization import serialize_message
from std_msgs.msg import UInt8MultiArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import match_repeat  # noqa: E402

from cmsoccer_msgs_py import bag, convert, radio, topics  # noqa: E402
from cmsoccer_msgs_py.types import Pose2D  # noqa: E402


def poses(ns, x):
    return convert.pose_array(ns, [Pose2D(x, 0.0, 0.0), Pose2D(math.nan, math.nan, math.nan)])


def test_an_unseen_robot_compares_equal_and_a_moved_one_does_not():
    a, b = match_repeat.canonical(poses(10, 0.5)), match_repeat.canonical(poses(10, 0.5))
    assert a == b                                           # NaN poses (unseen robots) are the same
    assert match_repeat.canonical(poses(10, 0.5001)) != a


def test_compare_names_the_first_differing_stamp_and_counts_the_rest():
    key = lambda ns: (ns, 0)
    run1 = {"/vision/yellow": {key(k): match_repeat.canonical(poses(k, 0.1 * k)) for k in range(1, 5)}}
    run2 = {"/vision/yellow": dict(run1["/vision/yellow"])}
    run2["/vision/yellow"][key(3)] = match_repeat.canonical(poses(3, 0.0))
    run2["/vision/yellow"][key(4)] = match_repeat.canonical(poses(4, 0.0))
    del run2["/vision/yellow"][key(1)]
    (row,) = match_repeat.compare(run1, run2)
    assert (row["common"], row["differ"], row["first"], row["only_a"], row["only_b"]) == (3, 2, 3e-9, 1, 0)
    assert match_repeat.compare(run1, run1)[0]["differ"] == 0


def test_messages_reads_a_bag_by_stamp_and_radio_packets_by_the_frame_they_answer(tmp_path):
    path = tmp_path / "two.mcap"
    pkt = radio.RadioPacket("yellow", 7, 2000, (radio.WheelCommand(0, 0.1, 0.2),))
    with bag.BagWriter(str(path)) as w:
        w.add_topic("/vision/yellow", bag.type_name_of(PoseArray), topics.STATE_QOS)
        w.add_topic(topics.RADIO_TX.name, bag.type_name_of(UInt8MultiArray), topics.RADIO_QOS)
        for k in (1, 2):
            w.write("/vision/yellow", serialize_message(poses(k * 1000, 0.1)), k * 1000)
        w.write(topics.RADIO_TX.name, serialize_message(UInt8MultiArray(data=radio.encode(pkt))), 2500)
    got = match_repeat.messages(path)
    assert sorted(got["/vision/yellow"]) == [(1000, 0), (2000, 0)]
    assert got[topics.RADIO_TX.name] == {(2000, 0): pkt}
