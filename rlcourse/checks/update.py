"""The checks of notebook 02's update rules: ``q_update``, ``sarsa_update`` and
``expected_sarsa_update``.

A wrong table is named by the classic mistake (a buggy update) that gives it.
SARSA (Sutton & Barto 2nd ed., §6.4) bootstraps from ``q[next_state,
next_action]``; Expected Sarsa (§6.6) from the epsilon-greedy policy's value.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import Verdict, _replaced, _run_update_check
from rlcourse.core.update import expected_sarsa_update, sarsa_update
from rlcourse.core.update import q_update as reference_q_update

# (case, table rows, state, action, reward, next_state, terminated, alpha, gamma)
Q_CASES: list[tuple[Any, ...]] = [
    ("zero table, one reward", [[0, 0], [0, 0], [0, 0]], 0, 1, 1.0, 2, False, 0.5, 0.9),
    ("bootstrap from the max of the next state's row", [[0, 1], [0, 0], [5, 2]],
     0, 1, 1.0, 2, False, 0.5, 0.9),
    ("terminal transition: no bootstrap", [[0, 1], [0, 0], [5, 2]],
     0, 1, 1.0, 2, True, 0.5, 0.9),
    ("time-limit cut (truncated, so terminated=False): bootstrap",
     [[3, 4], [10, 12], [0, 0]], 0, 0, 1.0, 1, False, 0.1, 0.99),
    ("negative values: the max is the least negative", [[-2, -1], [-4, -1.5], [0, 0]],
     0, 0, -1.0, 1, False, 0.2, 1.0),
    ("gamma = 0: only the reward matters", [[1, 1], [9, 9], [0, 0]],
     0, 1, 2.0, 1, False, 0.5, 0.0),
    ("self-loop: next_state == state", [[0, 0], [2, 3], [0, 0]],
     1, 0, -1.0, 1, False, 0.25, 0.9),
    ("alpha = 1: jump to the target", [[0, 0], [7, 7], [4, -3]],
     1, 1, 0.5, 2, False, 1.0, 0.5),
]  # fmt: skip


def _adds_the_target(q, s, a, r, s2, terminated, alpha, gamma) -> None:
    """Q + alpha * target: the old value never subtracted from the target."""
    q[s, a] += alpha * (r if terminated else r + gamma * q[s2].max())


#: The usual mistakes, as buggy versions of the package's update.
Q_MISTAKES = [
    (_replaced(reference_q_update, terminated=False),
     "a terminal transition has no future: the target is just the reward (do not "
     "add gamma * max Q(next_state))"),
    (_adds_the_target,
     "that adds alpha * target: the step is alpha times the TD ERROR, so subtract "
     "the old value first: q[state, action] += alpha * (target - q[state, action])"),
]  # fmt: skip


def check_q_update(fn: Callable[..., Any]) -> Verdict:
    """Check ``q_update``, the signature and answers of :func:`rlcourse.q_update`.

    Example:
        >>> check_q_update(lambda q, *transition: 0.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: q_update, case 'zero table, one reward':
          input:    q=[[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], state=0, action=1, ...
          expected: q[0, 1] changed in place to 0.5
          got:      q unchanged: [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
          hint: write into the table you were given ...
    """
    rule = "target = reward + gamma * max(q[next_state]) (the largest value in the "
    rule += "next state's row); then q[state, action] += alpha * (target - q[state, "
    rule += "action])"
    return _run_update_check(fn, Q_CASES, reference_q_update, Q_MISTAKES, rule)


# (case, table rows, state, action, reward, next_state, next_action, terminated,
#  alpha, gamma)
SARSA_CASES: list[tuple[Any, ...]] = [
    ("zero table, one reward", [[0, 0], [0, 0]], 0, 1, 1.0, 1, 0, False, 0.5, 0.9),
    ("the next action is not the greedy one", [[0, 1, 0], [8, 2, -4], [0, 0, 0]],
     0, 1, 1.0, 1, 2, False, 0.5, 0.9),
    ("the next action differs from this one", [[3, 0, 0], [6, 1, 9], [0, 0, 0]],
     0, 0, -1.0, 1, 1, False, 0.5, 1.0),
    ("terminal transition: no bootstrap", [[0, 2], [5, 7], [0, 0]],
     0, 1, 1.0, 1, 0, True, 0.5, 0.9),
    ("time-limit cut (truncated, so terminated=False): bootstrap",
     [[1, 4], [10, 12], [0, 0]], 0, 0, 1.0, 1, 0, False, 0.1, 0.99),
    ("self-loop: the next pair is the same pair", [[0, 0], [2, 3]],
     1, 1, -1.0, 1, 1, False, 0.25, 0.9),
    ("gamma = 0 and alpha = 1: jump to the reward", [[1, 1], [9, 9]],
     0, 1, 2.0, 1, 0, False, 1.0, 0.0),
]  # fmt: skip

#: The classic mistakes: buggy versions of the package's update, with their hints.
SARSA_MISTAKES = [
    (_replaced(sarsa_update,
               next_action=lambda x: int(np.argmax(x["q"][x["next_state"]]))),
     "that is Q-learning's target: SARSA bootstraps from the action chosen next, "
     "q[next_state, next_action], not from max(q[next_state])"),
    (_replaced(sarsa_update, next_action=lambda x: x["action"]), "bootstrap from the "
     "NEXT action: q[next_state, next_action], not q[next_state, action]"),
    (_replaced(sarsa_update, terminated=False), "a terminal transition has no future: "
     "the target is just the reward (no gamma * q[next_state, next_action])"),
    (_replaced(sarsa_update, state=lambda x: x["next_state"],
               action=lambda x: x["next_action"]),
     "update the pair the reward came from, q[state, action], not "
     "q[next_state, next_action]"),
]  # fmt: skip


def check_sarsa_update(fn: Callable[..., Any]) -> Verdict:
    """Check ``sarsa_update(q, state, action, reward, next_state, next_action,
    terminated, alpha, gamma)``: :func:`rlcourse.core.update.sarsa_update`'s answers.

    Example:
        >>> check_sarsa_update(lambda q, *transition: 0.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: sarsa_update, case 'zero table, one reward':
        ...
          hint: write into the table you were given ...
    """
    rule = "target = reward + gamma * q[next_state, next_action] (or just reward when "
    rule += "terminated); then q[state, action] += alpha * (target - q[state, action])"
    return _run_update_check(fn, SARSA_CASES, sarsa_update, SARSA_MISTAKES, rule)


def _split_among_the_others(q, s, a, r, s2, terminated, alpha, gamma, eps) -> None:
    """Epsilon shared by the actions other than the best one alone."""
    row = q[s2]
    future = (1 - eps) * row.max() + eps * (row.sum() - row.max()) / (row.size - 1)
    q[s, a] += alpha * ((r if terminated else r + gamma * future) - q[s, a])


#: The classic mistakes of Expected Sarsa, as buggy updates, with their hints.
EXPECTED_SARSA_MISTAKES = [
    (_replaced(expected_sarsa_update, epsilon=0.0), "that is Q-learning's target (a "
     "greedy policy): average q[next_state] over the epsilon-greedy policy instead"),
    (_replaced(expected_sarsa_update, epsilon=1.0), "a plain average weighs every "
     "action 1/n, as if epsilon were 1: the best action(s) also share 1 - epsilon"),
    (_split_among_the_others, "epsilon-greedy explores among ALL n actions, the best "
     "included: each action gets epsilon / n, and the best share 1 - epsilon on top"),
    (_replaced(expected_sarsa_update, terminated=False), "a terminal transition has "
     "no future: the target is just the reward"),
    (_replaced(expected_sarsa_update, alpha=1.0), "move only alpha of the way: "
     "q[state, action] += alpha * td_error"),
]  # fmt: skip


# (case, table rows, state, action, reward, next_state, terminated, alpha,
#  gamma, epsilon)
EXPECTED_SARSA_CASES = [
    ("three actions, epsilon 0.3", [[0, 0, 0], [6, 0, 3]], 0, 1, -1.0, 1, False,
     0.5, 0.9, 0.3),
    ("two best actions tie", [[1, 2, 0], [4, 4, -2]], 0, 0, 0.0, 1, False, 0.5,
     1.0, 0.2),
    ("terminal transition: no bootstrap", [[0, 2], [5, 7]], 0, 1, 1.0, 1, True,
     0.5, 0.9, 0.1),
    ("time-limit cut (truncated, so terminated=False): bootstrap",
     [[1, 4], [10, 12]], 0, 0, 1.0, 1, False, 0.1, 0.99, 0.1),
    ("epsilon 0: Q-learning's target", [[0, 0, 0, 0], [1, -2, 5, 0]], 0, 3, 1.0,
     1, False, 0.5, 1.0, 0.0),
    ("epsilon 1: the plain average", [[0, 0, 0, 0], [1, -2, 5, 0]], 0, 2, 1.0, 1,
     False, 0.5, 1.0, 1.0),
    ("negative values, four actions", [[-1, -3, -2, -4], [-6, -2, -8, -4]], 0, 1,
     -1.0, 1, False, 0.2, 1.0, 0.1),
    ("self-loop: next_state == state", [[0, 0], [2, 3]], 1, 0, -1.0, 1, False,
     0.25, 0.9, 0.5),
]  # fmt: skip


def check_expected_sarsa_update(fn: Callable) -> Verdict:
    """Check ``expected_sarsa_update(q, state, action, reward, next_state,
    terminated, alpha, gamma, epsilon) -> TD error``, target ``reward + gamma *
    sum_a' pi(a' | next_state) q[next_state, a']`` for the epsilon-greedy ``pi``.

    Example:
        >>> def with_max(q, s, a, r, s2, terminated, alpha, gamma, epsilon):
        ...     td = r + gamma * (not terminated) * q[s2].max() - q[s, a]
        ...     q[s, a] += alpha * td
        ...     return td
        >>> check_expected_sarsa_update(with_max)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: expected_sarsa_update, case 'three actions...
        ...
          hint: that is Q-learning's target ...
    """
    rule = "target = reward + gamma * (epsilon * mean(q[next_state]) + (1 - epsilon) "
    rule += "* max(q[next_state])), or just reward when terminated"
    cases, mistakes = EXPECTED_SARSA_CASES, EXPECTED_SARSA_MISTAKES
    return _run_update_check(fn, cases, expected_sarsa_update, mistakes, rule)
