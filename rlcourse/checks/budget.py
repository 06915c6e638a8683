"""The check of notebook 03's schedule exercise, worked out on paper.

``eps_k = max(floor, eps_0 * d**k)`` reaches its floor at episode ``K`` when
``d = (floor / eps_0) ** (1 / K)``; its budget over ``N`` episodes is ``B =
eps_0 (1 - d**K) / (1 - d) + (N - K) floor``. The student types
``schedule_by_hand() -> (d, B)``; a wrong number is named by every slip.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rlcourse.checks._framework import Case, Verdict, _real, _run_check
from rlcourse.core.exploration import epsilon_schedule_values

NAME = "schedule_by_hand"

#: The question: from epsilon_start, reach epsilon_end at episode floor_at.
SCHEDULE_QUESTION: dict[str, Any] = dict(
    episodes=2000, epsilon_start=1.0, epsilon_end=0.01, floor_at=500
)

#: Relative tolerances of the floor reached and of B: d typed to 5 decimals passes.
DECAY_TOLERANCE = 5e-3
BUDGET_TOLERANCE = 1e-3


def schedule_budget(episodes: int, start: float, floor: float, decay: float) -> float:
    """The sum of the package's schedule over ``episodes`` episodes.

    Example:
        >>> schedule_budget(4, 1.0, 0.3, 0.5)  # 1 + 0.5 + 0.3 + 0.3
        2.1
    """
    return float(epsilon_schedule_values(episodes, start, floor, decay).sum())


def answers() -> tuple[float, float]:
    """The question's ``(d, B)``, from the package's schedule."""
    q = SCHEDULE_QUESTION
    decay = (q["epsilon_end"] / q["epsilon_start"]) ** (1 / q["floor_at"])
    budget = schedule_budget(q["episodes"], q["epsilon_start"], q["epsilon_end"], decay)
    return decay, budget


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
    right_decay, right_budget = answers()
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
        case = Case(NAME, "the decay d", f"{NAME}()[0]")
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
        case = Case(NAME, "the budget B", f"{NAME}()[1]")
        _, budget = typed(case)
        close = functools.partial(math.isclose, budget, rel_tol=BUDGET_TOLERANCE)
        if close(right_budget):
            return
        slips = [h for v, h in _budget_slips(right_decay) if close(v)]
        if close(schedule_budget(q["episodes"], 1.0, q["epsilon_end"], 0.995)):
            slips.append(
                "that is the tutorial's schedule (0.995, at the floor from episode "
                "919), section 4's budget; yours reaches the floor sooner"
            )
        case.fail(
            f"the budget B of that schedule over {q['episodes']:,} episodes",
            f"{budget:g}",
            "; or ".join(slips)
            or "the episodes before the floor are a geometric series, "
            "epsilon_start * (1 - d**K) / (1 - d); each one after it spends the floor",
        )

    return _run_check(NAME, fn, [judge_decay, judge_budget])
