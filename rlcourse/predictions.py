"""Recorded predictions: write a guess down before a run, compare it after.

A "Predict first" cell such as ``guess = None`` takes a number or a choice
before the experiment runs; the cell after prints :func:`compare_prediction`.
Nothing is graded, and a blank guess only prints the measured answer.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence


def compare_prediction(
    guess: float | str | None,
    measured: float | str,
    *,
    choices: Sequence[str] = (),
    unit: str = "",
) -> str:
    """Say how far a recorded guess is from the measured answer.

    Args:
        guess: ``None`` or ``""`` if not written, a number, or one of
            ``choices`` (case and spaces do not matter).
        measured: What the run measured: a number, or one of ``choices``.
        choices: The answers a choice question allows; empty for a number.
        unit: Written after each number (``" seeds"``).

    Raises:
        TypeError, ValueError: For a guess that is not a number or a choice, or NaN.

    Example:
        >>> compare_prediction(3, 0, unit=" seeds")
        'You guessed 3 seeds; measured: 0 seeds. Off by 3 seeds.'
        >>> compare_prediction("Better", "worse", choices=("better", "worse"))
        "You guessed 'better'; measured: 'worse'. Not this time."
        >>> compare_prediction(None, -13.0)
        'No guess recorded; measured: -13.'
    """
    if choices:
        allowed = [str(c).strip().lower() for c in choices]
        shown = repr(str(measured).strip().lower())
    else:
        allowed = []
        shown = f"{_number('measured', measured):.4g}{unit}"
    if guess is None or (isinstance(guess, str) and not guess.strip()):
        return f"No guess recorded; measured: {shown}."
    if choices:
        said = str(guess).strip().lower()
        if said not in allowed:
            raise ValueError(f"`guess` must be one of {allowed} or None, got {guess!r}")
        verdict = "Right." if repr(said) == shown else "Not this time."
        return f"You guessed {said!r}; measured: {shown}. {verdict}"
    value, true = _number("guess", guess), _number("measured", measured)
    off = abs(value - true)
    relative = f" ({off / abs(true):.0%} of the measured value)" if true and off else ""
    verdict = "Exactly right." if off == 0 else f"Off by {off:.4g}{unit}{relative}."
    return f"You guessed {value:.4g}{unit}; measured: {shown}. {verdict}"


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"`{name}` must be a number (or None), got {value!r}")
    if math.isnan(value):
        raise ValueError(f"`{name}` must be a number, got NaN")
    return float(value)
