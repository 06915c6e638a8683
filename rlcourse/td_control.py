"""Sarsa, Expected Sarsa and Q-learning side by side: Sutton & Barto's Figure 6.3.

The three differ only in their TD target (S&B sections 6.4-6.6). Figure 6.3
runs each on the cliff walk (epsilon 0.1, gamma 1) for alpha from 0.1 to 1:
the mean return of the first 100 episodes (*interim*) and of 100,000.

Example:
    >>> runs = alpha_sweep([0.5], episodes=10, runs=3, algorithms=("sarsa",))
    >>> runs["sarsa"].shape  # (alphas, runs): each run's mean return
    (1, 3)
    >>> mean, se = mean_and_se(runs["sarsa"])
    >>> mean.shape, bool(se[0] > 0)
    ((1,), True)
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Sequence

import numpy as np

from rlcourse.core.config import ALGORITHMS, QLearningConfig
from rlcourse.core.validation import INT64_MAX, check_int
from rlcourse.engines import train

#: The names Figure 6.3 gives the algorithms, by ``QLearningConfig.algorithm``.
LABELS = {
    "sarsa": "Sarsa",
    "expected_sarsa": "Expected Sarsa",
    "q_learning": "Q-learning",
}

#: The book's cliff walk has no time limit: no episode may reach this one.
NO_LIMIT = {"max_episode_steps": 100_000}


class AlphaSweep(dict[str, np.ndarray]):
    """:func:`alpha_sweep`'s rows, ``{algorithm: (alphas finished, runs) array}``.

    ``interrupted`` is True if Ctrl-C stopped the sweep; then each algorithm
    holds only the rows it finished, in the order of ``alphas``.

    Example:
        >>> AlphaSweep({"sarsa": np.zeros((1, 2))}, interrupted=True).interrupted
        True
    """

    def __init__(self, rows: dict[str, np.ndarray], *, interrupted: bool = False):
        super().__init__(rows)
        self.interrupted = interrupted


def alpha_sweep(
    alphas: Sequence[float],
    episodes: int,
    runs: int,
    *,
    algorithms: Sequence[str] = ALGORITHMS,
    epsilon: float = 0.1,
    first_seed: int = 0,
) -> AlphaSweep:
    """Each run's mean return over its ``episodes``, for every algorithm and alpha.

    Run ``i`` is seed ``first_seed + i`` for every algorithm (names from
    :data:`~rlcourse.core.config.ALGORITHMS`) and alpha; epsilon is constant,
    gamma 1, the table starts at 0. Every argument is checked before the first
    training. Ctrl-C returns the rows finished, with a warning; an episode that
    reaches :data:`NO_LIMIT`'s time limit is a RuntimeError.
    """
    runs = check_int("runs", runs, minimum=1, maximum=INT64_MAX)
    first_seed = check_int("first_seed", first_seed, 0, INT64_MAX - runs + 1)
    names = _names(algorithms)
    alphas = _sequence("alphas", alphas, "a non-empty sequence of step sizes in (0, 1]")
    # Every config is checked now, not hours into the sweep.
    sweep = [
        (algorithm, alpha, _config(algorithm, alpha, episodes, epsilon))
        for algorithm, alpha in itertools.product(names, alphas)
    ]
    seeds = range(first_seed, first_seed + runs)
    limit = NO_LIMIT["max_episode_steps"]
    rows: dict[str, list[np.ndarray]] = {name: [] for name in names}
    interrupted = False
    try:
        for algorithm, alpha, config in sweep:
            with warnings.catch_warnings():  # the sweep's own warning says it
                warnings.filterwarnings("ignore", "Training interrupted")
                result = train("CliffWalking-v1", config, seeds, env_kwargs=NO_LIMIT)
            if result.interrupted:  # train caught the Ctrl-C
                interrupted = True
                break
            if result.lengths.max() >= limit:
                raise RuntimeError(
                    f"an episode of {algorithm} at alpha {alpha} reached the "
                    f"{limit:,}-step time limit, which the book's cliff walk lacks"
                )
            rows[algorithm].append(result.returns.mean(axis=1))
    except KeyboardInterrupt:  # between two trainings
        interrupted = True
    if interrupted:
        done = sum(len(r) for r in rows.values())
        warnings.warn(
            f"Sweep interrupted: returning the {done} of {len(sweep)} rows "
            "(algorithm, alpha) that finished; the one being trained is dropped",
            stacklevel=2,
        )
    return AlphaSweep(
        {name: np.array(r).reshape(len(r), runs) for name, r in rows.items()},
        interrupted=interrupted,
    )


def _config(
    algorithm: str, alpha: float, episodes: int, epsilon: float
) -> QLearningConfig:
    """Figure 6.3's setting: constant epsilon, gamma 1, a zero table."""
    return QLearningConfig(
        episodes=episodes, alpha=alpha, gamma=1.0, epsilon_start=epsilon,
        epsilon_end=epsilon, epsilon_decay=1.0, algorithm=algorithm,
    )  # fmt: skip


def _names(algorithms: Sequence[str]) -> tuple[str, ...]:
    """``algorithms`` as a tuple of distinct names from :data:`ALGORITHMS`."""
    allowed = f"a sequence of distinct names from {ALGORITHMS}"
    if isinstance(algorithms, str):
        raise TypeError(
            f"`algorithms` must be {allowed}, got the string {algorithms!r}: "
            f"write ({algorithms!r},)"
        )
    names = _sequence("algorithms", algorithms, allowed)
    if not all(isinstance(name, str) for name in names):
        raise TypeError(f"`algorithms` must be {allowed}, got {algorithms!r}")
    if len(set(names)) != len(names) or not set(names) <= set(ALGORITHMS):
        raise ValueError(f"`algorithms` must be {allowed}, got {algorithms!r}")
    return names


def _sequence(name: str, items: Sequence, allowed: str) -> tuple:
    """``items`` as a non-empty tuple, else an error naming ``name`` and ``allowed``."""
    try:
        values = tuple(items)
    except TypeError:
        raise TypeError(f"`{name}` must be {allowed}, got {items!r}") from None
    if not values:
        raise ValueError(f"`{name}` must be {allowed}, got {items!r}")
    return values


def mean_and_se(per_run: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean over runs (the last axis) and its standard error, ``s / sqrt(n)``."""
    per_run = np.asarray(per_run, dtype=np.float64)
    n = per_run.shape[-1]
    return per_run.mean(axis=-1), per_run.std(axis=-1, ddof=1) / np.sqrt(n)
