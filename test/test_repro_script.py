"""bench/repro.py's comparison: which trials of a run differ from run 1's, and from which frame."""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import repro  # noqa: E402

STATS = {"lockstep_timeouts": 0, "deadline_flushes": 0, "late_bench_frames": 9, "frames": 9, "wall_s": 1.0}


def trial(i, traj, success=True, ages=None):
    return {"trial": i, "success": success, "traj": traj, "ages": ages or {"1": len(traj)}}


def write(path, trials):
    with open(path, "w") as f:
        for t in trials:
            f.write(json.dumps(t) + "\n")
        f.write(json.dumps({"stats": STATS}) + "\n")
    return str(path)


A = [[0.0, 0.1, 0.2, 0.3], [1 / 30, 0.11, 0.2, 0.3]]


def test_first_difference():
    assert repro.first_difference(A, A) is None
    b = [A[0], [1 / 30, 0.11, 0.2, 0.3000000001]]
    assert repro.first_difference(A, b) == (1, 1 / 30)
    assert repro.first_difference(A, A[:1]) == (1, 1 / 30)   # one run stopped the trial a frame earlier


def test_identical_runs_differ_nowhere(tmp_path):
    one = write(tmp_path / "1.jsonl", [trial(0, A), trial(1, A, success=False, ages={"0": 1, "1": 3})])
    two = write(tmp_path / "2.jsonl", [trial(0, A), trial(1, A, success=False, ages={"0": 1, "1": 3})])
    rows, bad = repro.compare([repro.load(one), repro.load(two)])
    assert bad == {}
    assert rows[0][:4] == [1, 2, 1, "-"] and rows[1][:4] == [2, 2, 1, 0]
    assert rows[1][4] == "0: 16.7 %, 1: 83.3 %"      # the target ages, pooled over the trials


def test_a_differing_trial_is_found_with_its_first_frame(tmp_path):
    changed = [A[0], [1 / 30, 0.12, 0.2, 0.3]]
    one = write(tmp_path / "1.jsonl", [trial(0, A), trial(1, A)])
    two = write(tmp_path / "2.jsonl", [trial(0, A), trial(1, changed)])
    three = write(tmp_path / "3.jsonl", [trial(0, A), trial(1, A)])
    rows, bad = repro.compare([repro.load(p) for p in (one, two, three)])
    assert bad == {2: [(1, (1, 1 / 30))]}
    assert [r[3] for r in rows] == ["-", 1, 0]


def test_a_run_with_fewer_trials_differs(tmp_path):
    one = write(tmp_path / "1.jsonl", [trial(0, A), trial(1, A)])
    two = write(tmp_path / "2.jsonl", [trial(0, A)])
    _, bad = repro.compare([repro.load(one), repro.load(two)])
    assert bad == {2: [(1, None)]}
