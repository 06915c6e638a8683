"""Confidence intervals for verdicts counted over seeds ("31 of 32 solved").

"Every seed solves CartPole" is a claim about a proportion ``p`` measured on
a finite sample. :func:`clopper_pearson` gives the exact two-sided interval for
``p`` (Clopper & Pearson 1934, "The use of confidence or fiducial limits
illustrated in the case of the binomial", Biometrika 26(4)):

.. math::

    P(X \\ge k \\mid p_{low}) = \\frac{1 - c}{2}, \\qquad
    P(X \\le k \\mid p_{high}) = \\frac{1 - c}{2},
    \\qquad X \\sim \\mathrm{Binomial}(n, p),

with ``p_low = 0`` when ``k = 0`` and ``p_high = 1`` when ``k = n``: 32 of 32
seeds only say that ``p >= 0.891`` (at 95%). The tails are monotone in ``p``,
so each bound is found by bisection (numpy only, no scipy).

Example:
    >>> low, high = clopper_pearson(32, 32)
    >>> round(low, 3), high
    (0.891, 1.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from rlcourse.validation import check_int, check_range

#: Bisection steps allowed per bound: enough to reach the spacing of doubles.
MAX_BISECTIONS = 1100


def clopper_pearson(
    successes: int, trials: int, confidence: float = 0.95
) -> tuple[float, float]:
    """The exact (Clopper-Pearson) confidence interval of a binomial proportion.

    Args:
        successes, trials: ``k`` in ``0..n`` and ``n >= 1``, ints.
        confidence: The coverage ``c``, in (0, 1), leaving ``(1 - c) / 2`` a tail.

    Returns:
        ``(low, high)``, ``0 <= low <= k / n <= high <= 1``, covering the true
        proportion with probability at least ``c``.

    Example:
        >>> [round(b, 4) for b in clopper_pearson(0, 10)]  # 1 - 0.025 ** (1/10)
        [0.0, 0.3085]
        >>> clopper_pearson(3, 2)
        Traceback (most recent call last):
        ...
        ValueError: `successes` must be at most `trials` (2), got 3
    """
    trials = check_int("trials", trials, minimum=1)
    successes = check_int("successes", successes, minimum=0)
    if successes > trials:
        raise ValueError(
            f"`successes` must be at most `trials` ({trials}), got {successes}"
        )
    confidence = check_range(
        "confidence", confidence, 0, 1, low_open=True, high_open=True
    )
    tail = (1 - confidence) / 2
    n, k = trials, successes
    # P(X >= k | p) grows with p; P(X <= k | p) falls with p.
    low = 0.0 if k == 0 else _bisect(lambda p: _at_least(k, n, p) < tail)
    high = 1.0 if k == n else _bisect(lambda p: _at_most(k, n, p) > tail)
    return low, high


def _bisect(below: Callable[[float], bool]) -> float:
    """The point of [0, 1] where ``below(p)`` turns from True to False."""
    lo, hi = 0.0, 1.0
    for _ in range(MAX_BISECTIONS):
        mid = (lo + hi) / 2
        if mid <= lo or mid >= hi:  # nothing left to halve
            break
        if below(mid):
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


def _log_pmf(n: int, p: float) -> np.ndarray:
    """``log P(X = i)`` for ``i = 0..n``, ``X ~ Binomial(n, p)``, ``0 < p < 1``."""
    i = np.arange(1, n + 1, dtype=np.float64)
    log_choose = np.concatenate(([0.0], np.cumsum(np.log((n - i + 1) / i))))
    i = np.arange(n + 1, dtype=np.float64)
    return log_choose + i * math.log(p) + (n - i) * math.log1p(-p)


def _sum_exp(logs: np.ndarray) -> float:
    top = logs.max()
    return float(math.exp(top) * np.exp(logs - top).sum())


def _at_least(k: int, n: int, p: float) -> float:
    """``P(X >= k)``."""
    return _sum_exp(_log_pmf(n, p)[k:])


def _at_most(k: int, n: int, p: float) -> float:
    """``P(X <= k)``."""
    return _sum_exp(_log_pmf(n, p)[: k + 1])
