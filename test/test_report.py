"""The match report on the committed sample bag (a 10 s lockstep run of the whole graph)."""
from __future__ import annotations

from pathlib import Path

from cmsoccer_sim import report

SAMPLE = Path(__file__).resolve().parents[1] / "bags" / "sample.mcap"


def test_report_writes_png_and_summary(tmp_path):
    assert report.main([str(SAMPLE), "--out", str(tmp_path / "r")]) == 0
    png, txt = tmp_path / "r.png", tmp_path / "r.txt"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    text = txt.read_text()
    for word in ("score: yellow", "possession", "passes", "shots", "radio commands per second", "camera frames"):
        assert word in text


def test_summary_figures_are_consistent():
    d = report.load(SAMPLE)
    s = report.summary(d)
    assert 9.5 < s["duration_s"] <= 10.1
    assert s["camera_frames"] >= 300
    assert s["frames_answered_by_radio"] == s["camera_frames"]      # every frame answered in lockstep
    assert all(19.0 <= v <= 21.0 for v in s["radio_commands_per_s"].values())   # the 20 Hz radio
    assert 0.0 <= sum(s["possession"].values()) <= 1.0 + 1e-9   # before the first touch the ball is nobody's


def test_report_rejects_a_bag_without_truth(tmp_path):
    bad = tmp_path / "empty.mcap"
    bad.write_bytes(b"not an mcap file")
    assert report.main([str(bad)]) == 1
