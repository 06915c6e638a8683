"""check_expected_sarsa_update accepts correct updates and names each mistake."""

import numpy as np
import pytest

from rlcourse.checks import ExerciseError, check_expected_sarsa_update
from rlcourse.checks.update import EXPECTED_SARSA_MISTAKES
from rlcourse.core.update import expected_sarsa_update, q_update

KEYS = ["max", "uniform", "epsilon split among the others", "terminal bootstrap"]
KEYS.append("no alpha")
MISTAKE_HINTS = {
    key: hint for key, (_, hint) in zip(KEYS, EXPECTED_SARSA_MISTAKES, strict=True)
}


def with_a_loop(
    q, state, action, reward, next_state, terminated, alpha, gamma, epsilon
):
    """The policy's probabilities one action at a time, ties shared."""
    row = q[next_state]
    n = len(row)
    best = [a for a in range(n) if row[a] == max(row)]
    expected = 0.0
    for a in range(n):
        p = epsilon / n + ((1 - epsilon) / len(best) if a in best else 0.0)
        expected += p * row[a]
    target = reward if terminated else reward + gamma * expected
    td = target - q[state, action]
    q[state, action] += alpha * td
    return td


def vectorised(q, state, action, reward, next_state, terminated, alpha, gamma, epsilon):
    """The policy as an array, the first best action taking all of 1 - epsilon."""
    row = q[next_state]
    policy = np.full(row.size, epsilon / row.size)
    policy[np.argmax(row)] += 1 - epsilon
    td = reward + gamma * (1 - terminated) * policy @ row - q[state, action]
    q[state, action] += alpha * td
    return np.float64(td)


@pytest.mark.parametrize("update", [with_a_loop, vectorised])
def test_correct_updates_pass(update):
    verdict = check_expected_sarsa_update(update)
    assert verdict and repr(verdict) == "✓ expected_sarsa_update passes all 8 checks"


def mistaken(mistake):
    def update(q, state, action, reward, next_state, terminated, alpha, gamma, eps):
        row = q[next_state]
        n, best = row.size, row.max()
        future = {
            "max": best,
            "uniform": row.mean(),
            "epsilon split among the others": (1 - eps) * best
            + eps * (row.sum() - best) / (n - 1),
        }.get(mistake, eps * row.mean() + (1 - eps) * best)
        if terminated and mistake != "terminal bootstrap":
            future = 0.0
        td = reward + gamma * future - q[state, action]
        q[state, action] += td if mistake == "no alpha" else alpha * td
        return td

    return update


@pytest.mark.parametrize("mistake", MISTAKE_HINTS)
def test_each_classic_mistake_is_named(mistake):
    with pytest.raises(ExerciseError) as caught:
        check_expected_sarsa_update(mistaken(mistake))
    message = str(caught.value)
    assert MISTAKE_HINTS[mistake] in message
    assert [h for h in MISTAKE_HINTS.values() if h in message] == [
        message_hint(mistake)
    ]


def message_hint(mistake):
    return MISTAKE_HINTS[mistake]


def test_a_copy_and_a_late_td_error_are_named():
    def on_a_copy(q, *args):
        return with_a_loop(q.copy(), *args)

    def td_after(q, *args):
        with_a_loop(q, *args)
        return 0.0

    for update, text in {
        on_a_copy: "a copy does not reach the caller",
        td_after: "the value BEFORE the update",
    }.items():
        with pytest.raises(ExerciseError, match=text):
            check_expected_sarsa_update(update)


def test_a_stub_is_not_written_and_the_package_answer_is_refused():
    def stub(*args):
        raise NotImplementedError

    assert "not written yet" in repr(check_expected_sarsa_update(stub))
    with pytest.raises(ExerciseError, match="rlcourse's own"):
        check_expected_sarsa_update(expected_sarsa_update)


def test_the_reference_is_the_policy_weighted_average():
    # Sutton & Barto, equation 6.9, with the probabilities written out:
    # row [6, 0, 3], epsilon 0.3: 0.1 on each action, 0.7 more on action 0.
    q = np.array([[0.0, 0.0, 0.0], [6.0, 0.0, 3.0]])
    td = expected_sarsa_update(q, 0, 1, -1.0, 1, False, 0.5, 0.9, 0.3)
    assert td == pytest.approx(-1 + 0.9 * (0.8 * 6 + 0.1 * 0 + 0.1 * 3))
    assert q[0, 1] == pytest.approx(0.5 * td) and q[0, [0, 2]].tolist() == [0, 0]


def test_greedy_expected_sarsa_is_q_learning():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q1 = rng.normal(size=(3, 4))
        q2 = q1.copy()
        args = (int(rng.integers(3)), int(rng.integers(4)), 1.0, 2, False, 0.5, 0.9)
        assert expected_sarsa_update(q1, *args, 0.0) == q_update(q2, *args)
        assert np.array_equal(q1, q2)
