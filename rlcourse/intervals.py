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
seeds only say that ``p >= 0.891`` (at 95%). Each bound is found by bisection
on an incomplete beta function (no scipy), to the spacing of doubles.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from rlcourse.core.validation import check_int, check_range

#: Bisection steps allowed per bound: enough to reach the spacing of doubles.
MAX_BISECTIONS = 1100
#: The most trials accepted: beyond, the rounding of ``a log x`` (about
#: ``n * 2**-53`` relative) and the fraction's length grow too large.
MAX_TRIALS = 10**9
#: Terms allowed in the continued fraction (the middle of MAX_TRIALS needs ~7,500).
MAX_TERMS = 20_000

_TINY = 1e-300  # stands in for a zero denominator (Lentz's method)


def clopper_pearson(
    successes: int, trials: int, confidence: float = 0.95
) -> tuple[float, float]:
    """The exact (Clopper-Pearson) confidence interval of a binomial proportion.

    ``(low, high)`` covers the true proportion with probability at least
    ``confidence`` (``c`` in (0, 1), leaving ``(1 - c) / 2`` a tail), from
    ``successes`` ``k`` in ``0..n`` of ``trials`` ``n`` in ``1..10**9``.

    Example:
        >>> [round(b, 4) for b in clopper_pearson(0, 10)]  # 1 - 0.025 ** (1/10)
        [0.0, 0.3085]
        >>> clopper_pearson(3, 2)
        Traceback (most recent call last):
        ...
        ValueError: `successes` must be at most `trials` (2), got 3
    """
    trials = check_int("trials", trials, minimum=1, maximum=MAX_TRIALS)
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
    # P(X >= k | p) = I_p(k, n - k + 1) grows with p;
    # P(X <= k | p) = 1 - I_p(k + 1, n - k) falls with p.
    low = 0.0 if k == 0 else _bisect(lambda p: _beta_tails(p, k, n - k + 1)[0] < tail)
    high = 1.0 if k == n else _bisect(lambda p: _beta_tails(p, k + 1, n - k)[1] > tail)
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


def _beta_tails(x: float, a: float, b: float) -> tuple[float, float]:
    """``(I_x(a, b), 1 - I_x(a, b))`` by Numerical Recipes' continued fraction, §6.4."""
    # x^a (1 - x)^b / B(a, b), in logs: log1p keeps (1 - x)^b exact for tiny x.
    front = math.exp(a * math.log(x) + b * math.log1p(-x) - _log_beta(a, b))
    if x < (a + 1) / (a + b + 2):
        lower = front / a * _fraction(x, a, b)
        return lower, 1 - lower
    upper = front / b * _fraction(1 - x, b, a)
    return 1 - upper, upper


def _log_beta(a: float, b: float) -> float:
    """``log B(a, b)`` by Stirling: summing lgammas near ``n log n`` loses digits."""
    total = a + b
    small, large = min(a, b), max(a, b)
    return (
        0.5 * math.log(2 * math.pi / total)
        + (small - 0.5) * math.log(small / total)
        + (large - 0.5) * math.log1p(-small / total)
        + _stirling_error(a)
        + _stirling_error(b)
        - _stirling_error(total)
    )


def _stirling_error(x: float) -> float:
    """``lgamma(x) - ((x - 1/2) log x - x + log(2 pi) / 2)``, for ``x > 0``."""
    if x < 15:  # small numbers: lgamma itself, with no digits to lose
        return math.lgamma(x) - (x - 0.5) * math.log(x) + x - 0.5 * math.log(math.tau)
    # The asymptotic series 1/(12x) - 1/(360x^3) + ..., to 1e-15 from x = 15.
    y = 1 / (x * x)
    series = 1 / 12 - y * (1 / 360 - y * (1 / 1260 - y * (1 / 1680 - y / 1188)))
    return series / x


def _fraction(x: float, a: float, b: float) -> float:
    """The continued fraction of :func:`_beta_tails`, by Lentz's method."""
    value, c, d = _TINY, _TINY, 0.0
    for j in range(MAX_TERMS):
        numerator = 1.0 if j == 0 else _term(j, x, a, b)
        d = 1 + numerator * d
        d = 1 / (d if abs(d) > _TINY else _TINY)
        c = 1 + numerator / c
        c = c if abs(c) > _TINY else _TINY
        value *= c * d
        if abs(c * d - 1) < 1e-15:
            return value
    raise RuntimeError(
        f"the continued fraction of I_{x}({a}, {b}) did not converge in "
        f"{MAX_TERMS} terms"
    )


def _term(j: int, x: float, a: float, b: float) -> float:
    """The numerator ``d_j`` of the continued fraction, ``j >= 1``."""
    m = j // 2
    if j % 2 == 0:
        return m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m))
    return -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))
