"""Measuring a trained agent: greedy play on the real environment.

Training returns are a poor measure of what an agent learned: they include
exploration. :func:`evaluate` plays the *greedy* policy (epsilon 0,
``argmax`` of the Q-table) on the real Gymnasium environment under its
official time limit, and compares the mean return with the spec's
``reward_threshold``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rlcourse.environments import make_env, reward_threshold, state_encoder
from rlcourse.training import TrainingResult
from rlcourse.validation import check_int

#: Default seed of the evaluation episodes: far from the usual training
#: seeds, and the same for every table, so all are tested on the same starts.
EVAL_SEED = 10_000


@dataclasses.dataclass(frozen=True, eq=False)
class Evaluation:
    """Greedy returns of each trained table.

    Attributes:
        returns: Return of each evaluation episode, ``(n_seeds, episodes)``.
        lengths: Steps of each evaluation episode, same shape.
        terminated: Whether each episode ended by termination (the pole fell,
            the car reached the flag) rather than by the time limit.
        seeds: The training seeds, one per row.
        env_id: The environment evaluated on.
        threshold: The spec's ``reward_threshold``, None where it has none.
    """

    returns: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray
    seeds: tuple[int, ...]
    env_id: str
    threshold: float | None

    @property
    def seed_means(self) -> np.ndarray:
        """The mean greedy return of each seed's table."""
        return self.returns.mean(axis=1)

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

    def __repr__(self) -> str:
        means = np.array2string(self.seed_means, precision=1, separator=", ")
        return (
            f"Evaluation(env_id={self.env_id!r}, mean={self.mean:.1f}, "
            f"seed_means={means}, threshold={self.threshold}, "
            f"solved={int(self.solved.sum())}/{len(self.seeds)})"
        )


def greedy_episode(env, encode, q: np.ndarray, seed: int | None = None):
    """Play one episode with ``argmax`` actions; return (return, steps, terminated).

    Ties go to the lowest action (``np.argmax``): the greedy policy is a fixed
    function of the table, with no randomness in it.
    """
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        action = int(np.argmax(q[encode(obs)]))
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward
        steps += 1
        if terminated or truncated:
            return total, steps, terminated


def evaluate(
    result: TrainingResult,
    episodes: int = 100,
    seed: int = EVAL_SEED,
    *,
    engine: str = "gymnasium",
) -> Evaluation:
    """Play each seed's greedy policy for ``episodes`` episodes.

    Episode 0 resets with ``seed`` and the later ones continue that stream,
    so every table meets the same starting states. Environments with no time
    limit are capped at :data:`~rlcourse.environments.DEFAULT_MAX_STEPS`.

    Args:
        result: What :func:`~rlcourse.training.train` returned.
        episodes: Evaluation episodes per seed (an int >= 1).
        seed: Seed of the first evaluation reset.
        engine: ``"gymnasium"`` (the real environment, the default) or
            ``"fast"`` (the compiled copy of the environments that
            :func:`rlcourse.fast.supports`, tested to give exactly the same
            returns).

    Returns:
        An :class:`Evaluation`.

    Example:
        >>> from rlcourse.training import train
        >>> from rlcourse.config import QLearningConfig
        >>> cfg = QLearningConfig(episodes=300, alpha=0.5, gamma=1.0,
        ...                       epsilon_start=0.1, epsilon_decay=1.0)
        >>> evaluate(train("CliffWalking-v1", cfg), episodes=1).mean  # along the cliff
        -13.0
    """
    if not isinstance(result, TrainingResult):
        raise TypeError(
            f"`result` must be a TrainingResult, got {type(result).__name__}"
        )
    episodes = check_int("episodes", episodes, minimum=1)
    seed = check_int("seed", seed, minimum=0)
    if engine not in ("gymnasium", "fast"):
        raise ValueError(f"`engine` must be 'gymnasium' or 'fast', got {engine!r}")
    shape = (len(result.seeds), episodes)
    if engine == "fast":
        from rlcourse import fast

        returns, lengths, terminated = fast.evaluate_greedy(
            result.env_id,
            result.env_kwargs,
            result.q,
            result.discretizer,
            episodes,
            seed,
        )
    else:
        returns = np.zeros(shape)
        lengths = np.zeros(shape, dtype=np.int64)
        terminated = np.zeros(shape, dtype=bool)
        for i, q in enumerate(result.q):
            env = make_env(result.env_id, result.env_kwargs)
            encode, _, _ = state_encoder(env, result.config)
            try:
                for e in range(episodes):
                    returns[i, e], lengths[i, e], terminated[i, e] = greedy_episode(
                        env, encode, q, seed=seed if e == 0 else None
                    )
            finally:
                env.close()
    return Evaluation(
        returns=returns,
        lengths=lengths,
        terminated=terminated,
        seeds=result.seeds,
        env_id=result.env_id,
        threshold=reward_threshold(result.env_id),
    )
