"""Latency from the camera stamp through every stage, on the whole graph in real time.

    python bench/latency.py [--seconds 60] [--record]

Starts ./launch.sh --clock realtime (separate processes), listens in this
process to every stage's output and maps each message's camera stamp to the
moment of exposure through /game/state's monotonic_at_sim_zero (CLOCK_MONOTONIC
is shared by all processes). Prints p50 / p99 / max per stage and end to end,
the fraction of camera frames that became a radio packet, and CPU % and RSS
per node (from /proc). Writes docs/img/bench_latency.png.
"""
from __future__ import annotations

import argparse
import collections
import os
import re
import subprocess
import time

import numpy as np

from common import ROOT, IMG, progress, pyplot, table  # noqa: I001

import rclpy
from rclpy.node import Node

from cmsoccer_msgs_py import convert, radio, topics

NS = convert.NS
TICK = os.sysconf("SC_CLK_TCK")


class Probe(Node):
    def __init__(self):
        super().__init__("latency_probe")
        self.zero = None
        self.rtf = 1.0
        self.arrivals = collections.defaultdict(dict)  # stage -> stamp_ns -> first arrival (monotonic)
        self.frames = set()
        stages = [("vision", topics.vision_team("yellow")), ("ball_filter", topics.BALL_STATE),
                  ("team", topics.TEAM_DECISION)]
        stages += [(f"controller_{i}", topics.robot_cmd_vel("yellow", i)) for i in range(5)]
        for name, t in stages:
            self.create_subscription(t.type, t.name, lambda m, n=name: self.arrive(n, m.header.stamp), t.qos)
        self.create_subscription(topics.CAMERA_INFO.type, topics.CAMERA_INFO.name,
                                 lambda m: self.arrive("camera", m.header.stamp), topics.CAMERA_INFO.qos)
        self.create_subscription(topics.RADIO_TX.type, topics.RADIO_TX.name, self.on_radio, topics.RADIO_TX.qos)
        self.create_subscription(topics.GAME_STATE.type, topics.GAME_STATE.name, self.on_game, topics.GAME_STATE.qos)

    def arrive(self, stage, stamp, ns=None):
        ns = convert.ns_from_stamp(stamp) if ns is None else ns
        self.arrivals[stage].setdefault(ns, time.monotonic())

    def on_radio(self, msg):
        pkt, _ = radio.decode(bytes(msg.data))
        if pkt is not None:
            self.arrive("radio", None, pkt.stamp_ns)

    def on_game(self, msg):
        v = convert.diagnostic_values(msg)
        if "monotonic_at_sim_zero" in v:
            self.zero, self.rtf = float(v["monotonic_at_sim_zero"]), float(v["real_time_factor"])

    def latencies(self, stage, t_from_ns):
        out = []
        for ns, t in self.arrivals[stage].items():
            if ns >= t_from_ns:
                out.append((t - (self.zero + ns / NS / self.rtf)) * 1e3)
        return np.array(out)


def proc_stats(pid):
    with open(f"/proc/{pid}/stat") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    cpu = (int(parts[11]) + int(parts[12])) / TICK
    with open(f"/proc/{pid}/status") as f:
        rss = int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1)) / 1024
    return cpu, rss


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--warmup", type=float, default=5.0)
    ap.add_argument("--record", action="store_true", help="also run the bag recorder")
    a = ap.parse_args()
    args = [str(ROOT / "launch.sh"), "--clock", "realtime", "--duration", str(a.seconds + a.warmup + 2)]
    if not a.record:
        args.append("--no-record")
    progress(f"starting the graph: {' '.join(args[1:])}")
    launch = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              env=dict(os.environ))
    rclpy.init()
    probe = Probe()
    pids, lines = {}, []
    os.set_blocking(launch.stdout.fileno(), False)
    t0 = time.monotonic()
    cpu0 = {}
    while launch.poll() is None:
        rclpy.spin_once(probe, timeout_sec=0.005)
        for line in iter(launch.stdout.readline, ""):
            lines.append(line)
            m = re.search(r"started (\S+) \(pid (\d+)", line)
            if m:
                pids[m.group(1)] = int(m.group(2))
        el = time.monotonic() - t0
        if not cpu0 and el > a.warmup + 1 and pids:
            cpu0 = {n: (proc_stats(p), time.monotonic()) for n, p in pids.items()}
            progress(f"warm-up done, measuring {a.seconds:g} s")
        if cpu0 and el > a.warmup + 1 + a.seconds and "cpu1" not in locals():
            cpu1 = {n: (proc_stats(p), time.monotonic()) for n, p in pids.items()}
        if int(el) % 10 == 0 and abs(el - int(el)) < 0.01:
            progress(f"{el:.0f} s")
    for line in iter(launch.stdout.readline, ""):
        lines.append(line)
    print("".join(lines[-3:]))
    assert probe.zero is not None, "no /game/state with monotonic_at_sim_zero: was the sim in realtime mode?"
    from_ns = round(a.warmup * NS)
    frames = [ns for ns in probe.arrivals["camera"] if from_ns <= ns <= from_ns + a.seconds * NS]
    rows = []
    stage_names = ["camera", "vision", "ball_filter", "team"] + [f"controller_{i}" for i in range(5)] + ["radio"]
    series = {}
    for st in stage_names:
        lat = probe.latencies(st, from_ns)
        lat = lat[lat < 1e4]
        series[st] = lat
        if len(lat):
            rows.append([st, len(lat), f"{np.percentile(lat, 50):.2f}", f"{np.percentile(lat, 99):.2f}",
                         f"{lat.max():.2f}"])
    answered = sum(1 for ns in frames if ns in probe.arrivals["radio"])
    print(f"\nLatency from exposure (camera stamp) to this probe's receipt, ms, {a.seconds:g} s real time\n")
    print(table(["stage", "messages", "p50", "p99", "max"], rows))
    print(f"\ncamera frames {len(frames)}, answered by a radio packet {answered} "
          f"({100 * answered / max(1, len(frames)):.2f} %)")
    if cpu0 and "cpu1" in locals():
        prow = []
        for n in pids:
            (c0, _), w0 = cpu0[n]
            (c1, rss), w1 = cpu1[n]
            prow.append([n, f"{100 * (c1 - c0) / (w1 - w0):.1f}", f"{rss:.0f}"])
        print("\nCPU and memory per node\n")
        print(table(["node", "CPU %", "RSS MB"], prow))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4))
    names = [s for s in stage_names if len(series[s])]
    ax.boxplot([series[s] for s in names], vert=False, showfliers=False)
    ax.set_yticks(range(1, len(names) + 1), names)
    ax.set_xlabel("ms after exposure")
    ax.set_title(f"Camera-to-radio latency per stage, full graph in real time ({a.seconds:g} s)")
    fig.tight_layout()
    fig.savefig(IMG / "bench_latency.png", dpi=110)
    progress(f"wrote {IMG / 'bench_latency.png'}")


if __name__ == "__main__":
    main()
