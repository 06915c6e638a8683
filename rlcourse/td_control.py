"""Sarsa, Expected Sarsa and Q-learning side by side: Sutton & Barto's Figure 6.3.

The three differ only in their TD target (S&B sections 6.4-6.6). Figure 6.3
runs each on the cliff walk (epsilon 0.1, gamma 1) for alpha from 0.1 to 1 and
reports the online mean return of the first 100 episodes (*interim*, 50,000
runs in the book) and of 100,000 episodes (*asymptotic*, 10 runs).

Example:
    >>> runs = alpha_sweep([0.5], episodes=10, runs=3, algorithms=("sarsa",))
    >>> runs["sarsa"].shape  # (alphas, runs): each run's mean return
    (1, 3)
    >>> mean, se = mean_and_se(runs["sarsa"])
    >>> mean.shape, bool(se[0] > 0)
    ((1,), True)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rlcourse.config import ALGORITHMS, QLearningConfig
from rlcourse.training import train

#: The names Figure 6.3 gives the algorithms, by ``QLearningConfig.algorithm``.
LABELS = {
    "sarsa": "Sarsa",
    "expected_sarsa": "Expected Sarsa",
    "q_learning": "Q-learning",
}

#: The book's cliff walk has no time limit; :func:`alpha_sweep` checks that no
#: episode reaches this one.
NO_LIMIT = {"max_episode_steps": 100_000}


def alpha_sweep(
    alphas: Sequence[float],
    episodes: int,
    runs: int,
    *,
    algorithms: Sequence[str] = ALGORITHMS,
    epsilon: float = 0.1,
    first_seed: int = 0,
    env_id: str = "CliffWalking-v1",
) -> dict[str, np.ndarray]:
    """Each run's mean return over its ``episodes``, for every algorithm and alpha.

    Run ``i`` is seed ``first_seed + i`` for every algorithm and alpha;
    epsilon is constant, gamma 1, the table starts at 0.

    Returns:
        ``{algorithm: (len(alphas), runs) array}``.

    Raises:
        RuntimeError: If an episode reached :data:`NO_LIMIT`'s time limit.
    """
    seeds = range(first_seed, first_seed + runs)
    limit = NO_LIMIT["max_episode_steps"]
    sweep = {}
    for algorithm in algorithms:
        rows = []
        for alpha in alphas:
            config = QLearningConfig(
                episodes=episodes, alpha=alpha, gamma=1.0, epsilon_start=epsilon,
                epsilon_end=epsilon, epsilon_decay=1.0, algorithm=algorithm,
            )  # fmt: skip
            result = train(env_id, config, seeds, env_kwargs=NO_LIMIT)
            if result.lengths.max() >= limit:
                raise RuntimeError(
                    f"an episode of {algorithm} at alpha {alpha} reached the "
                    f"{limit:,}-step time limit, which the book's cliff walk lacks"
                )
            rows.append(result.returns)
        sweep[algorithm] = np.array([r.mean(axis=1) for r in rows])
    return sweep


def mean_and_se(per_run: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean over runs (the last axis) and its standard error, ``s / sqrt(n)``."""
    per_run = np.asarray(per_run, dtype=np.float64)
    n = per_run.shape[-1]
    return per_run.mean(axis=-1), per_run.std(axis=-1, ddof=1) / np.sqrt(n)
