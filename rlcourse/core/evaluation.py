"""Measuring a trained agent: greedy play on the real environment.

Training returns include exploration, so they are a poor measure of what an
agent learned. Evaluation plays the *greedy* policy (``argmax`` of the
Q-table) under the environment's time limit and compares the mean return with
the spec's ``reward_threshold``. :func:`rlcourse.evaluate` plays on the fast
engine where it applies, and replays a sample here as its referee.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import time_limit
from rlcourse.core.exploration import greedy_actions, state_masks
from rlcourse.core.tiles import TileCoder, tile_values

#: Default seed of the evaluation episodes: far from the usual training seeds.
EVAL_SEED = 10_000


@dataclasses.dataclass(frozen=True, eq=False)
class Evaluation:
    """Greedy returns of each trained table.

    Attributes:
        returns: Return of each evaluation episode, ``(n_seeds, episodes)``.
        lengths, terminated: Steps of each episode, and whether it ended by
            termination rather than by the time limit; same shape.
        seeds, env_id: The training seeds, one per row, and the environment.
        threshold: The spec's ``reward_threshold``, None where it has none.
        engine: Who played: ``"fast"`` or ``"gymnasium"``.
        referee_episodes: How many of each table's first episodes were
            replayed on ``gym.make`` (identical).
    """

    returns: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray
    seeds: tuple[int, ...]
    env_id: str
    threshold: float | None
    engine: str = "gymnasium"
    referee_episodes: int = 0

    @property
    def seed_means(self) -> np.ndarray:
        """The mean greedy return of each seed's table."""
        return self.returns.mean(axis=1)

    @property
    def standard_errors(self) -> np.ndarray:
        """The standard error of each seed's mean greedy return (NaN for one
        episode): about 95% of such means lie within 2 of the expected return."""
        episodes = self.returns.shape[1]
        if episodes < 2:
            return np.full(self.returns.shape[0], np.nan)
        return self.returns.std(ddof=1, axis=1) / np.sqrt(episodes)

    @property
    def mean(self) -> float:
        """The mean greedy return over all seeds and episodes."""
        return float(self.returns.mean())

    @property
    def std(self) -> float:
        """The standard deviation of the greedy returns over everything."""
        return float(self.returns.std())

    @property
    def solved(self) -> np.ndarray:
        """Per seed: does its mean reach the threshold? (all False without one)"""
        if self.threshold is None:
            return np.zeros(len(self.seeds), dtype=bool)
        return self.seed_means >= self.threshold

    @property
    def referee(self) -> str:
        """One phrase: who played, and what the real environment replayed."""
        episodes = self.returns.shape[1]
        if self.engine == "gymnasium":
            return "all episodes played on gym.make"
        return (
            f"fast engine; {self.referee_episodes} of {episodes} "
            f"episode{'s' * (episodes > 1)} per seed replayed on gym.make: identical"
        )

    def __repr__(self) -> str:
        """The means to about three significant digits: ``mean=0.886``.

        Example:
            >>> e = Evaluation(np.array([[0.886], [-1000.0]]), np.ones((2, 1)),
            ...                np.ones((2, 1), bool), (0, 1), "Env", None)
            >>> e.standard_errors.tolist(), repr(e)[:60]  # NaN: one episode each
            ([nan, nan], "Evaluation(env_id='Env', mean=-500, seed_means=[0.886, -1000")
        """
        means = ", ".join(_digits(m) for m in self.seed_means)
        return (
            f"Evaluation(env_id={self.env_id!r}, mean={_digits(self.mean)}, "
            f"seed_means=[{means}], threshold={self.threshold}, "
            f"solved={int(self.solved.sum())}/{len(self.seeds)}, "
            f"engine={self.engine!r}, referee_episodes={self.referee_episodes})"
        )


def _digits(value: float) -> str:
    """About three significant digits, all before the point: ``0.886``, ``-1000``."""
    return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def greedy_episode(
    env: gym.Env,
    encode: Callable[[object], int],
    policy: Sequence[int],
    seed: int | None = None,
) -> tuple[float, int, bool]:
    """Play one episode with a fixed policy; return (return, steps, terminated).

    ``policy`` is the action in each state (``q.argmax(axis=1).tolist()``),
    ``encode`` maps an observation to a state; the time limit bounds the loop.

    Example:
        >>> from rlcourse.core.environments import make_env
        >>> env = make_env("CliffWalking-v1")
        >>> always_right = [1] * 48  # from the start: into the cliff, every time
        >>> greedy_episode(env, int, always_right, seed=0)  # until the time limit
        (-100000.0, 1000, False)
    """
    return run_policy(env, lambda obs: policy[encode(obs)], seed)


