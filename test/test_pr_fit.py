"""Tests of cmsoccer_control.pr_fit (pr_shoot's and pr_pass's parameters fitted to outcomes) and
of team_play.pr_shoot_from / shot_features and pr_pass_from, the formulas it fits."""
import dataclasses
import math

import numpy as np
import pytest

from cmsoccer_control.pr_fit import fit_logistic, fit_pr_pass, fit_pr_shoot, log_likelihood, logistic
from cmsoccer_control.team_play import (ProbabilityParams, lane_gaps, pass_back, pr_pass, pr_pass_from, pr_shoot,
                                        pr_shoot_from, shoot_direction, shot_features)
from cmsoccer_msgs_py.field import goal_attacked_by

GOAL = goal_attacked_by("yellow")
SMALL_GRID = {
    "shoot_width_ref": (0.05, 0.15, 0.5),
    "shoot_dist_free": (0.0, 0.5),
    "shoot_dist_scale": (0.3, 1.0, 3.0),
    "shoot_blocked": (0.0, 0.3),
    "shoot_max": (0.1, 0.3, 0.6, 0.95),
}


def synthetic_shots(truth: ProbabilityParams, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.0, 0.6, n) * (rng.random(n) > 0.2)     # a fifth fully blocked
    d = rng.uniform(0.2, 3.5, n)
    return w, d, rng.random(n) < pr_shoot_from(w, d, truth)


def test_pr_shoot_from_is_pr_shoot_on_its_features():
    opponents = np.array([[1.0, 0.05], [0.6, -0.3]])
    for ball in ((0.0, 0.0), (0.8, 0.4), (1.2, -0.1), (-1.0, 0.6)):
        aim = shoot_direction(ball, GOAL, opponents)
        w, d = shot_features(ball, GOAL, aim)
        assert d == pytest.approx(math.hypot(GOAL.centre[0] - ball[0], GOAL.centre[1] - ball[1]))
        assert pr_shoot_from(w, d) == pytest.approx(pr_shoot(ball, GOAL, opponents))
    for ball in ((GOAL.x, 0.0), (GOAL.x + 0.05, 0.1)):   # on and behind the goal line: no features, Pr 0
        aim = shoot_direction(ball, GOAL, opponents)
        assert all(math.isnan(f) for f in shot_features(ball, GOAL, aim))
        assert pr_shoot(ball, GOAL, opponents) == 0.0


def test_pr_shoot_from_takes_arrays():
    w, d = np.array([0.0, 0.1, 0.4]), np.array([2.0, 1.0, 0.3])
    p = pr_shoot_from(w, d)
    assert p.shape == (3,)
    assert all(p[k] == pytest.approx(pr_shoot_from(float(w[k]), float(d[k]))) for k in range(3))
    assert p[0] == pytest.approx(0.95 * 0.3 * math.exp(-1.5 / 1.5))   # blocked: shoot_blocked


def test_log_likelihood():
    assert log_likelihood([0.5, 0.5], [1, 0]) == pytest.approx(2 * math.log(0.5))
    assert log_likelihood([1.0], [0]) == pytest.approx(math.log(1e-6))   # clipped, finite


def test_fit_is_at_least_as_likely_as_the_truth_and_the_defaults():
    truth = dataclasses.replace(ProbabilityParams(), shoot_width_ref=0.05, shoot_dist_free=0.0,
                                shoot_dist_scale=0.3, shoot_blocked=0.0, shoot_max=0.6)
    w, d, y = synthetic_shots(truth, 3000)
    fit = fit_pr_shoot(w, d, y, grid=SMALL_GRID)
    assert fit.n == 3000 and fit.successes == int(y.sum())
    assert fit.log_l >= log_likelihood(pr_shoot_from(w, d, truth), y) - 1e-9
    assert fit.log_l > fit.log_l_base
    # a steep truth, well sampled: the fit finds its distance scale and its blocked factor
    assert fit.params.shoot_dist_scale == 0.3
    assert fit.params.shoot_blocked == 0.0
    # the pass parameters are untouched
    assert fit.params.pass_max == ProbabilityParams().pass_max


