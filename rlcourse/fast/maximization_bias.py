"""Sutton & Barto's Example 6.7, compiled: thousands of runs in a second.

:func:`train_episodes` is one seed of :func:`rlcourse.train`'s Q-learning or
:func:`rlcourse.double_q.train_double_q`'s Double Q-learning (S&B 6.7) on
``rlcourse/MaximizationBias-v0``, with the world inlined; with the same draws
in the same order and the same action masks, it matches the reference bit for bit.
"""

from __future__ import annotations

import numpy as np

from rlcourse.fast._jit import jit
from rlcourse.fast.agent import double_q_update, epsilon_greedy, q_update

#: The states and A's two actions (as in :mod:`rlcourse.maximization_bias`).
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

    Args:
        double: Double Q-learning on ``q[0]`` and ``q[1]`` (acting on their
            sum), else Q-learning on ``q[0]``.
        q: float64 ``(n_tables, 2, n_actions)``, the starting tables.
        allowed: int8 ``(2, n_actions)``, each state's action mask.
        means, std: B's mean reward per action, and its standard deviation.
        time_limit, epsilons, alpha, gamma: As in the reference.
        env_rng, agent_rng: The world's (``reset(seed=s)``) and agent's Generators.
        left, lengths: Written per episode: went left from A?, and its steps.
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
            # (any other action in A is a no-op; the mask never picks one)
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
