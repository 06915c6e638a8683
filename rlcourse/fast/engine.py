"""Whole episodes in compiled code, and the Python driver that runs many seeds.

The compiled part, :func:`train_episodes` and :func:`evaluate_episodes`, is
the reference training loop of :mod:`rlcourse.training` written once more for
numba: reset, then ``epsilon_greedy`` / ``step`` / ``state_index`` /
``q_update`` until the episode terminates or reaches the time limit. Because
every piece reproduces its reference bit for bit and draws from the same two
Generators (the environment's and the agent's), the Q-tables, returns and
lengths are *identical* to the Gymnasium engine's for the same seed.

The Python part, :func:`train_seeds` and :func:`evaluate_greedy`, keeps one
pair of Generators and one Q-table per seed, and advances all seeds a chunk
of episodes at a time on a thread pool (the kernels release the GIL). A seed
never shares anything with another, so its result does not depend on how
many seeds or threads run beside it, nor on the chunk sizes.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, NamedTuple

import numpy as np

from rlcourse.fast import cartpole, mountaincar
from rlcourse.fast._jit import jit
from rlcourse.fast.agent import (
    epsilon_greedy,
    greedy_action,
    pack_edges,
    q_update,
    state_index,
)

CARTPOLE = 0
MOUNTAINCAR = 1


class EnvSpec(NamedTuple):
    """What the compiled loop needs to know about one Gymnasium id."""

    code: int
    """Which physics :func:`env_reset` and :func:`env_step` run."""
    n_obs: int
    """Length of the observation (and of the float64 state)."""
    n_actions: int
    """Number of discrete actions."""
    time_limit: int
    """``max_episode_steps`` of ``gym.make(env_id)``'s ``TimeLimit``."""


SPECS = {
    "CartPole-v1": EnvSpec(CARTPOLE, cartpole.N_OBS, cartpole.N_ACTIONS, 500),
    "CartPole-v0": EnvSpec(CARTPOLE, cartpole.N_OBS, cartpole.N_ACTIONS, 200),
    "MountainCar-v0": EnvSpec(
        MOUNTAINCAR, mountaincar.N_OBS, mountaincar.N_ACTIONS, 200
    ),
}
"""The environments the fast engine reproduces exactly (default kwargs only)."""

SUPPORTED = tuple(SPECS)
"""The ids in :data:`SPECS`, for messages."""


class FastRun(NamedTuple):
    """Everything :func:`train_seeds` learned, one row per seed."""

    returns: np.ndarray
    """float64 ``(n_seeds, episodes_done)``: each episode's summed reward."""
    lengths: np.ndarray
    """int64 ``(n_seeds, episodes_done)``: each episode's number of steps."""
    q: np.ndarray
    """float64 ``(n_seeds, n_states, n_actions)``: the final Q-tables."""
    steps: int
    """Total transitions over all seeds."""
    episodes_done: int
    """Episodes finished per seed (fewer than asked after a Ctrl-C)."""


class FastEvaluation(NamedTuple):
    """Greedy play of every table, one row per table."""

    returns: np.ndarray
    """float64 ``(n_tables, episodes)``: each episode's summed reward."""
    lengths: np.ndarray
    """int64 ``(n_tables, episodes)``: each episode's number of steps."""
    terminated: np.ndarray
    """bool ``(n_tables, episodes)``: ended by termination, not the time limit."""


# --------------------------------------------------------------------------
# Compiled kernels
# --------------------------------------------------------------------------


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
    q: np.ndarray,
    env_rng: np.random.Generator,
    agent_rng: np.random.Generator,
    epsilons: np.ndarray,
    first: int,
    stop: int,
    alpha: float,
    gamma: float,
    edges: np.ndarray,
    n_edges: np.ndarray,
    strides: np.ndarray,
    returns: np.ndarray,
    lengths: np.ndarray,
) -> None:
    """Train one seed for episodes ``first .. stop - 1``, updating ``q`` in place.

    Episode ``k`` explores with ``epsilons[k]`` and writes ``returns[k]`` and
    ``lengths[k]``. Calling it for ``0..10`` and then ``10..20`` is the same
    as calling it once for ``0..20``: all state lives in the arguments.
    """
    n_obs = edges.shape[0]
    state = np.empty(n_obs)  # the environment's float64 physics state
    obs = np.empty(n_obs, dtype=np.float32)  # what the agent sees
    for k in range(first, stop):
        env_reset(env, state, env_rng)
        env_observe(env, state, obs)
        s = state_index(obs, edges, n_edges, strides)
        total = 0.0
        length = 0
        while True:
            action = epsilon_greedy(q[s], epsilons[k], agent_rng)
            reward, terminated = env_step(env, state, action)
            env_observe(env, state, obs)
            next_s = state_index(obs, edges, n_edges, strides)
            q_update(q, s, action, reward, next_s, terminated, alpha, gamma)
            total += reward
            length += 1
            s = next_s
            truncated = length >= time_limit  # gymnasium's TimeLimit
            if terminated or truncated:
                break
        returns[k] = total
        lengths[k] = length


