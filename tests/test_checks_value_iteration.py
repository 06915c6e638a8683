"""check_value_iteration accepts synchronous and in-place sweeps and names each bug."""

import re

import numpy as np
import pytest

from rlcourse.checks import ExerciseError
from rlcourse.checks.value_iteration import (
    BUG_HINTS,
    CORRIDOR,
    _wrong_entries,
    check_value_iteration,
)
from rlcourse.core import planning


def student(bug=None, in_place=False):
    """A student's value iteration, written as a notebook would, with one bug."""

    def value_iteration(P, gamma):
        q = np.zeros((len(P), len(P[0])))
        for _ in range(1 if bug == "one sweep" else 5000):
            old = q.copy()
            source = q if in_place else old
            for s in range(len(P)):
                for a in range(len(P[s])):
                    outcomes = P[s][a][:1] if bug == "first outcome" else P[s][a]
                    total = 0.0
                    for p, s2, r, done in outcomes:
                        p = 1.0 if bug == "first outcome" else p
                        nxt = source[s2].mean() if bug == "no max" else source[s2].max()
                        g = 1.0 if bug == "gamma ignored" else gamma
                        end = done and bug != "terminal bootstrap"
                        total += p * (r + (0.0 if end else g * nxt))
                    q[s, a] = total
            if np.abs(q - old).max() < 1e-11:
                break
        return q.max(axis=1) if bug == "V" else q

    return value_iteration


@pytest.mark.parametrize("in_place", [False, True])
def test_synchronous_and_in_place_sweeps_pass(in_place):
    verdict = check_value_iteration(student(in_place=in_place))
    assert verdict and repr(verdict) == "✓ value_iteration passes all 4 checks"


@pytest.mark.parametrize("in_place", [False, True])
@pytest.mark.parametrize("bug", list(BUG_HINTS))
def test_each_bug_is_named(bug, in_place):
    with pytest.raises(ExerciseError, match=re.escape("hint: " + BUG_HINTS[bug][:30])):
        check_value_iteration(student(bug, in_place))


def test_v_instead_of_q_is_named():
    with pytest.raises(ExerciseError, match="that is V, one value per state"):
        check_value_iteration(student("V"))


def test_the_package_answer_and_a_stub():
    with pytest.raises(ExerciseError, match="rlcourse's own"):
        check_value_iteration(planning.value_iteration)

    def stub(P, gamma):
        raise NotImplementedError

    assert not check_value_iteration(stub)


def test_the_students_table_cannot_change_the_next_case():
    def spoils_p(P, gamma):
        q = planning.transition_arrays(P)[0] * 0
        P[0][0].clear()
        return q

    with pytest.raises(ExerciseError, match="case 'a corridor"):
        check_value_iteration(spoils_p)


def test_every_wrong_entry_is_listed_at_once():
    right = student()

    def two_entries_off(P, gamma):
        q = right(P, gamma)
        q[0, 1] += 0.5  # two slips of arithmetic, far apart in the table
        q[len(P) - 1, 0] -= 0.25
        return q

    with pytest.raises(ExerciseError, match="2 of the 8 entries differ") as caught:
        check_value_iteration(two_entries_off)
    expected = planning.value_iteration(CORRIDOR, 0.9)  # the first case's world
    message = str(caught.value)
    for s, a, off in ((0, 1, 0.5), (3, 0, -0.25)):
        entry = f"q[{s}, {a}] = {expected[s, a] + off:.6g} (q*: {expected[s, a]:.6g})"
        assert entry in message, message


def test_a_long_list_of_wrong_entries_is_cut_with_a_count():
    q_star = np.zeros((16, 4))  # FrozenLake's size
    listed = _wrong_entries(q_star + 1.0, q_star)
    assert listed.startswith("64 of the 64 entries differ: q[0, 0] = 1 (q*: 0)")
    assert listed.endswith("q[1, 1] = 1 (q*: 0), and 58 more")
    assert len(listed.splitlines()) == 2  # at most six entries, three a line
