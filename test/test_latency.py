"""Latency per stage from camera stamps and source timestamps (cmsoccer_sim.latency, the report's use of it)."""
from __future__ import annotations

import math

import numpy as np

from cmsoccer_sim import latency, report

NS = latency.NS
MS = 1_000_000


def test_exposure_maps_a_stamp_through_the_monotonic_start_and_the_clock_offset():
    assert latency.exposure_ns(2 * NS, 100.0, 1.0, 7 * NS) == 109 * NS
    assert latency.exposure_ns(2 * NS, 100.0, 0.5, 0) == 104 * NS  # half speed: 2 sim s took 4 wall s


def test_stage_latencies_in_ms_inside_the_window_and_only_with_a_reference():
    written = {"vision": {0: 3 * MS, NS: NS + 5 * MS, 2 * NS: 2 * NS + 1 * MS}, "radio": {NS: NS + 9 * MS}}
    series = latency.stage_latencies(written, lambda ns: ns if ns != 2 * NS else None, start_ns=NS // 2)
    assert series["vision"].tolist() == [5.0]        # stamp 0 before the window, 2 s without a reference
    assert series["radio"].tolist() == [9.0]
    rows = latency.latency_rows({"radio": series["radio"], "vision": np.array([1.0, 2.0, 3.0]),
                                 "team": np.zeros(0)})
    assert [r[0] for r in rows] == ["vision", "radio"]  # path order, empty stages left out
    assert rows[0] == ["vision", 3, "2.00", "2.98", "3.00"]
    assert math.isnan(latency.percentile([], 50))


def test_report_latency_from_exposure_in_real_time_and_from_the_camera_in_lockstep():
    offset, zero = 5 * NS, 1000.0  # CLOCK_REALTIME - CLOCK_MONOTONIC; sim time 0 at monotonic 1000 s
    stamps = [k * NS // 30 for k in range(30)]
    expo = {s: latency.exposure_ns(s, zero, 1.0, offset) for s in stamps}
    written = {"camera": {s: expo[s] + 1 * MS for s in stamps},
               "vision": {s: expo[s] + 4 * MS for s in stamps},
               "radio": {s: expo[s] + 8 * MS for s in stamps}}
    d = {"written": written, "clock_offset_ns": offset,
         "games": [{"monotonic_at_sim_zero": f"{zero:.6f}", "real_time_factor": 1.0}]}
    ref, series = report.stage_latency(d)
    assert ref == "exposure"
    assert np.allclose(series["vision"], 4.0, atol=1e-3) and np.allclose(series["radio"], 8.0, atol=1e-3)
    s = report.latency_summary(d)
    assert s["stages"]["radio"]["p50"] == 8.0 and s["stages"]["camera"]["n"] == 30
    # Lockstep: no monotonic start; from the camera frame's publication, the camera stage itself left out.
    ref, series = report.stage_latency(dict(d, games=[{}]))
    assert ref == "publication" and "camera" not in series
    assert np.allclose(series["vision"], 3.0) and np.allclose(series["radio"], 7.0)
    # A bag of an older recorder (publish_time = the header stamp, no clock offset): nothing.
    assert report.stage_latency(dict(d, clock_offset_ns=None)) == ("", {})
