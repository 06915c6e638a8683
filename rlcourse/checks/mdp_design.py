"""The check of notebook 06's design exercise: choose the world that makes a route.

After CS188's "discount grid" (UC Berkeley, project 3, question 3): for each
route of :data:`ASKED`, ``(gamma, noise, living_reward)`` on
:mod:`rlcourse.core.design_grid`'s grid; another route is drawn, with a hint.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from rlcourse.checks._framework import Case, Verdict, _run_check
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

NAME = "mdp_design"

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
    cases = [functools.partial(_case, fn, letter) for letter in ASKED]
    return _run_check(NAME, fn, cases)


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


def _case(fn: Callable[[], Any], letter: str) -> None:
    asked = ASKED[letter]
    case = Case(NAME, f"{letter}: {asked}", f"{NAME}()[{letter!r}]")
    choice = _choice(case, case.call(fn), letter)
    case.given = f"{NAME}()[{letter!r}] = {choice!r}"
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
        case.fail(
            asked,
            f"{route.name}:\n" + _indented(design_grid.picture(route.cells)),
            hint(asked, route.name),
        )


def _indented(text: str) -> str:
    return "\n".join(" " * 12 + line for line in text.splitlines())
