"""Sutton & Barto's Example 6.7, compiled: thousands of runs in a second.

:func:`train_episodes` is one seed of :func:`rlcourse.train`'s Q-learning or
:func:`rlcourse.core.double_q.train_double_q` (S&B 6.7) on
``rlcourse/MaximizationBias-v0``, with the world inlined.
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Sequence

import numpy as np

from rlcourse.core.config import QLearningConfig
from rlcourse.core.double_q import BOOK_CONFIG, METHODS, check_constant_step
from rlcourse.core.exploration import agent_rng, epsilon_schedule
from rlcourse.core.maximization_bias import MAX_EPISODE_STEPS, MaximizationBiasEnv
from rlcourse.core.validation import check_action_space, check_env_kwargs, check_seeds
from rlcourse.fast._jit import jit
from rlcourse.fast.agent import double_q_update, epsilon_greedy, q_update

#: The states and A's two actions (as in :mod:`rlcourse.core.maximization_bias`).
A, B, LEFT, RIGHT = 0, 1, 0, 1


@jit
def train_episodes(
    double: bool,
    q: np.ndarray,
    allowed: np.ndarray,
    means: np.ndarray,
    std: float,
    time_limit: int,
    env_rng: np.random.Generator,
    agent_rng: np.random.Generator,
    epsilons: np.ndarray,
    alpha: float,
    gamma: float,
    left: np.ndarray,
    lengths: np.ndarray,
) -> None:
    """Train one seed for ``epsilons.size`` episodes, updating ``q`` in place.

    ``double``: Double Q-learning on ``q[0]`` and ``q[1]``, else Q-learning on ``q[0]``.
    """
    n_actions = q.shape[2]
    acting = np.empty((2, n_actions))  # q1 + q2, for Double Q's choice
    for k in range(epsilons.size):
        s = A
        length = 0
        went_left = False
        while True:
            if double:
                for a in range(n_actions):
                    acting[s, a] = q[0, s, a] + q[1, s, a]
                action = epsilon_greedy(acting, s, epsilons[k], agent_rng, allowed)
            else:
                action = epsilon_greedy(q[0], s, epsilons[k], agent_rng, allowed)
            next_s, reward, terminated = s, 0.0, False
            if s == A and action == LEFT:
                next_s = B
                went_left = True
            elif s == A and action == RIGHT:
                terminated = True
            elif s == B:
                reward = env_rng.normal(means[action], std)
                terminated = True
            length += 1
            if double:
                double_q_update(
                    q[0], q[1], s, action, reward, next_s, terminated, alpha,
                    gamma, agent_rng, allowed[next_s],
                )  # fmt: skip
            else:
                q_update(
                    q[0], s, action, reward, next_s, terminated, alpha, gamma, allowed
                )
            if terminated or length >= time_limit:
                break
            s = next_s
        left[k] = went_left
        lengths[k] = length


@dataclasses.dataclass(frozen=True, eq=False)
class BiasRuns:
    """Many seeds of one method on the maximization-bias world.

    Attributes:
        method: ``"q_learning"`` or ``"double_q"``.
        left: bool ``(n_seeds, episodes)``: episode ``k`` of seed ``i`` went left.
        q: The final tables, ``(n_seeds, n_tables, 2, n_actions)`` (1 or 2 tables).
        seeds, config, env_kwargs: The seeds (one per row), config and world kwargs.
    """

    method: str
    left: np.ndarray
    q: np.ndarray
    seeds: tuple[int, ...]
    config: QLearningConfig
    env_kwargs: dict = dataclasses.field(default_factory=dict)

    @property
    def left_share(self) -> np.ndarray:
        """The share of seeds that went left from A, per episode."""
        return self.left.mean(axis=0)


def maximization_bias_runs(
    method: str,
    config: QLearningConfig = BOOK_CONFIG,
    seeds: int | Sequence[int] = range(1000),
    *,
    q_init: float | np.ndarray | None = None,
    env_kwargs: dict | None = None,
) -> BiasRuns:
    """Run ``method`` on the maximization-bias world, one row per seed, compiled.

    Sutton & Barto's Figure 6.5 (section 6.7); row ``i`` is bit for bit what
    :func:`rlcourse.train` or :func:`~rlcourse.core.double_q.train_double_q`
    give. ``q_init`` is None (``config.q_init``), a float or a ``(2, n_actions)``
    table (e.g. :func:`~rlcourse.core.maximization_bias.true_q`); ``env_kwargs``
    go to :class:`~rlcourse.core.maximization_bias.MaximizationBiasEnv`.

    Example:
        >>> runs = maximization_bias_runs("double_q", seeds=range(100))
        >>> runs.left.shape, runs.q.shape
        ((100, 300), (100, 2, 2, 10))
        >>> bool(runs.left_share[:5].mean() > 0.3)  # early on: often left
        True
    """
    if method not in METHODS:
        raise ValueError(f"`method` must be one of {METHODS}, got {method!r}")
    if not isinstance(config, QLearningConfig):
        raise TypeError(
            f"`config` must be a QLearningConfig, got {type(config).__name__}"
        )
    check_constant_step(config)
    seeds = check_seeds(seeds)
    env_kwargs = check_env_kwargs(env_kwargs)
    world = MaximizationBiasEnv(**env_kwargs)
    n_act = check_action_space(world.action_space)
    start = _starting_table(q_init, config, n_act)
    n_tables = 2 if method == "double_q" else 1
    q = np.empty((len(seeds), n_tables, 2, n_act))
    q[:] = start
    left = np.zeros((len(seeds), config.episodes), dtype=np.bool_)
    lengths = np.zeros((len(seeds), config.episodes), dtype=np.int64)
    epsilons = epsilon_schedule(config)
    for i, seed in enumerate(seeds):
        train_episodes(
            method == "double_q", q[i], world.masks, world.means, world.std,
            MAX_EPISODE_STEPS, np.random.default_rng(seed), agent_rng(seed),
            epsilons, config.alpha, config.gamma, left[i], lengths[i],
        )  # fmt: skip
    return BiasRuns(method, left, q, seeds, config, env_kwargs)


def _starting_table(q_init, config: QLearningConfig, n_actions: int) -> np.ndarray:
    """The ``(2, n_actions)`` table every run starts from."""
    q_init = config.q_init if q_init is None else q_init
    number = isinstance(q_init, numbers.Real) and not isinstance(q_init, bool)
    table = np.full((2, n_actions), float(q_init)) if number else np.asarray(q_init)
    if table.shape != (2, n_actions) or not np.issubdtype(table.dtype, np.number):
        raise ValueError(
            f"`q_init` must be None, a number or a (2, {n_actions}) table of "
            f"numbers, got {q_init!r}"
        )
    if not np.isfinite(table).all():
        raise ValueError(f"`q_init` must be finite, got {q_init!r}")
    return table.astype(np.float64)
