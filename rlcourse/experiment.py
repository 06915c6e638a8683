"""One experiment: train a configuration on several seeds, then evaluate it.

What an explorer runs at every slider change, without widgets:
:func:`run_experiment` trains and evaluates, timing both parts.

Example:
    >>> from rlcourse.config import QLearningConfig
    >>> cfg = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0,
    ...                       epsilon_start=0.1, epsilon_decay=1.0)
    >>> experiment = run_experiment("CliffWalking-v1", cfg, seeds=(0, 1),
    ...                             eval_episodes=1)
    >>> experiment.evaluation.returns.shape
    (2, 1)
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

from rlcourse.config import QLearningConfig
from rlcourse.evaluation import Evaluation, evaluate
from rlcourse.training import TrainingResult, train

#: The seeds an experiment (and an explorer) trains, and the greedy evaluation
#: episodes per seed, unless told otherwise.
DEFAULT_SEEDS = (0, 1, 2, 3)
DEFAULT_EVAL_EPISODES = 20


@dataclasses.dataclass(frozen=True, eq=False)
class Experiment:
    """One training run over several seeds, and its greedy evaluation.

    Attributes:
        result, evaluation: What :func:`~rlcourse.training.train` and
            :func:`~rlcourse.evaluation.evaluate` returned.
        train_seconds, evaluate_seconds: The wall time of each call.
    """

    result: TrainingResult
    evaluation: Evaluation
    train_seconds: float = 0.0
    evaluate_seconds: float = 0.0

    def summary(self) -> str:
        """One line: what was trained, the greedy result, and who played it.

        For example ``trained 4 seeds x 2000 episodes (fast engine); greedy mean
        500.0 over 20 episodes per seed, 4/4 seeds >= 475 (fast engine; 1 of
        20 episodes per seed replayed on gym.make: identical)``.
        """
        result, evaluation = self.result, self.evaluation
        n = len(result.seeds)
        episodes = evaluation.returns.shape[1]
        line = (
            f"trained {n} seed{'s' * (n > 1)} x {result.episodes} episodes "
            f"({result.engine} engine); greedy mean {evaluation.mean:.1f} over "
            f"{episodes} episode{'s' * (episodes > 1)} per seed"
        )
        if evaluation.threshold is not None:
            line += (
                f", {int(evaluation.solved.sum())}/{n} seeds >= "
                f"{evaluation.threshold:g}"
            )
        return f"{line} ({evaluation.referee})"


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
    """Train ``config`` on every seed, then evaluate each table greedily.

    Args:
        env_id, config, seeds, engine, env_kwargs, progress: As in
            :func:`~rlcourse.training.train` (progress also for the evaluation).
        eval_episodes: Greedy evaluation episodes per seed.

    Returns:
        An :class:`Experiment`, evaluated on :func:`~rlcourse.evaluation.evaluate`'s
        default engine (refereed by the real environment).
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
