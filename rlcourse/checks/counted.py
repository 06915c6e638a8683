"""The check of notebook 06's step-size exercise: Q-learning with ``alpha / n^omega``.

The ``n``-th update of a pair uses ``config.alpha / n ** config.omega``
(Sutton & Barto 2nd ed., §2.5). The check records every transition the loop
makes and replays them through the counted update; each bug is replayed too.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import Case, Verdict, _run_table
from rlcourse.checks._scripted import ContextEnv, TableEnv
from rlcourse.core.config import QLearningConfig
from rlcourse.core.training import train_one_episode
from rlcourse.core.update import q_update, step_size

NAME = "counted_q_learning"

BUG_HINTS = {
    "constant": "the step stayed alpha: use config.alpha / n ** config.omega, where n "
    "counts the updates of this (state, action) pair, this one included",
    "global": "one count for the whole run: keep a count per pair, counts = "
    "np.zeros_like(q), and raise counts[state, action] by 1",
    "per state": "one count per state: the actions of a state each need their own "
    "count, counts[state, action]",
    "omega ignored": "omega ignored: the step is alpha / n ** omega, not alpha / n",
    "alpha ignored": "alpha ignored: the step is alpha / n ** omega, not 1 / n**omega",
}

AFTER_HINT = "count the update BEFORE the step: the n-th update uses n >= 1"


def _replay(transitions, shape, config: QLearningConfig, bug=None) -> np.ndarray:
    """The table that these transitions give, counted right or with one bug."""
    q, counts, total = np.zeros(shape), np.zeros(shape), 0
    alpha, omega = config.alpha, config.omega
    for s, a, r, s2, terminated in transitions:
        counts[s, a] += 1
        total += 1
        n = {"global": total, "per state": counts[s].sum()}.get(bug, counts[s, a])
        step = {
            "constant": alpha,
            "omega ignored": alpha / n,
            "alpha ignored": 1.0 / n**omega,
        }.get(bug, step_size(alpha, n, omega))
        q_update(q, s, a, r, s2, terminated, step, config.gamma)
    return q


def _counted_after(crash: Exception) -> str | None:
    """:data:`AFTER_HINT` for a crash like a step alpha / 0 ** omega's (inf, NaN)."""
    zero = isinstance(crash, ZeroDivisionError)
    return AFTER_HINT if zero or re.search(r"\b(inf|nan)\b", str(crash), re.I) else None


def check_counted_q_learning(fn: Callable) -> Verdict:
    """Check ``counted_q_learning(env, config, rng) -> q``, per-pair step sizes.

    Example:
        >>> check_counted_q_learning(train_one_episode)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: counted_q_learning: this is rlcourse's own ...
    """
    random: dict[str, Any] = dict(epsilon_start=1.0, epsilon_end=1.0, epsilon_decay=1.0)
    corridor = ([[0, 1], [0, 2], [1, 3], [2, 3]], [[0, 0], [-1, 0], [0, 2], [3, 3]])
    worlds = [
        (
            "one-step episodes, rewards 10 * state + action (alpha 0.5, omega 0.6)",
            lambda case: ContextEnv(NAME, case, 2, 3),
            QLearningConfig(episodes=60, alpha=0.5, gamma=0.9, omega=0.6, **random),
        ),
        (
            "a corridor with a time limit of 6 steps (alpha 0.8, omega 0.8)",
            lambda case: TableEnv(
                NAME, case, *corridor, [[0, 0], [0, 0], [0, 0], [1, 1]], 6
            ),
            QLearningConfig(episodes=40, alpha=0.8, gamma=0.9, omega=0.8, **random),
        ),
    ]
    return _run_table(NAME, fn, _case, worlds, answers=[train_one_episode])


def _case(fn, name: str, make: Callable, config: QLearningConfig) -> None:
    env = make(name)
    shape = (env.observation_space.n, env.action_space.n)
    case = Case(NAME, name, f"{name}: {config}")
    rng = np.random.default_rng(2024)
    got = case.call(fn, env, config, rng, crash_hint=_counted_after)
    expected = _replay(env.transitions, shape, config)
    got = np.asarray(got, dtype=np.float64) if got is not None else None
    if got is None or got.shape != shape:
        case.fail(f"a table of shape {shape}", repr(got))
    if np.allclose(got, expected, rtol=1e-9, atol=1e-12):
        return
    hint = "raise counts[state, action] by 1, then step config.alpha / n ** omega"
    if not np.isfinite(got).all():
        hint = AFTER_HINT
    for bug, bug_hint in BUG_HINTS.items():
        replayed = _replay(env.transitions, shape, config, bug)
        if np.allclose(got, replayed) and not np.allclose(replayed, expected):
            hint = bug_hint
            break
    case.fail(
        f"from your {len(env.transitions)} transitions: {expected.round(4).tolist()}",
        got.round(4).tolist(),
        hint,
    )
