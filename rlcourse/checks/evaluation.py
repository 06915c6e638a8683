"""The check of notebook 04's Exercise 1: greedy evaluation, ``evaluate_agent``.

Real environments and hand-made tables; answers from ``engines.evaluate_tables``
on the real environment.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import Case, Verdict, _close, _run_table, _WatchedEnv
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import make_env
from rlcourse.core.evaluation import greedy_episode
from rlcourse.engines import evaluate, evaluate_tables

#: One bin for each of CartPole's first three dimensions, two for the last.
_CARTPOLE = Discretizer((-2.4, -3.0, -0.21, -3.5), (2.4, 3.0, 0.21, 3.5), (1, 1, 1, 2))
# FrozenLake 4x4 (slippery): a known good policy (0 left, 1 down, 2 right, 3 up),
# nothing in the holes and the goal.
_LAKE = np.eye(4)[[0, 3, 3, 3, 0, 0, 0, 0, 3, 1, 0, 0, 0, 2, 1, 0]]
_LAKE[[5, 7, 11, 12, 15]] = 0.0
# CliffWalking: 'up' everywhere walks into the top wall until the time limit.
_CLIFF = np.eye(4)[np.zeros(48, dtype=int)]

# (case, env_id, q, discretizer, n_episodes, seed)
CASES = [
    ("CartPole-v1, zero table: every action ties, argmax picks action 0",
     "CartPole-v1", np.zeros((2, 2)), _CARTPOLE, 20, 10_000),
    ("CartPole-v1, a table that pushes the way the pole turns",
     "CartPole-v1", np.eye(2), _CARTPOLE, 6, 123),
    ("FrozenLake-v1 (slippery): episodes continue the seeded stream",
     "FrozenLake-v1", _LAKE, None, 40, 7),
    ("CliffWalking-v1: a policy stuck at a wall, cut by the time limit",
     "CliffWalking-v1", _CLIFF, None, 2, 0),
]  # fmt: skip


def check_evaluate_agent(fn: Callable[..., Any]) -> Verdict:
    """Check ``evaluate_agent(q_table, env, encode, n_episodes=100, seed=10_000)``,
    ``(mean, std)`` of greedy episodes, only the first reset seeded.

    Example:
        >>> wrong = lambda q_table, env, encode, n_episodes, seed: (0, 0)
        >>> check_evaluate_agent(wrong)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: evaluate_agent, case 'CartPole-v1, zero ...
        ...
          hint: play exactly n_episodes episodes
    """
    answers = [evaluate, evaluate_tables, greedy_episode]
    return _run_table("evaluate_agent", fn, _case, CASES, answers=answers)


def _case(fn: Callable[..., Any], name: str, *row: Any) -> None:
    env_id, q, disc, n, seed = row
    # On gym.make itself: no numba compile inside the case's time limit.
    evaluation = evaluate_tables(
        q, env_id, disc, episodes=n, seed=seed, progress=False, engine="gymnasium"
    )
    returns = evaluation.returns[0]
    mean, std = float(np.mean(returns)), float(np.std(returns))
    env = _WatchedEnv(make_env(env_id), "evaluate_agent", name, max_steps=2000 * n)
    given = f"evaluate_agent(q_table, {env_id} env, encode, n_episodes={n}, seed="
    given += f"{seed}) with a q_table of shape {q.shape}"
    case = Case("evaluate_agent", name, given + (f": {q.tolist()}" * (q.size <= 8)))
    try:
        result = case.call(fn, q.copy(), env, disc or int, n_episodes=n, seed=seed)
    finally:
        env.close()
    case.require(
        isinstance(result, (tuple, list)) and len(result) == 2,
        f"a tuple (mean, std) = ({mean:g}, {std:g})",
        repr(result),
        "end with `return np.mean(returns), np.std(returns)`",
    )
    got = [case.number(v, "two numbers (mean, std)") for v in result]
    seeds = env.reset_seeds
    case.require(
        len(seeds) == n,
        f"{n} episodes (one env.reset each)",
        f"{len(seeds)} resets",
        "play exactly n_episodes episodes",
    )
    case.require(
        seeds[0] == seed,
        f"the first episode starts with env.reset(seed={seed})",
        f"env.reset(seed={seeds[0]!r})",
        "seed the first reset only: env.reset(seed=seed)",
    )
    later = [s for s in seeds[1:] if s is not None][:5]
    case.require(
        not later,
        "plain env.reset() for episodes 2, 3, ... (continuing the seeded stream)",
        f"later resets with seeds {later}...",
        "reseeding every episode replays the same start (or different ones "
        "than rlcourse.evaluate); seed only the first reset",
    )
    if _close(got[0], mean) and _close(got[1], std):
        return
    hint = "act greedily with int(np.argmax(q_table[encode(obs)])): no exploration and "
    hint += "no random tie-break (ties go to the lowest action); end an episode on "
    hint += "`terminated or truncated`"
    if _close(got[0], mean):
        hint = "std is np.std of the episode returns"
        if n > 1 and _close(got[1], float(np.std(returns, ddof=1))):
            hint = "use np.std(returns) (ddof=0), as rlcourse.evaluate does"
    case.fail(
        f"(mean, std) = ({mean:.6g}, {std:.6g}) (rlcourse.evaluate)",
        f"({got[0]:.6g}, {got[1]:.6g})",
        hint,
    )
