"""The checks of the pen-and-paper steps: the student works a number out, and types it.

Each answer is a function of no arguments returning the number (or table),
so that a student copy's stub is "not written yet" as elsewhere. The answers
come from :func:`rlcourse.update.q_update` (notebook 02),
:func:`rlcourse.planning.value_iteration` (02) and an enumeration of four
equally likely cases (06); a usual slip's number is named with its hint.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import Case, Verdict, _close, _real, _run_check
from rlcourse.planning import value_iteration
from rlcourse.update import q_update

#: One transition and the table before it: the new ``q[0, 0]`` is asked for.
TD_QUESTION: dict[str, Any] = dict(
    q=((-1.0, 0.5), (4.0, -2.0)),
    state=0,
    action=0,
    reward=-1.0,
    next_state=1,
    terminated=False,
    alpha=0.5,
    gamma=0.8,
)

#: Two states, A (0) and B (1), two actions, gamma 0.5. In A, action 0
#: stays in A paying 1, action 1 moves to B paying 0; in B, action 0 stays
#: in B paying 2, action 1 ends the episode paying 5.
TWO_STATES = {
    0: {0: [(1.0, 0, 1.0, False)], 1: [(1.0, 1, 0.0, False)]},
    1: {0: [(1.0, 1, 2.0, False)], 1: [(1.0, 1, 5.0, True)]},
}
TWO_STATES_GAMMA = 0.5

#: Each action's estimate is its true value plus or minus ``noise``, each
#: sign a fair coin, the two independent.
NOISY_ESTIMATES: dict[str, Any] = dict(true_values=(0.0, 0.5), noise=1.0)


def _new_q(alpha=None, gamma=None, future=np.max, terminated=None) -> float:
    """The new q[0, 0] of TD_QUESTION, with a slip replayed if asked."""
    question = dict(TD_QUESTION)
    q = np.array(question.pop("q"))
    row = q[question["next_state"]]
    question["alpha"] = question["alpha"] if alpha is None else alpha
    question["gamma"] = question["gamma"] if gamma is None else gamma
    if terminated is not None:
        question["terminated"] = terminated
    if future is not np.max:  # bootstrap from another number than the max
        q[question["next_state"]] = future(row)
    q_update(q, **question)
    return float(q[question["state"], question["action"]])


def check_td_by_hand(fn: Callable) -> Verdict:
    """Check the new ``q[0, 0]`` of :data:`TD_QUESTION`, typed as ``fn()``.

    Example:
        >>> check_td_by_hand(lambda: 1.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        rlcourse.checks.ExerciseError: td_by_hand, case 'your number':
        ...
          hint: the next row's max is discounted by gamma
    """
    right = _new_q()
    slips = {
        (right - TD_QUESTION["q"][0][0])
        / TD_QUESTION["alpha"]: "that is the TD error; the new value is "
        "Q + alpha * TD error",
        _new_q(alpha=1.0): "that is the TD target; the table moves only alpha of "
        "the way towards it",
        _new_q(
            future=np.mean
        ): "the target takes the MAX of the next row, not its mean",
        _new_q(future=np.min): "the target takes the MAX of the next row",
        _new_q(gamma=1.0): "the next row's max is discounted by gamma",
        _new_q(terminated=True): "the step did not terminate: the target bootstraps",
    }
    return _number_check("td_by_hand", fn, right, slips, "the new q[0, 0]")


def check_q_star_by_hand(fn: Callable) -> Verdict:
    """Check ``q*`` of :data:`TWO_STATES`, typed as ``fn()``: a 2 x 2 table.

    Example:
        >>> check_q_star_by_hand(lambda: [[0, 0], [0, 0]])  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        rlcourse.checks.ExerciseError: q_star_by_hand, case 'the two-state MDP':
        ...
          hint: work out B first ...
    """
    expected = value_iteration(TWO_STATES, TWO_STATES_GAMMA)
    name = "q_star_by_hand"
    case = Case(name, "the two-state MDP", "fn()")

    def judge():
        got = case.call(fn)
        try:
            table = np.asarray(got, dtype=np.float64)
        except (TypeError, ValueError):
            table = None
        if table is None or table.shape != (2, 2):
            case.fail("a 2 x 2 table [[qA0, qA1], [qB0, qB1]]", repr(got))
        for (s, a), value in np.ndenumerate(table):
            if abs(value - expected[s, a]) > 5e-4:
                case.fail(
                    f"q*({'AB'[s]}, {a}) is not {value:g}",
                    f"{value:g}",
                    "work out B first (is staying forever worth more than ending "
                    "now?), then A: q*(s, a) = r + gamma * max q*(next state) "
                    "unless the step ends",
                )

    return _run_check(name, fn, [judge], answers=[value_iteration])


def check_max_by_hand(fn: Callable) -> Verdict:
    """Check ``E[max of the estimates]`` of :data:`NOISY_ESTIMATES`, as ``fn()``.

    Example:
        >>> check_max_by_hand(lambda: 0.5)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        rlcourse.checks.ExerciseError: max_by_hand, case 'your number':
        ...
          hint: that is max E, the larger true value: ...
    """
    values, noise = NOISY_ESTIMATES["true_values"], NOISY_ESTIMATES["noise"]
    cases = itertools.product(*[(v - noise, v + noise) for v in values])
    right = float(np.mean([max(case) for case in cases]))
    slips = {
        max(values): "that is max E, the larger true value: the max of the ESTIMATES "
        "is higher on average; list the four equally likely cases",
        float(np.mean(values)): "that is the mean of the true values; take the max "
        "of the two estimates in each of the four cases, then average",
    }
    return _number_check("max_by_hand", fn, right, slips, "E[max of the estimates]")


def _number_check(name: str, fn: Callable, right: float, slips: dict, what: str):
    case = Case(name, "your number", "fn()")

    def judge():
        got = case.call(fn)
        value = _real(got)
        if value is None:
            case.fail(f"{what}, one number", repr(got))
        if abs(value - right) > 5e-4:  # typed to three decimals is enough
            hint = next((h for v, h in slips.items() if _close(v, value)), "")
            case.fail(
                f"{what} (not {value:g})",
                f"{value:g}",
                hint or "work it out again step by step",
            )

    return _run_check(name, fn, [judge], answers=[q_update, value_iteration])
