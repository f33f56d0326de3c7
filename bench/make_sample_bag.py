"""Record bags/sample.mcap from a short in-process lockstep run, or measure bag sizes.

    python bench/make_sample_bag.py [--duration 5] [--image-every 3] [--out bags/sample.mcap]
    python bench/make_sample_bag.py --measure [--duration 60]

The run: the sim (lockstep, scripted 'mix' opponents, seed 1), a responder
that answers every camera frame with one radio packet driving our five
robots on smooth curves (the radio bridge's place), and the bag_recorder, all
in one process and one executor. The graph's other nodes are not running, so
their topics have channels but no messages; regenerate with the full graph
(./launch.sh --clock lockstep) for a complete sample.

--measure records a run per image_every value (0, 10, 3, 1) and prints the
bag size per sim minute.
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time
from pathlib import Path

from common import ROOT, progress, table  # noqa: I001

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import UInt8MultiArray

from cmsoccer_control.bag_recorder_node import BagRecorderNode
from cmsoccer_msgs_py import bag, convert, radio, topics
from cmsoccer_sim.sim_node import SimNode


class Responder(Node):
    """Answers every frame with one packet: our five robots on slow sinusoidal wheel speeds."""

    def __init__(self, ctx):
        super().__init__("sample_responder", context=ctx)
        self.seq = 0
        self.pub = self.create_publisher(UInt8MultiArray, topics.RADIO_TX.name, topics.RADIO_TX.qos)
        self.create_subscription(topics.CAMERA_IMAGE.type, topics.CAMERA_IMAGE.name, self.on_image,
                                 topics.CAMERA_IMAGE.qos)

    def on_image(self, msg):
        ns = convert.ns_from_stamp(msg.header.stamp)
        t = ns / convert.NS
        cmds = tuple(radio.WheelCommand(i, 0.5 * math.sin(t * (i + 1) * 0.7), 0.5 * math.cos(t * (i + 2) * 0.5))
                     for i in range(5))
        self.pub.publish(UInt8MultiArray(data=radio.encode(radio.RadioPacket("yellow", self.seq, ns, cmds))))
        self.seq += 1


def record(duration: float, image_every: int, folder: Path, seed: int = 1) -> tuple[Path, dict]:
    """One lockstep run of `duration` sim seconds; returns the closed bag's path and counts."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    rec = BagRecorderNode(context=ctx, parameter_overrides=[
        Parameter("folder", value=str(folder)), Parameter("seed", value=seed),
        Parameter("image_every", value=image_every)])
    resp = Responder(ctx)
    for n in (rec, resp):
        ex.add_node(n)
    # Let the recorder and responder discover the sim before its first frame.
    sim = SimNode(context=ctx, parameter_overrides=[
        Parameter("clock", value="lockstep"), Parameter("opponent", value="mix"), Parameter("seed", value=seed),
        Parameter("duration", value=float(duration)), Parameter("lockstep_timeout", value=2.0)])
    ex.add_node(sim)
    t0 = time.monotonic()
    while not sim.done.done() and time.monotonic() - t0 < 60 + 10 * duration:
        ex.spin_once(timeout_sec=0.05)
    end = time.monotonic() + 0.5  # the last frame's messages reach the recorder
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    counts = rec.writer.counts() if rec.writer else {}
    path = rec.path
    wall = time.monotonic() - t0
    for n in (sim, resp, rec):
        ex.remove_node(n)
        n.destroy_node()  # the recorder finishes its file here
    ex.shutdown()
    rclpy.try_shutdown(context=ctx)
    counts["_wall_s"] = wall
    counts["_timeouts"] = sim.stats["lockstep_timeouts"]
    return path, counts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=None, help="sim seconds (5; 60 with --measure)")
    ap.add_argument("--image-every", type=int, default=3, help="the recorder's image_every (default 3)")
    ap.add_argument("--out", type=Path, default=ROOT / "bags" / "sample.mcap")
    ap.add_argument("--measure", action="store_true", help="bag size per sim minute for several image_every")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        if a.measure:
            duration = a.duration or 60.0
            rows = []
            for every in (0, 10, 3, 1):
                progress(f"recording {duration:g} sim s with image_every={every}")
                path, counts = record(duration, every, Path(tmp) / f"every_{every}")
                mb = path.stat().st_size / 1e6
                rows.append((every, counts.get(topics.CAMERA_IMAGE.name, 0), sum(
                    v for k, v in counts.items() if not k.startswith("_")), f"{mb:.2f}",
                    f"{mb * 60 / duration:.2f}", f"{counts['_wall_s']:.1f}", counts["_timeouts"]))
            print(table(["image_every", "images", "messages", "MB", "MB per sim minute", "wall s",
                         "lockstep timeouts"], rows))
            return 0
        duration = a.duration or 5.0
        progress(f"recording {duration:g} sim s with image_every={a.image_every}")
        path, counts = record(duration, a.image_every, Path(tmp))
        a.out.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(path), a.out)
    summary = bag.bag_summary(a.out)
    progress(f"wrote {a.out}: {a.out.stat().st_size / 1e6:.2f} MB, {summary.statistics.message_count} messages "
             f"on {sum(1 for c in counts if not c.startswith('_') and counts[c])} topics, "
             f"{counts['_wall_s']:.1f} s wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
