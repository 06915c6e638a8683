"""compare_prediction: blank guesses never fail, numbers and choices are compared."""

import numpy as np
import pytest

from rlcourse.predictions import compare_prediction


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


def test_choices_ignore_case_and_spaces():
    line = compare_prediction(" WORSE ", "worse", choices=("better", "worse"))
    assert line == "You guessed 'worse'; measured: 'worse'. Right."


@pytest.mark.parametrize(
    "guess, kwargs, error, says",
    [
        ("three", {}, TypeError, "`guess` must be a number"),
        (True, {}, TypeError, "`guess` must be a number"),
        (float("nan"), {}, ValueError, "got NaN"),
        ("maybe", {"choices": ("better", "worse")}, ValueError, "one of"),
    ],
)
def test_a_guess_of_the_wrong_kind_is_a_clear_error(guess, kwargs, error, says):
    with pytest.raises(error, match=says):
        compare_prediction(guess, "worse" if kwargs else 1.0, **kwargs)
