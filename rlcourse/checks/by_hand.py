"""The checks of the pen-and-paper steps: the student works a number out, and types it.

Each answer is ``fn()``, so that a stub is "not written yet" as elsewhere; a
wrong number is named by every usual slip that gives it. Notebook 03's schedule
``eps_k = max(floor, eps_0 * d**k)`` reaches its floor at episode ``K`` when
``d = (floor / eps_0) ** (1 / K)``; its budget over ``N`` episodes is ``B =
eps_0 (1 - d**K) / (1 - d) + (N - K) floor``: ``schedule_by_hand() -> (d, B)``.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rlcourse.checks._framework import Case, Verdict, _real, _run_check
from rlcourse.core.exploration import epsilon_schedule_values
from rlcourse.core.planning import value_iteration
from rlcourse.core.update import q_update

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

#: States A (0) and B (1): in A, action 0 stays paying 1, action 1 moves to B
#: paying 0; in B, action 0 stays paying 2, action 1 ends paying 5.
TWO_STATES = {
    0: {0: [(1.0, 0, 1.0, False)], 1: [(1.0, 1, 0.0, False)]},
    1: {0: [(1.0, 1, 2.0, False)], 1: [(1.0, 1, 5.0, True)]},
}
TWO_STATES_GAMMA = 0.5

#: Each action's estimate is its true value plus or minus ``noise`` (fair coins).
NOISY_ESTIMATES: dict[str, Any] = dict(true_values=(0.0, 0.5), noise=1.0)


def _td_slips() -> list[tuple[float, str]]:
    """The new q[0, 0] of TD_QUESTION worked out with each usual slip, and its hint."""
    question = TD_QUESTION
    q = np.array(question["q"])
    here, there = q[question["state"]], q[question["next_state"]]
    old, reward = here[question["action"]], question["reward"]
    alpha, gamma = question["alpha"], question["gamma"]
    best_next = there.max()
    target = reward + gamma * best_next
    td_error = target - old
    return [
        (td_error, "that is the TD error; the new value is Q + alpha * TD error"),
        (target, "that is the TD target; the table moves only alpha of the way "
         "towards it: Q + alpha * (target - Q)"),
        (old + alpha * target, "that is Q + alpha * target: the step is alpha times "
         "the TD ERROR, so subtract Q from the target first (target - Q)"),
        (alpha * td_error, "that is the step alpha * TD error alone; add it to the "
         "old value Q"),
        (old - alpha * td_error, "the TD error is target - Q, not Q - target: the "
         "value moves towards the target"),
        (alpha * target, "the old value Q is missing: Q + alpha * (target - Q), not "
         "alpha * target"),
        (old + alpha * (gamma * best_next - old), "the reward is missing from the "
         "target: reward + gamma * max(q[next_state])"),
        (old + alpha * (reward + gamma * here.max() - old), "that bootstraps from "
         "the current state's row: the target takes the max of the NEXT state's "
         "row, q[1]"),
        (old + alpha * (reward + gamma * there.mean() - old), "the target takes the "
         "MAX of the next row, not its mean"),
        (old + alpha * (reward + gamma * there.min() - old), "the target takes the "
         "MAX of the next row"),
        (old + alpha * (reward + best_next - old), "the next row's max is "
         "discounted by gamma"),
        (old + alpha * (reward - old), "the step did not terminate: the target "
         "bootstraps from the next state"),
    ]  # fmt: skip


def check_td_by_hand(fn: Callable) -> Verdict:
    """Check the new ``q[0, 0]`` of :data:`TD_QUESTION`, typed as ``fn()``.

    Example:
        >>> check_td_by_hand(lambda: 0.1)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: td_by_hand, case 'your number':
        ...
          hint: that is Q + alpha * target: ...
    """
    table = np.array(TD_QUESTION["q"])
    question = {k: v for k, v in TD_QUESTION.items() if k != "q"}
    q_update(table, **question)
    right = float(table[TD_QUESTION["state"], TD_QUESTION["action"]])
    hint = "work it out step by step: the target reward + gamma * max(q[1]), then "
    hint += "the TD error target - q[0, 0], then q[0, 0] + alpha * TD error"
    return _number_check("td_by_hand", fn, right, _td_slips(), "the new q[0, 0]", hint)


#: The entries of q* in the order the exercise works them out: B first, then A.
_B_FIRST = ((1, 0), (1, 1), (0, 0), (0, 1))

#: Each entry's usual slips: the number typed, and what it is.
_ENTRY_SLIPS: dict[tuple[int, int], dict[float, str]] = {
    (1, 0): {
        4.0: "that is staying in B forever, 2 / (1 - gamma); q*(B, 0) stays ONE "
        "step, then does the best: 2 + gamma * max(q*(B, 0), q*(B, 1))",
        2.0: "that is the reward alone; add gamma times the value of B, where "
        "the step lands",
        7.0: "the value of B after the step is discounted: 2 + gamma * max q*(B, .)",
    },
    (0, 0): {
        2.0: "that is staying in A forever, 1 / (1 - gamma); q*(A, 0) stays ONE "
        "step, then does the best: 1 + gamma * max(q*(A, 0), q*(A, 1))",
        1.0: "that is the reward alone; add gamma times the value of A, where "
        "the step lands",
    },
    (0, 1): {
        0.0: "that is the reward alone; moving to B pays 0, but B is worth "
        "gamma * max q*(B, .)",
        5.0: "the value of B is discounted: 0 + gamma * max q*(B, .)",
    },
}

#: What an entry is, for a number that no usual slip gives.
_ENTRY_RULES = {
    (1, 0): "q*(B, 0) = 2 + gamma * max q*(B, .): stay once, then do the best",
    (1, 1): "ending the episode has no future: q*(B, 1) is the reward of ending "
    "alone, with no gamma term",
    (0, 0): "q*(A, 0) = 1 + gamma * max q*(A, .): stay once, then do the best",
    (0, 1): "q*(A, 1) = 0 + gamma * max q*(B, .): move, then do the best from B",
}


def check_q_star_by_hand(fn: Callable) -> Verdict:
    """Check ``q*`` of :data:`TWO_STATES`, typed as ``fn()``: a 2 x 2 table whose
    wrong entries are named at once, B's first, each with its slip.

    Example:
        >>> check_q_star_by_hand(lambda: [[2, 2.5], [4, 5]])  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: q_star_by_hand, case 'the two-state MDP':
          input:    fn()
          expected: q* of the two-state MDP: 2 of your 4 entries are wrong
          got:      q*(B, 0) = 4: that is staying in B forever, ...
                    q*(A, 0) = 2: that is staying in A forever, ...
          hint: work out B first ...
    """
    expected = value_iteration(TWO_STATES, TWO_STATES_GAMMA)
    name = "q_star_by_hand"
    case = Case(name, "the two-state MDP", "fn()")
    rows = "[[q*(A, 0), q*(A, 1)], [q*(B, 0), q*(B, 1)]]"

    def judge():
        got = case.call(fn)
        try:
            table = np.asarray(got, dtype=np.float64)
        except (TypeError, ValueError):
            table = None
        if table is None or table.shape != (2, 2):
            hint = ""
            if table is not None and table.shape == (2,):
                hint = "that looks like one value per state: type one per action"
            case.fail(f"a 2 x 2 table {rows}", repr(got), hint)
        for moved, what in ((table.T, "rows and columns swapped"),
                            (table[::-1], "A and B swapped")):  # fmt: skip
            if np.allclose(moved, expected, atol=5e-4):
                case.fail(f"the table {rows}", what, "one row per state, A then B")
        wrong = [e for e in _B_FIRST if abs(table[e] - expected[e]) > 5e-4]
        if wrong:
            case.fail(
                f"q* of the two-state MDP: {len(wrong)} of your 4 entries "
                f"{'are' if len(wrong) > 1 else 'is'} wrong",
                "\n            ".join(_q_star_slip(table, e) for e in wrong),
                "work out B first (is staying forever worth more than ending "
                "now?), then A: q*(s, a) = r + gamma * max q*(next state) unless "
                "the step ends",
            )

    return _run_check(name, fn, [judge], answers=[value_iteration])


def _q_star_slip(table: np.ndarray, entry: tuple[int, int]) -> str:
    """One wrong entry of a typed q*, with what it is: a slip, or a consequence."""
    value = table[entry]
    shown = f"q*({'AB'[entry[0]]}, {entry[1]}) = {value:g}"
    ((_, landing, reward, ends),) = TWO_STATES[entry[0]][entry[1]]
    best_there = table[landing].max()  # the student's own value of the landing
    if not ends and abs(value - (reward + TWO_STATES_GAMMA * best_there)) <= 5e-4:
        return (
            f"{shown}: right for your row of {'AB'[landing]}, whose max "
            f"({best_there:g}) is wrong; it follows once that row is right"
        )
    slips = _ENTRY_SLIPS.get(entry, {})
    said = next((h for v, h in slips.items() if abs(v - value) <= 5e-4), None)
    return f"{shown}: {said or _ENTRY_RULES[entry]}"


def check_max_by_hand(fn: Callable) -> Verdict:
    """Check ``E[max of the estimates]`` of :data:`NOISY_ESTIMATES`, as ``fn()``.

    Example:
        >>> check_max_by_hand(lambda: 0.5)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: max_by_hand, case 'your number':
        ...
          hint: that is max E, the larger true value: ...
    """
    values, noise = NOISY_ESTIMATES["true_values"], NOISY_ESTIMATES["noise"]
    cases = itertools.product(*[(v - noise, v + noise) for v in values])
    right = float(np.mean([max(case) for case in cases]))
    slips = [
        (max(values), "that is max E, the larger true value: the max of the "
         "ESTIMATES is higher on average; list the four equally likely cases"),
        (float(np.mean(values)), "that is the mean of the true values; take the "
         "max of the two estimates in each of the four cases, then average"),
        (max(values) + noise, "that is the best case alone, both estimates high; "
         "average the max over all four equally likely cases"),
    ]  # fmt: skip
    default = "list the four equally likely cases, take the max in each, average"
    return _number_check(
        "max_by_hand", fn, right, slips, "E[max of the estimates]", default
    )


def _number_check(
    name: str,
    fn: Callable,
    right: float,
    slips: list[tuple[float, str]],
    what: str,
    default: str,
) -> Verdict:
    """Check one typed number, to three decimals; name every slip that gives it."""
    case = Case(name, "your number", "fn()")

    def judge():
        got = case.call(fn)
        value = _real(got)
        if value is None:
            case.fail(f"{what}, one number", repr(got))
        if abs(value - right) > 5e-4:  # typed to three decimals is enough
            hints = [h for v, h in slips if abs(v - value) <= 5e-4]
            case.fail(
                f"{what} (not {value:g})", f"{value:g}", "; or ".join(hints) or default
            )

    return _run_check(name, fn, [judge], answers=[q_update, value_iteration])


#: The question: from epsilon_start, reach epsilon_end at episode floor_at.
SCHEDULE_QUESTION: dict[str, Any] = dict(
    episodes=2000, epsilon_start=1.0, epsilon_end=0.01, floor_at=500
)

#: Relative tolerances of the floor reached and of B: d typed to 5 decimals passes.
DECAY_TOLERANCE = 5e-3
BUDGET_TOLERANCE = 1e-3


def schedule_answers() -> tuple[float, float]:
    """The question's ``(d, B)``, from the package's schedule."""
    q = SCHEDULE_QUESTION
    start, floor = q["epsilon_start"], q["epsilon_end"]
    decay = (floor / start) ** (1 / q["floor_at"])
    budget = epsilon_schedule_values(q["episodes"], start, floor, decay).sum()
    return decay, float(budget)


def _decay_slips() -> list[tuple[float, str]]:
    q = SCHEDULE_QUESTION
    ratio, k = q["epsilon_end"] / q["epsilon_start"], q["floor_at"]
    return [
        (ratio ** (1 / (k + 1)), "that reaches the floor one episode late: episode "
         f"0 has d**0, so episode {k} has d**{k}"),
        (ratio ** (1 / (k - 1)), "that reaches the floor one episode early: episode "
         f"{k} has d**{k}, not d**{k - 1}"),
        (1 - (1 - ratio) / k, "that is a straight line from epsilon_start to the "
         "floor; the schedule multiplies by d each episode: d**k, not 1 - k*step"),
        (1 + math.log(ratio) / k, "that is the first-order approximation 1 - "
         "ln(epsilon_start / floor) / k; take the k-th root exactly: "
         "(floor / epsilon_start) ** (1 / k)"),
        (0.995, "that is the tutorial's 0.995, which reaches 0.01 at episode 919"),
        (ratio / k, "d multiplies epsilon once per episode: epsilon_start * d**k = "
         "floor, so d = (floor / epsilon_start) ** (1 / k)"),
    ]  # fmt: skip


def _budget_slips(decay: float) -> list[tuple[float, str]]:
    q = SCHEDULE_QUESTION
    n, k = q["episodes"], q["floor_at"]
    start, floor = q["epsilon_start"], q["epsilon_end"]
    before = start * (1 - decay**k) / (1 - decay)
    tutorial = epsilon_schedule_values(n, 1.0, floor, 0.995)
    at_floor = (n - k) * floor
    return [
        (before, f"that is the {k} episodes before the floor alone; the "
         f"{n - k:,} at the floor spend {floor:g} each"),
        (at_floor, f"that is the floor's {n - k:,} episodes alone; add the "
         f"geometric series of the {k} before it"),
        (start * (1 - decay**n) / (1 - decay), "that ignores the floor: from "
         f"episode {k} on epsilon stays at {floor:g} instead of decaying further"),
        (start / (1 - decay), "that is epsilon_start / (1 - d), infinitely many "
         f"episodes with no floor; sum the {k} before the floor, then add the rest"),
        (before + n * floor, f"the floor is paid only from episode {k} on: "
         f"{n - k:,} episodes, not {n:,}"),
        (start * k, "that counts every episode before the floor as epsilon_start; "
         "they shrink by d each: epsilon_start * (1 - d**K) / (1 - d)"),
        (tutorial.sum(), "that is the tutorial's schedule (0.995, at the floor from "
         "episode 919), section 4's budget; yours reaches the floor sooner"),
    ]  # fmt: skip


def check_schedule_by_hand(fn: Callable[[], Any]) -> Verdict:
    """Check ``fn() -> (d, B)`` for :data:`SCHEDULE_QUESTION`.

    ``d`` passes within :data:`DECAY_TOLERANCE` of the floor at ``floor_at``,
    ``B`` within :data:`BUDGET_TOLERANCE` of the budget (both relative).

    Example:
        >>> check_schedule_by_hand(lambda: (0.99083, 208.8))  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: schedule_by_hand, case 'the budget B':
        ...
          hint: ... the tutorial's schedule ...
    """
    q = SCHEDULE_QUESTION
    right_decay, right_budget = schedule_answers()
    shape = "(d, B): two numbers"

    def typed(case: Case) -> tuple[float, float]:
        got = case.call(fn)
        pair = got if isinstance(got, Sequence) and not isinstance(got, str) else ()
        if isinstance(got, np.ndarray) and got.ndim == 1:
            pair = list(got)  # np.array([d, B]) is two numbers too
        numbers = [_real(x) for x in pair]
        if len(numbers) != 2 or None in numbers:
            case.fail(shape, repr(got)[:200], "return d, B (a tuple of two numbers)")
        return numbers[0], numbers[1]  # type: ignore[return-value]

    def judge_decay() -> None:
        case = Case("schedule_by_hand", "the decay d", "schedule_by_hand()[0]")
        decay, _ = typed(case)
        reached = q["epsilon_start"] * decay ** q["floor_at"] if 0 < decay <= 1 else -1
        if abs(reached - q["epsilon_end"]) <= DECAY_TOLERANCE * q["epsilon_end"]:
            return
        slips = [h for v, h in _decay_slips() if math.isclose(v, decay, rel_tol=5e-6)]
        case.fail(
            f"d with epsilon_start * d**{q['floor_at']} = {q['epsilon_end']:g}",
            f"d = {decay!r}"
            + (f", epsilon {reached:.4g} at episode {q['floor_at']}" * (reached >= 0)),
            "; or ".join(slips)
            or "epsilon_start * d**k = floor: d = (floor / epsilon_start) ** (1 / k)",
        )

    def judge_budget() -> None:
        case = Case("schedule_by_hand", "the budget B", "schedule_by_hand()[1]")
        _, budget = typed(case)
        close = functools.partial(math.isclose, budget, rel_tol=BUDGET_TOLERANCE)
        if close(right_budget):
            return
        slips = [h for v, h in _budget_slips(right_decay) if close(v)]
        case.fail(
            f"the budget B of that schedule over {q['episodes']:,} episodes",
            f"{budget:g}",
            "; or ".join(slips)
            or "the episodes before the floor are a geometric series, "
            "epsilon_start * (1 - d**K) / (1 - d); each one after it spends the floor",
        )

    return _run_check("schedule_by_hand", fn, [judge_decay, judge_budget])
