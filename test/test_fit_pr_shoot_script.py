"""bench/fit_pr_shoot.py: which shots it reads and how it labels them."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import fit_pr_shoot as fps  # noqa: E402

HEADER = "selector,seed,action,pr,result,width,distance,next_goal\n"


def write(tmp_path, rows, header=HEADER):
    p = tmp_path / "a.csv"
    p.write_text(header + "".join(r + "\n" for r in rows))
    return str(p)


def test_the_label_is_quick_matchs_judgement_or_the_next_goal_within_the_horizon(tmp_path):
    path = write(tmp_path, ["paper,1,shoot,0.3,scored,0.1,0.5,1.5",
                            "paper,1,shoot,0.2,missed,0.0,2.0,7.0",    # a goal 7 s later, after our touches
                            "paper,2,shoot,0.2,missed,0.0,2.5,inf",
                            "paper,2,pass,0.6,received,nan,nan,3.0",   # passes are not shots
                            "paper,3,shoot,0.2,missed,nan,nan,1.0"])   # no features: skipped
    seeds, w, d, y = fps.read_shots([path])
    assert list(seeds) == [1, 1, 2] and list(y) == [True, False, False]
    assert list(fps.read_shots([path], horizon=10.0)[3]) == [True, True, False]
    assert list(fps.read_shots([path], horizon=5.0)[3]) == [True, False, False]


def test_a_horizon_needs_the_next_goal_column(tmp_path):
    path = write(tmp_path, ["paper,1,shoot,0.3,scored,0.1,0.5"], header=HEADER.replace(",next_goal", ""))
    assert len(fps.read_shots([path])[3]) == 1
    with pytest.raises(SystemExit, match="next_goal"):
        fps.read_shots([path], horizon=10.0)
