"""The pen-and-paper checks take the right number and name the usual slips."""

import pytest

from rlcourse.checks import ExerciseError
from rlcourse.checks.by_hand import (
    check_max_by_hand,
    check_q_star_by_hand,
    check_td_by_hand,
)


def test_the_right_numbers_pass_rounded_to_three_decimals():
    assert check_td_by_hand(lambda: 0.6)
    assert check_q_star_by_hand(lambda: [[2.25, 2.5], [4.5, 5.0]])
    assert check_max_by_hand(lambda: 0.8749)


@pytest.mark.parametrize(
    "check, typed, says",
    [
        (check_td_by_hand, 3.2, "that is the TD error"),
        (check_td_by_hand, 2.2, "that is the TD target"),
        (check_td_by_hand, -0.6, "not its mean"),
        (check_td_by_hand, 1.0, "discounted by gamma"),
        (check_td_by_hand, -1.0, "did not terminate"),
        (check_td_by_hand, 7, "step by step"),
        (check_max_by_hand, 0.5, "that is max E"),
        (check_max_by_hand, 0.25, "mean of the true values"),
        (check_td_by_hand, "0.6", "one number"),
    ],
)
def test_wrong_numbers_are_refused_with_the_slip(check, typed, says):
    with pytest.raises(ExerciseError, match=says):
        check(lambda: typed)


def test_a_q_star_table_names_the_wrong_entry_and_its_shape():
    with pytest.raises(ExerciseError, match=r"q\*\(A, 0\) is not 2"):
        check_q_star_by_hand(lambda: [[2.0, 2.5], [4.5, 5.0]])  # A forever: 1 / 0.5
    with pytest.raises(ExerciseError, match="a 2 x 2 table"):
        check_q_star_by_hand(lambda: [2.5, 5.0])  # V, not Q


def test_a_stub_is_not_written_yet():
    def stub():
        raise NotImplementedError

    assert not check_td_by_hand(stub)
