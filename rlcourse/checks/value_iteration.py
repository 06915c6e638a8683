"""The checks of notebook 06's planning exercises, both solved by value iteration:
``value_iteration(P, gamma) -> q`` and ``mdp_design``, the world that makes a route.

Value iteration sweeps the Bellman optimality backup (Sutton & Barto 2nd ed.,
§4.4) on a toy-text table ``P``; synchronous and in-place sweeps reach the same
``q``. The design exercise follows CS188's "discount grid" (UC Berkeley, project
3, question 3): for each route of :data:`ASKED`, ``(gamma, noise,
living_reward)`` on :mod:`rlcourse.core.design_grid`'s grid; another route is
drawn, with a hint.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from rlcourse.checks._framework import Case, Verdict, _run_check, _run_table
from rlcourse.core import design_grid
from rlcourse.core.design_grid import (
    CLIFF,
    CLOSE_RISKY,
    CLOSE_SAFE,
    DISTANT_RISKY,
    DISTANT_SAFE,
    NEVER,
    ROUTES,
)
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


#: Three cells and an exit; the exit's landing cell is worth 4 on its own.
CORRIDOR = {
    0: {0: [(1.0, 0, 0.0, False)], 1: [(1.0, 1, 0.0, False)]},
    1: {0: [(1.0, 0, 0.0, False)], 1: [(1.0, 2, 0.0, False)]},
    2: {0: [(1.0, 1, 0.0, False)], 1: [(1.0, 3, 1.0, True)]},
    3: {0: [(1.0, 3, 4.0, True)], 1: [(1.0, 0, 4.0, True)]},
}

#: Two outcomes per action, the first one the worse; one random reward.
SLIPPERY = {
    0: {0: [(0.2, 1, 0.0, False), (0.8, 2, 0.0, False)], 1: [(1.0, 0, 0.5, True)]},
    1: {0: [(0.5, 1, 2.0, True), (0.5, 1, 0.0, True)], 1: [(1.0, 0, 0.0, False)]},
    2: {0: [(1.0, 2, 3.0, True)], 1: [(0.7, 0, 0.0, False), (0.3, 2, 1.0, True)]},
}


def _replay(P, gamma: float, bug: str, in_place: bool = False) -> np.ndarray:
    """Value iteration with one classic bug (at most 10,000 sweeps)."""
    q = np.zeros((len(P), len(P[0])))
    g = 1.0 if bug == "gamma ignored" else gamma
    cut = bug != "terminal bootstrap"
    for _ in range(1 if bug == "one sweep" else 10_000):
        before = q.copy()
        v = q.max(axis=1) if bug != "no max" else q.mean(axis=1)
        for s in P:
            for a, outcomes in P[s].items():
                if bug == "first outcome":  # as if it were certain
                    outcomes = [(1.0, *outcomes[0][1:])]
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
    lake = gym.make("FrozenLake-v1").unwrapped.P  # type: ignore[attr-defined]
    worlds = [
        ("a corridor whose exit lands on a cell worth 4", CORRIDOR, 0.9),
        ("two outcomes per action, the first the worse", SLIPPERY, 0.8),
        ("the corridor with gamma 0.5", CORRIDOR, 0.5),
        ("slippery FrozenLake 4 x 4", lake, 0.95),
    ]
    return _run_table(NAME, fn, _case, worlds, answers=[reference_value_iteration])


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


DESIGN = "mdp_design"

#: The routes asked for, by the letter the student answers under.
ASKED = {"a": CLOSE_RISKY, "b": DISTANT_SAFE, "c": NEVER}

#: What each parameter does, said when nothing more particular fits.
ROLES = (
    "gamma weighs later rewards (one k steps ahead is worth gamma**k of one "
    "now); noise is the chance a move slips sideways (beside the cliff a slip "
    "costs -10); the living reward is paid on every step that does not end "
    "(above 0 wandering pays, below 0 hurrying does)"
)

_CLOSE, _DISTANT = {CLOSE_RISKY, CLOSE_SAFE}, {DISTANT_RISKY, DISTANT_SAFE}
_RISKY, _SAFE = {CLOSE_RISKY, DISTANT_RISKY}, {CLOSE_SAFE, DISTANT_SAFE}

#: (the routes asked, the routes got, what moves one towards the other)
_MOVES = [
    (ROUTES, {NEVER}, "with a positive living reward and a large gamma, wandering "
     "pays: never ending is worth about living_reward / (1 - gamma), more than an "
     "exit; make the living reward smaller (0, or below)"),
    (ROUTES, {CLIFF}, "the living reward is so negative that ending at once in the "
     "cliff (-10) beats every walk to an exit; make it less negative"),
    ({NEVER}, ROUTES, "make the living reward positive: each step then pays it, and "
     "with gamma < 1 never ending is worth living_reward / (1 - gamma), which must "
     "beat the best exit"),
    (_CLOSE, _DISTANT, "lower gamma: the +10 is further away than the +1, and "
     "with a small gamma a reward two steps further is worth much less (gamma**2 "
     "of it)"),
    (_DISTANT, _CLOSE, "raise gamma: with a small gamma the +10, further away, is "
     "worth less at S than the +1 close by"),
    (_RISKY, _SAFE, "the policy detours because a slip beside the cliff costs -10: "
     "lower the noise (with 0 nothing slips), and the short way is safe"),
    (_SAFE, _RISKY, "with no slips, or rare ones, the row beside the cliff is "
     "safe, so the short way wins: raise the noise until a slip into the cliff "
     "costs more than the detour's extra steps"),
]  # fmt: skip


def hint(asked: str, got: str) -> str:
    """What moves the route ``got`` towards the route ``asked``.

    Example:
        >>> hint(CLOSE_RISKY, DISTANT_RISKY)  # doctest: +ELLIPSIS
        'lower gamma: the +10 is further away ...'
    """
    for asked_in, got_in, move in _MOVES:
        if asked in asked_in and got in got_in:
            return move
    return ROLES


def check_mdp_design(fn: Callable[[], Any]) -> Verdict:
    """Check ``fn() -> {"a": (gamma, noise, living_reward), "b": ..., "c": ...}``,
    one case per route of :data:`ASKED`.

    Example:
        >>> worlds = {"a": (0.9, 0.0, 0.0), "b": (0.9, 0.2, 0.0), "c": (0.9, 0.2, 2)}
        >>> check_mdp_design(lambda: worlds)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: mdp_design, case 'a: the close exit (+1), ...
          input:    mdp_design()['a'] = (0.9, 0.0, 0.0)
          expected: the close exit (+1), risking the cliff
          got:      the distant exit (+10), risking the cliff:
        ...
          hint: lower gamma: ...
    """
    cases = [functools.partial(_design_case, fn, letter) for letter in ASKED]
    return _run_check(DESIGN, fn, cases)


def _choice(case: Case, got: object, letter: str) -> tuple[Any, ...]:
    """The student's ``(gamma, noise, living_reward)`` for ``letter``, or fail."""
    shape = '{"a": (gamma, noise, living_reward), "b": (...), "c": (...)}'
    if not isinstance(got, Mapping) or letter not in got:
        case.fail(
            f"a dict {shape}",
            repr(got)[:200],
            f"return one dict with the keys {', '.join(map(repr, ASKED))}, "
            f"each route's letter",
        )
    choice = got[letter]
    if isinstance(choice, (str, bytes)) or not isinstance(choice, Sequence):
        choice = (choice,)
    if len(choice) != 3:
        case.fail(
            "three numbers (gamma, noise, living_reward)",
            repr(got[letter])[:200],
            "one tuple of three numbers per route, in that order",
        )
    return tuple(choice)


