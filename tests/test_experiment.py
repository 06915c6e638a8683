"""Tests for rlcourse.experiment: train on every seed, evaluate, say who played."""

from __future__ import annotations

import numpy as np
import pytest

from rlcourse import fast
from rlcourse.engines import evaluate, train
from rlcourse.experiment import Experiment, run_experiment
from tests.configs import CARTPOLE, CLIFF

needs_fast = pytest.mark.skipif(not fast.available(), reason="numba is not available")


def test_run_experiment_trains_and_evaluates_every_seed():
    experiment = run_experiment(
        "CliffWalking-v1", CLIFF, seeds=(3, 4), engine="gymnasium", eval_episodes=2
    )
    assert isinstance(experiment, Experiment)
    assert experiment.result.seeds == experiment.evaluation.seeds == (3, 4)
    assert experiment.result.returns.shape == (2, 40)
    assert experiment.evaluation.returns.shape == (2, 2)
    assert experiment.train_seconds > 0 and experiment.evaluate_seconds > 0


def test_one_int_is_one_seed():
    experiment = run_experiment("CliffWalking-v1", CLIFF, seeds=5, eval_episodes=1)
    assert experiment.result.seeds == (5,)


def test_the_evaluation_is_what_evaluate_gives_for_the_training():
    experiment = run_experiment(
        "CartPole-v1", CARTPOLE, seeds=(0, 1), engine="gymnasium", eval_episodes=3
    )
    again = train("CartPole-v1", CARTPOLE, seeds=(0, 1), engine="gymnasium")
    np.testing.assert_array_equal(experiment.result.q, again.q)  # seeded
    real = evaluate(again, episodes=3, engine="gymnasium")
    np.testing.assert_array_equal(experiment.evaluation.returns, real.returns)
    np.testing.assert_array_equal(experiment.evaluation.lengths, real.lengths)


@needs_fast
def test_the_fast_engine_plays_and_the_real_env_referees():
    experiment = run_experiment("CartPole-v1", CARTPOLE, seeds=(0, 1), eval_episodes=3)
    assert experiment.result.engine == "fast"
    assert experiment.evaluation.engine == "fast"
    assert experiment.evaluation.referee_episodes >= 1
    summary = experiment.summary()
    assert summary.startswith("trained 2 seeds x 20 episodes; greedy mean ")
    assert " over 3 episodes per seed, " in summary
    assert "replayed on gym.make: identical" in experiment.evaluation.referee


def test_the_summary_counts_solved_seeds_against_the_threshold():
    experiment = run_experiment(
        "CartPole-v1", CARTPOLE, seeds=(0, 1, 2), engine="gymnasium", eval_episodes=1
    )
    solved = int((experiment.evaluation.seed_means >= 475).sum())
    assert experiment.summary().endswith(f", {solved}/3 seeds ≥ 475")
    cliff = run_experiment("CliffWalking-v1", CLIFF, seeds=0, eval_episodes=1)
    assert "seeds ≥" not in cliff.summary()  # CliffWalking has no threshold
    assert "1 seed x 40 episodes" in cliff.summary()
