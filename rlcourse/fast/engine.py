"""CartPole and MountainCar compiled (:data:`PHYSICS`): whole episodes of
:mod:`rlcourse.core.training`'s loop on them.
"""

from __future__ import annotations

from typing import NamedTuple, cast

import gymnasium as gym
import numpy as np

from rlcourse.core.environments import FACTS
from rlcourse.fast import cartpole, mountaincar
from rlcourse.fast._jit import jit
from rlcourse.fast.agent import (
    epsilon_greedy,
    greedy_action,
    state_index,
    td_step,
    visit_step,
)

#: Physics codes of the compiled environments (see :func:`env_step`).
CARTPOLE = 0
MOUNTAINCAR = 1


class EnvSpec(NamedTuple):
    """What the compiled loop needs to know about one physics environment."""

    code: int  # CARTPOLE or MOUNTAINCAR
    n_obs: int  # the observation's (and the float64 state's) length
    n_actions: int
    time_limit: int  # gym.spec(env_id).max_episode_steps


_KERNELS = {"cartpole": (CARTPOLE, cartpole), "mountaincar": (MOUNTAINCAR, mountaincar)}

#: Physics environments reproduced exactly, read from ``FACTS`` and ``gym.spec``.
PHYSICS = {
    env_id: EnvSpec(
        _KERNELS[f.fast][0],
        _KERNELS[f.fast][1].N_OBS,
        _KERNELS[f.fast][1].N_ACTIONS,
        cast(int, gym.spec(env_id).max_episode_steps),  # registered with one
    )
    for env_id, f in FACTS.items()
    if f.fast in _KERNELS
}


@jit
def env_reset(env: int, state: np.ndarray, rng: np.random.Generator) -> None:
    """Reset environment ``env`` (a code such as ``CARTPOLE``) into ``state``."""
    if env == CARTPOLE:
        cartpole.reset(state, rng)
    else:
        mountaincar.reset(state, rng)


@jit
def env_step(env: int, state: np.ndarray, action: int) -> tuple[float, bool]:
    """Step environment ``env``; return ``(reward, terminated)``."""
    if env == CARTPOLE:
        return cartpole.step(state, action)
    return mountaincar.step(state, action)


@jit
def env_observe(env: int, state: np.ndarray, obs: np.ndarray) -> None:
    """Write environment ``env``'s float32 observation of ``state``."""
    if env == CARTPOLE:
        cartpole.observe(state, obs)
    else:
        mountaincar.observe(state, obs)


@jit
def train_episodes(
    env: int,
    time_limit: int,
    grid: tuple[np.ndarray, np.ndarray, np.ndarray],
    q: np.ndarray,
    env_rng: np.random.Generator,
    agent_rng: np.random.Generator,
    epsilons: np.ndarray,
    first: int,
    stop: int,
    alpha: float,
    gamma: float,
    omega: float,
    truncation_is_terminal: bool,
    algorithm: int,
    counts: np.ndarray,
    returns: np.ndarray,
    lengths: np.ndarray,
) -> None:
    """Train one seed for episodes ``first .. stop - 1`` in place: ``0..10`` then
    ``10..20`` is ``0..20`` (``grid``: :func:`~rlcourse.fast.agent.pack_edges`')."""
    edges, n_edges, strides = grid
    n_obs = edges.shape[0]
    state = np.empty(n_obs)  # the environment's float64 physics state
    obs = np.empty(n_obs, dtype=np.float32)  # what the agent sees
    for k in range(first, stop):
        env_reset(env, state, env_rng)
        env_observe(env, state, obs)
        s = state_index(obs, edges, n_edges, strides)
        total = 0.0
        length = 0
        action = epsilon_greedy(q, s, epsilons[k], agent_rng)
        while True:
            reward, terminated = env_step(env, state, action)
            env_observe(env, state, obs)
            next_s = state_index(obs, edges, n_edges, strides)
            size = visit_step(counts, s, action, alpha, omega)
            cut = truncation_is_terminal and length + 1 >= time_limit
            next_action = td_step(algorithm, q, s, action, reward, next_s,
                                  terminated or cut, size, gamma, epsilons[k],
                                  agent_rng)  # fmt: skip
            total += reward
            length += 1
            s = next_s
            truncated = length >= time_limit  # gymnasium's TimeLimit
            if terminated or truncated:
                break
            action = (next_action if next_action >= 0  # SARSA's a'
                      else epsilon_greedy(q, s, epsilons[k], agent_rng))  # fmt: skip
        returns[k] = total
        lengths[k] = length


@jit
def evaluate_episodes(
    env: int,
    time_limit: int,
    grid: tuple[np.ndarray, np.ndarray, np.ndarray],
    q: np.ndarray,
    env_rng: np.random.Generator,
    returns: np.ndarray,
    lengths: np.ndarray,
    terminations: np.ndarray,
) -> None:
    """Play ``returns.size`` greedy episodes with ``q``; no learning."""
    edges, n_edges, strides = grid
    n_obs = edges.shape[0]
    state = np.empty(n_obs)
    obs = np.empty(n_obs, dtype=np.float32)
    for e in range(returns.size):
        env_reset(env, state, env_rng)
        env_observe(env, state, obs)
        s = state_index(obs, edges, n_edges, strides)
        total = 0.0
        length = 0
        while True:
            reward, terminated = env_step(env, state, greedy_action(q, s))
            env_observe(env, state, obs)
            s = state_index(obs, edges, n_edges, strides)
            total += reward
            length += 1
            if terminated or length >= time_limit:
                break
        returns[e] = total
        lengths[e] = length
        terminations[e] = terminated
