"""bench/quick_match_groups.py: per-selector totals and the paper's edge paired by seed."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import quick_match_groups as qg  # noqa: E402


def match(selector, seed, gf, ga):
    return dict(selector=selector, seed=seed, score={"yellow": gf, "blue": ga}, duration=300.0)


def test_totals_and_the_paired_difference_use_only_seeds_both_played():
    results = [match("paper", 1, 3, 1), match("paper", 2, 1, 1), match("paper", 3, 5, 0),
               match("always_shoot", 1, 1, 1), match("always_shoot", 2, 2, 0)]
    rows, paired = qg.summarise(results)
    by = {r[0]: r for r in rows}
    assert by["paper"][:4] == ("paper", 3, 9, 2)
    assert by["paper"][4] == pytest.approx((4 + 0 + 10) / 3)      # per 10 min from 5-minute matches
    assert by["always_shoot"][:4] == ("always_shoot", 2, 3, 1)
    n, mean, se = paired                                            # seeds 1 and 2: (4 - 0), (0 - 4)
    assert (n, mean) == (2, pytest.approx(0.0))
    assert se == pytest.approx(4.0)


def test_no_pairing_without_both_selectors():
    rows, paired = qg.summarise([match("paper", 1, 1, 0), match("paper", 2, 0, 0)])
    assert paired is None and rows[0][1] == 2


def test_a_condition_paired_with_a_baseline_by_seed():
    cond = [match("paper", 1, 3, 1), match("paper", 2, 1, 1), match("paper", 7, 4, 0)]
    base = [match("paper", 1, 1, 1), match("paper", 2, 2, 0), match("always_shoot", 1, 0, 0),
            match("always_shoot", 3, 2, 2)]
    rows = {(s, b): (n, m, se) for s, b, n, m, se in qg.paired_against(cond, base)}
    n, m, se = rows[("paper", "paper")]                  # seeds 1 and 2: (4 - 0), (0 - 4)
    assert (n, m) == (2, pytest.approx(0.0)) and se == pytest.approx(4.0)
    assert ("paper", "always_shoot") not in rows         # one seed in common: no pair


def test_one_sided_bounds_are_the_mean_less_and_plus_1645_standard_errors():
    lo, hi = qg.one_sided_bounds(-0.28, 0.34)
    assert lo == pytest.approx(-0.28 - 1.645 * 0.34) and hi == pytest.approx(-0.28 + 1.645 * 0.34)
    assert qg.one_sided_bounds(1.0, 0.0) == (1.0, 1.0)
    assert qg.one_sided_bounds(0.0, 1.0, z=2.0) == (-2.0, 2.0)


def test_a_confirmation_look_gives_z_the_information_fraction_and_its_boundary():
    z, t, c = qg.confirmation_look(160, 1.0, 0.5, planned=400)
    assert (z, t) == (pytest.approx(2.0), pytest.approx(0.4))
    assert c == pytest.approx(2.887, abs=1e-3)  # O'Brien-Fleming, first look at 0.4
    z, t, c = qg.confirmation_look(400, 0.6, 0.3, planned=400, earlier=160)
    assert t == 1.0 and c == pytest.approx(1.651, abs=2e-3)
    with pytest.raises(qg.LookError):
        qg.confirmation_look(100, 1.0, 0.5, planned=400, earlier=160)
    with pytest.raises(qg.LookError):
        qg.confirmation_look(401, 1.0, 0.5, planned=400)


def test_a_last_look_short_of_the_plan_spends_all_the_alpha_left():
    # 160 seeds looked at, then the run ends at 300 of 400: the last look must reach less than it
    # would at 300 as an interim, and about the fixed bound, since the first look spent little
    _, t, c = qg.confirmation_look(300, 1.0, 0.5, planned=400, earlier=160, final=True)
    _, _, interim = qg.confirmation_look(300, 1.0, 0.5, planned=400, earlier=160)
    assert t == 1.0 and c < interim and c == pytest.approx(1.65, abs=0.02)


def test_a_look_with_no_spread_gives_an_infinite_or_zero_z():
    assert qg.confirmation_look(50, 2.0, 0.0, planned=400)[0] == float("inf")
    assert qg.confirmation_look(50, 0.0, 0.0, planned=400)[0] == 0.0
