"""check_sarsa_update accepts correct updates and names each classic mistake."""

import numpy as np
import pytest

from rlcourse.checks import ExerciseError
from rlcourse.checks.update import SARSA_MISTAKES as MISTAKES
from rlcourse.checks.update import check_sarsa_update
from rlcourse.core.update import sarsa_update

KEYS = ["max", "same action", "terminal bootstrap", "next pair updated"]
MISTAKE_HINTS = dict(zip(KEYS, (hint for _, hint in MISTAKES), strict=True))


def with_if(
    q, state, action, reward, next_state, next_action, terminated, alpha, gamma
):
    if terminated:
        target = reward
    else:
        target = reward + gamma * q[next_state, next_action]
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return td_error


def with_mask(
    q, state, action, reward, next_state, next_action, terminated, alpha, gamma
):
    old = q[state, action]
    td = reward + gamma * (1 - terminated) * q[next_state, next_action] - old
    q[state, action] = old + alpha * td
    return np.float64(td)


@pytest.mark.parametrize("update", [with_if, with_mask])
def test_correct_updates_pass(update):
    verdict = check_sarsa_update(update)
    assert verdict and repr(verdict) == "✓ sarsa_update passes all 7 checks"


def mistaken(mistake):
    def update(
        q, state, action, reward, next_state, next_action, terminated, alpha, gamma
    ):
        bootstrap_action = action if mistake == "same action" else next_action
        future = gamma * q[next_state, bootstrap_action]
        if mistake == "max":
            future = gamma * q[next_state].max()
        if terminated and mistake != "terminal bootstrap":
            future = 0.0
        s, a = (
            (next_state, next_action)
            if mistake == "next pair updated"
            else (state, action)
        )
        td = reward + future - q[s, a]
        q[s, a] += alpha * td
        return td

    return update


@pytest.mark.parametrize("mistake", MISTAKE_HINTS)
def test_each_classic_mistake_is_named(mistake):
    with pytest.raises(ExerciseError) as caught:
        check_sarsa_update(mistaken(mistake))
    message = str(caught.value)
    assert MISTAKE_HINTS[mistake] in message
    for other, hint in MISTAKE_HINTS.items():
        if other != mistake:
            assert hint not in message


def test_other_mistakes():
    def on_a_copy(
        q, state, action, reward, next_state, next_action, terminated, alpha, gamma
    ):
        return with_if(
            q.copy(),
            state,
            action,
            reward,
            next_state,
            next_action,
            terminated,
            alpha,
            gamma,
        )

    def returns_the_table(q, *args):
        with_if(q, *args)
        return q

    def td_after_the_update(q, state, action, *args):
        with_if(q, state, action, *args)
        return 0.0

    expected = {
        on_a_copy: "a copy does not reach the caller",
        returns_the_table: "return td_error",
        td_after_the_update: "the value BEFORE the update",
    }
    for update, text in expected.items():
        with pytest.raises(ExerciseError, match="sarsa_update") as caught:
            check_sarsa_update(update)
        assert text in str(caught.value), (update.__name__, str(caught.value))


def test_a_stub_is_reported_as_not_written():
    def stub(*args):
        raise NotImplementedError

    verdict = check_sarsa_update(stub)
    assert not verdict and "not written yet" in repr(verdict)


def test_the_package_update_is_refused():
    with pytest.raises(
        ExerciseError, match="rlcourse's own rlcourse.core.update.sarsa_update"
    ):
        check_sarsa_update(sarsa_update)


def test_its_answers_are_the_package_update():
    # Every case's expected table and TD error is sarsa_update's: a correct
    # update that a student wrote passes, and agrees with it on every case.
    assert check_sarsa_update(with_if)
