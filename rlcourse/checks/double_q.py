"""The checks of notebook 06's exercise: Double Q-learning's update and action.

The update's answers come from :func:`rlcourse.core.double_q.double_q_update`,
its coin fixed by :data:`COIN_SEEDS`. In the next state, ``q1``'s, ``q2``'s and
``q1 + q2``'s best actions all differ, so every mistake gives its own number.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import (
    Case,
    Verdict,
    _arguments,
    _close,
    _diagnose,
    _frequencies,
    _judge_table,
    _run_check,
    _run_table,
)
from rlcourse.core.double_q import double_q_update

NAME = "double_q_update"

#: Generators whose first coin updates q1 (0.26 < 0.5), then q2 (0.64).
COIN_SEEDS = (2, 0)

#: Coin flips tried: a fair coin updates q1 35-65% of the time (> 4 std each side).
COIN_FLIPS = 200

# In the next state q1 picks action 1, q2 action 0, q1 + q2 action 2.
Q1 = [[0.0, 0.0, 0.0], [1.0, 3.0, 2.5], [0.0, 0.0, 0.0]]
Q2 = [[0.0, 0.0, 0.0], [5.0, 0.5, 4.0], [0.0, 0.0, 0.0]]

# (case, q1, q2, state, action, reward, next_state, terminated, alpha, gamma)
UPDATE_CASES: list[tuple[Any, ...]] = [
    ("one update: the updated table picks, the other evaluates",
     Q1, Q2, 0, 1, 1.0, 1, False, 0.5, 0.9),
    ("negative values and gamma = 1",
     [[-1.0, -2.0, 0.0], [-4.0, -1.0, -3.0], [0.0, 0.0, 0.0]],
     [[-2.0, 0.5, 0.0], [-0.5, -6.0, -2.0], [0.0, 0.0, 0.0]],
     0, 0, -1.0, 1, False, 0.25, 1.0),
    ("terminal transition: no bootstrap", Q1, Q2, 0, 2, 2.0, 1, True, 0.5, 0.9),
    ("a time-limit cut (terminated=False): bootstrap",
     Q2, Q1, 2, 0, 0.0, 1, False, 1.0, 0.99),
    ("self-loop: next_state == state, with alpha = 1",
     [[2.0, 0.0], [0.0, 0.0]], [[1.0, 4.0], [0.0, 0.0]],
     0, 1, -1.0, 0, False, 1.0, 0.5),
]  # fmt: skip

#: The classic mistakes, as the value bootstrapped from the next state's rows of
#: the updated table and the other one, with their hints.
MISTAKES = [
    (lambda own, other: own.max(),
     "the target bootstraps from the updated table's own max, which is plain "
     "Q-learning and keeps its bias: let the updated table PICK the next action, "
     "best = argmax(update[next_state]), and let the OTHER table say what it is "
     "worth, other[next_state, best]"),
    (lambda own, other: other.max(),
     "the target takes the other table's max: its own pick, valued by itself. The "
     "updated table picks, best = argmax(update[next_state]), and the other table "
     "evaluates that action"),
    (lambda own, other: (own + other).max(),
     "the target uses q1 + q2; in the update the two tables play different roles: "
     "the updated one picks the action, the other evaluates it"),
    (lambda own, other: own[np.argmax(other)],
     "the roles are swapped: the OTHER table picked the action and the updated "
     "table valued it. The table being updated picks, best = "
     "argmax(update[next_state]); the other evaluates"),
]  # fmt: skip


def check_double_q_update(fn: Callable[..., Any]) -> Verdict:
    """Check ``double_q_update(q1, q2, state, action, reward, next_state,
    terminated, alpha, gamma, rng) -> TD error``: a fair coin from ``rng``
    picks ONE table to update; its argmax picks, the other evaluates.

    Example:
        >>> check_double_q_update(lambda q1, q2, *transition: 0.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: double_q_update, case 'one update: the ...
        ...
          hint: write into the table you were given ...
    """
    cases = [functools.partial(_update_case, fn, *row) for row in UPDATE_CASES]
    cases.insert(4, functools.partial(_coin_case, fn))
    cases.insert(5, functools.partial(_seeded_case, fn))
    return _run_check(NAME, fn, cases, answers=[double_q_update])


def _update_case(fn: Callable[..., Any], name: str, *row: Any) -> None:
    q1, q2, *transition = row
    state, action, reward, next_state, terminated, alpha, gamma = transition
    starts = (np.array(q1, dtype=float), np.array(q2, dtype=float))
    case = Case(NAME, name, _arguments(double_q_update, *starts, *transition))
    case.given += ", rng"
    outcomes = []  # the package's (table, TD error) for either coin outcome
    for i, seed in enumerate(COIN_SEEDS):
        tables, coin = (starts[0].copy(), starts[1].copy()), np.random.default_rng(seed)
        td = double_q_update(
            *tables, state, action, reward, next_state, terminated, alpha, gamma, coin
        )
        outcomes.append((tables[i], td))
    rng = np.random.default_rng(0)
    for _ in range(8):  # a few flips, so both coin outcomes are seen
        tables = (starts[0].copy(), starts[1].copy())
        td = case.call(fn, *tables, *transition, rng)
        changed = [not np.array_equal(tables[i], starts[i]) for i in (0, 1)]
        case.require(
            not all(changed),
            "exactly one table changed: q1 OR q2, chosen by a coin flip",
            "both q1 and q2 changed",
            "update only one table per step: if rng.random() < 0.5 update q1 (valued "
            "by q2), else update q2 (valued by q1). Updating both from the same "
            "sample makes them copies of one another, and the bias comes back",
        )
        case.require(
            any(changed),
            f"q1[{state}, {action}] or q2[{state}, {action}] changed in place",
            "both tables unchanged",
            "write into the table you were given (update[state, action] += ...); a "
            "copy does not reach the caller",
        )
        i = changed.index(True)
        rows = starts[i][next_state], starts[1 - i][next_state]
        old = starts[i][state, action]
        same = functools.partial(
            _gives, tables[i][state, action], old, rows, reward, alpha, gamma
        )
        mistakes, default = ([], _TERMINAL) if terminated else (MISTAKES, _RIGHT)
        hint = functools.partial(_diagnose, mistakes, same)
        start, table, entry, label = starts[i], tables[i], (state, action), f"q{i + 1}"
        _judge_table(case, start, table, td, outcomes[i], hint, default, entry, label)


_TERMINAL = (
    "a terminal transition has no future: the target is just the reward (do not "
    "bootstrap from either table)"
)
_RIGHT = (
    "the target is reward + gamma * other[next_state, best] with best = "
    "argmax(update[next_state]); then update[state, action] += alpha * (target - "
    "update[state, action])"
)


def _gives(got: float, old: float, rows: Any, *step: Any) -> bool:
    """Whether updating ``old`` with this ``bootstrap`` of the rows gives ``got``."""
    reward, alpha, gamma, bootstrap = step
    return _close(got, old + alpha * (reward + gamma * bootstrap(*rows) - old))


def _first_updated(fn: Callable[..., Any], case: Case, rng: Any, n: int) -> list[int]:
    """1 where a call of case 1's transition updated q1, 0 where it did not."""
    picks = []
    for _ in range(n):
        t1, t2 = np.array(Q1), np.array(Q2)
        case.call(fn, t1, t2, 0, 1, 1.0, 1, False, 0.5, 0.9, rng)
        picks.append(int(not np.array_equal(t1, Q1)))
    return picks


def _coin_case(fn: Callable[..., Any]) -> None:
    name = f"a fair coin: {COIN_FLIPS} updates from one seeded rng"
    given = f"the transition of case 1, {COIN_FLIPS} times with rng = "
    case = Case(NAME, name, given + "np.random.default_rng(2024)")
    first = sum(_first_updated(fn, case, np.random.default_rng(2024), COIN_FLIPS))
    case.require(
        0.35 <= first / COIN_FLIPS <= 0.65,
        "q1 updated about half of the time (between 35% and 65%)",
        f"q1 updated in {first} of {COIN_FLIPS} calls ({first / COIN_FLIPS:.0%})",
        "flip a fair coin from the generator you are given: "
        "`if rng.random() < 0.5:` update q1, else update q2",
    )


def _seeded_case(fn: Callable[..., Any]) -> None:
    name = "the coin comes from rng: two generators seeded alike agree"
    case = Case(NAME, name, "20 calls with rng = np.random.default_rng(7), twice")
    runs = [_first_updated(fn, case, np.random.default_rng(7), 20) for _ in range(2)]
    case.require(
        runs[0] == runs[1],
        "the same tables updated in the same order both times",
        f"q1 updated (1) or not (0): {runs[0]} then {runs[1]}",
        "draw the coin from `rng` (rng.random()), never from np.random or "
        "the random module: a seeded run must be repeatable",
    )


# Row 1: q1 prefers action 0, q2 (and the larger of the two) 1, the sum 2.
# (case, q1, q2, state, epsilon, expected share of each action)
Q1_A = [[0.0] * 4, [4.0, 0.0, 3.0, -1.0]]
Q2_A = [[0.0] * 4, [-3.0, 5.0, 3.0, 0.0]]
ACTION_CASES: list[tuple[Any, ...]] = [
    ("greedy: the best of q1 + q2", Q1_A, Q2_A, 1, 0.0, [0, 0, 1, 0]),
    ("greedy, the tables swapped", Q2_A, Q1_A, 1, 0.0, [0, 0, 1, 0]),
    ("a zero table: ties broken at random", Q1_A, Q2_A, 0, 0.0, [0.25] * 4),
    ("epsilon 1: uniform over all actions", Q1_A, Q2_A, 1, 1.0, [0.25] * 4),
    ("epsilon 0.2: greedy 0.8 of the time, plus its share of the random 0.2",
     Q1_A, Q2_A, 1, 0.2, [0.05, 0.05, 0.85, 0.05]),
]  # fmt: skip


def check_double_q_action(fn: Callable[..., Any]) -> Verdict:
    """Check ``double_q_action(q1, q2, state, epsilon, rng) -> int``: epsilon-greedy
    on ``q1[state] + q2[state]``, ties at random, the tables unchanged.

    Example:
        >>> from rlcourse import epsilon_greedy
        >>> def double_q_action(q1, q2, state, epsilon, rng):
        ...     return epsilon_greedy(q1[state] + q2[state], epsilon, rng)
        >>> check_double_q_action(double_q_action)
        ✓ double_q_action passes all 5 checks
    """
    return _run_table("double_q_action", fn, _action_case, ACTION_CASES)


def _action_case(fn: Callable[..., Any], name: str, *row: Any) -> None:
    q1, q2, state, epsilon, shares = row
    t1, t2, calls = np.array(q1, dtype=float), np.array(q2, dtype=float), 2000
    given = f"q1={t1.tolist()}, q2={t2.tolist()}, state={state}, epsilon={epsilon}"
    case = Case("double_q_action", name, given + f", {calls} calls with one seeded rng")
    rng = np.random.default_rng(11)
    draw = functools.partial(case.call, fn, t1, t2, state, epsilon, rng)
    counts, ok = _frequencies(case, draw, shares, calls, "return int(action)")
    case.require(
        np.array_equal(t1, q1) and np.array_equal(t2, q2),
        "the tables unchanged (choosing an action learns nothing)",
        "q1 or q2 changed",
        "only read the tables here; the update changes them",
    )
    hint = "with probability epsilon take a uniformly random action (any of them), "
    hint += "otherwise the best action of q1[state] + q2[state], choosing at random "
    hint += "among ties: rlcourse.epsilon_greedy does both"
    if max(shares) == 1:  # greedy: name the table acted on alone, if one was
        alone = "best action alone (or the larger of the two tables): act on their "
        hint = {
            int(np.argmax(t1[state])): "that is q1's " + alone + "sum, q1 + q2",
            int(np.argmax(t2[state])): "that is q2's " + alone + "sum, q1 + q2",
        }.get(int(np.argmax(counts)), hint)
    expected = (np.array(shares) * calls).round()
    case.require(ok, f"each action chosen about {expected} times", f"{counts}", hint)
