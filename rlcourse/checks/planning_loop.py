"""The check of notebook 08's exercise: Dyna-Q's step and planning loop.

``dyna_q_step`` is the box of Sutton & Barto 2nd ed., §8.2, for one real step.
A loop may draw a state then an action, or a pair among all: the cases' answers
do not depend on it.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import (
    Case,
    Verdict,
    _arguments,
    _diagnose,
    _replaced,
    _run_check,
)
from rlcourse.core import dyna
from rlcourse.core.update import q_update

NAME = "dyna_q_step"

#: The hints that name the classic bugs.
HINTS = {
    "direct": "the real step's own Q-learning update (d) is missing: Dyna-Q first "
    "updates q[state, action] from the step just taken (with n = 0, Q-learning)",
    "n = 0": "with n = 0 nothing is planned, so only q[state, action] may change "
    "(Q-learning): loop `for _ in range(n)`",
    "count": "count the planning updates: exactly n of them, after the real one",
    "model after": "the model learns the real step (e) BEFORE planning (f), so that "
    "planning can replay it: here the model was empty before the call",
    "unseen": "planning on pairs never seen (they have no outcome to replay): draw a "
    "state among the model's keys and an action among model[state]'s keys",
    "own outcome": "a planning update uses the drawn pair's own outcome, r, s_next, "
    "ended = model[s][a], not the real step's reward and next state",
    "only the real": "each planning update draws a pair at random with rng; replaying "
    "the step just taken n times is not planning",
    "terminal": "a modelled step that terminated has no future: keep terminated in the "
    "model and pass it to the planning update (the target is the reward alone)",
    "gamma": "a planning update is a Q-learning update: reward + gamma * "
    "max(q[s_next]) unless it terminated, with the alpha and gamma you were given",
    "last": "a deterministic model keeps the LAST outcome of each pair: set "
    "model[state][action] at every real step, even for a pair seen before (a world "
    "that changes, like the blocking maze, is learnt only so)",
    "update": "each planning update is a Q-learning update of the drawn pair with its "
    "outcome: r, s_next, ended = model[s][a]; q_update(q, s, a, r, s_next, ...)",
    "rng": "the planning draws must come from `rng`, the planning generator you were "
    "given: never np.random, random, env.np_random or the acting generator (sharing "
    "the world's or the agent's stream makes the real steps depend on n)",
}


def _learn(model: dict, state, action, reward, next_state, terminated) -> None:
    """Step (e): the model keeps what the real step did."""
    model.setdefault(state, {})[action] = (reward, next_state, terminated)


def _plan(q, model, n, alpha, gamma, rng, update=q_update) -> None:
    """Step (f): ``n`` Q-learning updates (or a bug's) of pairs drawn from the model."""
    for _ in range(n):
        states = list(model)
        s = states[rng.integers(len(states))]
        actions = list(model[s])
        a = actions[rng.integers(len(actions))]
        r, s_next, ended = model[s][a]
        update(q, s, a, r, s_next, ended, alpha, gamma)


def reference_dyna_q_step(q, model, state, action, reward, next_state, terminated,
                          n, alpha, gamma, rng) -> None:  # fmt: skip
    """Dyna-Q's step as the exercise asks for it, ``model`` a dict of dicts (the
    book's draw: a state, then one of its actions).

    Example:
        >>> q, model = np.zeros((3, 2)), {}
        >>> reference_dyna_q_step(q, model, 0, 1, 1.0, 2, True, 3, 0.5, 0.9,
        ...                       np.random.default_rng(0))
        >>> float(q[0, 1]), model  # 1 real update and 3 replays of it
        (0.9375, {0: {1: (1.0, 2, True)}})
    """
    q_update(q, state, action, reward, next_state, terminated, alpha, gamma)  # (d)
    _learn(model, state, action, reward, next_state, terminated)  # (e)
    _plan(q, model, n, alpha, gamma, rng)  # (f)


def _model_after_planning(q, model, state, action, reward, next_state, terminated,
                          n, alpha, gamma, rng) -> None:  # fmt: skip
    q_update(q, state, action, reward, next_state, terminated, alpha, gamma)
    if model:  # planning on the model as it was, without the step just taken
        _plan(q, model, n, alpha, gamma, rng)
    _learn(model, state, action, reward, next_state, terminated)


def _planning(n_extra: int = 0, update=q_update) -> Callable[..., None]:
    """The reference with ``n + n_extra`` planning updates, each by ``update``."""

    def buggy(q, model, state, action, reward, next_state, terminated, n, alpha,
              gamma, rng) -> None:  # fmt: skip
        q_update(q, state, action, reward, next_state, terminated, alpha, gamma)
        _learn(model, state, action, reward, next_state, terminated)
        _plan(q, model, max(0, n + n_extra), alpha, gamma, rng, update)

    return buggy


#: Buggy versions of the reference, with the hint each one earns.
MISTAKES = [
    (_model_after_planning, HINTS["model after"]),
    (_planning(-1), HINTS["count"]),
    (_planning(+1), HINTS["count"]),
    (_planning(update=_replaced(q_update, terminated=False)), HINTS["terminal"]),
    (_planning(update=_replaced(q_update, gamma=1.0)), HINTS["gamma"]),
    (_planning(update=_replaced(q_update, alpha=1.0)), HINTS["gamma"]),
]


def check_dyna_q_step(fn: Callable[..., Any]) -> Verdict:
    """Check ``dyna_q_step(q, model, state, action, reward, next_state, terminated,
    n, alpha, gamma, rng)``: (d) the real step's Q-learning update, (e)
    ``model[state][action] = (reward, next_state, terminated)``, (f) ``n``
    planning updates on pairs drawn with ``rng`` from the model.

    Example:
        >>> check_dyna_q_step(lambda q, model, *step: None)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: dyna_q_step, case 'n = 0: Q-learning...
        ...
          hint: the real step's own Q-learning update (d) is missing: ...
    """
    cases = [functools.partial(c, fn) for c in (_n_zero_case, _last_outcome_case,
             _empty_model_case, _seen_pairs_case, _chain_case, _rng_case)]  # fmt: skip
    answers = [reference_dyna_q_step, dyna.dyna_q_step]
    return _run_check(NAME, fn, cases, answers=answers)


def _start(rows: list[list[float]], model: dict) -> tuple[np.ndarray, dict]:
    return np.array(rows, dtype=np.float64), copy.deepcopy(model)


#: A call's arguments after q and model: state .. gamma.
_Args = tuple[int, int, float, int, bool, int, float, float]


@dataclasses.dataclass
class _Call:
    """A call of the student's step, and the reference's answer (draws from seed 0)."""

    case: Case
    start: np.ndarray
    q: np.ndarray
    model: dict
    rng: np.random.Generator
    expected: np.ndarray
    expected_model: dict


def _called(fn, title, rows, model, args: _Args, seed=0, crash=None) -> _Call:
    """Call ``fn`` on fresh ``q`` and ``model`` with ``args`` (state .. gamma)."""
    q, given_model = _start(rows, model)
    case = Case(NAME, title, _arguments(reference_dyna_q_step, q, model, *args))
    case.given += ", rng"
    expected, expected_model = _start(rows, model)
    reference_dyna_q_step(expected, expected_model, *args, np.random.default_rng(0))
    rng, start = np.random.default_rng(seed), q.copy()
    case.call(fn, q, given_model, *args, rng, crash_hint=crash)
    return _Call(case, start, q, given_model, rng, expected, expected_model)


def _crashed(*hints: tuple[type[Exception], str]) -> Callable[[Exception], Any]:
    """A crash's hint: that of the first ``(exception type, hint)`` it is."""
    return lambda crash: next((h for kind, h in hints if isinstance(crash, kind)), None)


def _judge_model(
    case: Case, got: Any, expected: dict, repeated: frozenset = frozenset()
) -> None:
    """The model, entry by ``expected`` entry (``repeated``: pairs seen before)."""
    if isinstance(got, dict) and any(isinstance(k, tuple) for k in got):
        case.fail(
            f"model == {expected!r}",
            f"model == {got!r}",
            "the model is a dict of dicts: model[state][action] = (reward, "
            "next_state, terminated), not model[(state, action)]",
        )
    for s, row in expected.items():
        for a, outcome in row.items():
            entry = got.get(s, {}).get(a) if isinstance(got.get(s), dict) else None
            if entry is None:
                hint = "(e) is missing: set model[state][action] = (reward, "
                hint += "next_state, terminated) in the dict you were given (a new "
                hint += "state needs its own dict: model.setdefault(state, {}))"
                case.fail(f"model[{s}][{a}] == {outcome!r}", f"model == {got!r}", hint)
            try:
                r, s_next, ended = entry
                same = (r, s_next, bool(ended)) == outcome
            except (TypeError, ValueError):
                same = False
            if not same:
                hint = HINTS["last"] if (s, a) in repeated else (
                    "store the three things the model must replay, in this order: "
                    "(reward, next_state, terminated)"
                )  # fmt: skip
                case.fail(f"model[{s}][{a}] == {outcome!r}", f"{entry!r}", hint)
    extra = {(s, a) for s, row in got.items() if isinstance(row, dict) for a in row}
    extra -= {(s, a) for s, row in expected.items() for a in row}
    case.require(
        not extra,
        f"model == {expected!r}",
        f"model == {got!r}",
        "add to the model only the pair of the real step",
    )


def _judge_q(case: Case, q: np.ndarray, expected: np.ndarray, hint: str) -> None:
    wrong = np.argwhere(~np.isclose(q, expected, rtol=1e-9, atol=1e-12))
    if wrong.size:
        s, a = (int(i) for i in wrong[0])
        case.fail(f"q[{s}, {a}] == {expected[s, a]:g} (q = {expected.tolist()})",
                  f"q[{s}, {a}] == {q[s, a]:g} (q = {np.round(q, 6).tolist()})",
                  hint)  # fmt: skip


def _diagnosed(start_q, start_model, args, q, default) -> str:
    """The hint of the first mistake whose replay gives the student's ``q``."""

    def matches(buggy: Callable[..., None]) -> bool:
        replayed, model = _start(start_q.tolist(), start_model)
        buggy(replayed, model, *args, np.random.default_rng(0))
        return bool(np.allclose(replayed, q, rtol=1e-9, atol=1e-12))

    return _diagnose(MISTAKES, matches, default)


def _n_zero_case(fn: Callable[..., Any]) -> None:
    """n = 0: the Q-learning update, the model learns the step, nothing planned."""
    args = (1, 0, 0.5, 2, False, 0, 0.5, 0.9)
    title = "n = 0: Q-learning, and the model learns the step"
    new_state = "a state seen for the first time has no dict yet: "
    new_state += "model.setdefault(state, {})[action] = ..."
    rows, model = [[0.0, 2.0], [1.0, -1.0], [3.0, 4.0]], {0: {1: (1.0, 2, False)}}
    run = _called(fn, title, rows, model, args, crash=_crashed((KeyError, new_state)))
    if np.array_equal(run.q, run.start):
        run.case.fail(
            f"q[1, 0] == {run.expected[1, 0]:g}", "q unchanged", HINTS["direct"]
        )
    _judge_q(run.case, run.q, run.expected, HINTS["n = 0"])
    _judge_model(run.case, run.model, run.expected_model)


def _last_outcome_case(fn: Callable[..., Any]) -> None:
    """A pair seen before, with a new outcome: the model keeps the new one."""
    args = (0, 0, 1.0, 2, True, 0, 0.5, 0.9)
    title = "a pair tried before, now with another outcome (n = 0)"
    model = {0: {0: (0.0, 1, False)}, 1: {1: (0.0, 0, False)}}
    run = _called(fn, title, [[0.0] * 2] * 3, model, args)
    _judge_model(run.case, run.model, run.expected_model, repeated=frozenset({(0, 0)}))


def _empty_model_case(fn: Callable[..., Any]) -> None:
    """The first real step: the only pair to replay is the step itself."""
    args = (0, 1, 1.0, 2, True, 3, 0.5, 0.9)
    title = "an empty model: the 3 planning updates replay the real step"
    crash = _crashed((KeyError, HINTS["unseen"]), (Exception, HINTS["model after"]))
    run = _called(fn, title, [[0.0] * 2] * 3, {}, args, crash=crash)
    if np.array_equal(run.q, run.start):
        run.case.fail(
            f"q[0, 1] == {run.expected[0, 1]:g}", "q unchanged", HINTS["direct"]
        )
    others = np.ones(run.q.shape, dtype=bool)
    others[0, 1] = False  # the one pair seen
    if not np.array_equal(run.q[others], run.start[others]):
        hint = HINTS["unseen"]
    else:
        hint = _diagnosed(run.start, {}, args, run.q, HINTS["update"])
    _judge_q(run.case, run.q, run.expected, hint)
    _judge_model(run.case, run.model, run.expected_model)


def _seen_pairs_case(fn: Callable[..., Any]) -> None:
    """alpha = 1, terminal steps: each seen pair gets its reward, the others keep 7."""
    start_model = {0: {0: (1.0, 3, True), 2: (2.0, 3, True)}, 1: {1: (3.0, 3, True)}}
    # 300 draws miss one of the 4 pairs with p < 4 * (5/6)**300 < 1e-22.
    args = (2, 0, 4.0, 3, True, 300, 1.0, 0.9)
    title = "planning on the pairs seen, each with its own outcome"
    unseen = _crashed((KeyError, HINTS["unseen"]))
    run = _called(fn, title, [[7.0] * 3] * 4, start_model, args, 5, unseen)
    q, expected = run.q, np.full((4, 3), 7.0)
    for s, row in {**start_model, 2: {0: (4.0, 3, True)}}.items():
        for a, (r, _, _) in row.items():
            expected[s, a] = r
    seen = expected != 7.0
    if not np.allclose(q[~seen], 7.0):
        hint = HINTS["unseen"]
    elif np.allclose(q[seen], 4.0):
        hint = HINTS["own outcome"]
    elif np.allclose(q[seen], expected[seen] + args[-1] * 7.0):  # gamma * q[3]
        hint = HINTS["terminal"]
    elif np.allclose(q[seen & (np.arange(4)[:, None] != 2)], 7.0):
        hint = HINTS["only the real"]
    else:
        hint = HINTS["update"]
    _judge_q(run.case, q, expected, hint)


#: A chain: 0 -(0)-> 1 -(0)-> 2 -(1)-> end (reward 1), the real step 1 -(1)-> 0;
#: state 3's row is not zero, so a step that ignores `terminated` shows.
CHAIN = {0: {0: (0.0, 1, False)}, 1: {0: (0.0, 2, False)}, 2: {1: (1.0, 3, True)}}


def _chain_case(fn: Callable[..., Any]) -> None:
    """alpha 1 and 400 planning updates reach the model's fixed point."""
    args = (1, 1, 0.0, 0, False, 400, 1.0, 0.5)
    title = "a chain with a terminal end: 400 updates reach its fixed point"
    rows = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [10.0, 10.0]]
    run = _called(
        fn, title, rows, CHAIN, args, 9, _crashed((KeyError, HINTS["unseen"]))
    )
    hint = _diagnosed(run.start, CHAIN, args, run.q, HINTS["update"])
    _judge_q(run.case, run.q, run.expected, hint)


def _rng_case(fn: Callable[..., Any]) -> None:
    """Two runs with two identical generators agree, and draw from them."""
    start_model = {0: {0: (0.0, 1, False), 1: (1.0, 2, False)},
                   1: {0: (-1.0, 0, False)}, 2: {1: (2.0, 0, True)}}  # fmt: skip
    args = (1, 1, 0.5, 2, False, 25, 0.5, 0.9)
    title = "the planning draws come from rng: two equal generators, one answer"
    calls = [_called(fn, title, [[0.0] * 2] * 3, start_model, args, 2024)
             for _ in range(2)]  # fmt: skip
    fresh = np.random.default_rng(2024).bit_generator.state
    for run in calls:
        run.case.require(run.rng.bit_generator.state != fresh,
                       "draws from the rng you were given", "rng never drawn from",
                       HINTS["rng"])  # fmt: skip
    q, other = calls[0].q, calls[1].q
    calls[0].case.require(np.array_equal(q, other),
                          "the same q from two generators seeded alike",
                          f"{np.round(q, 6).tolist()} and "
                          f"{np.round(other, 6).tolist()}", HINTS["rng"])  # fmt: skip
