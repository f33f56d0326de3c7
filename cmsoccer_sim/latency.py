"""Latency from the camera stamp to each stage's output. Pure (numpy only).

Every message derived from a camera frame carries that frame's stamp, and
each stage's output has a moment it was written: the DDS source timestamp
(CLOCK_REALTIME ns; bench/latency.py's probe takes it live, bag_recorder
keeps it as the bag's publish_time). Given, per stage, the first such moment
for each camera stamp, these functions give the latency per stage:

* in real time, from the frame's moment of exposure: the simulator's camera
  stamp t maps to CLOCK_MONOTONIC as monotonic_at_sim_zero + t / rtf
  (/game/state), and CLOCK_MONOTONIC to CLOCK_REALTIME by the offset between
  the two clocks (`cmsoccer_msgs_py.bag.realtime_minus_monotonic_ns`, measured where
  the source timestamps were taken; a bag keeps it in its custom_data);
* in lockstep (sim time does not follow the wall clock), from the
  publication of the camera frame itself (its camera_info's source time).
"""
from __future__ import annotations

from typing import Callable, Mapping, Optional

import numpy as np

NS = 1_000_000_000
# The stages in path order (their topics: cmsoccer_msgs_py.topics.latency_stages);
# ball_filter and team are off the camera-to-radio path.
STAGES = ("camera", "vision", "ball_filter", "team") + tuple(f"controller_{i}" for i in range(5)) + ("radio",)


def exposure_ns(stamp_ns: int, monotonic_at_sim_zero_s: float, real_time_factor: float,
                realtime_minus_monotonic: int) -> float:
    """The CLOCK_REALTIME moment (ns) a real-time camera frame stamped `stamp_ns` was exposed."""
    return monotonic_at_sim_zero_s * NS + stamp_ns / real_time_factor + realtime_minus_monotonic


def stage_latencies(written: Mapping[str, Mapping[int, int]], reference: Callable[[int], Optional[float]],
                    start_ns: int = 0, end_ns: Optional[int] = None) -> dict[str, np.ndarray]:
    """Per stage, the latencies (ms) of its outputs: written[stage][stamp] - reference(stamp), for the
    camera stamps in [start_ns, end_ns]. reference(stamp) is None when it is unknown for that stamp
    (the output is then left out)."""
    out = {}
    for st, by_stamp in written.items():
        lat = []
        for ns, src in by_stamp.items():
            if ns < start_ns or (end_ns is not None and ns > end_ns):
                continue
            ref = reference(ns)
            if ref is not None:
                lat.append((src - ref) / 1e6)
        out[st] = np.array(lat, dtype=float)
    return out


def camera_latencies(written: Mapping[str, Mapping[int, int]], exposure: Optional[tuple] = None,
                     start_ns: int = 0, end_ns: Optional[int] = None) -> dict[str, np.ndarray]:
    """`stage_latencies` from the camera frame: with exposure = (monotonic_at_sim_zero s, real-time
    factor, realtime_minus_monotonic ns) from its exposure (real time), else from its publication,
    written["camera"] (lockstep; the camera stage itself is then left out)."""
    if exposure is not None:
        return stage_latencies(written, lambda ns: exposure_ns(ns, *exposure), start_ns, end_ns)
    base = written.get("camera", {})
    return stage_latencies({st: v for st, v in written.items() if st != "camera"}, base.get, start_ns, end_ns)


def percentile(x, q: float) -> float:
    return float(np.percentile(x, q)) if len(x) else float("nan")


def latency_rows(series: Mapping[str, np.ndarray]) -> list[list]:
    """Table rows [stage, messages, p50, p99, max] (ms, 2 decimals) in STAGES order, then any other stage."""
    names = [s for s in STAGES if s in series] + sorted(s for s in series if s not in STAGES)
    return [[st, len(series[st]), f"{percentile(series[st], 50):.2f}", f"{percentile(series[st], 99):.2f}",
             f"{series[st].max():.2f}"] for st in names if len(series[st])]