@jit
def evaluate_episodes(
    env: int,
    time_limit: int,
    q: np.ndarray,
    env_rng: np.random.Generator,
    edges: np.ndarray,
    n_edges: np.ndarray,
    strides: np.ndarray,
    returns: np.ndarray,
    lengths: np.ndarray,
    terminations: np.ndarray,
) -> None:
    """Play ``returns.size`` greedy episodes with table ``q``; no learning.

    Episode ``e`` writes its return, its number of steps and whether it
    terminated (rather than reaching the time limit).
    """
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
            reward, terminated = env_step(env, state, greedy_action(q[s]))
            env_observe(env, state, obs)
            s = state_index(obs, edges, n_edges, strides)
            total += reward
            length += 1
            if terminated or length >= time_limit:
                break
        returns[e] = total
        lengths[e] = length
        terminations[e] = terminated


# --------------------------------------------------------------------------
# Python driver
# --------------------------------------------------------------------------


def supports(env_id: str, env_kwargs: dict[str, Any] | None = None) -> bool:
    """Whether the fast engine reproduces ``gym.make(env_id, **env_kwargs)``.

    Example:
        >>> supports("CartPole-v1", {})
        True
        >>> supports("CartPole-v1", {"render_mode": "human"})
        False
    """
    return env_id in SPECS and not env_kwargs


def _spec(env_id: str, env_kwargs: dict[str, Any] | None) -> EnvSpec:
    if not supports(env_id, env_kwargs):
        raise ValueError(
            f"The fast engine supports {list(SUPPORTED)} with no env_kwargs, got "
            f"env_id={env_id!r}, env_kwargs={env_kwargs!r}; use "
            f"engine='gymnasium'"
        )
    return SPECS[env_id]


def _agent_rng(seed: int) -> np.random.Generator:
    """The agent's own Generator, as the reference engine makes it."""
    try:
        from rlcourse.exploration import agent_rng
    except ImportError:  # the core module is not there yet
        return np.random.default_rng([seed, 1])
    return agent_rng(seed)


def _n_threads(n_threads: int | None, n_jobs: int) -> int:
    if n_threads is None:
        n_threads = os.cpu_count() or 1
    if isinstance(n_threads, bool) or not isinstance(n_threads, int) or n_threads < 1:
        raise ValueError(f"`n_threads` must be an int >= 1 or None, got {n_threads!r}")
    return max(1, min(n_threads, n_jobs))


def _run_all(pool: ThreadPoolExecutor, jobs: list[Callable[[], None]]) -> bool:
    """Run ``jobs`` on ``pool`` and wait for every one of them.

    A Ctrl-C while waiting does not abandon the jobs (compiled code cannot be
    stopped half way, and a half-finished chunk would leave a Q-table ahead
    of its returns): it is remembered and reported once all jobs are done.

    Returns:
        Whether a KeyboardInterrupt arrived while waiting.
    """
    futures = [pool.submit(job) for job in jobs]
    interrupted = False
    for future in futures:
        while True:
            try:
                future.result()
                break
            except KeyboardInterrupt:
                interrupted = True
    return interrupted


