"""Recorded predictions: write a guess down before a run, compare it after.

A "Predict first" cell records the guess with :func:`record_guess`, which
refuses a guess of the wrong kind before any training runs::

    guess_solved = record_guess(None, between=(0, 4), whole=True,
                                choices=MORE_OR_FEWER)  # replace None

The cell after the experiment prints :func:`compare_prediction`: how far off
the guess is and whether it went the right way. Nothing is graded.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Sequence

#: Direction words (below, equal to, above a baseline) for a count, and the default.
MORE_OR_FEWER = ("fewer", "as many", "more")
LOWER_OR_HIGHER = ("lower", "the same", "higher")

Guess = float | int | str | None


def record_guess(
    guess: object,
    *,
    choices: Sequence[str] = (),
    between: tuple[float, float] | None = None,
    whole: bool = False,
) -> Guess:
    """A guess, checked where it is written; prints the one line it recorded.

    Args:
        guess: ``None`` (or ``""``) while not written; else a number, or one
            of ``choices`` (case and spaces do not matter).
        choices: The words the question accepts; with none, only numbers.
        between: The numbers accepted, ``(low, high)``, both included; None
            for any finite number if ``choices`` is empty, else for none.
        whole: Accept whole numbers only (a count of seeds, say), as ints.

    Returns:
        None for a blank guess, the choice (stripped), or the number.

    Raises:
        TypeError: For a guess of the wrong kind, saying what is accepted.
        ValueError: For a number out of range, NaN, inf or not whole when
            ``whole``, a word not among ``choices``, or bad ``choices``.

    Example:
        >>> record_guess(None, between=(0, 4), whole=True) is None
        Not guessed yet: replace None with a whole number from 0 to 4, then run this cell again.
        True
        >>> record_guess(" Fewer", between=(0, 4), whole=True, choices=MORE_OR_FEWER)
        Guess recorded: 'Fewer'.
        'Fewer'
        >>> record_guess("fewer", between=(0, 4), whole=True)
        Traceback (most recent call last):
        ...
        TypeError: `guess` must be a whole number from 0 to 4, or None (not yet written); got 'fewer'
    """  # noqa: E501
    allowed = _choices(choices)
    numbers_ok = between is not None or whole or not allowed
    low, high = _bounds(between)
    kinds = _kinds(allowed, numbers_ok, low, high, whole)
    if guess is None or (isinstance(guess, str) and not guess.strip()):
        print(f"Not guessed yet: replace None with {kinds}, then run this cell again.")
        return None
    wanted = f"{kinds}, or None (not yet written)"
    recorded: Guess
    if isinstance(guess, str):
        if _match(guess, allowed) is None:
            error = ValueError if allowed else TypeError
            raise error(f"`guess` must be {wanted}; got {guess!r}")
        recorded = guess.strip()
    else:
        if not numbers_ok or not _is_number(guess):
            raise TypeError(f"`guess` must be {wanted}; got {guess!r}")
        value = float(guess)  # type: ignore[arg-type]
        fits = math.isfinite(value) and low <= value <= high
        if not fits or (whole and not value.is_integer()):
            raise ValueError(f"`guess` must be {wanted}; got {guess!r}")
        recorded = int(value) if whole else value
    print(f"Guess recorded: {recorded!r}.")
    return recorded


def compare_prediction(
    guess: Guess,
    measured: float | str,
    *,
    choices: Sequence[str] = (),
    unit: str | tuple[str, str] = "",
    baseline: float | None = None,
    directions: Sequence[str] = LOWER_OR_HIGHER,
) -> str:
    """Say how far a recorded guess is from the measured answer.

    Args:
        guess: ``None`` or ``""`` if not written, a number, one of
            ``choices``, or (with ``baseline``) one of ``directions``, in any case.
        measured: What the run measured: a finite number, or one of ``choices``.
        choices: The answers a choice question allows; empty for a number.
        unit: The noun after each number, singular or plural, or a
            ``(singular, plural)`` pair; with ``"%"``, differences are points.
        baseline: The number the question compares with ("more or fewer than
            at 0.995?"): a guess on the measured side of it is credited.
        directions: The words for below, equal to and above ``baseline``.

    Raises:
        TypeError, ValueError: For a guess that is none of these, a NaN or
            infinite number, a measured answer outside ``choices``, or bad
            ``choices`` or ``unit``.

    Example:
        >>> compare_prediction(1, 0, unit="seeds")
        'You guessed 1 seed; measured: 0 seeds. Off by 1 seed.'
        >>> compare_prediction(1, 0, unit="seeds", baseline=4, directions=MORE_OR_FEWER)
        'You guessed 1 seed; measured: 0 seeds (fewer than the baseline, 4 seeds). Off by 1 seed, but the right direction: fewer.'
        >>> compare_prediction(20, 44.5, unit="%")
        'You guessed 20%; measured: 44.5%. Off by 24.5 percentage points (55% of the measured value).'
        >>> compare_prediction(None, -13.0)
        'No guess recorded; measured: -13.'
    """  # noqa: E501
    singular, plural = _unit(unit)
    allowed = _choices(choices)
    if allowed and baseline is not None:
        raise ValueError(
            "`baseline` compares numbers; a choice question (`choices` "
            f"{list(allowed)}) takes none, got baseline={baseline!r}"
        )
    if allowed:
        answer = _choice("measured", measured, allowed)
        shown = repr(answer)
    else:
        true = _finite("measured", measured)
        shown = _amount(true, singular, plural)
    if baseline is not None:
        words, base = _choices(directions), _finite("baseline", baseline)
        if len(words) != 3:
            raise ValueError(
                "`directions` must be three words, for below, equal to and above "
                f"the baseline, such as {MORE_OR_FEWER}; got {directions!r}"
            )
        way = words[_side(true, base)]
        than = "as" if way == words[1] else "than"
        shown += f" ({way} {than} the baseline, {_amount(base, singular, plural)})"
    if guess is None or (isinstance(guess, str) and not guess.strip()):
        return f"No guess recorded; measured: {shown}."
    if isinstance(guess, str) and not allowed and baseline is None:
        raise TypeError(
            f"`guess` must be a number (or None), got {guess!r}; a word such "
            f"as {directions[0]!r} needs the `baseline` it compares with"
        )
    if allowed or isinstance(guess, str):  # a choice, or a direction word
        if allowed:
            said, right = _choice("guess", guess, allowed), answer
        else:
            said, right = _choice("guess", guess, words, "a number or one of"), way
        verdict = "Right." if said == right else "Not this time."
        return f"You guessed {str(guess).strip()!r}; measured: {shown}. {verdict}"
    value = _finite("guess", guess)
    line = f"You guessed {_amount(value, singular, plural)}; measured: {shown}. "
    off = _off(value, true, singular, plural)
    if baseline is None or value == true:
        return line + off
    guessed_way = words[_side(value, base)]
    if guessed_way == way:
        return line + off[:-1] + f", but the right direction: {way}."
    return line + off[:-1] + f"; the direction was {way}, not {guessed_way}."


def _off(value: float, true: float, singular: str, plural: str) -> str:
    """``"Off by 3 seeds (75% of the measured value)."``, or "Exactly right."."""
    off = abs(value - true)
    if off == 0:
        return "Exactly right."
    relative = f" ({off / abs(true):.0%} of the measured value)" if true else ""
    if singular == "%":  # 20% against 44.5%: 24.5 points, not 24.5% of 44.5%
        singular, plural = "percentage point", "percentage points"
    return f"Off by {_amount(off, singular, plural)}{relative}."


def _side(value: float, baseline: float) -> int:
    """0 below ``baseline``, 1 equal to it, 2 above it."""
    return 1 + (value > baseline) - (value < baseline)


def _amount(value: float, singular: str, plural: str) -> str:
    """``value`` with its unit: ``"1 seed"``, ``"0 seeds"``, ``"2.5 seeds"``."""
    noun = singular if abs(value) == 1 else plural
    space = " " if noun[:1].isalpha() else ""  # "2 seeds", but "2%"
    return f"{value:.4g}{space}{noun}"


def _unit(unit: object) -> tuple[str, str]:
    """The unit's singular and plural: ``"seeds"`` -> ``("seed", "seeds")``."""
    if isinstance(unit, tuple) and all(isinstance(u, str) for u in unit):
        if len(unit) == 2:
            return unit[0].strip(), unit[1].strip()
    if not isinstance(unit, str):
        raise TypeError(
            f'`unit` must be a string such as "seeds" ("" for none), or a '
            f"(singular, plural) pair of strings; got {unit!r}"
        )
    word = unit.strip()
    if not word.isalpha():  # "", "%", "m/s": no plural
        return word, word
    if word.endswith("s") and len(word) > 1:
        return word[:-1], word
    return word, word + "s"


def _choices(choices: object) -> tuple[str, ...]:
    """``choices`` stripped, checked: non-blank strings, distinct in any case."""
    if isinstance(choices, str):
        raise TypeError(
            f"`choices` must be a sequence of strings such as ('better', "
            f"'worse'), not one string; got {choices!r}"
        )
    if not isinstance(choices, Iterable):
        raise TypeError(f"`choices` must be a sequence of strings, got {choices!r}")
    items = tuple(choices)
    words = [c for c in items if isinstance(c, str) and c.strip()]
    if len(words) != len(items):
        raise TypeError(f"`choices` must hold non-blank strings, got {items!r}")
    allowed = tuple(c.strip() for c in words)
    if len({c.casefold() for c in allowed}) != len(allowed):
        raise ValueError(f"`choices` must differ (case aside), got {items!r}")
    return allowed


def _choice(
    name: str, value: object, allowed: tuple[str, ...], kind: str = "one of"
) -> str:
    """The one of ``allowed`` that ``value`` is (case and spaces aside), else raise."""
    if not isinstance(value, str):
        raise TypeError(f"`{name}` must be {kind} {list(allowed)}, got {value!r}")
    match = _match(value, allowed)
    if match is None:
        raise ValueError(f"`{name}` must be {kind} {list(allowed)}, got {value!r}")
    return match


def _match(value: str, allowed: tuple[str, ...]) -> str | None:
    """The one of ``allowed`` that ``value`` is, case and spaces aside; or None."""
    said = value.strip().casefold()
    return next((word for word in allowed if word.casefold() == said), None)


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _finite(name: str, value: object) -> float:
    """``value`` as a float, if it is a finite real number (not a bool)."""
    if not _is_number(value):
        raise TypeError(f"`{name}` must be a number (or None), got {value!r}")
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        raise ValueError(f"`{name}` must be a finite number, got {value!r}")
    return number


def _bounds(between: object) -> tuple[float, float]:
    """``between`` as ``(low, high)``, checked; None is the whole line."""
    if between is None:
        return -math.inf, math.inf
    if not (isinstance(between, (tuple, list)) and len(between) == 2):
        raise TypeError(f"`between` must be a pair (low, high), got {between!r}")
    if not all(_is_number(b) and not math.isnan(b) for b in between):
        raise TypeError(f"`between` must hold two numbers, got {between!r}")
    low, high = (float(b) for b in between)
    if low > high:
        raise ValueError(f"`between` must have low <= high, got {between!r}")
    return low, high


def _kinds(
    allowed: tuple[str, ...], numbers_ok: bool, low: float, high: float, whole: bool
) -> str:
    """What a guess may be, in words: 'a whole number from 0 to 4, or ...'."""
    parts = []
    if numbers_ok:
        kind = "a whole number" if whole else "a number"
        if math.isfinite(low) and math.isfinite(high):
            kind += f" from {low:g} to {high:g}"
        elif math.isfinite(low):
            kind += f" of at least {low:g}"
        elif math.isfinite(high):
            kind += f" of at most {high:g}"
        parts.append(kind)
    if allowed:
        parts.append(f"one of {list(allowed)}")
    return ", or ".join(parts)
