"""What one DDS hop costs here: a two-process ping-pong of TwistStamped per Fast DDS transport.

    python bench/dds_pingpong.py [--n 400] [--transports DEFAULT,UDPv4,SHM] [--sched none|rt]

For each transport (FASTDDS_BUILTIN_TRANSPORTS), an echo process sends every
/ping straight back as /pong; this process sends a ping 30 times a second
(as the camera frames come) carrying its CLOCK_MONOTONIC send time and
records the round trip when the pong arrives. Both run rclpy's
EventsExecutor in a spin_once loop, as the nodes do (cmsoccer_msgs_py.runner;
EventsExecutor.spin() itself spun at 100 % CPU here, rclpy 7.1). Prints p50 /
p99 / max per transport; the first row (DEFAULT, what the graph uses) is the
baseline of the others. One hop of the graph costs about half a round trip
before any callback runs.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

from common import progress, table  # noqa: I001

QOS_DEPTH = 1
RATE = 30.0


def _node_main(role: str, n: int, seconds: float) -> None:
    import rclpy
    from geometry_msgs.msg import TwistStamped
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    qos = QoSProfile(depth=QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
    rclpy.init()
    node = Node(f"pingpong_{role}")
    trips: list[int] = []
    if role == "echo":
        pub = node.create_publisher(TwistStamped, "pong", qos)
        node.create_subscription(TwistStamped, "ping", pub.publish, qos)
    else:
        pub = node.create_publisher(TwistStamped, "ping", qos)
        node.create_subscription(TwistStamped, "pong",
                                 lambda m: trips.append(time.monotonic_ns() - int(m.twist.linear.x)), qos)

        def ping():
            m = TwistStamped()
            m.twist.linear.x = float(time.monotonic_ns())  # exact below 2**53 ns (104 days of uptime)
            pub.publish(m)
        node.create_timer(1.0 / RATE, ping)
    executor = EventsExecutor()
    executor.add_node(node)
    end = time.monotonic() + seconds
    while time.monotonic() < end and len(trips) < n:
        executor.spin_once(timeout_sec=0.1)
    if role == "ping":
        print(" ".join(str(t) for t in trips), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def measure(transport: str, n: int, sched: str, domain: int) -> np.ndarray:
    env = dict(os.environ, FASTDDS_BUILTIN_TRANSPORTS=transport, ROS_DOMAIN_ID=str(domain))
    prefix = ["chrt", "-f", "10"] if sched == "rt" else []
    seconds = n / RATE + 15.0
    me = [sys.executable, os.path.abspath(__file__), "--role"]
    echo = subprocess.Popen(prefix + me + ["echo", "--n", str(n), "--seconds", str(seconds + 5)], env=env,
                            stdout=subprocess.DEVNULL)
    try:
        time.sleep(1.0)
        out = subprocess.run(prefix + me + ["ping", "--n", str(n), "--seconds", str(seconds)], env=env,
                             capture_output=True, text=True, timeout=seconds + 30).stdout
    finally:
        echo.kill()
        echo.wait()
    trips = np.array([int(t) for t in out.split()], dtype=float) / 1e6
    return trips[min(50, len(trips) // 4):]  # after discovery and the first, slower, messages


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=400, help="round trips per transport")
    ap.add_argument("--transports", default="DEFAULT,UDPv4,SHM")
    ap.add_argument("--sched", default="none", choices=("none", "rt"), help="rt: both at SCHED_FIFO 10")
    ap.add_argument("--role", choices=("echo", "ping"), help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, default=30.0, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.role:
        return _node_main(a.role, a.n, a.seconds)
    domain = int(os.environ.get("ROS_DOMAIN_ID") or 1 + os.getpid() % 100)  # 0..101 is safe on Linux
    rows, base = [], None
    load = " ".join(open("/proc/loadavg").read().split()[:3])
    for k, transport in enumerate(a.transports.split(",")):
        progress(f"{transport}: {a.n} round trips at {RATE:g} Hz")
        ms = measure(transport, a.n, a.sched, domain)
        if len(ms) == 0:
            rows.append([transport, 0, "-", "-", "-", "-"])
            continue
        p50 = float(np.median(ms))
        base = p50 if base is None else base
        rows.append([transport, len(ms), f"{p50:.3f}", f"{np.percentile(ms, 99):.3f}", f"{ms.max():.2f}",
                     "baseline" if k == 0 else f"{p50 - base:+.3f}"])
    print(f"\nround trip ms, TwistStamped, {a.sched} scheduling, load average {load} at the start")
    print(table(["transport", "round trips", "p50", "p99", "max", "p50 vs first"], rows))


if __name__ == "__main__":
    main()