def test_fit_keeps_parameters_missing_from_the_grid():
    w, d, y = synthetic_shots(ProbabilityParams(), 500, seed=1)
    base = dataclasses.replace(ProbabilityParams(), shoot_blocked=0.25)
    fit = fit_pr_shoot(w, d, y, base=base, grid={"shoot_max": (0.5, 0.95)})
    assert fit.params.shoot_blocked == 0.25
    assert fit.params.shoot_width_ref == base.shoot_width_ref
    assert fit.params.shoot_max in (0.5, 0.95)


def test_fit_skips_unrecorded_features_and_rejects_bad_input():
    w, d, y = synthetic_shots(ProbabilityParams(), 200, seed=2)
    w[:10] = np.nan
    assert fit_pr_shoot(w, d, y, grid=SMALL_GRID).n == 190
    with pytest.raises(ValueError, match="one length"):
        fit_pr_shoot(w, d[:-1], y)
    with pytest.raises(ValueError, match="no shots"):
        fit_pr_shoot([], [], [])
    with pytest.raises(ValueError, match="no shots"):
        fit_pr_shoot([math.nan], [1.0], [True])


def test_logistic_fit_recovers_the_coefficients_of_its_data():
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(0.0, 3.0, 20000), rng.normal(0.0, 1.0, 20000)])
    truth = np.array([0.5, -1.2, 0.8])
    y = rng.random(20000) < logistic(X, truth)
    coef = fit_logistic(X, y, l2=0.0)
    assert np.allclose(coef, truth, atol=0.08)
    # no better than the truth on its own data is impossible for a maximum-likelihood fit
    assert log_likelihood(logistic(X, coef), y) >= log_likelihood(logistic(X, truth), y)


def test_logistic_fit_stays_finite_on_separable_data_and_rejects_bad_input():
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    coef = fit_logistic(X, [False, False, True, True], l2=1e-2)
    assert np.all(np.isfinite(coef)) and coef[1] > 0
    with pytest.raises(ValueError, match="one length"):
        fit_logistic(X, [True])
    with pytest.raises(ValueError, match="one length"):
        fit_logistic(X, True)
    with pytest.raises(ValueError, match="finite"):
        fit_logistic([[math.inf]], [True])
    assert np.allclose(fit_logistic(X[:, 0], [False, True, False, True]), fit_logistic(X, [False, True, False, True]))
    with pytest.warns(RuntimeWarning, match="not converged"):
        fit_logistic(X, [False] * 4, l2=1e-2)


PASS_SMALL_GRID = {
    "pass_block": (0.0, 0.95),
    "pass_lane_width": (0.15,),
    "pass_dist_free": (0.0, 0.5),
    "pass_dist_scale": (0.3, 1.0, 3.0),
    "pass_time_scale": (0.5, 3.0),
    "pass_back_scale": (0.0, 0.3),
    "pass_max": (0.1, 0.3, 0.6, 0.95),
}


