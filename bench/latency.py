"""Latency from the camera stamp through every stage, on the whole graph as separate processes.

    python bench/latency.py [--seconds 60] [--record] [--trace] [--profile]
    python bench/latency.py --clock lockstep [--seconds 60]

Real time (default): starts ./launch.sh --clock realtime, listens in this
process to every stage's output and takes, for each message, the DDS source
timestamp (the moment the stage's publisher wrote it, CLOCK_REALTIME), so the
figures do not depend on how quickly this probe gets to run. Each message's
camera stamp is mapped to its moment of exposure through /game/state's
monotonic_at_sim_zero (CLOCK_MONOTONIC is shared by all processes). Prints
p50 / p99 / max per stage and end to end (the radio packet), the fraction of
camera frames that became a radio packet, and CPU % and RSS per node (from
/proc), with the load average at start and end (other jobs share the
machine). Writes docs/img/bench_latency.png unless --no-plot.

--trace loads bench/trace/sitecustomize.py into every node (PYTHONPATH) and
prints, per node and input, how long messages waited in DDS and for the
executor, and how long each callback took; --profile adds a cProfile of every
node (bench/trace/*.prof under the run folder; slows Python about 2x).

Lockstep (--clock lockstep): the graph as fast as it goes; prints sim
seconds per wall second (from /clock's source timestamps), CPU % and RSS per
node, and the per-stage times after the camera frame's publication.
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import re
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import random


def _free_domain_id() -> int:
    """A ROS_DOMAIN_ID whose Fast DDS ports (7400 + 250 d ... + 249) no process has bound: the default pick
    (101 + pid % 100, bench/common.py) once met another engineer's graph on the same domain, and each
    graph received the other's messages."""
    bound = set()
    for f in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            for line in open(f).read().splitlines()[1:]:
                bound.add(int(line.split()[1].rsplit(":", 1)[1], 16))
        except OSError:
            pass
    free = [d for d in range(101, 233) if not any(7400 + 250 * d <= port < 7650 + 250 * d for port in bound)]
    return random.choice(free or [101 + os.getpid() % 100])


if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(_free_domain_id())

from common import ROOT, IMG, progress, pyplot, table  # noqa: E402, I001

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from std_msgs.msg import UInt8MultiArray

from cmsoccer_msgs_py import convert, radio, topics
from cmsoccer_msgs_py.bag import header_stamp_ns, realtime_minus_monotonic_ns
from cmsoccer_sim.latency import STAGES, camera_latencies, latency_rows, percentile as pct

NS = convert.NS
TICK = os.sysconf("SC_CLK_TCK")


def loadavg() -> str:
    return "load average " + " ".join(open("/proc/loadavg").read().split()[:3])


class Probe(Node):
    """Records, per stage, the DDS source timestamp (CLOCK_REALTIME ns) of the first message per camera stamp."""

    def __init__(self):
        super().__init__("latency_probe")
        self.zero_mono = None
        self.rtf = 1.0
        self.game = {}
        self.lock = threading.Lock()
        self.written = collections.defaultdict(dict)  # stage -> stamp ns -> source timestamp ns
        self.acks = set()
        self.clock = []  # (sim ns, source timestamp ns)
        deep = lambda q: QoSProfile(history=q.history, depth=200, reliability=q.reliability,  # noqa: E731
                                    durability=q.durability)
        for name, t in topics.latency_stages("yellow")[:-1]:
            self.create_subscription(t.type, t.name, lambda d, info, n=name: self.stamped(n, d, info),
                                     deep(t.qos), raw=True)
        self.create_subscription(topics.RADIO_TX.type, topics.RADIO_TX.name, self.on_radio, deep(topics.RADIO_TX.qos),
                                 raw=True)
        self.create_subscription(topics.GAME_STATE.type, topics.GAME_STATE.name, self.on_game,
                                 deep(topics.GAME_STATE.qos))
        self.create_subscription(topics.CLOCK.type, topics.CLOCK.name, self.on_clock, deep(topics.CLOCK.qos), raw=True)

    def stamped(self, stage, data, info):
        ns = header_stamp_ns(data)
        if ns is not None:
            with self.lock:
                self.written[stage].setdefault(ns, info["source_timestamp"])

    def on_radio(self, data, info):
        pkt, _ = radio.decode(bytes(deserialize_message(data, UInt8MultiArray).data))
        if pkt is not None:
            with self.lock:
                self.written["radio"].setdefault(pkt.stamp_ns, info["source_timestamp"])
                if pkt.ack_only:
                    self.acks.add(pkt.stamp_ns)

    def on_clock(self, data, info):
        ns = header_stamp_ns(data)
        if ns is not None:
            self.clock.append((ns, info["source_timestamp"]))

    def on_game(self, msg):
        v = convert.diagnostic_values(msg)
        self.game = v
        if "monotonic_at_sim_zero" in v:
            self.zero_mono, self.rtf = float(v["monotonic_at_sim_zero"]), float(v["real_time_factor"])


