"""Planning: the exact optimal Q-table of a toy-text world, by value iteration.

Q-learning *samples* the Bellman optimality equation; value iteration applies
it exactly, from the model a toy-text environment publishes:
``env.unwrapped.P[s][a]`` lists ``(probability, next_state, reward, terminated)``.

.. math::

    q_*(s, a) = \\sum_{s', r} p(s', r \\mid s, a)\\,
    \\bigl[r + \\gamma \\max_{a'} q_*(s', a') \\cdot (1 - \\text{terminated})\\bigr]

Value iteration (Sutton & Barto, 2nd ed., section 4.4) applies the right-hand
side to a zero table until it stops changing: :func:`q_error`'s ground truth.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from rlcourse.core.validation import check_int, check_range


def transition_arrays(env_or_P: Any) -> tuple[np.ndarray, np.ndarray]:
    """The model as ``(reward, moves)``: the expected reward ``(S, A)`` and the
    probability ``(S, A, S)`` of moving to ``s2`` *without* terminating, so that
    ``reward + gamma * moves @ v`` is one Bellman backup.

    ``env_or_P`` is a toy-text environment, or its table ``P``.

    Example:
        >>> P = {0: {0: [(1.0, 1, 2.0, False)]}, 1: {0: [(1.0, 1, 5.0, True)]}}
        >>> reward, moves = transition_arrays(P)
        >>> reward.tolist(), moves.tolist()
        ([[2.0], [5.0]], [[[0.0, 1.0]], [[0.0, 0.0]]])
    """
    P = _transition_table(env_or_P)
    n_states, n_actions = len(P), len(P[0])
    reward = np.zeros((n_states, n_actions))
    moves = np.zeros((n_states, n_actions, n_states))
    for s in range(n_states):
        if sorted(P[s]) != list(range(n_actions)):
            raise ValueError(
                f"`P[{s}]` must have the actions 0..{n_actions - 1}, like P[0]; "
                f"got {sorted(P[s])}"
            )
        for a in range(n_actions):
            for p, s2, r, terminated in P[s][a]:
                if not 0 <= s2 < n_states:
                    raise ValueError(
                        f"`P[{s}][{a}]` leads to state {s2!r}, outside "
                        f"0..{n_states - 1}"
                    )
                reward[s, a] += p * r
                if not terminated:
                    moves[s, a, s2] += p
            total = sum(outcome[0] for outcome in P[s][a])
            if not np.isclose(total, 1.0, rtol=0, atol=1e-9):
                raise ValueError(
                    f"the probabilities of `P[{s}][{a}]` must sum to 1, got {total!r}"
                )
    return reward, moves


def value_iteration(
    env_or_P: Any, gamma: float, *, tol: float = 1e-10, max_iterations: int = 10_000
) -> np.ndarray:
    """The optimal Q-table ``q_*``, by value iteration on the environment's model.

    Sweeps ``q = reward + gamma * moves @ max_a' q`` until no entry moves by
    ``tol`` (with ``gamma < 1``, within ``tol * gamma / (1 - gamma)`` of
    ``q_*``; with ``gamma = 1`` only if the favoured policies end their
    episodes). After ``max_iterations`` sweeps it raises RuntimeError.

    Example:
        >>> q_star = value_iteration(gym.make("CliffWalking-v1"), gamma=1.0)
        >>> float(q_star[36].max())  # the start: 13 steps from the goal
        -13.0
    """
    check_range("gamma", gamma, 0, 1)
    check_range("tol", tol, 0, float("inf"), low_open=True, high_open=True)
    max_iterations = check_int("max_iterations", max_iterations, minimum=1)
    reward, moves = transition_arrays(env_or_P)
    q = np.zeros_like(reward)
    for _ in range(max_iterations):
        new_q = reward + gamma * moves @ q.max(axis=1)
        change = float(np.abs(new_q - q).max())
        q = new_q
        if change < tol:
            return q
    raise RuntimeError(
        f"value_iteration did not converge in `max_iterations`={max_iterations} "
        f"sweeps (gamma={gamma}, the last sweep still changed a value by "
        f"{change:.3g}, tol={tol}); raise max_iterations, or use gamma < 1 if "
        f"some policy never ends its episodes"
    )


def start_distribution(env: gym.Env) -> np.ndarray:
    """The probability of each state at ``env.reset()``: ``initial_state_distrib``.

    Example:
        >>> start = start_distribution(gym.make("CliffWalking-v1"))
        >>> start.shape, int(start.argmax()), float(start.max())
        ((48,), 36, 1.0)
    """
    unwrapped = getattr(env, "unwrapped", env)
    distribution = getattr(unwrapped, "initial_state_distrib", None)
    if distribution is None:
        raise TypeError(
            f"`env` must be a toy-text Gymnasium environment with an "
            f"`initial_state_distrib` (CliffWalking, FrozenLake, Taxi), got {env!r}"
        )
    return np.asarray(distribution, dtype=np.float64)


def start_value(env: gym.Env, q: np.ndarray) -> float:
    """The expected value of the start state, ``sum_s start(s) * max_a q(s, a)``:
    for ``q_*``, the best expected return from ``env.reset()``.

    Example:
        >>> env = gym.make("FrozenLake-v1", is_slippery=False)
        >>> value = start_value(env, value_iteration(env, gamma=0.9))
        >>> round(value, 12)  # the goal is 6 steps away: reward 1 discounted 5 times
        0.59049
    """
    return float(start_distribution(env) @ np.asarray(q).max(axis=-1))


def reachable_states(env: gym.Env) -> np.ndarray:
    """The states the agent can ever act in, sorted: the start states and every
    state a *non-terminal* transition can reach (others are never updated).

    Example:
        >>> states = reachable_states(gym.make("CliffWalking-v1"))
        >>> len(states), 37 in states, 47 in states  # 48 cells minus cliff and goal
        (37, False, False)
    """
    _, moves = transition_arrays(env)
    seen = start_distribution(env) > 0
    frontier = seen.copy()
    while frontier.any():  # at most n_states rounds: each adds a state
        after = moves[frontier].sum(axis=(0, 1)) > 0
        frontier = after & ~seen
        seen |= after
    return np.flatnonzero(seen)


def q_error(
    q: np.ndarray, q_star: np.ndarray, states: Sequence[int] | np.ndarray | None = None
) -> np.ndarray | float:
    """How far a learned table is from ``q_*``: the max-norm ``max |q - q_*|``,
    over ``states`` (e.g. :func:`reachable_states`) or all; a float for one
    table, an array for a stack of them (one per seed).

    Example:
        >>> q_star = np.array([[1.0, 2.0], [0.0, 5.0]])
        >>> q_error(np.zeros((3, 2, 2)), q_star, states=[0]).tolist()
        [2.0, 2.0, 2.0]
    """
    q, q_star = np.asarray(q, dtype=np.float64), np.asarray(q_star, dtype=np.float64)
    if q_star.ndim != 2 or q.shape[-2:] != q_star.shape:
        raise ValueError(
            f"`q` must end in the shape of `q_star` {q_star.shape}, got {q.shape}"
        )
    if states is not None:
        q, q_star = q[..., states, :], q_star[states]
    error = np.abs(q - q_star).max(axis=(-2, -1))
    return float(error) if error.ndim == 0 else error


def _transition_table(env_or_P: Any) -> Mapping:
    P: Any = env_or_P
    if not isinstance(P, Mapping):
        P = getattr(getattr(env_or_P, "unwrapped", env_or_P), "P", None)
        if not isinstance(P, Mapping):
            raise TypeError(
                f"`env_or_P` must be a toy-text Gymnasium environment with a "
                f"transition table `env.unwrapped.P` (CliffWalking, FrozenLake, "
                f"Taxi) or such a table itself, got {env_or_P!r}"
            )
    if sorted(P) != list(range(len(P))) or not P:
        raise ValueError(
            f"`P` must have the states 0..n-1 as keys, got {sorted(P)[:10]!r}"
        )
    return P
