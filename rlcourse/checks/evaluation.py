"""The checks of notebook 04: greedy evaluation, ``evaluate_agent``, and a fair
comparison of configurations, ``fair_sweep``.

``evaluate_agent`` runs on real environments, its answers from
``engines.evaluate_tables``; ``fair_sweep`` gets a recording ``train`` and
``evaluate``, and each unfairness is named.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from rlcourse.checks._framework import (
    Case,
    Verdict,
    _close,
    _real,
    _run_table,
    _WatchedEnv,
)
from rlcourse.core.config import QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import make_env
from rlcourse.core.evaluation import EVAL_SEED, greedy_episode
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
    return _run_table("evaluate_agent", fn, _evaluate_case, CASES, answers=answers)


def _evaluate_case(fn: Callable[..., Any], name: str, *row: Any) -> None:
    env_id, q, disc, n, seed = row
    # On gym.make itself: no numba compile inside the case's time limit.
    evaluation = evaluate_tables(
        q, env_id, disc, episodes=n, seed=seed, progress=False, engine="gymnasium"
    )
    returns = evaluation.returns[0]
    mean, std = float(np.mean(returns)), float(np.std(returns))
    given = f"evaluate_agent(q_table, {env_id} env, encode, n_episodes={n}, seed="
    given += f"{seed}) with a q_table of shape {q.shape}"
    case = Case("evaluate_agent", name, given + (f": {q.tolist()}" * (q.size <= 8)))
    env = _WatchedEnv(make_env(env_id), case, max_steps=2000 * n)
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


@dataclasses.dataclass(eq=False)
class _Run:
    """What the recording ``train`` returns: no tables, only its inputs."""

    env_id: str
    config: QLearningConfig
    seeds: tuple
    returns: np.ndarray  # training returns, so that judging on them shows


@dataclasses.dataclass(eq=False)
class _Score:
    run: _Run
    episodes: int
    seed: int
    mean: float


def check_fair_sweep(fn: Callable) -> Verdict:
    """Check the student's ``fair_sweep(configs, seeds, train, evaluate)``.

    Example:
        >>> def fair_sweep(configs, seeds, train, evaluate):
        ...     return {name: evaluate(train("CartPole-v1", config, seeds=seeds))
        ...             for name, config in configs.items()}
        >>> check_fair_sweep(fair_sweep)
        ✓ fair_sweep passes all 2 checks
    """
    base = QLearningConfig(episodes=500, alpha=0.1, gamma=0.99, bins=(1, 1, 6, 12))
    cases = [
        (
            "two grids, seeds (0, 1, 2)",
            {"a": base, "b": dataclasses.replace(base, bins=(3, 3, 8, 12))},
            (0, 1, 2),
        ),
        (
            "three configurations, seeds (5, 9)",
            {"x": base, "y": dataclasses.replace(base, alpha=0.2), "z": base},
            (5, 9),
        ),
    ]
    return _run_table("fair_sweep", fn, _sweep_case, cases)


def _sweep_case(fn, name: str, configs: dict, seeds: tuple) -> None:
    runs: list[_Run] = []
    scores: list[_Score] = []

    def train(env_id, config, seeds=(0,), **kwargs):
        seeds = tuple(int(s) for s in seeds)
        run = _Run(env_id, config, seeds, np.full((len(seeds), config.episodes), -1.0))
        runs.append(run)
        return run

    def evaluate(result, episodes=100, seed=EVAL_SEED, **kwargs):
        if not isinstance(result, _Run):
            fail("evaluate(the result of train)", f"evaluate({result!r:.60})", "")
        scores.append(_Score(result, episodes, seed, 1000.0 + runs.index(result)))
        return scores[-1]

    case = Case("fair_sweep", name, f"configs {list(configs)}, seeds={seeds}")
    fail = case.fail
    got = case.call(fn, dict(configs), seeds, train, evaluate)
    if len(runs) != len(configs) or [r.config for r in runs] != list(configs.values()):
        fail(
            f"{len(configs)} trainings, one per configuration, each config as given",
            f"{len(runs)} trainings: {[r.config for r in runs]}",
            "train each configuration once, as it is, in the order given: changing "
            "its episodes (or anything else) gives it another budget than the others",
        )
    if any(r.seeds != tuple(seeds) for r in runs):
        fail(
            f"every training with seeds={seeds}",
            f"seeds {[r.seeds for r in runs]}",
            "every configuration must train on the same seeds, train(env_id, "
            "config, seeds=seeds): otherwise luck differs, not the configurations",
        )
    if len({r.env_id for r in runs}) > 1:
        fail("one environment", f"{sorted({r.env_id for r in runs})}", "")
    judged = [s.run for s in scores]
    if sorted(map(id, judged)) != sorted(map(id, runs)):
        fail(
            "each trained result judged once, by evaluate(result)",
            f"{len(scores)} evaluations of {len(runs)} results",
            "judge with evaluate(result), on fresh greedy episodes: the training "
            "returns include exploration, and are the training seeds' own",
        )
    if any(s.seed in seeds for s in scores) or len({s.episodes for s in scores}) > 1:
        fail(
            "the same evaluation episodes for all, from a seed nobody trained on",
            f"evaluate seeds {[s.seed for s in scores]}, episodes "
            f"{[s.episodes for s in scores]}",
            "judge every result alike, on seeds it was not trained on (the "
            "default evaluate(result) does both)",
        )
    expected = {
        name: scores[judged.index(run)] for name, run in zip(configs, runs, strict=True)
    }
    if not isinstance(got, dict) or list(got) != list(configs):
        fail(f"a dict with the keys {list(configs)}", repr(got)[:200], "")
    for name, score in expected.items():
        if got[name] is not score and _real(got[name]) != score.mean:
            fail(
                f"{name!r}: the evaluation of {name!r}'s result (or its .mean)",
                repr(got[name])[:200],
                "keep each configuration's own result under its name",
            )
