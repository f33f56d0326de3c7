"""Fitting `pr_shoot`'s parameters to shot outcomes (maximum likelihood). Pure numpy, no ROS.

The paper (4.2) leaves the success probabilities to "a heuristic function". Ours
(`team_play.pr_shoot`) has five parameters set by judgement; the quick matches
(`bench/quick_match.py --outcomes-csv`) record for every shot carried out its two
features, the open width w and the distance D, and whether it scored. With

    p_i = team_play.pr_shoot_from(w_i, D_i, params)

the log-likelihood of the outcomes y_i in {0, 1} is

    log L = sum_i y_i log p_i + (1 - y_i) log(1 - p_i)

(`log_likelihood`, p clipped to [EPS, 1 - EPS]), and `fit_pr_shoot` returns the
parameters on a grid that maximise it. Only the shape parameters change which
action the team selects: shoot_max multiplies every Value alike (Value_shoot and
Value_pass each hold one Pr_shoot), so it only makes the numbers calibrated.

`fit_pr_pass` does the same for `team_play.pr_pass` (through `pr_pass_from`) on passes
with their length, lane gaps, receiver time and `pass_back`, as `--outcomes-csv` records
them, and the outcome 'received'. Here the scale pass_max does change decisions: a pass's
value holds Pr_pass times a Pr_shoot, a shot's a Pr_shoot alone.

`fit_logistic` fits p = 1 / (1 + exp(-(b0 + b . x))) to the outcomes of any features x
(`bench/pass_outcomes.py`): it measures which of them tell a pass that arrives from one
that does not, whatever pr_pass's form.
"""
from __future__ import annotations

import dataclasses
import itertools
import warnings
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from cmsoccer_control.team_play import ProbabilityParams, pr_pass_from, pr_shoot_from

__all__ = ["EPS", "DEFAULT_GRID", "PASS_GRID", "Fit", "log_likelihood", "fit_pr_shoot", "fit_pr_pass",
           "logistic", "fit_logistic"]

EPS = 1e-6

# The searched values of each shape parameter (shoot_max is searched for every combination).
DEFAULT_GRID: Mapping[str, Sequence[float]] = {
    "shoot_width_ref": tuple(np.geomspace(0.02, 1.0, 12)),
    "shoot_dist_free": (0.0, 0.25, 0.5, 0.75, 1.0, 1.5),
    "shoot_dist_scale": tuple(np.geomspace(0.1, 5.0, 14)),
    "shoot_blocked": (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0),
    "shoot_max": tuple(np.geomspace(0.02, 1.0, 36)),
}
# pr_pass's parameters (pass_max is searched for every combination of the others).
PASS_GRID: Mapping[str, Sequence[float]] = {
    "pass_block": (0.0, 0.5, 0.95),
    "pass_lane_width": (0.05, 0.15, 0.4),
    "pass_dist_free": (0.0, 0.25, 0.5, 1.0),
    "pass_dist_scale": tuple(np.geomspace(0.1, 5.0, 10)),
    "pass_time_scale": tuple(np.geomspace(0.3, 10.0, 8)),
    "pass_back_scale": (0.0, 0.1, 0.3, 1.0, 3.0),
    "pass_max": tuple(np.geomspace(0.02, 1.0, 36)),
}


@dataclass(frozen=True)
class Fit:
    """The best parameters found, their log-likelihood, the defaults' for comparison, and the
    number of outcomes fitted and of successes among them (shots scored, passes received)."""

    params: ProbabilityParams
    log_l: float
    log_l_base: float
    n: int
    successes: int


def log_likelihood(p, y):
    """sum y log p + (1 - y) log (1 - p) over the last axis, with p clipped to [EPS, 1 - EPS]:
    a float for 1-D p, one value per row for p (k, n) against y (n,)."""
    p = np.clip(np.asarray(p, float), EPS, 1.0 - EPS)
    y = np.asarray(y, float)
    ll = np.sum(y * np.log(p) + (1.0 - y) * np.log1p(-p), axis=-1)
    return float(ll) if np.ndim(ll) == 0 else ll


def _grid_fit(shape, y, base: ProbabilityParams, grid: Mapping[str, Sequence[float]], names: Sequence[str],
              scale: str) -> ProbabilityParams:
    """The grid point with the largest log-likelihood of y for p = scale * shape(params), where
    shape(params) is the formula with `scale` set to 1 and the `names` as given: every
    combination of the names' values, and for each all the values of `scale` at once."""
    def values(name):
        return tuple(grid.get(name, (getattr(base, name),)))

    maxes = np.asarray(values(scale), float)[:, None]
    best, best_l = base, -np.inf
    for combo in itertools.product(*(values(n) for n in names)):
        trial = dataclasses.replace(base, **dict(zip(names, map(float, combo))), **{scale: 1.0})
        ll = log_likelihood(maxes * shape(trial)[None, :], y)
        k = int(np.argmax(ll))
        if ll[k] > best_l:
            best_l, best = float(ll[k]), dataclasses.replace(trial, **{scale: float(maxes[k, 0])})
    return best


