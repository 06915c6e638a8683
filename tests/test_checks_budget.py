"""check_schedule_by_hand passes the schedule's numbers and names each usual slip."""

import math

import numpy as np
import pytest

from rlcourse import checks
from rlcourse.checks.by_hand import (
    SCHEDULE_QUESTION,
    check_schedule_by_hand,
)
from rlcourse.checks.by_hand import schedule_answers as answers
from rlcourse.core.exploration import epsilon_schedule_values

Q = SCHEDULE_QUESTION


def by_search():
    """The question's (d, B) without its formula: the d whose schedule, run by
    the package, first reaches the floor at episode floor_at (bisection)."""
    low, high = 0.5, 1.0
    for _ in range(100):
        middle = (low + high) / 2
        if Q["epsilon_start"] * middle ** Q["floor_at"] > Q["epsilon_end"]:
            high = middle
        else:
            low = middle
    values = epsilon_schedule_values(
        Q["episodes"], Q["epsilon_start"], Q["epsilon_end"], low
    )
    return low, float(values.sum())


def rejected(pair, case, *fragments):
    with pytest.raises(checks.ExerciseError) as info:
        check_schedule_by_hand(lambda: pair)
    message = str(info.value)
    assert f"case '{case}'" in message, message
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in:\n{message}"
    return message


def test_the_answers_are_the_package_schedules():
    decay, budget = answers()
    found_decay, found_budget = by_search()
    assert math.isclose(decay, found_decay, rel_tol=1e-12)
    assert math.isclose(budget, found_budget, rel_tol=1e-9)
    # The geometric series until the floor, then the floor: 108.0 + 15.0.
    before = (1 - decay**500) / (1 - decay)
    assert round(before, 1) == 108.0 and math.isclose(budget, before + 15.0)


@pytest.mark.parametrize(
    "pair",
    [
        answers(),
        by_search(),
        (0.01 ** (1 / 500), 123.0),  # B to one decimal
        (0.99083, 122.98),  # d to five decimals
        np.array(answers()),
        [np.float64(x) for x in answers()],
    ],
    ids=["exact", "searched", "B rounded", "d rounded", "array", "list"],
)
def test_right_numbers_pass(pair):
    verdict = check_schedule_by_hand(lambda: pair)
    assert verdict and repr(verdict) == "✓ schedule_by_hand passes all 2 checks"


_, B = answers()


@pytest.mark.parametrize(
    ("decay", "says"),
    [
        (0.01 ** (1 / 501), "one episode late"),
        (0.01 ** (1 / 499), "one episode early"),
        (1 - 0.99 / 500, "a straight line"),
        (1 + math.log(0.01) / 500, "first-order approximation"),
        (0.995, "the tutorial's 0.995"),
        (0.01 / 500, "multiplies epsilon once per episode"),
        (1.2, "(floor / epsilon_start) ** (1 / k)"),
    ],
)
def test_wrong_decays_are_named(decay, says):
    rejected((decay, B), "the decay d", says)


D, _ = answers()


@pytest.mark.parametrize(
    ("budget", "says"),
    [
        ((1 - D**500) / (1 - D), "before the floor alone"),
        (15.0, "the floor's 1,500 episodes alone"),
        ((1 - D**2000) / (1 - D), "ignores the floor"),
        (1 / (1 - D), "infinitely many"),
        ((1 - D**500) / (1 - D) + 20.0, "1,500 episodes, not 2,000"),
        (500.0, "counts every episode before the floor as epsilon_start"),
        (
            epsilon_schedule_values(2000, 1.0, 0.01, 0.995).sum(),
            "the tutorial's schedule",
        ),
        (150.0, "a geometric series"),
    ],
)
def test_wrong_budgets_are_named(budget, says):
    rejected((D, budget), "the budget B", says)


@pytest.mark.parametrize("got", [0.99, (0.99,), (0.99, "123"), "0.99, 123", None])
def test_anything_but_two_numbers_is_refused(got):
    rejected(got, "the decay d", "(d, B): two numbers")


def test_a_crash_is_reported_as_the_case_that_caused_it():
    def crashes():
        return 0.01 ** (1 / 0), 0

    with pytest.raises(checks.ExerciseError, match="ZeroDivisionError"):
        check_schedule_by_hand(crashes)


def test_not_written_yet_is_one_line():
    def stub():
        raise NotImplementedError("Exercise")

    verdict = check_schedule_by_hand(stub)
    assert not verdict and "not written yet" in repr(verdict)


def test_it_is_exported_next_to_the_other_checks():
    assert checks.check_schedule_by_hand is check_schedule_by_hand
    assert "check_schedule_by_hand" in checks.__all__
    assert not hasattr(checks, "check_decay_for_budget")  # the chore it replaced
