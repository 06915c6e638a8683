"""Predictions: a guess is checked where it is written, and compared after the run."""

import math
import re

import numpy as np
import pytest

from rlcourse.predictions import (
    MORE_OR_FEWER,
    compare_prediction,
    record_guess,
)


@pytest.mark.parametrize("blank", [None, "", "   "])
def test_a_blank_guess_only_gives_the_measured_answer(blank):
    assert compare_prediction(blank, 2.5) == "No guess recorded; measured: 2.5."
    line = compare_prediction(blank, "Worse", choices=("better", "worse"))
    assert line == "No guess recorded; measured: 'worse'."


def test_numbers_say_how_far_off():
    line = compare_prediction(-20, np.float64(-30.5))
    assert line == (
        "You guessed -20; measured: -30.5. Off by 10.5 (34% of the measured value)."
    )
    assert compare_prediction(np.int64(4), 4).endswith("Exactly right.")


def test_choices_ignore_case_and_spaces_and_show_the_guess_as_written():
    line = compare_prediction(" WORSE ", "worse", choices=("better", "worse"))
    assert line == "You guessed 'WORSE'; measured: 'worse'. Right."
    # Issue: "You guessed '1/n^0.6'" for 1/N^0.6 (notebook 06's step sizes).
    sizes = ("alpha 0.2", "alpha 0.05", "1/N^0.6", "1/N")
    line = compare_prediction("1/N^0.6", "1/n", choices=sizes)
    assert line == "You guessed '1/N^0.6'; measured: '1/N'. Not this time."
    assert compare_prediction("1/n", "1/N", choices=sizes).endswith("Right.")
    with pytest.raises(
        ValueError,
        match=re.escape("one of ['alpha 0.2', 'alpha 0.05', '1/N^0.6', '1/N']"),
    ):
        compare_prediction("1/N^2", "1/N", choices=sizes)


def test_a_percentage_is_off_by_percentage_points():
    # Issue: "Off by 28.5% (55% of the measured value)": points or percent?
    line = compare_prediction(80, 51.5, unit="%")
    assert line == (
        "You guessed 80%; measured: 51.5%. Off by 28.5 percentage points (55% of "
        "the measured value)."
    )
    assert compare_prediction(2, 1, unit="%").endswith(
        "Off by 1 percentage point (100% of the measured value)."
    )


@pytest.mark.parametrize(
    "guess, kwargs, error, says",
    [
        ("three", {}, TypeError, "`guess` must be a number"),
        (True, {}, TypeError, "`guess` must be a number"),
        (float("nan"), {}, ValueError, "must be a finite number, got nan"),
        ("maybe", {"choices": ("better", "worse")}, ValueError, "one of"),
    ],
)
def test_a_guess_of_the_wrong_kind_is_a_clear_error(guess, kwargs, error, says):
    with pytest.raises(error, match=says):
        compare_prediction(guess, "worse" if kwargs else 1.0, **kwargs)


@pytest.mark.parametrize(
    "unit, one, two, off",
    [
        ("seeds", "1 seed", "2 seeds", "1 seed"),
        (" seeds", "1 seed", "2 seeds", "1 seed"),  # the notebooks' older spelling
        ("seed", "1 seed", "2 seeds", "1 seed"),
        (("episode", "episodes"), "1 episode", "2 episodes", "1 episode"),
        ("%", "1%", "2%", "1 percentage point"),
        ("", "1", "2", "1"),
    ],
)
def test_a_unit_is_singular_for_one_and_plural_otherwise(unit, one, two, off):
    # Issue 32: "You guessed 1 seeds ... Off by 1 seeds".
    line = compare_prediction(1, 2, unit=unit)
    assert line == f"You guessed {one}; measured: {two}. Off by {off} (50% of the " + (
        "measured value)."
    )
    assert compare_prediction(3, 1, unit=unit).startswith("You guessed 3")


FEWER = dict(unit="seeds", baseline=4, directions=MORE_OR_FEWER)


@pytest.mark.parametrize(
    "guess, ends",
    [
        (1, "Off by 1 seed, but the right direction: fewer."),
        (3, "Off by 3 seeds, but the right direction: fewer."),
        (4, "Off by 4 seeds; the direction was fewer, not as many."),
        (0, "Exactly right."),
        ("Fewer", "Right."),
        ("more", "Not this time."),
    ],
)
def test_a_guess_in_the_right_direction_is_credited(guess, ends):
    # Notebook 03: 4 of 4 seeds solved at decay 0.995; at 0.999, more or fewer?
    line = compare_prediction(guess, 0, **FEWER)
    assert "measured: 0 seeds (fewer than the baseline, 4 seeds)" in line
    assert line.endswith(ends), line


def test_the_direction_of_an_equal_measure_and_a_blank_guess():
    line = compare_prediction(None, 4, **FEWER)
    assert (
        line
        == "No guess recorded; measured: 4 seeds (as many as the baseline, 4 seeds)."
    )
    worse = compare_prediction(
        -120, -150, baseline=-130, directions=("worse", "the same", "better")
    )
    assert worse.endswith("; the direction was worse, not better.")


