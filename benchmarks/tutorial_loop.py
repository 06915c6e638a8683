"""A faithful replica of the seed tutorial's training loop, as a speed baseline.

The seed tutorial ("Example 2") trains CartPole-v1 with a loop that many
courses share. This module re-implements that loop, operation for operation,
so the benchmark can time it next to our engines:

* 20 bins per dimension: ``np.linspace`` edges over ±4.8, ±4, ±0.42 and ±4,
  looked up one dimension at a time with ``np.digitize(...) - 1`` and then
  ``np.clip`` into ``0..19``;
* a ``(20, 20, 20, 20, 2)`` Q-table indexed with a tuple of four bin numbers;
* per step, ``np.random.uniform(0, 1)`` decides between
  ``env.action_space.sample()`` and ``np.argmax``;
* alpha 0.1, gamma 0.99, epsilon from 1 down to 0.01 by a factor 0.995 per
  episode, and the tutorial's target ``r + gamma * max Q(s') * (not done)``
  (which, unlike ours, also refuses to bootstrap on the time limit).

It draws from numpy's *global* random state, as the tutorial does, seeded
once. This replica is the only place in the project that uses the global
RNG, on purpose: a baseline must do what the tutorial does, slow parts and
all. Nothing else here should copy it.

Run ``python benchmarks/tutorial_loop.py`` to train it for a few episodes.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

N_BINS = 20
BOUNDS = ((-4.8, 4.8), (-4.0, 4.0), (-0.42, 0.42), (-4.0, 4.0))
ALPHA = 0.1
GAMMA = 0.99
EPSILON_START = 1.0
EPSILON_END = 0.01
EPSILON_DECAY = 0.995


def make_edges() -> list[np.ndarray]:
    """The tutorial's bin edges: ``N_BINS`` points spanning each dimension."""
    return [np.linspace(low, high, N_BINS) for low, high in BOUNDS]


def to_cell(observation: np.ndarray, edges: list[np.ndarray]) -> tuple:
    """Bin number in each dimension, one ``np.digitize`` call at a time."""
    cell = []
    for value, dim_edges in zip(observation, edges, strict=True):
        index = np.digitize(value, dim_edges) - 1
        cell.append(np.clip(index, 0, N_BINS - 1))
    return tuple(cell)


def train_tutorial(episodes: int, seed: int = 0) -> tuple[np.ndarray, list, int]:
    """Train with the tutorial's loop; return the table, returns and step count.

    Args:
        episodes: How many episodes to run (the tutorial runs 5,000).
        seed: Seeds numpy's global RNG, the environment and its action space.

    Returns:
        ``(q_table, episode_returns, transitions)``.
    """
    np.random.seed(seed)  # noqa: NPY002 - the tutorial's global RNG, on purpose
    env = gym.make("CartPole-v1")
    env.action_space.seed(seed)
    edges = make_edges()
    q_table = np.zeros([N_BINS] * 4 + [env.action_space.n])
    epsilon = EPSILON_START
    episode_returns = []
    transitions = 0
    for episode in range(episodes):
        observation, _ = env.reset(seed=seed if episode == 0 else None)
        cell = to_cell(observation, edges)
        episode_return = 0.0
        done = False
        while not done:
            if np.random.uniform(0, 1) < epsilon:  # noqa: NPY002 - as the tutorial
                action = env.action_space.sample()
            else:
                action = np.argmax(q_table[cell])
            observation, reward, terminated, truncated, _ = env.step(action)
            next_cell = to_cell(observation, edges)
            done = terminated or truncated
            old_value = q_table[cell][action]
            best_next = np.max(q_table[next_cell])
            target = reward + GAMMA * best_next * (not done)
            q_table[cell][action] += ALPHA * (target - old_value)
            cell = next_cell
            episode_return += reward
            transitions += 1
        epsilon = max(EPSILON_END, epsilon * EPSILON_DECAY)
        episode_returns.append(episode_return)
    env.close()
    return q_table, episode_returns, transitions


if __name__ == "__main__":
    start = time.perf_counter()
    _, returns, steps = train_tutorial(200)
    seconds = time.perf_counter() - start
    print(
        f"200 episodes, {steps} transitions in {seconds:.2f} s "
        f"({steps / seconds:,.0f}/s); mean return of the last 50: "
        f"{np.mean(returns[-50:]):.1f}"
    )
