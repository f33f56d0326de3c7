"""The real-time clock's arithmetic (cmsoccer_sim/realtime.py): no clock, no ROS."""
from __future__ import annotations

import pytest

from cmsoccer_sim.realtime import NS, LeadTime, exposure_wall, sim_ns_at

T = 1.0 / 30.0


def test_exposure_and_sim_time_are_inverse():
    assert exposure_wall(100.0, 0, 1.0) == 100.0
    assert exposure_wall(100.0, NS, 2.0) == pytest.approx(100.5)
    for ns in (0, 33_333_333, 10 * NS + 7):
        assert sim_ns_at(5.0, exposure_wall(5.0, ns, 1.5), 1.5) == pytest.approx(ns, abs=2)
    assert sim_ns_at(5.0, 4.0, 1.0) == -NS  # before the start: negative


def test_lead_starts_at_its_initial_value_then_follows_the_computing_times():
    lead = LeadTime(T, margin=0.002, quantile=0.9, window=20, initial=0.02, min_samples=5)
    assert lead.lead == pytest.approx(0.02)
    for _ in range(4):
        lead.add(0.010)
    assert lead.lead == pytest.approx(0.02)   # too few samples yet
    lead.add(0.010)
    assert lead.lead == pytest.approx(0.012)  # 10 ms + 2 ms margin
    for _ in range(20):
        lead.add(0.005)
    assert lead.lead == pytest.approx(0.007)  # the window forgets the old 10 ms


def test_lead_covers_a_high_quantile_not_the_mean():
    lead = LeadTime(T, margin=0.001, quantile=0.9, window=100, min_samples=1)
    for k in range(100):
        lead.add(0.020 if k % 5 == 0 else 0.005)  # one in five takes 20 ms
    assert lead.lead == pytest.approx(0.021)


def test_lead_is_clamped_to_a_frame_period():
    lead = LeadTime(T, margin=0.002, min_samples=1)
    lead.add(0.5)  # a stall
    assert lead.lead == pytest.approx(T - 0.002)
    lead = LeadTime(T, margin=0.002, min_samples=1, window=1)
    lead.add(-1.0)
    assert lead.lead == pytest.approx(0.002)
    with pytest.raises(ValueError):
        LeadTime(0.003, margin=0.002)


def test_answer_age_reports_the_median_of_each_full_window():
    from cmsoccer_sim.realtime import AnswerAge
    ages = AnswerAge(window=5)
    assert [ages.add(a) for a in (0.010, 0.008, 0.500, 0.009, 0.011)] == [None] * 4 + [pytest.approx(0.010)]
    assert ages.median == pytest.approx(0.010)  # one stall in five does not move it
    assert [ages.add(0.120) for _ in range(4)] == [None] * 4
    assert ages.median == pytest.approx(0.010)  # until the next window is complete
    assert ages.add(0.120) == pytest.approx(0.120)
    with pytest.raises(ValueError):
        AnswerAge(window=0)