def _design_case(fn: Callable[[], Any], letter: str) -> None:
    asked = ASKED[letter]
    case = Case(DESIGN, f"{letter}: {asked}", f"{DESIGN}()[{letter!r}]")
    choice = _choice(case, case.call(fn), letter)
    case.given = f"{DESIGN}()[{letter!r}] = {choice!r}"
    try:
        gamma, noise, living = design_grid.check_design(*choice)
        route = design_grid.optimal_route(gamma, noise, living)
    except (TypeError, ValueError) as error:  # a bad number, or no limit
        allowed = "gamma in [0, 1], noise in [0, 1), living_reward a finite number, "
        allowed += "with gamma < 1 if the living reward is positive"
        case.fail(allowed, str(error), ROLES)
    except RuntimeError as error:  # value iteration's bounded loop ran out
        case.fail(
            "values that converge within value iteration's sweeps",
            str(error),
            f"gamma = {choice[0]!r} is so close to 1 that the values settle "
            f"too slowly: gamma 0.99 or 0.999 tells the same story",
        )
    if route.name is None:
        case.fail(
            asked,
            "a tie: in some cell two actions are worth the same (to 1e-7 of "
            "the largest reward) and lead to different routes: "
            + "; or ".join(route.ties),
            "break the tie: gamma 0 values only the next reward, and gamma 1 with a "
            "living reward of 0 makes waiting free; move a parameter a little",
        )
    if route.name != asked:
        picture = design_grid.picture(route.cells).splitlines()
        drawn = "".join(f"\n{' ' * 12}{line}" for line in picture)
        case.fail(asked, f"{route.name}:{drawn}", hint(asked, route.name))
