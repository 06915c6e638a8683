import numpy as np
import pytest

from rlcourse.config import QLearningConfig
from rlcourse.environments import DEFAULT_MAX_STEPS
from rlcourse.evaluation import Evaluation, evaluate
from rlcourse.training import train


def cliff_result(seeds=(0, 1)):
    cfg = QLearningConfig(
        episodes=200,
        alpha=0.5,
        gamma=1.0,
        epsilon_start=0.1,
        epsilon_end=0.1,
        epsilon_decay=1.0,
    )
    return train("CliffWalking-v1", cfg, seeds=seeds)


def test_greedy_cliff_walking_takes_the_optimal_path():
    evaluation = evaluate(cliff_result(), episodes=3)
    assert isinstance(evaluation, Evaluation)
    assert evaluation.returns.shape == (2, 3)
    assert (evaluation.returns == -13).all()
    assert evaluation.mean == -13 and evaluation.std == 0
    assert evaluation.threshold is None
    assert not evaluation.solved.any()


def test_the_threshold_is_v1s_not_v0s():
    result = train(
        "CartPole-v1",
        QLearningConfig(
            episodes=1, bins=(1, 1, 2, 2), low=(-1, -1, -1, -1), high=(1, 1, 1, 1)
        ),
        engine="gymnasium",
    )
    assert evaluate(result, episodes=1).threshold == 475.0


def test_every_table_meets_the_same_starting_states():
    result = cliff_result()
    zero = result.__class__(**{**result.__dict__, "q": np.zeros_like(result.q)})
    lake = train("FrozenLake-v1", QLearningConfig(episodes=1), seeds=(0, 1, 2))
    lake = lake.__class__(**{**lake.__dict__, "q": np.zeros_like(lake.q)})
    evaluation = evaluate(lake, episodes=20)
    # Same (all-zero) table and same evaluation seed: identical episodes.
    assert (evaluation.returns == evaluation.returns[0]).all()
    assert evaluate(zero, episodes=1).lengths.tolist() == [[DEFAULT_MAX_STEPS]] * 2


def test_an_environment_without_a_time_limit_is_capped():
    # A zero table walks "up" (action 0) into the wall forever: the cap ends it.
    result = cliff_result(seeds=(0,))
    stuck = result.__class__(**{**result.__dict__, "q": np.zeros_like(result.q)})
    evaluation = evaluate(stuck, episodes=1)
    assert evaluation.lengths[0, 0] == DEFAULT_MAX_STEPS
    assert evaluation.returns[0, 0] == -DEFAULT_MAX_STEPS
    assert not evaluation.terminated[0, 0]


def test_evaluation_is_deterministic_and_depends_on_its_seed():
    lake = train("FrozenLake-v1", QLearningConfig(episodes=500), seeds=(0,))
    a = evaluate(lake, episodes=50, seed=1)
    b = evaluate(lake, episodes=50, seed=1)
    c = evaluate(lake, episodes=50, seed=2)
    np.testing.assert_array_equal(a.returns, b.returns)
    assert not np.array_equal(a.lengths, c.lengths)


def test_solved_compares_each_seed_mean_with_the_threshold():
    lake = train("FrozenLake-v1", QLearningConfig(episodes=1), seeds=(0, 1))
    evaluation = evaluate(lake, episodes=2)
    fake = Evaluation(
        returns=np.array([[1.0, 1.0], [0.0, 1.0]]),
        lengths=evaluation.lengths,
        terminated=evaluation.terminated,
        seeds=(0, 1),
        env_id="FrozenLake-v1",
        threshold=0.7,
    )
    assert fake.solved.tolist() == [True, False]
    assert fake.seed_means.tolist() == [1.0, 0.5]
    assert "solved=1/2" in repr(fake)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"episodes": 0}, ValueError, "`episodes` must be an int >= 1, got 0"),
        ({"seed": -3}, ValueError, "`seed` must be an int >= 0"),
        ({"engine": "auto"}, ValueError, "`engine` must be 'gymnasium' or 'fast'"),
    ],
)
def test_bad_arguments_are_named(kwargs, error, message):
    lake = train("FrozenLake-v1", QLearningConfig(episodes=1))
    with pytest.raises(error, match=message):
        evaluate(lake, **kwargs)


def test_only_training_results_are_evaluated():
    with pytest.raises(TypeError, match="TrainingResult"):
        evaluate(np.zeros((16, 4)))
