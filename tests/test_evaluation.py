import dataclasses
import os
import signal
import warnings

import numpy as np
import pytest

from rlcourse import fast
from rlcourse.core.config import QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import DEFAULT_MAX_STEPS, config_for
from rlcourse.core.evaluation import Evaluation
from rlcourse.engines import CrossCheckError, evaluate, evaluate_tables, train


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
    zero = dataclasses.replace(result, q=np.zeros_like(result.q))
    lake = train("FrozenLake-v1", QLearningConfig(episodes=1), seeds=(0, 1, 2))
    lake = dataclasses.replace(lake, q=np.zeros_like(lake.q))
    evaluation = evaluate(lake, episodes=20)
    # Same (all-zero) table and same evaluation seed: identical episodes.
    assert (evaluation.returns == evaluation.returns[0]).all()
    assert evaluate(zero, episodes=1).lengths.tolist() == [[DEFAULT_MAX_STEPS]] * 2


def test_an_environment_without_a_time_limit_is_capped():
    # A zero table walks "up" (action 0) into the wall forever: the cap ends it.
    result = cliff_result(seeds=(0,))
    stuck = dataclasses.replace(result, q=np.zeros_like(result.q))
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
        ({"engine": "slow"}, ValueError, "`engine` must be one of"),
        ({"referee_episodes": 0}, ValueError, "`referee_episodes` must be an int"),
    ],
)
def test_bad_arguments_are_named(kwargs, error, message):
    lake = train("FrozenLake-v1", QLearningConfig(episodes=1))
    with pytest.raises(error, match=message):
        evaluate(lake, **kwargs)


def test_only_training_results_are_evaluated():
    with pytest.raises(TypeError, match="TrainingResult"):
        evaluate(np.zeros((16, 4)))


def short_cartpole(seeds=(0, 1, 2)):
    cfg = dataclasses.replace(config_for("CartPole-v1"), episodes=300)
    return train("CartPole-v1", cfg, seeds=seeds)


@pytest.mark.parametrize("make", [cliff_result, short_cartpole], ids=["cliff", "pole"])
def test_auto_plays_on_the_fast_engine_and_equals_the_real_environment(make):
    result = make()
    auto = evaluate(result, episodes=7)
    real = evaluate(result, episodes=7, engine="gymnasium")
    assert (auto.engine, auto.referee_episodes) == ("fast", 1)
    assert (real.engine, real.referee_episodes) == ("gymnasium", 7)
    np.testing.assert_array_equal(auto.returns, real.returns)
    np.testing.assert_array_equal(auto.lengths, real.lengths)
    np.testing.assert_array_equal(auto.terminated, real.terminated)
    assert "replayed on gym.make: identical" in auto.referee


@pytest.mark.parametrize("field", [0, 1, 2], ids=["return", "length", "ending"])
def test_a_wrong_fast_result_is_caught_by_the_referee(monkeypatch, field):
    result = short_cartpole(seeds=(0, 1))
    honest = fast.evaluate_greedy

    def wrong(*args, **kwargs):
        run = [array.copy() for array in honest(*args, **kwargs)]
        run[field][1, 0] = not run[field][1, 0] if field == 2 else run[field][1, 0] + 1
        return fast.FastEvaluation(*run)

    monkeypatch.setattr(fast, "evaluate_greedy", wrong)
    name = ["return", "length", "terminated"][field]
    with pytest.raises(CrossCheckError, match=f"table 1, episode 0 has {name}"):
        evaluate(result, episodes=3)


def test_the_referee_replays_as_many_episodes_as_asked(monkeypatch):
    result = short_cartpole(seeds=(0,))
    honest = fast.evaluate_greedy

    def wrong_third(*args, **kwargs):
        run = [array.copy() for array in honest(*args, **kwargs)]
        run[0][0, 2] += 1.0
        return fast.FastEvaluation(*run)

    monkeypatch.setattr(fast, "evaluate_greedy", wrong_third)
    assert evaluate(result, episodes=5, referee_episodes=2).referee_episodes == 2
    with pytest.raises(CrossCheckError, match="episode 2"):
        evaluate(result, episodes=5, referee_episodes=3)


