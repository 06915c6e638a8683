"""Tests for rlcourse.experiment: train on every seed, evaluate, say who played."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rlcourse import fast
from rlcourse.engines import evaluate, train
from rlcourse.experiment import Experiment, _listed, run_experiment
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


@pytest.fixture(scope="module")
def looping():
    """CliffWalking after 40 episodes at alpha 0.5: both greedy walks go
    round until the 1,000-step limit."""
    experiment = run_experiment("CliffWalking-v1", CLIFF, (0, 1), "auto", 1)
    assert experiment.evaluation.seed_means.tolist() == [-1000.0, -1000.0]
    return experiment


def test_the_students_line_says_what_was_trained_how_it_scored_and_why(looping):
    assert looping.summary() == (
        "trained 2 seeds x 40 episodes; greedy mean -1,000 over 1 episode per "
        "seed; on every seed the greedy policy never reaches the goal: it loops "
        "until the 1,000-step limit"
    )


def test_the_loop_is_read_from_the_evaluation_not_from_the_return(looping):
    evaluation = dataclasses.replace(
        looping.evaluation,
        returns=np.full((2, 1), -37.0),  # falls: a return unlike -1000
        lengths=np.full((2, 1), 250),
        terminated=np.array([[True], [False]]),
    )
    experiment = dataclasses.replace(looping, evaluation=evaluation)
    assert experiment.looping_note() == (
        "on seed 1 the greedy policy never reaches the goal: it loops until the "
        "250-step limit"
    )
    arrived = dataclasses.replace(evaluation, terminated=np.ones((2, 1), bool))
    assert dataclasses.replace(looping, evaluation=arrived).looping_note() == ""


def test_a_time_limit_reached_in_a_continuous_world_is_no_loop():
    # CartPole's 500 steps are a success, and a box has no states to revisit.
    experiment = run_experiment("CartPole-v1", CARTPOLE, (0,), "auto", 1)
    experiment = dataclasses.replace(
        experiment,
        evaluation=dataclasses.replace(
            experiment.evaluation,
            lengths=np.full((1, 1), 500),
            terminated=np.zeros((1, 1), bool),
        ),
    )
    assert experiment.looping_note() == ""
    assert "≥ 475" in experiment.summary()


def test_seeds_are_listed_in_words():
    assert [_listed(s) for s in ([1], [1, 3], [0, 1, 3])] == [
        "1",
        "1 and 3",
        "0, 1 and 3",
    ]