def fit_pr_shoot(width, distance, scored, base: ProbabilityParams = ProbabilityParams(),
                 grid: Mapping[str, Sequence[float]] = DEFAULT_GRID) -> Fit:
    """The grid point of (shoot_width_ref, shoot_dist_free, shoot_dist_scale, shoot_blocked,
    shoot_max) with the largest log-likelihood of the outcomes `scored` (bools) of shots with
    features `width` (rad) and `distance` (m). The pass parameters stay those of `base`.
    A parameter missing from `grid` keeps its `base` value. Raises ValueError on no shots or
    on arrays of different lengths."""
    w = np.asarray(width, float)
    d = np.asarray(distance, float)
    y = np.asarray(scored, bool)
    if not (w.shape == d.shape == y.shape) or w.ndim != 1:
        raise ValueError(f"width, distance and scored must be 1-D of one length, got {w.shape}, {d.shape}, {y.shape}")
    ok = np.isfinite(w) & np.isfinite(d)
    w, d, y = w[ok], d[ok], y[ok].astype(float)
    if len(w) == 0:
        raise ValueError("no shots to fit (none with finite features)")
    best = _grid_fit(lambda prm: pr_shoot_from(w, d, prm), y, base, grid,
                     ("shoot_width_ref", "shoot_dist_free", "shoot_dist_scale", "shoot_blocked"), "shoot_max")
    return Fit(params=best, log_l=log_likelihood(pr_shoot_from(w, d, best), y),
               log_l_base=log_likelihood(pr_shoot_from(w, d, base), y), n=int(len(y)), successes=int(y.sum()))


def fit_pr_pass(length, gaps, receiver_time, back, received, base: ProbabilityParams = ProbabilityParams(),
                grid: Mapping[str, Sequence[float]] = PASS_GRID) -> Fit:
    """The grid point of pr_pass's parameters (PASS_GRID's keys) with the largest log-likelihood
    of the outcomes `received` (bools) of passes with features as `team_play.pr_pass_from` takes
    them: length (n,), gaps (n, m) padded with inf, receiver_time (n,), back (n,). Passes whose
    receiver time is not finite (not recorded) are left out. The shot parameters stay those of
    `base`; a parameter missing from `grid` keeps its `base` value. Raises ValueError on no
    passes or on features of different lengths."""
    L = np.asarray(length, float)
    g = np.asarray(gaps, float).reshape(len(L), -1) if len(L) else np.zeros((0, 0))
    t = np.asarray(receiver_time, float)
    b = np.asarray(back, float)
    y = np.asarray(received, bool)
    if not (L.shape == t.shape == b.shape == y.shape == g.shape[:1]) or L.ndim != 1:
        raise ValueError(f"the pass features and received must be of one length, got {L.shape}, {g.shape}, "
                         f"{t.shape}, {b.shape}, {y.shape}")
    ok = np.isfinite(t) & np.isfinite(L)
    L, g, t, b, y = L[ok], g[ok], t[ok], b[ok], y[ok].astype(float)
    if len(L) == 0:
        raise ValueError("no passes to fit (none with a recorded receiver time)")
    best = _grid_fit(lambda prm: pr_pass_from(L, g, t, b, prm), y, base, grid,
                     tuple(k for k in PASS_GRID if k != "pass_max"), "pass_max")
    return Fit(params=best, log_l=log_likelihood(pr_pass_from(L, g, t, b, best), y),
               log_l_base=log_likelihood(pr_pass_from(L, g, t, b, base), y), n=int(len(y)), successes=int(y.sum()))


def logistic(X, coef) -> np.ndarray:
    """p_i = 1 / (1 + exp(-(coef[0] + X_i . coef[1:]))) for the rows of X (n, k)."""
    X = np.atleast_2d(np.asarray(X, float))
    z = coef[0] + X @ np.asarray(coef[1:], float)
    return 1.0 / (1.0 + np.exp(-z))


def fit_logistic(X, y, l2: float = 1e-3, iterations: int = 50) -> np.ndarray:
    """Maximum-likelihood logistic regression (Newton's method) of the outcomes y (bools) on
    the features X (n, k): returns coef (k + 1,), the intercept first. `l2` is a small ridge
    penalty on the slopes (not the intercept), which keeps separable data finite. A 1-D X is
    one feature. Raises ValueError on no rows, mismatched lengths or non-finite features; warns
    (RuntimeWarning) if Newton's steps have not settled within `iterations`, as when every
    outcome is alike and the intercept runs off."""
    X = np.asarray(X, float)
    X = X[:, None] if X.ndim == 1 else X   # n samples of one feature
    y = np.asarray(y, float)
    if X.ndim != 2 or y.ndim != 1 or X.shape[0] == 0 or X.shape[0] != y.shape[0]:
        raise ValueError(f"X (n, k) and y (n,) must have one length n > 0, got {X.shape}, {y.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("features must be finite")
    A = np.column_stack([np.ones(len(y)), X])
    ridge = np.diag([0.0] + [l2 * len(y)] * X.shape[1])
    coef = np.zeros(A.shape[1])
    coef[0] = np.log((y.sum() + 0.5) / (len(y) - y.sum() + 0.5))
    for _ in range(iterations):
        p = logistic(X, coef)
        grad = A.T @ (y - p) - ridge @ coef
        hess = (A * (p * (1.0 - p))[:, None]).T @ A + ridge
        step = np.linalg.solve(hess, grad)
        coef = coef + step
        if np.max(np.abs(step)) < 1e-9:
            return coef
    warnings.warn(f"fit_logistic: not converged in {iterations} iterations (all outcomes alike?)",
                  RuntimeWarning, stacklevel=2)
    return coef
