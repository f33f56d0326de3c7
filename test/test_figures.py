"""The paper figures are drawn from bags: record two short Fig. 3a-like runs, read them back, draw.

One lockstep graph as bench/figures.py builds it (SimNode, VisionTrackerNode,
MotionControllerNode, RadioBridgeNode, the bench's truth node) with the real
BagRecorderNode and the run marker in its executor; two StillBallTrials of
0.5 sim s each. Sim time only: the wall-clock timeouts are safety nets.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"
sys.path.insert(0, str(BENCH))

import figure_bags  # noqa: E402
import figures  # noqa: E402

from cmsoccer_msgs_py import bag  # noqa: E402
from cmsoccer_msgs_py.field import BALL_RADIUS  # noqa: E402

STARTS = [(0.30, 0.10, math.radians(170.0)), (-0.25, -0.15, math.radians(20.0))]
LIMIT = 0.5


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("figbags")
    trials = []
    for s in STARTS:
        tr = figures.StillBallTrial(s, (0.0, 0.0), 0.0)
        tr.limit = LIMIT
        trials.append(tr)
    runs = [figures.RunSpec(f"start{i}", tr, figures.still_ball_info) for i, tr in enumerate(trials)]
    path = figures.record(folder / "fig3a.mcap", "fig3a", runs, seed=3, weights_file=figures.WEIGHTS_FILE)
    return {"path": path, "trials": trials, "folder": folder}


def test_the_bag_is_the_recorders_with_the_figure_topics_and_no_images(recorded):
    path = recorded["path"]
    assert path.exists() and not list(recorded["folder"].glob(".recording-*"))   # moved, staging folder gone
    counts = bag.bag_summary(path).statistics.channel_message_counts
    chans = {c.id: c.topic for c in bag.bag_summary(path).channels.values()}
    n = {chans[k]: v for k, v in counts.items()}
    for topic in ("/clock", "/sim/truth/yellow", "/sim/truth/blue", "/sim/truth/ball", "/vision/yellow",
                  "/vision/blue", "/yellow/robot_0/target", "/yellow/robot_0/cmd_vel", "/radio/tx"):
        assert n.get(topic, 0) > 0, topic
    assert n[figure_bags.RUN_TOPIC] == 2
    assert "/camera/image_raw" not in n and "/camera/camera_info" not in n
    assert path.stat().st_size < 300_000


def test_runs_from_the_bag_match_the_truth_the_trials_saw(recorded):
    runs = figure_bags.load_runs(recorded["path"])
    assert [r.name for r in runs] == ["start0", "start1"] and all(r.figure == "fig3a" for r in runs)
    for run, tr in zip(runs, recorded["trials"]):
        live = np.array(tr.traj)                       # (t, x, y, phi) from /sim/truth, collected live
        assert run.robot.shape == live.shape and len(live) >= int(LIMIT * 30)
        np.testing.assert_allclose(run.robot, live, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.column_stack([run.t, run.ball[:, :2]]), np.array(tr.ball_traj),
                                   rtol=0, atol=1e-9)
        assert run.t[0] == 0.0 and run.t_end_ns - run.t0_ns == round(live[-1, 0] * 1e9)
        assert run.info["start"] == pytest.approx(list(tr.robot)) and run.info["t_touch"] == tr.t_touch
        # the truth at t = 0 is where the trial placed the robot and the ball
        assert np.hypot(*(run.ours[0, 0, :2] - tr.robot[:2])) < 0.02
        assert np.hypot(*run.ball[0, :2]) < BALL_RADIUS
        # the recorded target after t = 0 is the ball's position with theta* = 0
        assert len(run.targets) and np.allclose(run.targets[-1, 1:], [0.0, 0.0, 0.0], atol=1e-9)
    assert runs[0].t_end_ns < runs[1].t0_ns


def test_the_figure_is_drawn_from_the_bag(recorded, tmp_path):
    [png] = figure_bags.draw_from_bags(recorded["folder"], tmp_path, ["fig3a"])
    assert png == tmp_path / "fig3a_orientation.png"
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
