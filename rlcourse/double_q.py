"""Double Q-learning (Sutton & Barto, section 6.7), and the maximization bias.

Q-learning's target ``r + gamma * max_a' Q(s', a')`` uses the *same* noisy
estimates twice: to pick the best next action and to say how good it is.
Whichever estimate happens to be too high wins the max, so the target is too
high on average: the *maximization bias*. Double Q-learning keeps two
tables, learned from different halves of the experience, and lets one pick
while the other evaluates. Each step a fair coin chooses the table to update:

.. math::

    a^* = \\arg\\max_{a'} Q_1(s', a'), \\qquad
    Q_1(s, a) \\leftarrow Q_1(s, a) + \\alpha \\bigl[r + \\gamma\\, Q_2(s', a^*)
    \\cdot (1 - \\text{terminated}) - Q_1(s, a)\\bigr]

and the same with 1 and 2 swapped. The agent acts epsilon-greedily on the
sum ``Q_1 + Q_2``, so it uses everything both tables have learned.

This module holds

* :func:`double_q_update`, the update rule, a short pure function;
* :func:`train_double_q`, the readable training loop on a real Gymnasium
  environment (plain Q-learning's is :func:`rlcourse.train`);
* :func:`maximization_bias_runs`, both algorithms on
  :mod:`rlcourse.maximization_bias`'s world for thousands of seeds at once,
  with numpy arrays: one row per seed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from rlcourse.config import QLearningConfig, config_or_preset
from rlcourse.environments import make_env, n_actions
from rlcourse.exploration import agent_rng, epsilon_greedy, epsilon_schedule
from rlcourse.maximization_bias import A, B, MaximizationBiasEnv
from rlcourse.training import check_env_kwargs, check_seeds
from rlcourse.validation import check_int

#: The settings of Sutton & Barto's Figure 6.5: 300 episodes, alpha 0.1, no
#: discounting, and a constant epsilon of 0.1.
BOOK_CONFIG = QLearningConfig(
    episodes=300,
    alpha=0.1,
    gamma=1.0,
    epsilon_start=0.1,
    epsilon_end=0.1,
    epsilon_decay=1.0,
)

METHODS = ("q_learning", "double_q")


def double_q_update(
    q1: np.ndarray,
    q2: np.ndarray,
    state: int,
    action: int,
    reward: float,
    next_state: int,
    terminated: bool,
    alpha: float,
    gamma: float,
    rng: np.random.Generator,
) -> float:
    """Apply one Double Q-learning update to ``q1`` or ``q2``, in place.

    A fair coin (``rng.random() < 0.5``: update ``q1``) chooses the table to
    update. That table's argmax picks the next action (ties: the lowest
    index, as ``np.argmax``); the *other* table says what it is worth.

    Args:
        q1: The first Q-table, shape ``(n_states, n_actions)``.
        q2: The second, same shape.
        state: The state ``s`` the action was taken in.
        action: The action ``a``.
        reward: The reward ``r`` received.
        next_state: The state ``s'`` reached.
        terminated: True if ``s'`` is terminal (no bootstrapping; pass
            ``terminated``, never ``terminated or truncated``).
        alpha: The learning rate, in (0, 1].
        gamma: The discount factor, in [0, 1].
        rng: The generator that flips the coin (one ``random()`` draw).

    Returns:
        The TD error of the table that was updated, before the update.

    Example:
        >>> q1, q2 = np.zeros((2, 2)), np.zeros((2, 2))
        >>> q1[1], q2[1] = [1.0, 3.0], [5.0, 0.0]
        >>> rng = np.random.default_rng(0)  # first draw 0.64: update q2
        >>> double_q_update(q1, q2, 0, 0, 1.0, 1, False, 0.5, 1.0, rng)
        2.0
        >>> q2[0].tolist()  # q2 picks action 0 in state 1, q1 rates it 1: 1 + 1
        [1.0, 0.0]
    """
    if rng.random() < 0.5:
        update, evaluate = q1, q2
    else:
        update, evaluate = q2, q1
    if terminated:
        target = reward
    else:
        best = int(np.argmax(update[next_state]))
        target = reward + gamma * evaluate[next_state, best]
    td_error = target - update[state, action]
    update[state, action] += alpha * td_error
    return float(td_error)


@dataclasses.dataclass(frozen=True, eq=False)
class DoubleQResult:
    """What :func:`train_double_q` learned from one seed.

    Attributes:
        q1: The first table, shape ``(n_states, n_actions)``.
        q2: The second table.
        returns: The return of each training episode.
        lengths: The number of steps of each training episode.
        seed: The training seed.
    """

    q1: np.ndarray
    q2: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    seed: int

    @property
    def q(self) -> np.ndarray:
        """The table the agent acts on: ``q1 + q2``."""
        return self.q1 + self.q2


def train_double_q(
    env_id: str,
    config: QLearningConfig | None = None,
    seed: int = 0,
    *,
    env_kwargs: dict | None = None,
) -> DoubleQResult:
    """Train Double Q-learning for one seed, on the real Gymnasium environment.

    The loop of :func:`rlcourse.training.train_one_episode` with two tables:
    act epsilon-greedily on ``q1 + q2``, then :func:`double_q_update`. Seed
    ``s`` seeds the environment (``reset(seed=s)`` in the first episode) and
    the agent's generator :func:`~rlcourse.exploration.agent_rng` (``s``),
    which makes the action choices and the coin flips.

    Args:
        env_id: A Gymnasium id with Discrete observation and action spaces.
        config: alpha, gamma, episodes and the epsilon schedule; None uses
            :func:`~rlcourse.config.config_for`.
        seed: The training seed, an int >= 0.
        env_kwargs: Extra keyword arguments for ``gymnasium.make``.

    Returns:
        A :class:`DoubleQResult`.

    Example:
        >>> import rlcourse
        >>> result = train_double_q("rlcourse/MaximizationBias-v0", BOOK_CONFIG)
        >>> result.q1.shape, result.returns.shape
        ((2, 10), (300,))
    """
    env_id, config = config_or_preset(env_id, config)
    _refuse_omega(config)
    (seed,) = check_seeds(seed)
    env = make_env(env_id, check_env_kwargs(env_kwargs))
    space = env.observation_space
    if not isinstance(space, spaces.Discrete) or int(space.start) != 0:
        env.close()
        raise TypeError(
            f"train_double_q needs a Discrete observation space starting at 0, "
            f"but {env_id} has {space!r}"
        )
    q1 = np.zeros((int(space.n), n_actions(env)))
    q2 = np.zeros_like(q1)
    rng = agent_rng(seed)
    returns = np.zeros(config.episodes)
    lengths = np.zeros(config.episodes, dtype=np.int64)
    epsilons = epsilon_schedule(config)
    try:
        for k in range(config.episodes):
            state, _ = env.reset(seed=seed if k == 0 else None)
            while True:
                action = epsilon_greedy(q1[state] + q2[state], epsilons[k], rng)
                next_state, reward, terminated, truncated, _ = env.step(action)
                double_q_update(
                    q1,
                    q2,
                    state,
                    action,
                    reward,
                    next_state,
                    terminated,
                    config.alpha,
                    config.gamma,
                    rng,
                )
                returns[k] += reward
                lengths[k] += 1
                state = next_state
                if terminated or truncated:
                    break
    finally:
        env.close()
    return DoubleQResult(q1=q1, q2=q2, returns=returns, lengths=lengths, seed=seed)


@dataclasses.dataclass(frozen=True, eq=False)
class BiasRuns:
    """Many seeds of one method on the maximization-bias world.

    Attributes:
        method: ``"q_learning"`` or ``"double_q"``.
        left: Whether episode ``k`` of seed ``i`` went left from A, a bool
            array ``(n_seeds, episodes)``.
        q: The final tables, ``(n_seeds, n_tables, 2, n_actions)``: one
            table for Q-learning, two for Double Q-learning.
        seeds: The seeds, one per row.
        config: The :class:`~rlcourse.config.QLearningConfig` used.
    """

    method: str
    left: np.ndarray
    q: np.ndarray
    seeds: tuple[int, ...]
    config: QLearningConfig

    @property
    def left_share(self) -> np.ndarray:
        """The share of seeds that went left from A, per episode."""
        return self.left.mean(axis=0)


def maximization_bias_runs(
    method: str,
    config: QLearningConfig = BOOK_CONFIG,
    seeds: int | Sequence[int] = range(1000),
    *,
    chunk: int = 50,
) -> BiasRuns:
    """Run ``method`` on the maximization-bias world, one numpy row per seed.

    This is the experiment of Sutton & Barto's Figure 6.5 for thousands of
    seeds in a second: every seed is a row of the arrays, and each step of
    the episode is a few array operations over all rows at once.

    **How a seed maps to random numbers.** Row ``i`` with seed ``s`` draws
    only from its own two generators, so its result does not depend on the
    other seeds run with it:

    * the world: ``np.random.default_rng(s)``, the generator that
      ``env.reset(seed=s)`` gives the real environment. Its ``k``-th draw
      ``normal(-0.1, 1)`` is the reward of the ``k``-th visit to B, exactly
      as in ``gym.make("rlcourse/MaximizationBias-v0")``;
    * the agent: :func:`~rlcourse.exploration.agent_rng` (``s``), which
      gives 6 uniforms per episode, 3 for each of its (at most two) steps:
      ``u[0] < epsilon`` explores; ``u[1]`` picks the random action
      (``floor(u[1] * n_actions)``) or, when greedy, one of the tied best
      actions (``floor(u[1] * n_ties)``); ``u[2] < 0.5`` updates ``Q1`` (the
      coin of :func:`double_q_update`; drawn, unused, by Q-learning). A step
      not taken (B, after going right) leaves its 3 uniforms unused.

    The agent behaves as :func:`train_double_q` and :func:`rlcourse.train`
    do: epsilon-greedy on ``Q1 + Q2`` (on ``Q`` for Q-learning) with random
    tie-breaking, then one update per step. Only the order in which it reads
    its random numbers differs, so the results agree in distribution (the
    tests compare them), not draw for draw.

    Args:
        method: ``"q_learning"`` or ``"double_q"``.
        config: alpha, gamma, episodes and the epsilon schedule
            (:data:`BOOK_CONFIG` by default).
        seeds: One seed, or distinct seeds (ints >= 0), one row each.
        chunk: Episodes of uniforms drawn at once per seed (memory only: the
            result does not depend on it), an int >= 1.

    Returns:
        A :class:`BiasRuns`.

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
    _refuse_omega(config)
    seeds = check_seeds(seeds)
    chunk = check_int("chunk", chunk, minimum=1)
    world = MaximizationBiasEnv()
    n_seeds, n_act, episodes = len(seeds), int(world.action_space.n), config.episodes
    n_tables = 2 if method == "double_q" else 1
    q = np.zeros((n_seeds, n_tables, 2, n_act))
    left = np.zeros((n_seeds, episodes), dtype=bool)
    # The world's rewards: at most one visit to B per episode.
    b_rewards = np.stack(
        [
            np.random.default_rng(s).normal(world.mean, world.std, size=episodes)
            for s in seeds
        ]
    )
    b_visits = np.zeros(n_seeds, dtype=np.int64)
    agents = [agent_rng(s) for s in seeds]
    epsilons = epsilon_schedule(config)
    rows = np.arange(n_seeds)
    for first in range(0, episodes, chunk):
        size = min(chunk, episodes - first)
        uniforms = np.stack([rng.random((size, 2, 3)) for rng in agents])
        for j in range(size):
            k = first + j
            u = uniforms[:, j]  # (n_seeds, step, 3)
            # Step 1, in A, for every row.
            action = _choose(q[:, :, A].sum(axis=1), epsilons[k], u[:, 0])
            went_left = action % 2 == 0
            left[:, k] = went_left
            _update(q, rows, A, action, 0.0, B, ~went_left, u[:, 0, 2], config)
            # Step 2, in B, only for the rows that went left.
            at_b = rows[went_left]
            action = _choose(q[at_b, :, B].sum(axis=1), epsilons[k], u[at_b, 1])
            reward = b_rewards[at_b, b_visits[at_b]]
            b_visits[at_b] += 1
            terminal = np.ones(at_b.size, dtype=bool)
            _update(q, at_b, B, action, reward, B, terminal, u[at_b, 1, 2], config)
    return BiasRuns(method=method, left=left, q=q, seeds=seeds, config=config)