def run_policy(
    env: gym.Env, act: Callable[[object], int], seed: int | None = None
) -> tuple[float, int, bool]:
    """Play one episode, taking ``act(obs)``; return (return, steps, terminated):
    :func:`greedy_episode` for any way of acting (a tile-coded agent's, say)."""
    limit = time_limit(env)
    if limit is None:
        raise ValueError(
            f"{env.spec.id if env.spec else env} has no time limit, so a greedy "
            f"episode could run forever; make it with "
            f"rlcourse.core.environments.make_env"
        )
    obs, _ = env.reset(seed=seed)
    total = 0.0
    for steps in range(1, limit + 1):
        obs, reward, terminated, truncated, _ = env.step(act(obs))
        total += float(reward)
        if terminated or truncated:
            return total, steps, bool(terminated)
    return total, limit, False


def play_on_gymnasium(
    env, encode, q: np.ndarray, episodes: int, seed: int, bar=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each table's greedy episodes on ``env``; ``encode`` may be a TileCoder."""
    shape = (q.shape[0], episodes)
    returns = np.zeros(shape)
    lengths = np.zeros(shape, dtype=np.int64)
    terminated = np.zeros(shape, dtype=bool)
    for i, table in enumerate(q):
        act = _greedy_act(table, encode, env)
        for e in range(episodes):
            returns[i, e], lengths[i, e], terminated[i, e] = run_policy(
                env, act, seed=seed if e == 0 else None
            )
            if bar is not None:
                bar.update(1)
    return returns, lengths, terminated


def _greedy_act(table: np.ndarray, encode, env) -> Callable[[Any], int]:
    """The first best (allowed) action of ``table``, like the fast engine's."""
    if isinstance(encode, TileCoder):  # of the summed weights
        return lambda obs: int(np.argmax(tile_values(table, encode.index(obs))))
    policy = greedy_actions(table, state_masks(env)).tolist()
    return lambda obs: policy[encode(obs)]


def check_tables(q) -> np.ndarray:
    """``q`` as a float64 ``(n_tables, n_states, n_actions)`` array."""
    q = np.asarray(q)
    if q.dtype.kind not in "fiu":
        raise TypeError(f"`q` must hold numbers, got dtype {q.dtype}")
    q = np.asarray(q, dtype=np.float64)
    if q.ndim == 2:
        q = q[np.newaxis]
    if q.ndim != 3 or 0 in q.shape:
        raise ValueError(
            f"`q` must have shape (n_tables, n_states, n_actions) or "
            f"(n_states, n_actions), got {q.shape}"
        )
    if not np.isfinite(q).all():
        raise ValueError("`q` holds NaN or infinite values")
    return q


@dataclasses.dataclass(frozen=True, eq=False)
class Progress:
    """Greedy returns measured along one training run, at chosen episodes.

    Attributes:
        episodes: The training episodes at which the tables were judged.
        seed_means: Each seed's mean greedy return, ``(len(episodes), n_seeds)``.
        seeds: The training seeds, one per column.
        evaluations: The :class:`Evaluation` at each of ``episodes``.
        q: The tables (or tile weights) at the last checkpoint, one per seed.
        coder: Their ``Discretizer`` or ``TileCoder``.
    """

    episodes: tuple[int, ...]
    seed_means: np.ndarray
    seeds: tuple[int, ...]
    evaluations: tuple[Evaluation, ...]
    q: np.ndarray | None = None
    coder: Discretizer | TileCoder | None = None

    def first_at(self, level: float) -> int | None:
        """The first of ``episodes`` where every seed's mean is >= ``level``, or None.

        Example:
            >>> p = Progress((10, 20), np.array([[-120.0, -100.0], [-105.0, -101.0]]),
            ...              (0, 1), ())
            >>> p.first_at(-110), p.first_at(-100)
            (20, None)
        """
        reached = np.flatnonzero((self.seed_means >= level).all(axis=1))
        return int(self.episodes[reached[0]]) if reached.size else None
