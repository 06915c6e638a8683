"""Training tabular Q-learning agents: the readable reference loops.

:func:`train_one_episode` is the whole algorithm, on the real environment;
:func:`train_one_tile_episode` the same with tile coding; the rest is the
bookkeeping of many seeds. :func:`rlcourse.train` runs these loops, or their
compiled twin in :mod:`rlcourse.fast`: *identical* Q-tables for the same seed.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
import warnings
from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rlcourse.core.config import QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import Resolved, encoder
from rlcourse.core.exploration import (
    action_mask,
    agent_rng,
    epsilon_greedy,
    epsilon_schedule,
    masks_actions,
)
from rlcourse.core.progress import progress_bar
from rlcourse.core.tiles import (
    TileCoder,
    initial_weight,
    semi_gradient_q_update,
    tile_values,
)
from rlcourse.core.update import (
    expected_sarsa_update,
    q_update,
    sarsa_update,
    step_size,
)
from rlcourse.core.validation import (
    EDGE_BYTES,
    MAX_TABLE_BYTES,
    check_bins,
    check_int,
    coder_edges,
    format_bytes,
    table_shape,
)


@dataclasses.dataclass(frozen=True, eq=False)
class TrainingResult:
    """What :func:`rlcourse.train` learned, for every seed.

    Attributes:
        returns, lengths: Return and steps of each episode, ``(n_seeds, episodes)``.
        q: The Q-tables ``(n_seeds, n_states, n_actions)``, or with
            ``config.tilings > 1`` the weights ``(n_seeds, n_features, n_actions)``.
        config, seeds, env_id, env_kwargs: What was trained (a seed per row).
        discretizer: The Discretizer, the TileCoder, or None (discrete space).
        steps, seconds: Transitions learned from over all seeds, wall time.
        engine: The engine that ran: ``"gymnasium"`` or ``"fast"``.
        interrupted: True if stopped early (fewer than ``config.episodes`` columns).
        resolved: The :func:`~rlcourse.core.environments.resolve` facts, for
            :func:`~rlcourse.engines.evaluate` (``dataclasses.replace`` drops it).
    """

    returns: np.ndarray
    lengths: np.ndarray
    q: np.ndarray
    config: QLearningConfig
    seeds: tuple[int, ...]
    env_id: str
    env_kwargs: dict
    discretizer: Discretizer | TileCoder | None
    steps: int
    seconds: float
    engine: str = "gymnasium"
    interrupted: bool = False
    resolved: Resolved | None = dataclasses.field(default=None, init=False)

    @property
    def episodes(self) -> int:
        """The number of finished episodes per seed."""
        return self.returns.shape[1]

    def __repr__(self) -> str:
        return (
            f"TrainingResult(env_id={self.env_id!r}, seeds={self.seeds}, "
            f"episodes={self.episodes}, steps={self.steps}, "
            f"seconds={self.seconds:.2f}, engine={self.engine!r})"
        )


def train_one_episode(
    env: gym.Env,
    encode: Callable[[object], int],
    q: np.ndarray,
    epsilon: float,
    alpha: float,
    gamma: float,
    rng: np.random.Generator,
    seed: int | None = None,
    *,
    omega: float | None = None,
    counts: np.ndarray | None = None,
    truncation_is_terminal: bool = False,
    masked: bool = False,
    algorithm: str = "q_learning",
) -> tuple[float, int]:
    """Play one epsilon-greedy episode, updating ``q`` each step: (return, steps).

    Args:
        encode: Maps an observation to a row of ``q`` (updated in place).
        epsilon, alpha, gamma: This episode's exploration rate, the learning
            rate and the discount; ``rng`` is the agent's generator.
        seed: Passed to ``env.reset`` (give it for the first episode only).
        omega, counts: None for the constant step ``alpha``, else the exponent
            of :func:`~rlcourse.core.update.step_size` and each pair's count.
        truncation_is_terminal: No bootstrap at a time limit (the tutorial's error).
        masked: Honour ``info["action_mask"]`` (acting and in the max).
        algorithm: The TD target (:attr:`QLearningConfig.algorithm`); SARSA
            chooses ``a'`` before the update.
    """
    if omega is not None and counts is None:
        raise ValueError("`omega` needs `counts`, an array shaped like `q`")
    obs, info = env.reset(seed=seed)
    state = encode(obs)
    mask = action_mask(info, q.shape[1]) if masked else None
    total_reward, steps = 0.0, 0
    action = epsilon_greedy(q[state], epsilon, rng, mask)
    while True:
        obs, r, terminated, truncated, info = env.step(action)
        reward = float(r)
        next_state = encode(obs)
        next_mask = action_mask(info, q.shape[1]) if masked else None
        step = alpha
        if omega is not None and counts is not None:  # shrinks with each visit
            counts[state, action] += 1.0
            step = step_size(alpha, counts[state, action], omega)
        ended = terminated or (truncation_is_terminal and truncated)
        if algorithm == "sarsa":
            # After an ending there is no a' to draw (and none is used).
            next_action = (
                0 if ended else epsilon_greedy(q[next_state], epsilon, rng, next_mask)
            )
            sarsa_update(
                q, state, action, reward, next_state, next_action, ended, step, gamma
            )
        elif algorithm == "expected_sarsa":
            expected_sarsa_update(
                q, state, action, reward, next_state, ended, step, gamma, epsilon
            )
        else:
            q_update(
                q, state, action, reward, next_state, ended, step, gamma, next_mask
            )
        total_reward += reward
        steps += 1
        if terminated or truncated:
            return total_reward, steps
        state, mask = next_state, next_mask
        if algorithm != "sarsa":
            next_action = epsilon_greedy(q[state], epsilon, rng, mask)
        action = next_action


def train_one_tile_episode(
    env: gym.Env,
    coder: TileCoder,
    weights: np.ndarray,
    epsilon: float,
    alpha: float,
    gamma: float,
    rng: np.random.Generator,
    seed: int | None = None,
    *,
    truncation_is_terminal: bool = False,
) -> tuple[float, int]:
    """:func:`train_one_episode` with tile coding, updating ``weights``
    ``(coder.n_features, n_actions)`` in place: a state's row is replaced by its
    active tiles (:func:`~rlcourse.core.tiles.tile_values`), the update is
    :func:`~rlcourse.core.tiles.semi_gradient_q_update`."""
    obs, _ = env.reset(seed=seed)
    features = coder.index(obs)
    total_reward, steps = 0.0, 0
    while True:
        action = epsilon_greedy(tile_values(weights, features), epsilon, rng)
        obs, r, terminated, truncated, _ = env.step(action)
        reward = float(r)
        next_features = coder.index(obs)
        ended = terminated or (truncation_is_terminal and truncated)
        semi_gradient_q_update(
            weights, features, action, reward, next_features, ended, alpha, gamma
        )
        total_reward += reward
        steps += 1
        features = next_features
        if terminated or truncated:
            return total_reward, steps


def train_reference(
    setup: Resolved, config: QLearningConfig, seeds: tuple[int, ...], coder, progress
) -> TrainingResult:
    """Train every seed on the real environment, as ``train`` checked it."""
    start = time.perf_counter()
    masked = masks_actions(setup.env_id)
    if masked and config.algorithm == "expected_sarsa":
        raise ValueError(
            f"`algorithm`='expected_sarsa' averages over every action; "
            f"{setup.env_id} masks actions: use 'q_learning' or 'sarsa'"
        )
    shape = setup.table_shape(config)  # rows: states, grid cells or tile features
    tiled = config.tilings > 1
    initial = initial_weight(config.q_init, config.tilings)
    q = np.full((len(seeds), *shape), initial)
    counts = np.zeros(q.shape)  # updates of each pair, for config.omega
    rngs = [agent_rng(seed) for seed in seeds]
    epsilons = epsilon_schedule(config)
    cut = config.truncation_is_terminal

    def play(i: int, env: gym.Env, k: int, first: int | None) -> tuple[float, int]:
        if tiled:
            return train_one_tile_episode(
                env, coder, q[i], epsilons[k], config.alpha, config.gamma,
                rngs[i], first, truncation_is_terminal=cut,
            )  # fmt: skip
        return train_one_episode(
            env, encoder(env, coder)[0], q[i], epsilons[k], config.alpha,
            config.gamma, rngs[i], first, omega=config.omega, counts=counts[i],
            truncation_is_terminal=cut, masked=masked, algorithm=config.algorithm,
        )  # fmt: skip

    bar = progress_bar(
        progress, len(seeds) * config.episodes, f"Training {setup.env_id}"
    )
    returns, lengths, done = take_turns(setup, seeds, config.episodes, bar, play)
    steps = int(lengths[:, :done].sum())
    return training_result(setup, config, seeds, coder, returns[:, :done],
                           lengths[:, :done], q, steps, start, "gymnasium")  # fmt: skip


def take_turns(
    setup: Resolved, seeds: tuple[int, ...], episodes: int, bar, play
) -> tuple[np.ndarray, np.ndarray, int]:
    """Play ``episodes`` episodes of every seed on its own environment, taking
    turns, so that an interruption leaves all with equal episodes: ``(returns,
    lengths, done)``. ``play(i, env, k, first)`` plays seed ``i``'s episode ``k``
    (``first``: the seed of its first ``reset``, else None): (return, steps)."""
    returns = np.zeros((len(seeds), episodes))
    lengths = np.zeros((len(seeds), episodes), dtype=np.int64)
    done = 0  # episodes finished by every seed
    with contextlib.ExitStack() as opened:  # closed, whatever happens
        if bar is not None:
            opened.callback(bar.close)
        envs = [opened.enter_context(setup.make()) for _ in seeds]
        for env, seed in zip(envs, seeds, strict=True):
            env.action_space.seed(seed)
        try:
            for k in range(episodes):
                for i, (env, seed) in enumerate(zip(envs, seeds, strict=True)):
                    returns[i, k], lengths[i, k] = play(
                        i, env, k, seed if k == 0 else None
                    )
                done = k + 1
                if bar is not None:
                    bar.update(len(seeds))
        except KeyboardInterrupt:
            warn_interrupted(done, episodes, cut_short=True)
    return returns, lengths, done


def training_result(setup, config, seeds, coder, returns, lengths, q, steps, start,
                    engine) -> TrainingResult:  # fmt: skip
    """The :class:`TrainingResult` of a run that started at ``start``."""
    result = TrainingResult(
        returns=returns,
        lengths=lengths,
        q=q,
        config=config,
        seeds=seeds,
        env_id=setup.env_id,
        env_kwargs=setup.env_kwargs,
        discretizer=coder,
        steps=steps,
        seconds=time.perf_counter() - start,
        engine=engine,
        interrupted=returns.shape[1] < config.episodes,
    )
    object.__setattr__(result, "resolved", setup)
    return result


def warn_interrupted(done: int, episodes: int, *, cut_short: bool) -> None:
    """Say how much survived; ``cut_short``: an episode was stopped midway."""
    note = " (the Q-tables keep the cut episode's updates too)" if cut_short else ""
    warnings.warn(
        f"Training interrupted: returning the {done} of {episodes} episodes that "
        f"every seed finished{note}",
        stacklevel=4,
    )


def training_bytes(
    observation_space: spaces.Space,
    action_space: spaces.Space,
    config: QLearningConfig,
    n_seeds: int,
    engine: str,
) -> dict[str, int]:
    """What :func:`rlcourse.train` allocates, part by part, in bytes.

    Example:
        >>> cfg = QLearningConfig(episodes=1000, bins=10)
        >>> box = spaces.Box(-1, 1, shape=(2,))
        >>> training_bytes(box, spaces.Discrete(3), cfg, 4, "fast")
        {'Q-tables': 9600, 'returns and lengths': 72000, 'discretizer': 864, "fast engine's edges": 144}
    """  # noqa: E501
    n_states, n_actions = table_shape(
        observation_space, action_space, config.bins, config.tilings
    )
    table = n_seeds * n_states * n_actions * 8
    parts = {"Q-tables": table}
    if config.omega is not None:
        parts["visit counts"] = table
    parts["returns and lengths"] = (2 * n_seeds + 1) * config.episodes * 8
    if isinstance(observation_space, spaces.Box):
        bins = check_bins(config.bins, n_dims=math.prod(observation_space.shape))
        parts["discretizer"] = EDGE_BYTES * coder_edges(bins, config.tilings)
        if engine == "fast":  # rlcourse.fast.agent.pack_edges: padded float64 rows
            tiled = 2 * config.tilings * max(bins)  # and, packing, each tiling's
            width = max(1, max(bins) - 1) if config.tilings == 1 else tiled
            parts["fast engine's edges"] = 8 * len(bins) * width
    return parts


def check_training_memory(
    setup: Resolved,
    config: QLearningConfig,
    seeds: Sequence[int],
    engine: str,
    max_bytes: int | None = MAX_TABLE_BYTES,
) -> None:
    """Refuse a run over ``max_bytes`` before it starts, saying what takes what."""
    if max_bytes is None:
        return
    check_int("max_table_bytes", max_bytes, minimum=1)
    seeds = tuple(seeds)
    n_states, n_actions = setup.table_shape(config)
    space, actions = setup.observation_space, setup.action_space
    parts = training_bytes(space, actions, config, len(seeds), engine)
    total = sum(parts.values())
    if total <= max_bytes:
        return
    n = f"{len(seeds)} seed{'s' * (len(seeds) > 1)}"
    sizes = [f"{name} {format_bytes(size)}" for name, size in parts.items()]
    sizes[0] += f": {n} x {n_states} states x {n_actions} actions x 8 bytes"
    shown = seeds if len(seeds) <= 8 else (*seeds[:8], "...")
    raise ValueError(
        f"Training would take {format_bytes(total)} ({'; '.join(sizes)}) with "
        f"bins={config.bins!r}, {config.episodes} episodes and {n} "
        f"{str(shown).replace(chr(39), '')}, more "
        f"than max_table_bytes={max_bytes} ({format_bytes(max_bytes)}). Use fewer "
        f"bins, episodes or seeds, or pass train(..., max_table_bytes=None) to "
        f"try anyway."
    )
