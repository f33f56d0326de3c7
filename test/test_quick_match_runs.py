"""bench/quick_match.py's runs: a stopped run keeps its finished matches, and saved outputs are read back."""
import multiprocessing
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import quick_match as qm  # noqa: E402

TABLE = """# at abc1234: python bench/quick_match.py --minutes 5 --seeds 7-8 --jobs 1 --selectors paper

5 sim minutes per match, quick (no ROS, true state), opponent 'mix'

| selector | seed | for | against | diff/10min | passes | completed | shots | shots against | poss. | opp. poss. | wall s |
|----------|------|-----|---------|------------|--------|-----------|-------|---------------|-------|------------|--------|
| paper    | 7    | 3   | 1       | +4.0       | 120    | 40        | 10    | 12            | 50%   | 50%        | 60     |
| paper    | 8    | 0   | 2       | -4.0       | 110    | 30        | 5     | 20            | 40%   | 60%        | 55     |

| selector | matches | goals for | against | diff / 10 min (mean +- s.e.) |
|----------|---------|-----------|---------|------------------------------|
| paper    | 2       | 3         | 3       | +0.00 +- 4.00                |
"""

PROGRESS = """# at abc1234: python bench/quick_match.py --minutes 5 --seeds 737-928 --jobs 1 --selectors always_shoot
# stopped after 2 matches: its progress lines
[08:19:48] always_shoot seed 737: 1 min, yellow 1 - blue 0 (11 s wall)
[08:20:31] always_shoot seed 737: 2-1 in 43 s wall; chosen: shoot 100%
[08:21:20] always_shoot seed 738: 0-3 in 49 s wall; chosen: shoot 100%
[08:21:29] always_shoot seed 739: 1 min, yellow 0 - blue 0 (9 s wall)
"""


def one_job(job):
    """A stand-in for one match (module level, so that a process pool can run it)."""
    if job == "bad":
        raise ValueError("no such seed")
    return {"job": job}


def test_a_stopped_run_keeps_the_matches_it_finished():
    def one(job):
        if job == 3:
            raise KeyboardInterrupt
        return {"job": job}
    assert qm.play_all([1, 2, 3, 4], 1, one) == ([{"job": 1}, {"job": 2}], [])
    assert qm.play_all([1, 2], 1, one) == ([{"job": 1}, {"job": 2}], [])


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failed_match_is_reported_and_the_others_kept_in_order(workers):
    # spawn, not fork: the test process may hold other tests' threads (rclpy's)
    results, failed = qm.play_all([1, "bad", 3, 4], workers, one_job, multiprocessing.get_context("spawn"))
    assert results == [{"job": 1}, {"job": 3}, {"job": 4}]
    assert failed == [(1, "ValueError: no such seed")]


def test_saved_tables_are_read_back(tmp_path):
    f = tmp_path / "run.txt"
    f.write_text(TABLE)
    rows, results, duration = qm.rows_from_output([f])
    assert duration == 300.0 and len(rows) == 2                    # the totals table is not a match
    assert [(r["selector"], r["seed"], r["score"]["yellow"], r["score"]["blue"]) for r in results] == [
        ("paper", 7, 3, 1), ("paper", 8, 0, 2)]


def test_a_stopped_runs_progress_lines_are_read_back(tmp_path):
    """Runs stopped before their tables: each finished match's progress line, the length from the
    header's --minutes; the one-minute lines and the unfinished match are not matches."""
    f = tmp_path / "stopped.txt"
    f.write_text(PROGRESS)
    rows, results, duration = qm.rows_from_output([f])
    assert duration == 300.0
    assert [(r["seed"], r["score"]["yellow"], r["score"]["blue"]) for r in results] == [(737, 2, 1), (738, 0, 3)]
    assert [row[:5] for row in rows] == [["always_shoot", "737", "2", "1", "+2.0"],
                                         ["always_shoot", "738", "0", "3", "-6.0"]]
    assert qm.per_10_min(results[1]) == pytest.approx(-6.0)
    # both kinds of file read together: every match of each
    g = tmp_path / "run.txt"
    g.write_text(TABLE)
    assert len(qm.rows_from_output([f, g])[1]) == 4


def test_a_file_without_a_match_length_is_refused(tmp_path):
    f = tmp_path / "bare.txt"
    f.write_text(PROGRESS.split("\n", 1)[1])                        # no header: no --minutes
    with pytest.raises(SystemExit, match="minutes"):
        qm.rows_from_output([f])


@pytest.mark.parametrize("header, minutes", [
    ("# at abc: python bench/quick_match.py --minutes=2.5 --seeds 1-3", 2.5),
    ("# at abc: python bench/quick_match.py --seeds 1-3", qm.DEFAULT_MINUTES),   # the default length
    ("# a note, no command", None)])
def test_the_match_length_of_a_header_command(header, minutes):
    assert qm.command_minutes(header + "\n[08:20:31] paper seed 1: 2-1 in 43 s wall\n") == minutes


def test_a_file_with_a_table_is_read_from_its_table_alone(tmp_path):
    """A run stopped after this change prints its tables under its progress lines: read once."""
    f = tmp_path / "both.txt"
    f.write_text(PROGRESS.replace("always_shoot", "paper").replace("737", "7").replace("738", "8") + TABLE)
    rows, results, _ = qm.rows_from_output([f])
    assert [(r["seed"], r["score"]["yellow"]) for r in results] == [(7, 3), (8, 0)]