def _refuse_omega(config: QLearningConfig) -> None:
    """Double Q-learning here uses a constant step: refuse a step-size schedule."""
    omega = getattr(config, "omega", None)
    if omega is not None:
        raise ValueError(
            f"`config.omega`={omega!r}: the Double Q-learning of this module uses "
            f"the constant step `alpha`; pass a config with omega=None"
        )


def _choose(values: np.ndarray, epsilon: float, u: np.ndarray) -> np.ndarray:
    """Epsilon-greedy with random tie-breaking, one row per seed.

    ``values`` is ``(rows, n_actions)``; ``u[:, 0]`` decides to explore and
    ``u[:, 1]`` picks the random action or one of the tied best ones.
    """
    n_act = values.shape[1]
    ties = values == values.max(axis=1, keepdims=True)
    pick = np.floor(u[:, 1] * ties.sum(axis=1)).astype(np.int64)
    # The pick-th tied action: the first column where the running count passes it.
    greedy = np.argmax(np.cumsum(ties, axis=1) > pick[:, None], axis=1)
    random_action = np.floor(u[:, 1] * n_act).astype(np.int64)
    return np.where(u[:, 0] < epsilon, random_action, greedy)


def _update(q, rows, state, action, reward, next_state, terminal, coin, config):
    """One update per row: Q-learning on table 0, or Double Q on the coin's table.

    The same arithmetic as :func:`rlcourse.q_update` and
    :func:`double_q_update`, for the arrays of all ``rows`` at once.
    """
    n_tables = q.shape[1]
    if n_tables == 1:
        table = np.zeros(rows.size, dtype=np.int64)
        bootstrap = q[rows, 0, next_state].max(axis=1)
    else:
        table = np.where(coin < 0.5, 0, 1)  # heads: update Q1 (index 0)
        other = 1 - table
        best = np.argmax(q[rows, table, next_state], axis=1)
        bootstrap = q[rows, other, next_state, best]
    target = np.where(terminal, reward, reward + config.gamma * bootstrap)
    td_error = target - q[rows, table, state, action]
    q[rows, table, state, action] += config.alpha * td_error
