"""compare_prediction: blank guesses never fail, numbers and choices are compared."""

import json
import re
from pathlib import Path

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


NOTEBOOKS = sorted(Path(__file__).resolve().parents[1].glob("notebooks/0[2-6]_*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.stem)
def test_every_predict_first_is_recorded_then_compared(path):
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    sources = ["".join(cell["source"]) for cell in cells]
    prompts = [i for i, s in enumerate(sources) if "**Predict first:**" in s]
    assert prompts, f"{path.name} has no recorded prediction"
    for i in prompts:
        guess = re.search(r"^(guess_\w+) = None", sources[i + 1], re.MULTILINE)
        assert guess, f"{path.name}: no guess cell after the prompt in cell {i}"
        later = "".join(sources[i + 2 :])
        assert re.search(rf"compare_prediction\(\s*{guess[1]},", later), guess[1]
