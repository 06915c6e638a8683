"""Choosing actions: epsilon-greedy exploration and its decay schedule.

With probability ``epsilon`` the agent tries a uniformly random action
(exploration); otherwise it takes the action its Q-table rates best
(exploitation). Ties between equally good actions are broken at random: with
a zero-initialised table every action ties, and ``np.argmax`` would always
pick action 0, so an "exploiting" agent would push CartPole left forever.
"""

from __future__ import annotations

import numpy as np

from rlcourse.config import QLearningConfig
from rlcourse.validation import check_range


def agent_rng(seed: int) -> np.random.Generator:
    """Return the agent's random generator for a training seed.

    The environment is seeded with ``seed`` itself; the agent draws from the
    generator seeded with the pair ``(seed, 1)``, so the two never share a
    stream of numbers.

    Example:
        >>> float(agent_rng(0).random()) == float(agent_rng(0).random())
        True
    """
    return np.random.default_rng([seed, 1])


def epsilon_greedy(
    q_values: np.ndarray, epsilon: float, rng: np.random.Generator
) -> int:
    """Pick an action: random with probability ``epsilon``, else greedy.

    The generator is always advanced by one draw first, even when
    ``epsilon`` is 0, so that runs with different epsilons stay comparable.

    Args:
        q_values: The Q-values of the current state, shape ``(n_actions,)``.
        epsilon: The exploration probability, in [0, 1].
        rng: The generator to draw from.

    Returns:
        The chosen action, as a Python int.

    Example:
        >>> rng = np.random.default_rng(0)
        >>> epsilon_greedy(np.array([0.0, 2.0, 1.0]), epsilon=0.0, rng=rng)
        1
        >>> sorted({epsilon_greedy(np.zeros(2), 0.0, rng) for _ in range(50)})
        [0, 1]
    """
    if rng.random() < epsilon:
        return int(rng.integers(0, len(q_values)))
    best = np.flatnonzero(q_values == q_values.max())
    if best.size == 1:
        return int(best[0])
    return int(best[rng.integers(0, best.size)])


def epsilon_at(
    episode: int, epsilon_start: float, epsilon_end: float, epsilon_decay: float
) -> float:
    """Epsilon in episode ``k``: ``max(epsilon_end, epsilon_start * epsilon_decay**k)``.

    Example:
        >>> epsilon_at(0, 1.0, 0.01, 0.995)
        1.0
        >>> round(epsilon_at(1000, 1.0, 0.01, 0.995), 4)  # 0.995**1000 = 0.0067
        0.01
    """
    return float(
        epsilon_schedule_values(episode + 1, epsilon_start, epsilon_end, epsilon_decay)[
            -1
        ]
    )


def epsilon_schedule_values(
    episodes: int, epsilon_start: float, epsilon_end: float, epsilon_decay: float
) -> np.ndarray:
    """The epsilon of every episode ``0 .. episodes - 1`` as a float64 array.

    Example:
        >>> epsilon_schedule_values(3, 1.0, 0.3, 0.5).tolist()
        [1.0, 0.5, 0.3]
    """
    check_range("epsilon_start", epsilon_start, 0, 1)
    check_range("epsilon_end", epsilon_end, 0, 1)
    check_range("epsilon_decay", epsilon_decay, 0, 1, low_open=True)
    k = np.arange(episodes, dtype=np.float64)
    return np.maximum(epsilon_end, epsilon_start * epsilon_decay**k)


def epsilon_schedule(config: QLearningConfig) -> np.ndarray:
    """The epsilon of every training episode of ``config``.

    Both training engines read epsilon from this one array, so they agree to
    the last bit.

    Example:
        >>> from rlcourse.config import QLearningConfig
        >>> cfg = QLearningConfig(episodes=3, epsilon_start=1.0, epsilon_end=0.0,
        ...                       epsilon_decay=0.5)
        >>> epsilon_schedule(cfg).tolist()
        [1.0, 0.5, 0.25]
    """
    return epsilon_schedule_values(
        config.episodes, config.epsilon_start, config.epsilon_end, config.epsilon_decay
    )