def test_evaluate_tables_takes_bare_tables():
    q = np.zeros((48, 4))
    q[36, 0] = 1.0  # up from the start,
    q[24:35, 1] = 1.0  # right along the row above the cliff,
    q[35, 2] = 1.0  # and down into the goal: 13 steps
    evaluation = evaluate_tables(q, "CliffWalking-v1", episodes=2)
    assert evaluation.returns.tolist() == [[-13.0, -13.0]]
    assert evaluation.seeds == (0,)
    pole = short_cartpole(seeds=(4, 5))
    tables = evaluate_tables(pole.q, "CartPole-v1", pole.discretizer, seeds=(4, 5))
    np.testing.assert_array_equal(tables.returns, evaluate(pole).returns)


@pytest.mark.parametrize(
    ("q", "env_id", "disc", "error", "message"),
    [
        (np.zeros((48, 7)), "CliffWalking-v1", None, ValueError, "48, 4"),
        (np.zeros((10, 2)), "CartPole-v1", None, TypeError, "pass the `discretizer`"),
        (np.zeros((16, 4)), "FrozenLake-v1", Discretizer([0], [1], 4), ValueError,
         "discretizer=None"),
        (np.zeros(5), "FrozenLake-v1", None, ValueError, "shape"),
        (np.full((16, 4), np.nan), "FrozenLake-v1", None, ValueError, "NaN"),
        (np.zeros((16, 4), dtype=object), "FrozenLake-v1", None, TypeError, "dtype"),
    ],
)  # fmt: skip
def test_evaluate_tables_refuses_tables_that_do_not_fit(
    q, env_id, disc, error, message
):
    with pytest.raises(error, match=message):
        evaluate_tables(q, env_id, disc, engine="gymnasium")


def test_no_time_limit_is_refused_on_every_engine_instead_of_hanging():
    stuck = cliff_result(seeds=(0,))
    stuck = dataclasses.replace(
        stuck, q=np.zeros_like(stuck.q), env_kwargs={"max_episode_steps": None}
    )
    for engine in ("auto", "gymnasium"):
        with pytest.raises(ValueError, match="no time limit"):
            evaluate(stuck, episodes=1, engine=engine)
    with pytest.raises(ValueError, match="max_episode_steps=None has no time limit"):
        evaluate(stuck, episodes=1, engine="fast")


def test_a_random_frozenlake_map_is_refused_instead_of_evaluated():
    # A hand-built result, or a file from elsewhere, must not be judged on a
    # map drawn afresh for the evaluation.
    with pytest.raises(ValueError, match="draws a new random map"):
        evaluate_tables(
            np.zeros((16, 4)), "FrozenLake-v1", env_kwargs={"map_name": None}
        )


def test_standard_errors_are_each_seeds_std_over_root_episodes():
    returns = np.array([[1.0, 2.0, 3.0, 6.0], [5.0, 5.0, 5.0, 5.0]])
    result = Evaluation(
        returns, np.ones_like(returns), np.ones(returns.shape, bool), (0, 1), "X", None
    )
    first = np.sqrt(((returns[0] - 3.0) ** 2).sum() / 3) / 2  # ddof=1, sqrt(4)
    np.testing.assert_allclose(result.standard_errors, [first, 0.0], rtol=1e-15)


def test_one_episode_has_no_standard_error():
    result = Evaluation(
        np.array([[1.0], [2.0]]),
        np.ones((2, 1)),
        np.ones((2, 1), bool),
        (0, 1),
        "X",
        None,
    )
    assert np.isnan(result.standard_errors).all()


