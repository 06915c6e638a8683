"""Checks for user input, with messages that name the argument, value and range.

Every public function validates eagerly: a typo such as ``alpha=10`` should
fail at once with a sentence a student can act on, not deep inside training.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence


def check_int(name: str, value, minimum: int) -> int:
    """Return ``value`` as an int, or raise if it is not an int >= ``minimum``.

    Example:
        >>> check_int("episodes", 10, minimum=1)
        10
        >>> check_int("episodes", 0, minimum=1)
        Traceback (most recent call last):
        ...
        ValueError: `episodes` must be an int >= 1, got 0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(
            f"`{name}` must be an int >= {minimum}, got {value!r} "
            f"({type(value).__name__})"
        )
    if value < minimum:
        raise ValueError(f"`{name}` must be an int >= {minimum}, got {value!r}")
    return int(value)


def check_range(
    name: str,
    value,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, or raise if it lies outside the interval.

    Args:
        name: The argument's name, quoted in the message.
        value: The value to check.
        low: The interval's lower end.
        high: The interval's upper end.
        low_open: Whether ``low`` itself is excluded.
        high_open: Whether ``high`` itself is excluded.

    Example:
        >>> check_range("alpha", 0.1, 0, 1, low_open=True)
        0.1
        >>> check_range("alpha", 0, 0, 1, low_open=True)
        Traceback (most recent call last):
        ...
        ValueError: `alpha` must be in (0, 1], got 0
    """
    interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(
            f"`{name}` must be a number in {interval}, got {value!r} "
            f"({type(value).__name__})"
        )
    below = value <= low if low_open else value < low
    above = value >= high if high_open else value > high
    if below or above or value != value:  # value != value catches NaN
        raise ValueError(f"`{name}` must be in {interval}, got {value!r}")
    return float(value)


def check_bins(bins, n_dims: int | None = None) -> tuple[int, ...]:
    """Return ``bins`` as a tuple of ints >= 1, one per dimension.

    Args:
        bins: One int for every dimension, or a sequence with one per dimension.
        n_dims: The number of dimensions, or None to accept any length.

    Example:
        >>> check_bins(3, n_dims=2)
        (3, 3)
        >>> check_bins((3, 0))
        Traceback (most recent call last):
        ...
        ValueError: `bins` must hold ints >= 1, got (3, 0)
    """
    if isinstance(bins, numbers.Integral) and not isinstance(bins, bool):
        if bins < 1:
            raise ValueError(f"`bins` must hold ints >= 1, got {bins!r}")
        if n_dims is None:
            return (int(bins),)
        return (int(bins),) * n_dims
    if not isinstance(bins, Sequence) or isinstance(bins, str):
        try:
            bins = tuple(bins)
        except TypeError:
            raise TypeError(
                f"`bins` must be an int or a sequence of ints, got {bins!r}"
            ) from None
    bins = tuple(bins)
    if not bins or not all(
        isinstance(b, numbers.Integral) and not isinstance(b, bool) for b in bins
    ):
        raise TypeError(f"`bins` must be an int or a sequence of ints, got {bins!r}")
    if any(b < 1 for b in bins):
        raise ValueError(f"`bins` must hold ints >= 1, got {bins!r}")
    if n_dims is not None and len(bins) != n_dims:
        raise ValueError(
            f"`bins` must have one entry per dimension ({n_dims}), got "
            f"{len(bins)}: {bins!r}"
        )
    return tuple(int(b) for b in bins)
