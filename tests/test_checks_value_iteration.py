"""check_value_iteration accepts synchronous and in-place sweeps and names each bug."""

import re

import numpy as np
import pytest

from rlcourse import planning
from rlcourse.checks import ExerciseError
from rlcourse.checks.value_iteration import BUG_HINTS, check_value_iteration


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
