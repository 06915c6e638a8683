"""The check of notebook 03's first exercise: ``epsilon_greedy``."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import Case, Verdict, _frequencies, _run_check
from rlcourse.core.exploration import epsilon_greedy

# (case, q_values, epsilon, the expected share of each action)
CASES: list[tuple[Any, ...]] = [
    ("epsilon 0, one best action", [0.1, 0.5, -0.2], 0.0, [0, 1, 0]),
    ("epsilon 0, negative values", [-3.0, -1.0, -2.0], 0.0, [0, 1, 0]),
    ("epsilon 0, a tie between actions 0 and 2", [1.0, 0.0, 1.0], 0.0, [0.5, 0, 0.5]),
    ("epsilon 0, a zero table (every action ties)", [0.0] * 4, 0.0, [0.25] * 4),
    ("epsilon 1: uniform over ALL actions, the greedy one included",
     [0.0, 10.0, 0.0], 1.0, [1 / 3] * 3),
    ("epsilon 0.3: greedy 0.7 of the time, plus its share of the random 0.3",
     [0.0, 0.0, 5.0], 0.3, [0.1, 0.1, 0.8]),
]  # fmt: skip


def check_epsilon_greedy(fn: Callable[..., Any]) -> Verdict:
    """Check ``epsilon_greedy(q_values, epsilon, rng) -> int`` by counting the
    actions of 4,000 seeded calls (ties broken at random, all from ``rng``).

    Example:
        >>> wrong = lambda q_values, epsilon, rng: int(np.argmax(q_values))
        >>> check_epsilon_greedy(wrong)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: epsilon_greedy, case 'epsilon 0, a tie ...
        ...
          hint: break ties at random among the best actions ...
    """
    cases = [functools.partial(_case, fn, i, *row) for i, row in enumerate(CASES)]
    cases += [functools.partial(_rng_case, fn), functools.partial(_unchanged_case, fn)]
    return _run_check("epsilon_greedy", fn, cases, answers=[epsilon_greedy])


def _case(fn: Callable[..., Any], seed: int, name: str, *row: Any) -> None:
    q_values, epsilon, shares = row
    q, calls = np.array(q_values), 4000
    given = f"epsilon_greedy(q_values={q_values}, epsilon={epsilon}, rng) called "
    case = Case("epsilon_greedy", name, given + f"{calls} times")
    rng = np.random.default_rng(seed)
    draw = lambda: case.call(fn, q.copy(), epsilon, rng)  # noqa: E731
    hint = "return one action number, e.g. int(rng.integers(n_actions))"
    counts, ok = _frequencies(case, draw, shares, calls, hint)
    if epsilon == 0 and max(shares) < 1 and counts.max() == calls:
        hint = "break ties at random among the best actions (e.g. "
        hint += "rng.choice(np.flatnonzero(q_values == q_values.max()))): with a "
        hint += "zero-initialised table np.argmax always returns action 0"
    elif epsilon == 1:
        hint = "when exploring, draw from ALL actions with "
        hint += "rng.integers(len(q_values)); explore when rng.random() < epsilon"
    elif epsilon == 0:
        hint = "with epsilon 0, always pick an action with the largest Q-value"
    else:
        hint = "explore when rng.random() < epsilon (not >), otherwise act greedily"
    case.require(
        ok,
        f"each action's share about {np.round(shares, 2).tolist()}",
        f"shares {np.round(counts / calls, 2).tolist()} (counts {counts.tolist()})",
        hint,
    )


def _rng_case(fn: Callable[..., Any]) -> None:
    given = "60 calls with epsilon 0.5 on q_values [0, 0, 0], twice with the same seed"
    case = Case("epsilon_greedy", "all randomness comes from rng", given)

    def actions(seed: int) -> list[int]:
        rng = np.random.default_rng(seed)
        return [int(case.call(fn, np.zeros(3), 0.5, rng)) for _ in range(60)]

    # Drawing from a global generator instead of `rng` makes the runs differ.
    first, second, other = actions(7), actions(7), actions(8)
    case.require(
        first == second,
        "the same 60 actions both times",
        f"{first[:12]}... then {second[:12]}...",
        "draw every random number from `rng` (rng.random(), rng.integers"
        "(...), rng.choice(...)), not from np.random or random",
    )
    case.given = "two differently seeded rngs"
    case.require(
        first != other,
        "different action sequences",
        f"the same 60 actions: {first[:12]}...",
        "use the rng you are given; do not make a new generator inside",
    )


def _unchanged_case(fn: Callable[..., Any]) -> None:
    q = np.array([0.0, 2.0, 2.0, 1.0])
    case = Case("epsilon_greedy", "q_values is not changed", f"q_values={q.tolist()}")
    rng = np.random.default_rng(3)
    for _ in range(20):
        case.call(fn, q, 0.5, rng)
    case.require(
        np.array_equal(q, [0.0, 2.0, 2.0, 1.0]),
        "q_values unchanged after choosing",
        f"q_values={q.tolist()}",
        "choosing an action must not modify the Q-table",
    )