def synthetic_passes(truth: ProbabilityParams, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    length = rng.uniform(0.05, 2.0, n)
    gaps = np.where(rng.random((n, 2)) < 0.4, rng.uniform(0.0, 0.4, (n, 2)), np.inf)
    t = rng.uniform(0.0, 3.0, n)
    back = rng.uniform(-1.0, 0.6, n)
    return length, gaps, t, back, rng.random(n) < pr_pass_from(length, gaps, t, back, truth)


def test_pr_pass_from_is_pr_pass_on_its_features():
    opponents = np.array([[0.5, 0.05], [0.3, -0.1], [-1.0, 0.5]])
    for ball, recv, t in (((0.0, 0.0), (1.0, 0.0), 0.4), ((0.2, 0.3), (-0.4, -0.2), 1.5),
                          ((0.0, 0.0), (0.1, 0.6), 0.0), ((0.0, 0.0), (1.0, 0.1), -0.2)):
        gaps = lane_gaps(ball, recv, opponents, 0.06)
        length = math.dist(ball, recv)
        assert pr_pass_from(length, gaps, t, pass_back(ball, recv, GOAL)) == pytest.approx(
            pr_pass(ball, recv, opponents, t, goal=GOAL))
        assert pr_pass_from(length, gaps, t, -math.inf) == pytest.approx(pr_pass(ball, recv, opponents, t))
    assert len(lane_gaps((0.0, 0.0), (1.0, 0.0), opponents, 0.06)) == 2   # the first case has two in the lane
    assert pr_pass_from(0.5, [], math.nan, 0.0) == 0.0
    assert pr_pass((0.0, 0.0), (1.0, 0.0), opponents, math.inf) == 0.0


def test_pr_pass_from_takes_arrays_padded_with_inf():
    length = np.array([0.3, 1.2, 0.8])
    gaps = np.array([[np.inf, np.inf], [0.05, np.inf], [0.0, 0.2]])
    t, back = np.array([0.5, 1.0, np.nan]), np.array([-0.2, 0.1, 0.0])
    p = pr_pass_from(length, gaps, t, back)
    assert p.shape == (3,)
    assert p[0] == pytest.approx(pr_pass_from(0.3, [], 0.5, -0.2))
    assert p[1] == pytest.approx(pr_pass_from(1.2, [0.05], 1.0, 0.1))
    assert p[2] == 0.0   # no receiver time


def test_pass_fit_is_at_least_as_likely_as_the_truth():
    truth = dataclasses.replace(ProbabilityParams(), pass_max=0.3, pass_dist_free=0.0, pass_dist_scale=1.0,
                                pass_time_scale=3.0, pass_back_scale=0.0, pass_block=0.95)
    length, gaps, t, back, y = synthetic_passes(truth, 4000)
    fit = fit_pr_pass(length, gaps, t, back, y, grid=PASS_SMALL_GRID)
    assert fit.n == 4000 and fit.successes == int(y.sum())
    assert fit.log_l >= log_likelihood(pr_pass_from(length, gaps, t, back, truth), y) - 1e-9
    assert fit.log_l > fit.log_l_base
    assert fit.params.pass_max == 0.3 and fit.params.pass_dist_scale == 1.0
    assert fit.params.shoot_max == ProbabilityParams().shoot_max   # the shot parameters are untouched


def test_pass_fit_skips_unrecorded_times_and_rejects_bad_input():
    length, gaps, t, back, y = synthetic_passes(ProbabilityParams(), 300, seed=4)
    t[:7] = np.nan
    assert fit_pr_pass(length, gaps, t, back, y, grid={"pass_max": (0.3, 0.6)}).n == 293
    with pytest.raises(ValueError, match="one length"):
        fit_pr_pass(length, gaps, t[:-1], back, y)
    with pytest.raises(ValueError, match="no passes"):
        fit_pr_pass([1.0], [[np.inf]], [math.nan], [0.0], [True])


def test_pr_pass_from_reads_nan_terms_as_python_max_does():
    clear = pr_pass_from(0.4, [], 1.0, 0.0)
    assert pr_pass_from(0.4, [], 1.0, math.nan) == pytest.approx(clear)     # max(0, nan) is 0: no back penalty
    assert pr_pass_from(0.4, [], 1.0, -math.inf) == pytest.approx(clear)    # no goal
    assert pr_pass_from(0.4, [], 1.0, math.inf) == 0.0                      # infinitely far back
    assert pr_pass_from(math.nan, [], 1.0, 0.0) == pytest.approx(pr_pass_from(0.0, [], 1.0, 0.0))
    assert pr_pass_from(0.4, [math.nan], 1.0, 0.0) == 0.0                   # an unknown gap: nothing promised


def test_log_likelihood_sums_each_row_of_a_2d_p():
    p = np.array([[0.5, 0.5], [0.9, 0.2]])
    ll = log_likelihood(p, [1, 0])
    assert ll.shape == (2,)
    assert ll[1] == pytest.approx(log_likelihood([0.9, 0.2], [1, 0]))
