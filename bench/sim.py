"""Benchmark of the simulator alone: render ms, physics ms, lockstep frames per wall second.

    python bench/sim.py [--frames N]

Baselines in the same run: the camera with the floor drawn (what the
renderer costs without our choice), and the other resolutions.
Writes docs/img/bench_sim.png.
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from common import progress, pyplot, table, IMG  # noqa: I001

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import UInt8MultiArray

from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_sim.world import World, WorldParams


def busy_world(**kw) -> World:
    w = World(WorldParams(**kw))
    rng = np.random.default_rng(0)
    for (team, i) in w.robots:
        w.place_robot(team, i, rng.uniform(-1.2, 1.2), rng.uniform(-0.6, 0.6), rng.uniform(-3, 3))
        w.set_wheels(team, i, rng.uniform(-1, 1), rng.uniform(-1, 1))
    w.place_ball(0.0, 0.0, 1.0, 0.5)
    return w


def time_render(w: World, n: int) -> list[float]:
    w.render()
    out = []
    for _ in range(n):
        t = time.perf_counter()
        w.render()
        out.append((time.perf_counter() - t) * 1e3)
    return out


def time_physics(w: World, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t = time.perf_counter()
        for _ in range(8):  # one camera period at 240 Hz physics
            w.step()
        out.append((time.perf_counter() - t) * 1e3)
    return out


class Responder(Node):
    """Answers every frame at once with an ACK_ONLY packet (a zero-cost radio bridge)."""

    def __init__(self, ctx):
        super().__init__("bench_responder", context=ctx)
        self.n = 0
        self.pub = self.create_publisher(UInt8MultiArray, topics.RADIO_TX.name, topics.RADIO_TX.qos)
        self.create_subscription(topics.CAMERA_IMAGE.type, topics.CAMERA_IMAGE.name, self.on_image,
                                 topics.CAMERA_IMAGE.qos)

    def on_image(self, msg):
        self.n += 1
        pkt = radio.RadioPacket("yellow", self.n, convert.ns_from_stamp(msg.header.stamp), ack_only=True)
        self.pub.publish(UInt8MultiArray(data=radio.encode(pkt)))


def lockstep_rate(frames: int) -> tuple[float, int]:
    from cmsoccer_sim.sim_node import SimNode
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    sim = SimNode(context=ctx, parameter_overrides=[Parameter("clock", value="lockstep"),
                                                    Parameter("opponent", value="mix")])
    resp = Responder(ctx)
    ex.add_node(sim)
    ex.add_node(resp)
    while resp.n < 5:
        ex.spin_once(timeout_sec=0.05)
    t0, n0 = time.perf_counter(), resp.n
    while resp.n < n0 + frames:
        ex.spin_once(timeout_sec=0.05)
    rate = (resp.n - n0) / (time.perf_counter() - t0)
    timeouts = sim.stats["lockstep_timeouts"]
    ex.shutdown()
    sim.destroy_node()
    resp.destroy_node()
    rclpy.shutdown(context=ctx)
    return rate, timeouts


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=300)
    args = ap.parse_args()
    rows, series = [], {}
    configs = [("320x180", dict(camera_width=320, camera_height=180)),
               ("480x270 (default)", dict()),
               ("640x360", dict(camera_width=640, camera_height=360)),
               ("480x270, floor drawn (baseline)", dict(draw_floor=True))]
    for name, kw in configs:
        progress(f"render {name}: {args.frames} frames")
        w = busy_world(**kw)
        ms = time_render(w, args.frames)
        w.close()
        series[name] = ms
        kb = w.params.camera_width * w.params.camera_height * 3 / 1000
        rows.append([name, f"{statistics.median(ms):.2f}", f"{np.percentile(ms, 99):.2f}", f"{kb:.0f}"])
    progress(f"physics: {args.frames} frames of 8 steps, 10 robots driving")
    w = busy_world()
    pyplot().imsave(IMG / "camera_frame.png", w.render())  # what the vision tracker sees
    phys = time_physics(w, args.frames)
    w.close()
    progress(f"lockstep: sim node + instant responder, {args.frames} frames")
    rate, timeouts = lockstep_rate(args.frames)
    base = statistics.median(series["480x270, floor drawn (baseline)"])
    ours = statistics.median(series["480x270 (default)"])
    print("\nCamera render (TinyRenderer, 10 robots + ball)\n")
    print(table(["camera", "median ms", "p99 ms", "frame KB"], rows))
    print(f"\nfloor not drawn vs drawn at 480x270: {base / ours:.1f}x faster")
    print("\nPhysics and lockstep\n")
    print(table(["figure", "value"], [
        ["physics ms per camera frame (8 steps at 240 Hz), median", f"{statistics.median(phys):.2f}"],
        ["physics ms per camera frame, p99", f"{np.percentile(phys, 99):.2f}"],
        ["lockstep frames per wall second (sim + instant responder)", f"{rate:.0f}"],
        ["lockstep sim seconds per wall second", f"{rate / 30:.1f}"],
        ["lockstep timeouts", f"{timeouts}"],
    ]))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.2))
    names = list(series)
    ax.boxplot([series[n] for n in names], vert=False, showfliers=False)
    ax.set_yticks(range(1, len(names) + 1), names)
    ax.set_xlabel("render ms per frame")
    ax.set_title(f"Overhead camera render cost; physics {statistics.median(phys):.1f} ms/frame; "
                 f"lockstep {rate:.0f} frames/s", fontsize=9)
    fig.tight_layout()
    fig.savefig(IMG / "bench_sim.png", dpi=110)
    progress(f"wrote {IMG / 'bench_sim.png'}")


if __name__ == "__main__":
    main()
