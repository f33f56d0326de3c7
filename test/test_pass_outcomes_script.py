"""bench/pass_outcomes.py --horizon: how often our goal followed each kind of action."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import pass_outcomes as po  # noqa: E402

HEADER = "selector,seed,action,pr,result,length,back,next_goal\n"


def test_goal_within_counts_per_selector_direction_and_length(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text(HEADER + "\n".join([
        "paper,1,shoot,0.3,missed,nan,nan,4.0",
        "paper,1,shoot,0.3,missed,nan,nan,inf",
        "paper,1,pass,0.6,lost,0.2,0.1,9.0",        # back, 0-0.3 m, our goal 9 s later
        "paper,2,pass,0.6,received,0.7,-0.3,12.0",  # forward, 0.6-1 m, too late
        "always_shoot,2,shoot,0.3,scored,nan,nan,0.5"]) + "\n")
    got = {g: (n, k) for g, n, k in po.goal_within([str(p)], 10.0)}
    assert got["paper: shoot"] == (2, 1) and got["always_shoot: shoot"] == (1, 1)
    assert got["paper: pass"] == (2, 1)
    assert got["paper: pass back"] == (1, 1) and got["paper: pass forward"] == (1, 0)
    assert got["paper: pass 0-0.3 m"] == (1, 1) and got["paper: pass 0.6-1 m"] == (1, 0)


def test_goal_within_needs_the_next_goal_column(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("selector,seed,action,pr,result\npaper,1,shoot,0.3,missed\n")
    with pytest.raises(SystemExit, match="next_goal"):
        po.goal_within([str(p)], 10.0)
