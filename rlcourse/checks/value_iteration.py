"""The check of notebook 06's planning exercise: ``value_iteration(P, gamma) -> q``.

Sweeps of the Bellman optimality backup (Sutton & Barto 2nd ed., §4.4) on a
toy-text table ``P``; synchronous and in-place sweeps reach the same ``q``.
"""

from __future__ import annotations

import copy
from collections.abc import Callable

import numpy as np

from rlcourse.checks._framework import Case, Verdict, _run_table
from rlcourse.core.planning import value_iteration as reference_value_iteration

NAME = "value_iteration"

#: The classic bugs, with their hints.
BUG_HINTS = {
    "no max": "that is the value of the uniform random policy: the backup takes the "
    "MAX over the next state's actions, max(q[next_state]), not their mean",
    "first outcome": "only the first outcome of P[s][a] was used, as if it were "
    "certain: sum over every (prob, next_state, reward, terminated), weighted by prob",
    "terminal bootstrap": "a terminating outcome has no future: its term is prob * "
    "reward, with no gamma * max(q[next_state])",
    "gamma ignored": "gamma ignored: each outcome is worth reward + gamma * max(...)",
    "one sweep": "a single sweep: repeat the sweep until no entry changes by more than "
    "a small tolerance (1e-10, say)",
}


def _corridor():
    """Three cells and an exit; the exit's landing cell is worth 4 on its own."""
    go = lambda s2, r=0.0, t=False: [(1.0, s2, r, t)]  # noqa: E731
    return {
        0: {0: go(0), 1: go(1)},
        1: {0: go(0), 1: go(2)},
        2: {0: go(1), 1: go(3, 1.0, True)},
        3: {0: go(3, 4.0, True), 1: go(0, 4.0, True)},
    }


def _slippery():
    """Two outcomes per action, the first one the worse; one random reward."""
    return {
        0: {0: [(0.2, 1, 0.0, False), (0.8, 2, 0.0, False)], 1: [(1.0, 0, 0.5, True)]},
        1: {0: [(0.5, 1, 2.0, True), (0.5, 1, 0.0, True)], 1: [(1.0, 0, 0.0, False)]},
        2: {0: [(1.0, 2, 3.0, True)], 1: [(0.7, 0, 0.0, False), (0.3, 2, 1.0, True)]},
    }


def _replay(P, gamma: float, bug: str, in_place: bool = False) -> np.ndarray:
    """Value iteration with one classic bug (at most 10,000 sweeps)."""
    q = np.zeros((len(P), len(P[0])))
    for _ in range(1 if bug == "one sweep" else 10_000):
        before = q.copy()
        v = q.max(axis=1) if bug != "no max" else q.mean(axis=1)
        g = 1.0 if bug == "gamma ignored" else gamma
        for s in P:
            for a in P[s]:
                outcomes = (
                    [(1.0, *P[s][a][0][1:])] if bug == "first outcome" else P[s][a]
                )
                cut = bug != "terminal bootstrap"
                q[s, a] = sum(
                    p * (r + g * v[s2] * (not (t and cut))) for p, s2, r, t in outcomes
                )
                if in_place:
                    v[s] = q[s].max() if bug != "no max" else q[s].mean()
        if np.abs(q - before).max() < 1e-12:
            break
    return q


def check_value_iteration(fn: Callable) -> Verdict:
    """Check ``value_iteration(P, gamma) -> q`` against
    :func:`rlcourse.core.planning.value_iteration`, within ``1e-6``; names the
    bugs of :data:`BUG_HINTS`, and ``V`` returned instead of ``Q``.

    Example:
        >>> def one_sweep(P, gamma):
        ...     return np.array([[sum(p * r for p, _, r, _ in P[s][a]) for a in P[s]]
        ...                      for s in P])
        >>> check_value_iteration(one_sweep)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: value_iteration, case 'a corridor ...
        ...
          hint: a single sweep: ...
    """
    import gymnasium as gym

    lake = gym.make("FrozenLake-v1").unwrapped.P  # type: ignore[attr-defined]
    worlds = [
        ("a corridor whose exit lands on a cell worth 4", _corridor(), 0.9),
        ("two outcomes per action, the first the worse", _slippery(), 0.8),
        ("the corridor with gamma 0.5", _corridor(), 0.5),
        ("slippery FrozenLake 4 x 4", lake, 0.95),
    ]
    answers = [reference_value_iteration]
    return _run_table(NAME, fn, _case, worlds, answers=answers)


def _case(fn, name: str, P, gamma: float) -> None:
    expected = reference_value_iteration(P, gamma)
    given = f"P with {len(P)} states x {len(P[0])} actions, gamma={gamma}"
    case = Case(NAME, name, given)
    got = case.call(fn, copy.deepcopy(P), gamma)
    shape = expected.shape
    try:
        got = np.asarray(got, dtype=np.float64)
    except (TypeError, ValueError):
        case.fail(f"an array of shape {shape}", repr(got))
    if got.shape != shape:
        hint = "return the whole table q, one row per state and one column per action"
        if got.shape == shape[:1]:
            hint = "that is V, one value per state: return Q, with q[s, a] for each "
            hint += "action"
        case.fail(f"an array of shape {shape}", f"shape {got.shape}", hint)
    if np.allclose(got, expected, rtol=0, atol=1e-6):
        return
    hint = "q[s, a] = sum over P[s][a] of prob * (reward + gamma * max(q[next_state]) "
    hint += "unless terminated), swept until it stops changing"
    for bug, bug_hint in BUG_HINTS.items():
        replays = [_replay(P, gamma, bug, in_place) for in_place in (False, True)]
        if any(
            np.allclose(got, r, atol=1e-6) and not np.allclose(r, expected)
            for r in replays
        ):
            hint = bug_hint
            break
    case.fail(
        "q* by value iteration, every entry within 1e-6",
        _wrong_entries(got, expected),
        hint,
    )


#: At most this many wrong entries are listed, in state order.
SHOWN_ENTRIES = 6


def _wrong_entries(got: np.ndarray, expected: np.ndarray) -> str:
    """The first :data:`SHOWN_ENTRIES` entries off by more than 1e-6, and a count."""
    wrong = [tuple(map(int, e)) for e in np.argwhere(np.abs(got - expected) > 1e-6)]
    shown = [f"q[{s}, {a}] = {got[s, a]:.6g} (q*: {expected[s, a]:.6g})"
             for s, a in wrong[:SHOWN_ENTRIES]]  # fmt: skip
    lines = [", ".join(shown[i : i + 3]) for i in range(0, len(shown), 3)]
    if len(wrong) > SHOWN_ENTRIES:
        lines[-1] += f", and {len(wrong) - SHOWN_ENTRIES} more"
    head = f"{len(wrong)} of the {got.size} entries differ: "
    return head + ("\n" + " " * 12).join(lines)