def test_nan_rewards_on_both_engines_are_no_disagreement():
    """NaN != NaN, but the same NaN return on both engines is agreement."""
    nan_on_ice = (1, 0, np.nan)  # rewards for the goal, a hole, a frozen tile
    kwargs = {"map_name": "4x4", "is_slippery": False, "reward_schedule": nan_on_ice}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Gymnasium's checker: "reward is a NaN"
        result = evaluate_tables(
            np.zeros((16, 4)), "FrozenLake-v1", env_kwargs=kwargs, episodes=3
        )
    assert result.engine == "fast" and result.referee_episodes == 1
    assert np.isnan(result.returns).all()  # left, forever, on frozen ice: NaN each step
    assert (result.lengths == 100).all()


def test_a_nan_against_a_number_is_still_a_disagreement(monkeypatch):
    real = fast.evaluate_greedy

    def nan_return(*args, **kwargs):
        run = real(*args, **kwargs)
        run.returns[0, 0] = np.nan
        return run

    monkeypatch.setattr(fast, "evaluate_greedy", nan_return)
    with pytest.raises(CrossCheckError, match="return nan on the fast engine"):
        evaluate_tables(np.zeros((48, 4)), "CliffWalking-v1", episodes=2)


def test_a_retired_id_is_evaluated_as_its_successor_with_a_warning():
    with pytest.warns(UserWarning, match="Taxi-v3 is retired.*Taxi-v4"):
        result = evaluate_tables(np.zeros((500, 6)), "Taxi-v3", episodes=2)
    assert result.env_id == "Taxi-v4"
    assert result.threshold == 8.0


def test_max_episode_steps_beyond_int64_is_refused_by_name():
    kwargs = {"max_episode_steps": 2**63}
    for engine in ("fast", "gymnasium"):
        with pytest.raises(
            ValueError, match=r"max_episode_steps'\]` must be an int in \[1, 2\*\*63"
        ):
            evaluate_tables(
                np.zeros((16, 4)), "FrozenLake-v1", env_kwargs=kwargs, engine=engine
            )


def test_no_max_episode_steps_means_the_specs_limit_on_the_fast_engine():
    kwargs = {"max_episode_steps": None}
    on_fast = evaluate_tables(
        np.zeros((16, 4)), "FrozenLake-v1", env_kwargs=kwargs, episodes=3, engine="fast"
    )
    on_gym = evaluate_tables(
        np.zeros((16, 4)), "FrozenLake-v1", env_kwargs=kwargs, episodes=3,
        engine="gymnasium",
    )  # fmt: skip
    assert on_fast.lengths.max() <= 100
    np.testing.assert_array_equal(on_fast.lengths, on_gym.lengths)


def test_an_interrupted_fast_evaluation_raises_keyboard_interrupt_promptly(
    ctrl_c_raises,
):
    """Ctrl-C while the fast engine plays: it stops after the running chunk.

    The interrupt is a real SIGINT, sent as the first chunk starts; the
    evaluation asked for far more episodes than one chunk holds.
    """
    from rlcourse.fast import parallel

    played = []
    real = parallel.toytext.evaluate_episodes

    def counting(*args):
        if not played:
            os.kill(os.getpid(), signal.SIGINT)
        played.append(args[-1].size)
        real(*args)

    episodes = 1_000_000  # of 20 steps each: seconds, where a chunk is 8 at first
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(parallel.toytext, "evaluate_episodes", counting)
        with pytest.raises(KeyboardInterrupt):
            evaluate_tables(
                np.zeros((48, 4)), "CliffWalking-v1", episodes=episodes,
                env_kwargs={"max_episode_steps": 20},
            )  # fmt: skip
    assert 0 < sum(played) < episodes / 10


def test_the_repr_gives_the_means_to_about_three_digits():
    # Issue: "mean=0.9" beside an exact 0.886.
    returns = np.array([[1.0, 1.0, 0.658], [0.886, 0.886, 0.886], [-1000.0] * 3])
    e = Evaluation(
        returns, np.ones((3, 3)), np.ones((3, 3), bool), (0, 1, 2), "Env", 0.7
    )
    text = repr(e)
    assert f"mean={e.mean:.3g}, seed_means=[0.886, 0.886, -1000]" in text
    assert "solved=2/3" in text