def proc_stats(pid):
    with open(f"/proc/{pid}/stat") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    cpu = (int(parts[11]) + int(parts[12])) / TICK
    with open(f"/proc/{pid}/status") as f:
        rss = int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1)) / 1024
    return cpu, rss


def trace_report(folder: Path) -> str:
    """Per node and input topic: delay from the upstream publish() to the callback, callback time (ms);
    timers; publish() calls."""
    out = []
    rows, trows, prows = [], [], []
    data = {f.stem.rsplit("-", 1)[0]: np.load(f, allow_pickle=False) for f in sorted(folder.glob("*.npz"))}
    published = collections.defaultdict(dict)  # topic -> stamp -> end of the publish() call
    for d in data.values():
        for topic, (stamp, _, t1) in zip(d["pub_topic"].tolist(), d["pub"].tolist()):
            if stamp >= 0:
                published[topic].setdefault(stamp, t1)
    for node, d in data.items():
        sub, st = d["sub"], d["sub_topic"]
        for topic in sorted(set(st.tolist())):
            s = sub[st == topic]
            s = s[len(s) // 10:]  # skip start-up
            if len(s) < 5:
                continue
            up = published.get(topic, {})
            wait = np.array([(e - up[k]) / 1e6 for k, e, _ in s.tolist() if k in up])
            run = (s[:, 2] - s[:, 1]) / 1e6
            rows.append([node, topic, len(s), f"{pct(wait, 50):.2f}", f"{pct(wait, 99):.2f}",
                         f"{np.median(run):.2f}", f"{pct(run, 99):.2f}", f"{run.sum() / 1e3:.2f}"])
        tm, tp = d["timer"], d["timer_period"]
        for period in sorted(set(tp.tolist())):
            s = tm[tp == period]
            s = s[len(s) // 10:]
            if len(s) < 5:
                continue
            run = (s[:, 2] - s[:, 1]) / 1e6
            trows.append([node, period, len(s), f"{np.median(run):.3f}", f"{pct(run, 99):.2f}", f"{run.max():.2f}",
                          f"{run.sum() / 1e3:.2f}"])
        pb, pt = d["pub"], d["pub_topic"]
        for topic in sorted(set(pt.tolist())):
            s = pb[pt == topic]
            s = s[len(s) // 10:]
            if len(s) < 5 or topic == "/parameter_events":
                continue
            run = (s[:, 2] - s[:, 1]) / 1e6
            prows.append([node, topic, len(s), f"{np.median(run):.3f}", f"{pct(run, 99):.2f}", f"{run.sum() / 1e3:.2f}"])
    out.append("Subscription callbacks (ms): wait = end of the upstream publish() -> callback entry (DDS and "
               "executor), run = the callback; total = s spent in it")
    out.append(table(["node", "topic", "n", "wait p50", "wait p99", "run p50", "run p99", "total s"], rows))
    out.append("\nTimer callbacks (ms)")
    out.append(table(["node", "period s", "n", "run p50", "run p99", "max", "total s"], trows))
    out.append("\npublish() calls (ms)")
    out.append(table(["node", "topic", "n", "p50", "p99", "total s"], prows))
    return "\n".join(out)


def plot(series, result) -> None:
    """docs/img/bench_latency.png: per stage, the distribution of ms after exposure (log axis)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4.4))
    names = [s for s in STAGES if len(series.get(s, []))]
    data = [np.maximum(np.asarray(series[s], float), 0.05) for s in names]
    ax.boxplot(data, vert=False, whis=(1, 99), showfliers=False)
    for k, d in enumerate(data, start=1):
        ax.plot([d.max()], [k], "k|", ms=9)
        ax.annotate(f"p50 {np.percentile(d, 50):.1f}, p99 {np.percentile(d, 99):.1f}, max {d.max():.0f}",
                    (d.max(), k), xytext=(6, -3), textcoords="offset points", fontsize=7)
    ax.set_xscale("log")
    ax.set_xlim(0.3, max(200.0, 4 * max(float(d.max()) for d in data)))
    ax.axvline(5, color="tab:green", lw=0.8, ls="--")
    ax.axvline(10, color="tab:red", lw=0.8, ls="--")
    ax.set_yticks(range(1, len(names) + 1), names)
    ax.invert_yaxis()
    ax.set_xlabel("ms after exposure, log scale (box p25-p75, line p50, whiskers p1-p99, | max; "
                  "dashed: 5 and 10 ms)", fontsize=8)
    ax.set_title(f"Camera-to-radio latency per stage, full graph in real time ({result['seconds']:g} s): "
                 f"{100 * result['answered_fraction']:.2f} % of frames answered\n"
                 f"{result['load_start']} at start, {result['load_end'].split('average ')[-1]} at end",
                 fontsize=9)
    ax.grid(axis="x", alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(IMG / "bench_latency.png", dpi=110)
    progress(f"wrote {IMG / 'bench_latency.png'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0, help="measured sim seconds (after the warm-up)")
    ap.add_argument("--warmup", type=float, default=5.0, help="sim seconds left out at the start")
    ap.add_argument("--clock", default="realtime", choices=("realtime", "lockstep"))
    ap.add_argument("--record", action="store_true", help="also run the bag recorder")
    ap.add_argument("--sched", choices=("none", "nice", "rt"), help="launch.sh --sched (default: launch.sh's)")
    ap.add_argument("--preset", choices=("ideal", "realistic"), help="launch.sh --preset (the sim's faults)")
    ap.add_argument("--trace", action="store_true", help="per-callback timing in every node (bench/trace)")
    ap.add_argument("--profile", action="store_true", help="with --trace: cProfile every node")
    ap.add_argument("--no-plot", action="store_true", help="do not write docs/img/bench_latency.png")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--label", default="", help="a name for this run in the output (A/B comparisons)")
    ap.add_argument("--replot", metavar="JSON", help="only redraw the figure from a --json file of a real-time run")
    ap.add_argument("--root", default=str(ROOT), help="run DIR/launch.sh: a copy of the tree with other code "
                    "(A/B against a baseline in the same session; its .venv may be a link to this one)")
    a = ap.parse_args()
    if a.replot:
        result = json.loads(Path(a.replot).read_text())
        plot({k: np.array(v) for k, v in result["series_ms"].items()}, result)
        return
    lockstep = a.clock == "lockstep"
    total = a.seconds + a.warmup + 1
    args = [str(Path(a.root) / "launch.sh"), "--clock", a.clock, "--duration", f"{total:g}"]
    if a.sched:
        args += ["--sched", a.sched]
    if a.preset:
        args += ["--preset", a.preset]
    if not a.record:
        args.append("--no-record")
    env = dict(os.environ)
    trace_dir = None
    if a.trace or a.profile:
        trace_dir = Path(tempfile.mkdtemp(prefix="cmsoccer_trace_"))
        env["PYTHONPATH"] = str(ROOT / "bench" / "trace") + os.pathsep + env.get("PYTHONPATH", "")
        env["CMSOCCER_TRACE_DIR"] = str(trace_dir)
        if a.profile:
            env["CMSOCCER_PROFILE"] = "1"
    load0 = loadavg()
    progress(f"{a.label} starting the graph: {' '.join(args[1:])} ({load0}, ROS_DOMAIN_ID "
             f"{os.environ['ROS_DOMAIN_ID']})")
    rclpy.init()
    probe = Probe()
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    launch = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    pids, lines = {}, []

    def read_output():
        for line in launch.stdout:
            lines.append(line)
            m = re.search(r"started (\S+) \(pid (\d+)", line)
            if m:
                pids[m.group(1)] = int(m.group(2))
    reader = threading.Thread(target=read_output, daemon=True)
    reader.start()
    cpu0 = cpu1 = None
    wall_mark = None
    while launch.poll() is None:
        time.sleep(0.05)
        sim_s = probe.clock[-1][0] / NS if probe.clock else 0.0
        if cpu0 is None and sim_s >= a.warmup and "sim" in pids:
            cpu0 = {n: (proc_stats(p), time.monotonic()) for n, p in pids.items()}
            progress(f"warm-up done, measuring {a.seconds:g} sim s")
            wall_mark = time.monotonic()
        if cpu0 is not None and cpu1 is None and sim_s >= a.warmup + a.seconds:
            try:
                cpu1 = {n: (proc_stats(p), time.monotonic()) for n, p in pids.items()}
            except (FileNotFoundError, ProcessLookupError):
                pass
        if wall_mark is not None and time.monotonic() - wall_mark > 10:
            wall_mark = time.monotonic()
            progress(f"sim {sim_s:.0f} s")
    reader.join(timeout=5)
    load1 = loadavg()
    executor.shutdown(timeout_sec=1)
    print("".join(lines[-3:]))
    from_ns, to_ns = round(a.warmup * NS), round((a.warmup + a.seconds) * NS)
    with probe.lock:
        written = {k: dict(v) for k, v in probe.written.items()}
    frames = sorted(ns for ns in written.get("camera", {}) if from_ns <= ns <= to_ns)
    result = {"label": a.label, "clock": a.clock, "seconds": a.seconds, "load_start": load0, "load_end": load1,
              "frames": len(frames)}
    if lockstep:
        ref, exposure = "publication of the camera frame (camera_info)", None
    else:
        assert probe.zero_mono is not None, "no /game/state with monotonic_at_sim_zero: was the sim in realtime mode?"
        ref, exposure = "exposure (the camera stamp)", (probe.zero_mono, probe.rtf, realtime_minus_monotonic_ns())
    series = camera_latencies(written, exposure, from_ns, to_ns)
    series = {st: series.get(st, np.zeros(0)) for st in STAGES}
    rows = latency_rows(series)
    print(f"\n{a.label} latency from {ref} to each stage's output (DDS source timestamp), ms, "
          f"{a.seconds:g} sim s, {a.clock}; {load0} at start, {load1} at end\n")
    print(table(["stage", "messages", "p50", "p99", "max"], rows))
    answered = [ns for ns in frames if ns in written.get("radio", {})]
    commanded = [ns for ns in answered if ns not in probe.acks]
    frac = len(answered) / max(1, len(frames))
    print(f"\ncamera frames {len(frames)}, answered by a radio packet {len(answered)} ({100 * frac:.2f} %; "
          f"{len(commanded)} with wheel speeds, {len(answered) - len(commanded)} ACK_ONLY by the 20/s rate limit)")
    result.update(stages={st: {"n": len(v), "p50": pct(v, 50), "p99": pct(v, 99),
                               "max": float(v.max()) if len(v) else float("nan")} for st, v in series.items()},
                  answered=len(answered), answered_fraction=frac)
    clk = [(s, w) for s, w in probe.clock if from_ns <= s <= to_ns]
    if len(clk) > 2:
        rate = (clk[-1][0] - clk[0][0]) / max(1, clk[-1][1] - clk[0][1])
        result["sim_s_per_wall_s"] = rate
        print(f"sim seconds per wall second: {rate:.2f} ({(clk[-1][0] - clk[0][0]) / NS:.1f} sim s in "
              f"{(clk[-1][1] - clk[0][1]) / NS:.1f} wall s)")
    g = probe.game
    keys = ("realtime_overruns", "camera_late", "radio_late", "timer_early", "lead_ms", "lockstep_timeouts",
            "camera_frames", "radio_packets", "radio_acks")
    print("sim: " + ", ".join(f"{k} {g.get(k)}" for k in keys if k in g))
    result["sim"] = {k: g.get(k) for k in keys if k in g}
    if cpu0 and cpu1:
        prow, per = [], {}
        for n in pids:
            if n not in cpu0 or n not in cpu1:
                continue
            (c0, _), w0 = cpu0[n]
            (c1, rss), w1 = cpu1[n]
            per[n] = {"cpu": 100 * (c1 - c0) / (w1 - w0), "rss": rss}
            prow.append([n, f"{per[n]['cpu']:.1f}", f"{rss:.0f}"])
        prow.append(["all nodes", f"{sum(v['cpu'] for v in per.values()):.1f}",
                     f"{sum(v['rss'] for v in per.values()):.0f}"])
        result["nodes"] = per
        print(f"\nCPU (% of one core) and memory per node ({load1})\n")
        print(table(["node", "CPU %", "RSS MB"], prow))
    if trace_dir is not None:
        time.sleep(1.0)
        print(f"\nPer-callback trace ({trace_dir})\n")
        print(trace_report(trace_dir))
    if a.json:
        result["series_ms"] = {st: [round(float(x), 3) for x in v] for st, v in series.items()}
        Path(a.json).write_text(json.dumps(result, indent=1))
    if not a.no_plot and not lockstep:
        plot(series, result)
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