def train_seeds(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    config,
    seeds: Sequence[int],
    discretizer,
    epsilons: np.ndarray,
    on_chunk: Callable[[int], Any] | None = None,
    *,
    n_threads: int | None = None,
    chunk_seconds: float = 0.2,
) -> FastRun:
    """Train one Q-table per seed, exactly as the Gymnasium engine would.

    Seed ``s`` seeds the environment with ``reset(seed=s)`` on the first
    episode and the agent with ``rlcourse.exploration.agent_rng(s)``; all its
    randomness comes from those two Generators.

    Args:
        env_id: A Gymnasium id for which :func:`supports` is True.
        env_kwargs: Keyword arguments for ``gym.make``; must be empty.
        config: A ``QLearningConfig`` (``episodes``, ``alpha``, ``gamma`` used).
        seeds: One int per Q-table to train.
        discretizer: A ``Discretizer`` (its ``edges``, ``bins`` and
            ``n_states`` are used).
        epsilons: float64, one exploration rate per episode
            (``rlcourse.exploration.epsilon_schedule(config)``).
        on_chunk: Called after each chunk with the number of episodes it
            finished, summed over seeds (for a progress bar).
        n_threads: Worker threads; None means ``os.cpu_count()``. Results do
            not depend on it.
        chunk_seconds: Aimed-at wall time of one chunk; chunks grow or shrink
            to match. Results do not depend on it.

    Returns:
        A :class:`FastRun`. After a KeyboardInterrupt it holds the episodes
        finished so far (``episodes_done < config.episodes``), with no
        warning; the caller decides what to say.
    """
    spec = _spec(env_id, env_kwargs)
    seeds = [int(s) for s in seeds]
    episodes = int(config.episodes)
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64)
    if epsilons.shape != (episodes,):
        raise ValueError(
            f"`epsilons` must have one entry per episode ({episodes}), got shape "
            f"{epsilons.shape}"
        )
    if len(discretizer.bins) != spec.n_obs:
        raise ValueError(
            f"{env_id} observes {spec.n_obs} numbers, but the discretizer has "
            f"{len(discretizer.bins)} dimensions: {discretizer!r}"
        )
    edges, n_edges, strides = pack_edges(discretizer.edges, discretizer.bins)
    alpha, gamma = float(config.alpha), float(config.gamma)

    n = len(seeds)
    q = np.zeros((n, discretizer.n_states, spec.n_actions))
    returns = np.zeros((n, episodes))
    lengths = np.zeros((n, episodes), dtype=np.int64)
    env_rngs = [np.random.default_rng(s) for s in seeds]  # = reset(seed=s)
    agent_rngs = [_agent_rng(s) for s in seeds]

    def job(i: int, first: int, stop: int) -> Callable[[], None]:
        def run() -> None:
            train_episodes(
                spec.code, spec.time_limit, q[i], env_rngs[i], agent_rngs[i],
                epsilons, first, stop, alpha, gamma, edges, n_edges, strides,
                returns[i], lengths[i],
            )  # fmt: skip

        return run

    done = 0
    chunk = 8  # small at first: the first call may compile
    workers = _n_threads(n_threads, n)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        try:
            while done < episodes:
                stop = min(episodes, done + chunk)
                started = time.perf_counter()
                interrupted = _run_all(pool, [job(i, done, stop) for i in range(n)])
                finished, done = stop - done, stop
                if interrupted:
                    break
                if on_chunk is not None:
                    on_chunk(finished * n)
                elapsed = max(time.perf_counter() - started, 1e-6)
                chunk = int(min(4 * chunk, max(1, chunk * chunk_seconds / elapsed)))
        except KeyboardInterrupt:
            pass
    return FastRun(
        returns=returns[:, :done],
        lengths=lengths[:, :done],
        q=q,
        steps=int(lengths[:, :done].sum()),
        episodes_done=done,
    )


def evaluate_greedy(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    q: np.ndarray,
    discretizer,
    episodes: int,
    seed: int,
    *,
    n_threads: int | None = None,
) -> FastEvaluation:
    """Greedy play of each Q-table, as ``rlcourse.evaluation`` does it.

    Every table plays on a fresh environment reset with ``reset(seed=seed)``
    for its first episode and ``reset()`` after, so all tables meet the same
    initial states; the action is always ``argmax q[state]`` (the first best).

    Args:
        env_id: A Gymnasium id for which :func:`supports` is True.
        env_kwargs: Keyword arguments for ``gym.make``; must be empty.
        q: float64 ``(n_tables, n_states, n_actions)``, or one 2-D table.
        discretizer: The ``Discretizer`` the tables were trained with.
        episodes: Episodes per table.
        seed: The evaluation seed.
        n_threads: Worker threads; None means ``os.cpu_count()``.

    Returns:
        A :class:`FastEvaluation` ``(returns, lengths, terminated)``, each of
        shape ``(n_tables, episodes)``.
    """
    spec = _spec(env_id, env_kwargs)
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 2:
        q = q[np.newaxis]
    if q.shape[1:] != (discretizer.n_states, spec.n_actions):
        raise ValueError(
            f"`q` must have shape (n_tables, {discretizer.n_states}, "
            f"{spec.n_actions}) for {env_id} with this discretizer, got {q.shape}"
        )
    q = np.ascontiguousarray(q)
    edges, n_edges, strides = pack_edges(discretizer.edges, discretizer.bins)
    shape = (q.shape[0], int(episodes))
    returns = np.zeros(shape)
    lengths = np.zeros(shape, dtype=np.int64)
    terminated = np.zeros(shape, dtype=np.bool_)

    def job(i: int) -> Callable[[], None]:
        def run() -> None:
            evaluate_episodes(
                spec.code, spec.time_limit, q[i], np.random.default_rng(int(seed)),
                edges, n_edges, strides, returns[i], lengths[i], terminated[i],
            )  # fmt: skip

        return run

    workers = _n_threads(n_threads, q.shape[0])
    with ThreadPoolExecutor(max_workers=workers) as pool:
        if _run_all(pool, [job(i) for i in range(q.shape[0])]):
            raise KeyboardInterrupt
    return FastEvaluation(returns, lengths, terminated)
