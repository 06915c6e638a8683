"""One experiment, what an explorer runs at every slider change: train a
configuration on several seeds, then evaluate it (:func:`run_experiment`), and
the key of everything its result depends on (:func:`result_key`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Hashable, Sequence
from typing import Any

import numpy as np

from rlcourse.core.config import QLearningConfig
from rlcourse.core.evaluation import Evaluation
from rlcourse.core.training import TrainingResult
from rlcourse.core.validation import check_env_kwargs
from rlcourse.engines import evaluate, train

#: The seeds an experiment trains, and its greedy evaluation episodes per seed.
DEFAULT_SEEDS = (0, 1, 2, 3)
DEFAULT_EVAL_EPISODES = 20


@dataclasses.dataclass(frozen=True, eq=False)
class Experiment:
    """One training run over several seeds (:func:`~rlcourse.engines.train`), its
    greedy evaluation (:func:`~rlcourse.engines.evaluate`), and each call's seconds."""

    result: TrainingResult
    evaluation: Evaluation
    train_seconds: float = 0.0
    evaluate_seconds: float = 0.0

    def summary(self) -> str:
        """What was trained and how it scored, the explorer's status line: ``trained
        4 seeds x 500 episodes; greedy mean 500 over 20 episodes per seed, 4/4
        seeds ≥ 475`` (a mean to about three digits: ``-13``, ``0.775``,
        ``-1,000``), then the :meth:`looping_note` if there is one."""
        result, evaluation = self.result, self.evaluation
        n, episodes = len(result.seeds), evaluation.returns.shape[1]
        mean = evaluation.mean
        shown = f"{mean:,.0f}" if abs(mean) >= 100 else f"{mean:.3g}"
        line = (
            f"trained {n} seed{'s' * (n > 1)} x {result.episodes} episodes; greedy "
            f"mean {shown} over {episodes} episode{'s' * (episodes > 1)} per seed"
        )
        if evaluation.threshold is not None:
            solved = int(evaluation.solved.sum())
            line += f", {solved}/{n} seeds ≥ {evaluation.threshold:g}"
        note = self.looping_note()
        return f"{line}; {note}" if note else line

    def engines(self) -> str:
        """Which engine trained and who refereed the evaluation: ``trained on the
        fast engine; evaluated: fast engine; 1 of 20 episodes per seed replayed on
        gym.make: identical``."""
        return (
            f"trained on the {self.result.engine} engine; evaluated: "
            f"{self.evaluation.referee}"
        )

    def looping_note(self) -> str:
        """Words for the seeds whose greedy policy loops, else "": every episode cut
        by a time limit longer than the number of states, so some state recurred."""
        result, evaluation = self.result, self.evaluation
        if getattr(result, "discretizer", None) is not None:  # not a table of states
            return ""
        ended = np.asarray(evaluation.terminated, dtype=bool).any(axis=1)
        seeds = [result.seeds[i] for i in np.flatnonzero(~ended)]  # never ended
        limit = int(evaluation.lengths.max())
        if not seeds or limit <= np.shape(result.q)[1]:
            return ""
        who = (
            "on every seed"
            if len(seeds) == len(result.seeds)
            else f"on seed{'s' * (len(seeds) > 1)} {_listed(seeds)}"
        )
        return (
            f"{who} the greedy policy never reaches the goal: it loops until the "
            f"{limit:,}-step limit"
        )


def _listed(items: Sequence[object]) -> str:
    """``1``, ``1 and 3``, ``0, 1 and 3``."""
    words = [str(item) for item in items]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def run_experiment(
    env_id: str,
    config: QLearningConfig,
    seeds: int | Sequence[int] = DEFAULT_SEEDS,
    engine: str = "auto",
    eval_episodes: int = DEFAULT_EVAL_EPISODES,
    *,
    env_kwargs: dict | None = None,
    progress: bool | None = None,
) -> Experiment:
    """Train ``config`` on every seed, then evaluate each table greedily for
    ``eval_episodes``; the other arguments are :func:`~rlcourse.engines.train`'s.

    Example:
        >>> cfg = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0,
        ...                       epsilon_start=0.1, epsilon_decay=1.0)
        >>> run_experiment("CliffWalking-v1", cfg, (0, 1), eval_episodes=1
        ...                ).evaluation.returns.shape
        (2, 1)
    """
    start = time.perf_counter()
    result = train(
        env_id, config, seeds, env_kwargs=env_kwargs, engine=engine, progress=progress
    )
    trained = time.perf_counter()
    evaluation = evaluate(result, episodes=eval_episodes, progress=progress)
    return Experiment(
        result=result,
        evaluation=evaluation,
        train_seconds=trained - start,
        evaluate_seconds=time.perf_counter() - trained,
    )


def result_key(
    env_id: str,
    config: QLearningConfig,
    seeds: Sequence[int],
    eval_episodes: int,
    engine: str,
    env_kwargs: dict | None = None,
) -> tuple:
    """Everything a result depends on, as a hashable key (``env_kwargs`` by
    content: two maps that differ in one cell get two keys).

    Example:
        >>> from rlcourse.core.environments import config_for
        >>> cfg = config_for("CartPole-v1")
        >>> result_key("CartPole-v1", cfg, (0, 1), 20, "auto") == result_key(
        ...     "CartPole-v1", cfg, [0, 1], 20, "auto")
        True
    """
    kwargs = content_key(check_env_kwargs(env_kwargs))  # as gym.make gets them
    seeds = tuple(int(s) for s in seeds)
    return (env_id, kwargs, config, seeds, int(eval_episodes), engine)


def content_key(value: Any) -> Hashable:
    """A hashable key equal for equal contents, and only for them.

    Each value is tagged with its type (``1``, ``1.0`` and ``True`` differ); a
    float is keyed by its ``repr`` (``-0.0`` is not ``0.0``), a numpy array by
    its dtype, shape and SHA-256; anything unknown by a key equal to no other.

    Example:
        >>> import numpy as np
        >>> content_key({"desc": np.array([b"SF", b"HG"])}) == content_key(
        ...     {"desc": np.array([b"SF", b"HG"])})
        True
        >>> content_key(1) == content_key(1.0), content_key(0.1) == content_key(0.1)
        (False, True)
    """
    if isinstance(value, (np.generic, np.ndarray)) and value.dtype != object:
        digest = hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest()
        return (type(value).__name__, value.dtype.str, np.shape(value), digest)
    if isinstance(value, np.ndarray):  # of Python objects: keyed one by one
        return ("ndarray", "object", value.shape, content_key(value.tolist()))
    if isinstance(value, float):
        return ("float", repr(value))
    if value is None or isinstance(value, (int, str, bytes)):  # bool is an int
        return (type(value).__name__, value)
    if isinstance(value, (list, tuple)):  # gym.make takes either alike
        return ("sequence", tuple(content_key(item) for item in value))
    if isinstance(value, dict):
        items = [(content_key(k), content_key(v)) for k, v in value.items()]
        return ("dict", tuple(sorted(items, key=repr)))
    return ("unkeyed", object())  # equal to no other key
