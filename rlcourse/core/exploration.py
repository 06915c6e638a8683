"""Choosing actions: epsilon-greedy exploration and its decay schedule.

With probability ``epsilon`` the agent tries a uniformly random action,
otherwise the one its Q-table rates best. Ties are broken at random: in a zero
table every action ties, and ``np.argmax`` would push CartPole left forever.
Where an ``info["action_mask"]`` says which actions are allowed, choices and
the updates' max use those only (:func:`masks_actions`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rlcourse.core.config import QLearningConfig
from rlcourse.core.validation import check_range


def agent_rng(seed: int) -> np.random.Generator:
    """The agent's random generator for a training seed: seeded with
    ``(seed, 1)``, it never shares a stream with the environment.

    Example:
        >>> float(agent_rng(0).random()) == float(agent_rng(0).random())
        True
    """
    return np.random.default_rng([seed, 1])


#: Whether training honours each environment's ``info["action_mask"]``
#: (:func:`masks_actions`; an id not listed here: no).
MASKS_ACTIONS: dict[str, bool] = {
    # S&B Example 6.7: A *has* only two actions; the mask is part of the MDP.
    "rlcourse/MaximizationBias-v0": True,
    # Taxi's mask marks actions that change nothing (a move into a wall, a
    # failed pickup), which are legal and cost their reward: honouring it
    # would make an easier MDP, so training ignores it.
    "Taxi-v4": False,
}


def masks_actions(env_id: str) -> bool:
    """Whether training honours ``env_id``'s mask (:data:`MASKS_ACTIONS`)."""
    return MASKS_ACTIONS.get(env_id, False)


def state_masks(env: Any) -> np.ndarray | None:
    """Every state's action mask, or None unless :func:`masks_actions` says so."""
    if env.spec is None or not masks_actions(env.spec.id):
        return None
    n_states = int(env.observation_space.n)
    return np.stack([env.unwrapped.action_mask(s) for s in range(n_states)])


def greedy_actions(q: np.ndarray, masks: np.ndarray | None = None) -> np.ndarray:
    """Each state's first best action, ``np.argmax`` over its allowed actions
    (``masks``: None, or ``q``'s shape with nonzero = allowed).

    Example:
        >>> q = np.array([[0.0, -1.0, 5.0], [1.0, 2.0, 2.0]])
        >>> greedy_actions(q, [[1, 1, 0], [1, 1, 1]]).tolist()  # 2 not allowed in 0
        [0, 1]
    """
    if masks is None:
        return q.argmax(axis=1)
    return np.where(np.asarray(masks) != 0, q, -np.inf).argmax(axis=1)


def action_mask(info: dict, n_actions: int) -> np.ndarray:
    """Read and check ``info["action_mask"]``: an int8 entry per action, 1 = allowed.

    Example:
        >>> action_mask({"action_mask": np.array([1, 1, 0], dtype=np.int8)}, 3)
        array([1, 1, 0], dtype=int8)
    """
    if not isinstance(info, dict) or "action_mask" not in info:
        raise ValueError(
            f"the environment's info must hold an 'action_mask' (this "
            f"environment's mask is honoured), got info={info!r}"
        )
    mask = np.asarray(info["action_mask"])
    if mask.shape != (n_actions,) or not np.isin(mask, (0, 1)).all():
        raise ValueError(
            f"`info['action_mask']` must be {n_actions} zeros and ones, got {mask!r}"
        )
    if not mask.any():
        raise ValueError(f"`info['action_mask']` allows no action: {mask!r}")
    return mask.astype(np.int8, copy=False)


def epsilon_greedy(
    q_values: np.ndarray,
    epsilon: float,
    rng: np.random.Generator,
    mask: np.ndarray | None = None,
) -> int:
    """Pick an action: random with probability ``epsilon``, else greedy.

    One ``rng.random()`` draw always comes first, even at ``epsilon`` 0, so
    runs with different epsilons stay comparable; then one ``rng.integers``
    picks among the allowed actions (``mask``: None, or nonzero = allowed), or
    among tied best ones (none if one is best). NaN values are refused.

    Example:
        >>> rng = np.random.default_rng(0)
        >>> epsilon_greedy(np.array([0.0, 2.0, 1.0]), epsilon=0.0, rng=rng)
        1
        >>> sorted({epsilon_greedy(np.zeros(2), 0.0, rng) for _ in range(50)})
        [0, 1]
    """
    try:
        in_range = 0.0 <= epsilon <= 1.0  # False for NaN; O(1) beside the max
    except (TypeError, ValueError):  # not a number
        in_range = False
    if not in_range:
        check_range("epsilon", epsilon, 0, 1)  # raises, naming the value
    actions = _allowed_actions(len(q_values), mask)
    values = q_values if mask is None else q_values[actions]
    best_value = values.max()  # NaN if any value is NaN
    if best_value != best_value:
        raise ValueError(
            f"`q_values` must not hold NaN (no action is best), got {q_values!r}"
        )
    if rng.random() < epsilon:
        return int(actions[rng.integers(0, actions.size)])
    best = actions[values == best_value]
    if best.size == 1:
        return int(best[0])
    return int(best[rng.integers(0, best.size)])


def _allowed_actions(n_actions: int, mask: np.ndarray | None) -> np.ndarray:
    """The allowed actions, in increasing order: all of them when ``mask`` is None."""
    if mask is None:
        return np.arange(n_actions)
    if np.shape(mask) != (n_actions,):
        raise ValueError(
            f"`mask` must have one entry per action ({n_actions}), got {mask!r}"
        )
    actions = np.flatnonzero(mask)
    if actions.size == 0:
        raise ValueError(f"`mask` allows no action: {mask!r}")
    return actions


def epsilon_at(
    episode: int, epsilon_start: float, epsilon_end: float, epsilon_decay: float
) -> float:
    """Epsilon in episode ``k``: ``max(epsilon_end, epsilon_start * epsilon_decay**k)``.

    Example:
        >>> round(epsilon_at(1000, 1.0, 0.01, 0.995), 4)  # 0.995**1000 = 0.0067
        0.01
    """
    values = epsilon_schedule_values(
        episode + 1, epsilon_start, epsilon_end, epsilon_decay
    )
    return float(values[-1])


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
    return _schedule(episodes, epsilon_start, epsilon_end, epsilon_decay)


def epsilon_schedule(config: QLearningConfig) -> np.ndarray:
    """The epsilon of every training episode of ``config`` (checked when made):
    both engines read this one array, so they agree to the last bit.

    Example:
        >>> cfg = QLearningConfig(episodes=3, epsilon_start=1.0, epsilon_end=0.0,
        ...                       epsilon_decay=0.5)
        >>> epsilon_schedule(cfg).tolist()
        [1.0, 0.5, 0.25]
    """
    return _schedule(
        config.episodes, config.epsilon_start, config.epsilon_end, config.epsilon_decay
    )


def _schedule(episodes: int, start: float, end: float, decay: float) -> np.ndarray:
    return np.maximum(end, start * decay ** np.arange(episodes, dtype=np.float64))
