"""Per-callback timing inside every node of a launch.sh graph (bench/latency.py --trace).

Python imports this module at start-up when bench/trace is on PYTHONPATH;
it does nothing unless CMSOCCER_TRACE_DIR is set. It wraps rclpy's own
Node.create_subscription / create_timer / create_publisher so that each
process records, in CLOCK_REALTIME ns (the clock of DDS's source
timestamps):

- every subscription callback: topic, the message's camera stamp, callback
  entry and exit (the delay since the upstream publish() comes from that
  publisher's record of the same topic and stamp);
- every publish: topic, stamp, before and after the call;
- every timer callback: its period, entry and exit.

At exit it writes <dir>/<node>-<pid>.npz. With CMSOCCER_PROFILE=1 it also
runs cProfile over the whole process and writes <node>-<pid>.prof (cProfile
slows Python code about twofold: use it for where the time goes, not for
latency figures). Nothing here changes what a node does; it is bench code,
never loaded by the nodes themselves.
"""
from __future__ import annotations

import atexit
import inspect
import os
import sys
import time

_DIR = os.environ.get("CMSOCCER_TRACE_DIR")


def _install() -> None:
    import numpy as np
    from rclpy.node import Node

    now = time.time_ns
    subs, pubs, timers = [], [], []
    names = []

    def stamp_of(msg) -> int:
        try:
            h = getattr(msg, "header", None)
            s = h.stamp if h is not None else getattr(msg, "clock", None)
            if s is not None:
                return s.sec * 1_000_000_000 + s.nanosec
            data = msg if isinstance(msg, (bytes, bytearray)) else getattr(msg, "data", None)
            if data is not None and len(data) >= 14 and bytes(data[:2]) == b"CM":  # a radio packet
                return int.from_bytes(bytes(data[6:14]), "little")
            if isinstance(msg, (bytes, bytearray)) and len(msg) >= 12:  # raw CDR: header first
                return int.from_bytes(msg[4:8], "little") * 1_000_000_000 + int.from_bytes(msg[8:12], "little")
        except Exception:  # noqa: BLE001  (tracing must never break a node)
            pass
        return -1

    orig_sub, orig_pub, orig_timer = Node.create_subscription, Node.create_publisher, Node.create_timer

    def create_subscription(self, msg_type, topic, callback, qos_profile, **kw):
        # The same arity as the node's callback: rclpy passes message info to a two-argument one (the
        # recorder's, on the SingleThreadedExecutor), none to a one-argument one.
        if not names:
            names.append(self.get_fully_qualified_name())
        cell = [topic]

        def traced(msg, *info):
            t0 = now()
            try:
                callback(msg, *info)
            finally:
                subs.append((cell[0], stamp_of(msg), t0, now()))
        try:
            inspect.signature(callback).bind(object())
            wrapper = lambda msg: traced(msg)  # noqa: E731
        except TypeError:
            wrapper = lambda msg, info: traced(msg, info)  # noqa: E731
        sub = orig_sub(self, msg_type, topic, wrapper, qos_profile, **kw)
        cell[0] = sub.topic_name
        return sub

    def create_publisher(self, msg_type, topic, qos_profile, **kw):
        pub = orig_pub(self, msg_type, topic, qos_profile, **kw)
        inner = pub.publish
        name = pub.topic_name

        def publish(msg):
            t0 = now()
            inner(msg)
            pubs.append((name, stamp_of(msg), t0, now()))
        pub.publish = publish
        return pub

    def create_timer(self, period, callback, *a, **kw):
        def traced():
            t0 = now()
            try:
                callback()
            finally:
                timers.append((str(period), -1, t0, now()))
        return orig_timer(self, period, traced, *a, **kw)

    Node.create_subscription, Node.create_publisher, Node.create_timer = (create_subscription, create_publisher,
                                                                          create_timer)
    prof = None
    if os.environ.get("CMSOCCER_PROFILE"):
        import cProfile
        prof = cProfile.Profile()
        prof.enable()

    def dump() -> None:
        node = (names[0] if names else os.path.basename(sys.argv[0])).strip("/").replace("/", ".") or "node"
        base = os.path.join(_DIR, f"{node}-{os.getpid()}")
        if prof is not None:
            prof.disable()
            prof.dump_stats(base + ".prof")

        def arr(rows, n):
            topics = np.array([r[0] for r in rows], dtype=object) if rows else np.zeros(0, dtype=object)
            nums = np.array([r[1:] for r in rows], dtype=np.int64).reshape(-1, n)
            return topics, nums
        st, sn = arr(subs, 3)
        pt, pn = arr(pubs, 3)
        tt, tn = arr(timers, 3)
        np.savez(base + ".npz", sub_topic=st.astype(str), sub=sn, pub_topic=pt.astype(str), pub=pn,
                 timer_period=tt.astype(str), timer=tn)
    atexit.register(dump)


if _DIR:
    _install()
