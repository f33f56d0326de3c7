"""bench/sequential.py: group-sequential boundaries for a confirmation run looked at twice."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import sequential as sq  # noqa: E402


def test_one_look_at_the_end_is_the_fixed_one_sided_bound():
    assert sq.obf_spent(1.0, 0.05) == pytest.approx(0.05)
    assert sq.boundaries([1.0]) == pytest.approx([1.6449], abs=1e-4)


def test_two_looks_match_the_published_obrien_fleming_table():
    # Lan-DeMets O'Brien-Fleming, one-sided 0.025, looks at half and at the end: 2.963, 1.969
    assert sq.boundaries([0.5, 1.0], 0.025) == pytest.approx([2.963, 1.969], abs=2e-3)


def test_the_two_boundaries_hold_the_overall_alpha_with_no_real_difference():
    t1 = 0.4
    c1, c2 = sq.boundaries([t1, 1.0])
    rng = np.random.default_rng(7)
    first, rest = rng.standard_normal((2, 400_000))
    z1 = first  # the first look's z; the last one's adds the later seeds' independent part
    z2 = np.sqrt(t1) * first + np.sqrt(1.0 - t1) * rest
    crossed = (z1 >= c1) | (z2 >= c2)
    assert crossed.mean() == pytest.approx(0.05, abs=0.003)
    assert (z1 >= c1).mean() == pytest.approx(sq.obf_spent(t1), abs=0.001)


def test_bad_looks_are_refused():
    with pytest.raises(ValueError):
        sq.boundaries([0.6, 0.4])
    with pytest.raises(ValueError):
        sq.boundaries([0.2, 0.5, 1.0])
    with pytest.raises(ValueError):
        sq.obf_spent(0.0)
