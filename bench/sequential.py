"""Boundaries of a confirmation run that is looked at more than once (group-sequential, one-sided).

A paired difference read at several points of a planned run would reach
"significant" by chance far more often than its alpha if each look used the
fixed 1.645. The Lan-DeMets spending function of the O'Brien-Fleming type
spends little alpha at early looks and almost all of it at the last:

    alpha(t) = 2 (1 - Phi(z_{1 - alpha/2} / sqrt(t)))      t = n / N_planned

and each look's boundary c_k is the z for which the chance, with no real
difference, of first crossing at look k is alpha(t_k) - alpha(t_{k-1}). The z
statistics of nested samples are normal with correlation sqrt(t_j / t_k), so
with at most two looks that chance is a one-dimensional integral, which is
all this module computes (numpy only; the first look's boundary is closed
form). docs/team_play.md's confirmation run of shot aims by value fixed its
looks with these functions.
"""
from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

_N = NormalDist()


def obf_spent(t: float, alpha: float = 0.05) -> float:
    """The one-sided alpha spent by information fraction t (0 < t <= 1), O'Brien-Fleming type."""
    if not 0.0 < t <= 1.0:
        raise ValueError(f"information fraction must be in (0, 1], got {t}")
    return 2.0 * (1.0 - _N.cdf(_N.inv_cdf(1.0 - alpha / 2.0) / math.sqrt(t)))


def _cross_second(c1: float, c2: float, rho: float) -> float:
    """P(Z1 < c1 and Z2 >= c2) for standard normals with correlation rho (0 <= rho < 1)."""
    z1 = np.linspace(-9.0, c1, 8001)
    s = math.sqrt(1.0 - rho * rho)
    tail = np.array([1.0 - _N.cdf((c2 - rho * z) / s) for z in z1])
    pdf = np.exp(-0.5 * z1 * z1) / math.sqrt(2.0 * math.pi)
    return float(np.trapezoid(pdf * tail, z1))


def boundaries(fractions: list[float], alpha: float = 0.05, rho: float | None = None) -> list[float]:
    """The z each look must reach, for looks at the given increasing information fractions
    (one or two; the last may be 1.0, the planned end). The two looks' z are correlated by
    sqrt(t1 / t2) when each fraction is its look's share of the plan; a last look that spends what
    is left before the plan is full (fraction 1.0 on fewer seeds) passes the true correlation,
    sqrt(n1 / n2), as rho."""
    if not 1 <= len(fractions) <= 2:
        raise ValueError(f"one or two looks are supported, got {len(fractions)}")
    if any(b <= a for a, b in zip(fractions, fractions[1:])):
        raise ValueError(f"look fractions must increase: {fractions}")
    t1 = fractions[0]
    c1 = _N.inv_cdf(1.0 - obf_spent(t1, alpha))
    if len(fractions) == 1:
        return [c1]
    t2 = fractions[1]
    target = obf_spent(t2, alpha) - obf_spent(t1, alpha)
    rho = math.sqrt(t1 / t2) if rho is None else rho
    if not 0.0 < rho < 1.0:
        raise ValueError(f"the looks' correlation must be in (0, 1), got {rho}")
    lo, hi = 0.0, 6.0  # _cross_second falls as c2 rises
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _cross_second(c1, mid, rho) > target:
            lo = mid
        else:
            hi = mid
    return [c1, 0.5 * (lo + hi)]