@pytest.mark.parametrize(
    "call, error, says",
    [
        # issue 27's four
        (lambda: compare_prediction(math.inf, math.inf), ValueError,
         "`measured` must be a finite number, got inf"),
        (lambda: compare_prediction(1.0, -math.inf), ValueError, "finite number"),
        (lambda: compare_prediction(math.inf, 1.0), ValueError,
         "`guess` must be a finite number, got inf"),
        (lambda: compare_prediction("better", "maybe", choices=("better", "worse")),
         ValueError, "`measured` must be one of ['better', 'worse'], got 'maybe'"),
        (lambda: compare_prediction("better", "worse", choices="better"), TypeError,
         "`choices` must be a sequence of strings such as ('better', 'worse'), not "
         "one string"),
        (lambda: compare_prediction(1, 2, unit=None), TypeError,
         "`unit` must be a string"),
        # and their neighbours
        (lambda: compare_prediction("a", "a", choices=("a", "A")), ValueError,
         "`choices` must differ"),
        (lambda: compare_prediction("a", "a", choices=("a", 1)), TypeError,
         "non-blank strings"),
        (lambda: compare_prediction("fewer", 0), TypeError,
         "needs the `baseline` it compares with"),
        (lambda: compare_prediction("less", 0, **FEWER), ValueError,
         "a number or one of ['fewer', 'as many', 'more']"),
        (lambda: compare_prediction(1, 0, unit="seeds", baseline=math.nan), ValueError,
         "`baseline` must be a finite number"),
        (lambda: compare_prediction(1, 0, baseline=4, directions=("up", "down")),
         ValueError, "`directions` must be three words"),
        (lambda: compare_prediction("a", "a", choices=("a", "b"), baseline=1),
         ValueError, "a choice question"),
    ],
)  # fmt: skip
def test_bad_arguments_are_clear_errors(call, error, says):
    with pytest.raises(error, match=re.escape(says)):
        call()


# record_guess: the guess cell refuses a guess of the wrong kind --------------


COUNT = dict(between=(0, 4), whole=True)


@pytest.mark.parametrize(
    "guess, kwargs, recorded",
    [
        (None, COUNT, None),
        ("  ", COUNT, None),
        (3, COUNT, 3),
        (np.int64(0), COUNT, 0),
        (4.0, COUNT, 4),
        (" Fewer ", {**COUNT, "choices": MORE_OR_FEWER}, "Fewer"),  # as written
        (2, {**COUNT, "choices": MORE_OR_FEWER}, 2),
        ("WORSE", {"choices": ("better", "worse")}, "WORSE"),
        (-0.25, {}, -0.25),
    ],
)
def test_record_guess_keeps_a_guess_of_the_right_kind(guess, kwargs, recorded):
    got = record_guess(guess, **kwargs)
    assert got == recorded and type(got) is type(recorded)


@pytest.mark.parametrize(
    "guess, kwargs, error, says",
    [
        # notebook 03's "more or fewer?", where the question takes a number
        ("fewer", COUNT, TypeError,
         "`guess` must be a whole number from 0 to 4, or None (not yet written); "
         "got 'fewer'"),
        ("3", COUNT, TypeError, "got '3'"),
        (2.5, COUNT, ValueError, "a whole number from 0 to 4"),
        (5, COUNT, ValueError, "a whole number from 0 to 4"),
        (7, {**COUNT, "choices": MORE_OR_FEWER}, ValueError,
         "or one of ['fewer', 'as many', 'more']"),
        ("maybe", {"choices": ("better", "worse")}, ValueError,
         "`guess` must be one of ['better', 'worse'], or None"),
        (1, {"choices": ("better", "worse")}, TypeError, "one of ['better', 'worse']"),
        (True, {}, TypeError, "`guess` must be a number"),
        (math.nan, {}, ValueError, "got nan"),
        (math.inf, {"between": (0, math.inf)}, ValueError, "of at least 0"),
        ([1], {}, TypeError, "got [1]"),
    ],
)  # fmt: skip
def test_record_guess_refuses_a_guess_of_the_wrong_kind(guess, kwargs, error, says):
    with pytest.raises(error, match=re.escape(says)):
        record_guess(guess, **kwargs)


def test_record_guess_says_what_it_recorded_or_what_to_write(capsys):
    # Issue: the guess cell printed nothing, so a student had no confirmation.
    record_guess(3, **COUNT)
    assert capsys.readouterr().out == "Guess recorded: 3.\n"
    record_guess(" Fewer ", **COUNT, choices=MORE_OR_FEWER)
    assert capsys.readouterr().out == "Guess recorded: 'Fewer'.\n"
    record_guess(None, **COUNT, choices=MORE_OR_FEWER)
    assert capsys.readouterr().out == (
        "Not guessed yet: replace None with a whole number from 0 to 4, or one of "
        "['fewer', 'as many', 'more'], then run this cell again.\n"
    )
    with pytest.raises(ValueError):
        record_guess(7, **COUNT)
    assert capsys.readouterr().out == ""  # a refused guess: only the error


def test_record_guess_refuses_bad_arguments_even_with_a_blank_guess():
    with pytest.raises(TypeError, match="`between` must be a pair"):
        record_guess(None, between=4)
    with pytest.raises(ValueError, match="low <= high"):
        record_guess(None, between=(4, 0))
    with pytest.raises(TypeError, match="not one string"):
        record_guess(None, choices="better")


def test_a_recorded_guess_compares_as_typed():
    for typed in (1, "fewer", None):
        recorded = record_guess(typed, **COUNT, choices=MORE_OR_FEWER)
        assert compare_prediction(recorded, 0, **FEWER) == compare_prediction(
            typed, 0, **FEWER
        )


# The notebooks' own guess cells are checked in tests/test_notebooks.py
# (test_every_predict_first_is_recorded_then_compared, for every notebook).
