"""Tile-coded Q-learning: the fast engine against the reference loop on gym.make,
and one tiling against today's grid of bins, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rlcourse import fast
from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import (
    CARTPOLE_BOUNDS,
    config_for,
    make_env,
    unsupported_reason,
)
from rlcourse.core.exploration import agent_rng, epsilon_schedule
from rlcourse.core.tiles import TileCoder
from rlcourse.core.training import train_one_tile_episode
from rlcourse.engines import CrossCheckError, evaluate, evaluate_tables, train
from rlcourse.storage import load, save

needs_numba = pytest.mark.skipif(not fast.available(), reason="numba is not installed")

MOUNTAINCAR = QLearningConfig(
    episodes=200,
    alpha=0.5,
    gamma=1.0,
    epsilon_start=0.1,  # some exploration, so the agent's draws matter
    epsilon_end=0.0,
    epsilon_decay=0.99,
    bins=6,
    tilings=8,
)
CARTPOLE = dataclasses.replace(
    config_for("CartPole-v1"), episodes=200, bins=(3, 3, 6, 6), tilings=4
)


def assert_identical(a, b):
    assert np.array_equal(a.q, b.q)
    assert np.array_equal(a.returns, b.returns)
    assert np.array_equal(a.lengths, b.lengths)
    assert a.steps == b.steps


@needs_numba
@pytest.mark.parametrize(
    ("env_id", "config"), [("MountainCar-v0", MOUNTAINCAR), ("CartPole-v1", CARTPOLE)]
)
def test_the_fast_tile_engine_matches_the_reference_bit_for_bit(env_id, config):
    reference = train(env_id, config, seeds=(0, 3), engine="gymnasium")
    compiled = train(env_id, config, seeds=(0, 3), engine="fast")
    assert compiled.engine == "fast" and reference.engine == "gymnasium"
    assert reference.q.shape == (
        2,
        compiled.discretizer.n_features,
        reference.q.shape[2],
    )
    assert_identical(reference, compiled)
    assert reference.returns.std() > 0  # it learned something that varies


@needs_numba
def test_optimistic_zero_weights_and_epsilon_0_match_too():
    # Ties between the summed values are broken at random, by both engines.
    config = dataclasses.replace(MOUNTAINCAR, epsilon_start=0.0, episodes=100)
    reference = train("MountainCar-v0", config, seeds=(1,), engine="gymnasium")
    assert_identical(
        reference, train("MountainCar-v0", config, seeds=(1,), engine="fast")
    )


@needs_numba
def test_a_long_time_limit_is_honoured_by_both_engines():
    config = dataclasses.replace(MOUNTAINCAR, episodes=20, epsilon_start=0.0)
    kwargs = {"max_episode_steps": 5000}
    reference = train(
        "MountainCar-v0", config, 2, env_kwargs=kwargs, engine="gymnasium"
    )
    compiled = train("MountainCar-v0", config, 2, env_kwargs=kwargs, engine="fast")
    assert_identical(reference, compiled)
    assert reference.lengths.max() > 200  # beyond the usual limit


@needs_numba
def test_results_do_not_depend_on_the_other_seeds_or_the_chunks():
    config = dataclasses.replace(MOUNTAINCAR, episodes=60)
    both = train("MountainCar-v0", config, seeds=(4, 5))
    alone = train("MountainCar-v0", config, seeds=(5,))
    assert np.array_equal(both.q[1], alone.q[0])
    coder = both.discretizer
    run = fast.train_seeds(
        "MountainCar-v0", {}, config, (5,), coder, epsilon_schedule(config),
        chunk_seconds=1e-9,
    )  # fmt: skip
    assert np.array_equal(run.q[0], alone.q[0])


def test_q_init_gives_each_weight_its_share():
    config = dataclasses.replace(MOUNTAINCAR, episodes=1, q_init=-8.0)
    result = train("MountainCar-v0", config, engine="gymnasium")
    untouched = result.q[0][np.all(result.q[0] == result.q[0][-1], axis=1)]
    assert (untouched == -1.0).all()  # -8 / 8 tilings


# --- one tiling is the grid --------------------------------------------------


@pytest.mark.parametrize("env_id", ["CartPole-v1", "MountainCar-v0"])
def test_tilings_1_is_the_default_and_the_tables_are_unchanged(env_id):
    preset = dataclasses.replace(config_for(env_id), episodes=150)
    fields = {f.name: getattr(preset, f.name) for f in dataclasses.fields(preset)}
    del fields["tilings"]
    without = QLearningConfig(**fields)  # a config made without the field
    assert without.tilings == 1 and without == preset
    for engine in ("gymnasium", "fast") if fast.available() else ("gymnasium",):
        a = train(env_id, without, seeds=(0, 1), engine=engine)
        b = train(env_id, dataclasses.replace(preset, tilings=1), (0, 1), engine=engine)
        assert_identical(a, b)
        assert not isinstance(b.discretizer, TileCoder)  # the grid's own path


@pytest.mark.parametrize("env_id", ["CartPole-v1", "MountainCar-v0"])
def test_the_tile_loop_with_one_tiling_is_the_table_loop(env_id):
    """The generalised update reduces to Q-learning: one feature per state."""
    config = dataclasses.replace(config_for(env_id), episodes=40)
    grid = train(env_id, config, seeds=(7,), engine="gymnasium")
    env = make_env(env_id)
    env.action_space.seed(7)
    coder = TileCoder(
        grid.discretizer.low, grid.discretizer.high, grid.discretizer.bins
    )
    weights = np.full_like(grid.q[0], config.q_init)
    rng, epsilons = agent_rng(7), epsilon_schedule(config)
    returns = [
        train_one_tile_episode(
            env, coder, weights, epsilons[k], config.alpha, config.gamma, rng,
            seed=7 if k == 0 else None,
        )[0]
        for k in range(config.episodes)
    ]  # fmt: skip
    assert np.array_equal(weights, grid.q[0])
    assert np.array_equal(returns, grid.returns[0])


@needs_numba
@pytest.mark.parametrize("env_id", ["CartPole-v1", "MountainCar-v0"])
def test_the_tile_kernel_with_one_tiling_is_the_table_kernel(env_id):
    config = dataclasses.replace(config_for(env_id), episodes=150)
    grid = train(env_id, config, seeds=(2,), engine="fast")
    coder = TileCoder(
        grid.discretizer.low, grid.discretizer.high, grid.discretizer.bins
    )
    spec = fast.PHYSICS[env_id]
    weights = np.full_like(grid.q[0], config.q_init)
    returns = np.zeros(config.episodes)
    lengths = np.zeros(config.episodes, dtype=np.int64)
    fast.tiles.train_tile_episodes(
        spec.code, spec.time_limit, fast.tiles.pack_tilings(coder), weights,
        np.random.default_rng(2), agent_rng(2), epsilon_schedule(config), 0,
        config.episodes, config.alpha, config.gamma, False, returns, lengths,
    )  # fmt: skip
    assert np.array_equal(weights, grid.q[0])
    assert np.array_equal(returns, grid.returns[0])
    assert np.array_equal(lengths, grid.lengths[0])


# --- evaluation and storage --------------------------------------------------


@needs_numba
def test_evaluate_is_refereed_on_gym_make_for_tiles():
    result = train(
        "MountainCar-v0", dataclasses.replace(MOUNTAINCAR, episodes=100), (0, 1)
    )
    fast_eval = evaluate(result, episodes=4)
    real_eval = evaluate(result, episodes=4, engine="gymnasium")
    assert fast_eval.engine == "fast" and fast_eval.referee_episodes == 1
    assert np.array_equal(fast_eval.returns, real_eval.returns)
    assert np.array_equal(fast_eval.terminated, real_eval.terminated)
    # A wrong weight array is caught by shape, a tampered engine by the referee.
    with pytest.raises(ValueError, match="must have shape"):
        evaluate_tables(result.q[:, :-1], "MountainCar-v0", result.discretizer)


@needs_numba
def test_the_referee_catches_a_fast_engine_that_differs(monkeypatch):
    result = train("MountainCar-v0", dataclasses.replace(MOUNTAINCAR, episodes=30))
    real = fast.evaluate_greedy

    def off_by_one(*args, **kwargs):
        run = real(*args, **kwargs)
        run.returns[0, 0] += 1.0
        return run

    monkeypatch.setattr(fast, "evaluate_greedy", off_by_one)
    with pytest.raises(CrossCheckError, match="return"):
        evaluate(result, episodes=2)


def test_save_and_load_keep_the_tile_coder(tmp_path):
    result = train("MountainCar-v0", dataclasses.replace(MOUNTAINCAR, episodes=3))
    save(result, tmp_path / "tiles.npz")
    loaded = load(tmp_path / "tiles.npz")
    assert isinstance(loaded.discretizer, TileCoder)
    assert loaded.discretizer == result.discretizer
    assert np.array_equal(loaded.q, result.q) and loaded.config == result.config


def test_load_refuses_weights_of_the_wrong_shape(tmp_path):
    result = train("MountainCar-v0", dataclasses.replace(MOUNTAINCAR, episodes=3))
    wrong = dataclasses.replace(result, q=result.q[:, :-1])
    save(wrong, tmp_path / "wrong.npz")
    with pytest.raises(ValueError, match="do not fit"):
        load(tmp_path / "wrong.npz")


def test_tile_coding_needs_a_box_and_no_omega():
    with pytest.raises(ValueError, match="tiling"):
        train("CliffWalking-v1", QLearningConfig(episodes=2, tilings=4))
    with pytest.raises(ValueError, match="`omega`"):
        QLearningConfig(bins=4, tilings=4, omega=0.8)
    with pytest.raises(ValueError, match="`tilings` must be an int in \\[1, 1_024\\]"):
        QLearningConfig(bins=4, tilings=0)


# --- snapshots and learning progress -----------------------------------------


@needs_numba
@pytest.mark.parametrize("config", [MOUNTAINCAR, config_for("MountainCar-v0")])
def test_a_snapshot_after_n_episodes_is_the_table_of_a_run_of_n(config):
    config = dataclasses.replace(config, episodes=120)
    coder = train("MountainCar-v0", dataclasses.replace(config, episodes=1)).discretizer
    run = fast.train_seeds(
        "MountainCar-v0", {}, config, (0, 1), coder, epsilon_schedule(config),
        snapshots=(30, 75),
    )  # fmt: skip
    assert sorted(run.snapshots) == [30, 75]
    for n in (30, 75):
        short = train("MountainCar-v0", dataclasses.replace(config, episodes=n), (0, 1))
        assert np.array_equal(run.snapshots[n], short.q)
    assert np.array_equal(run.q, train("MountainCar-v0", config, (0, 1)).q)
    with pytest.raises(ValueError, match="`snapshots`"):
        fast.train_seeds("MountainCar-v0", {}, config, (0,), coder,
                         epsilon_schedule(config), snapshots=(121,))  # fmt: skip


@needs_numba
def test_learning_progress_judges_each_checkpoint_like_evaluate():
    from rlcourse.engines import learning_progress

    config = dataclasses.replace(MOUNTAINCAR, episodes=1)
    progress = learning_progress("MountainCar-v0", config, (0, 1), (40, 20), episodes=5)
    assert progress.episodes == (20, 40) and progress.seed_means.shape == (2, 2)
    short = train("MountainCar-v0", dataclasses.replace(config, episodes=40), (0, 1))
    assert np.array_equal(
        progress.seed_means[1], evaluate(short, episodes=5).seed_means
    )
    assert progress.first_at(0.0) is None


@needs_numba
def test_the_grid_too_runs_fast_with_a_longer_time_limit():
    assert unsupported_reason("MountainCar-v0", {"max_episode_steps": 1000}) is None
    assert unsupported_reason(
        "MountainCar-v0", {"max_episode_steps": 1000, "goal_velocity": 0.1}
    )
    config = dataclasses.replace(config_for("MountainCar-v0"), episodes=5)
    kwargs = {"max_episode_steps": 3000}
    reference = train(
        "MountainCar-v0", config, 0, env_kwargs=kwargs, engine="gymnasium"
    )
    compiled = train("MountainCar-v0", config, 0, env_kwargs=kwargs, engine="fast")
    assert_identical(reference, compiled)
    assert reference.lengths.max() > 200
    assert np.array_equal(
        evaluate(compiled, episodes=2).returns,
        evaluate(compiled, episodes=2, engine="gymnasium").returns,
    )


@needs_numba
def test_ctrl_c_keeps_the_finished_tile_episodes_also_across_snapshots():
    calls = []

    def interrupt_on_fourth_chunk(n):
        calls.append(n)
        if len(calls) == 4:
            raise KeyboardInterrupt

    config = dataclasses.replace(MOUNTAINCAR, episodes=300)
    coder = train("MountainCar-v0", dataclasses.replace(config, episodes=1)).discretizer
    run = fast.train_seeds(
        "MountainCar-v0", {}, config, (0, 1), coder, epsilon_schedule(config),
        on_chunk=interrupt_on_fourth_chunk, chunk_seconds=1e-6, snapshots=(10,),
    )  # fmt: skip
    done = run.episodes_done
    assert 10 < done < 300 and sum(calls) == 2 * done
    assert sorted(run.snapshots) == [10]
    full = train("MountainCar-v0", dataclasses.replace(config, episodes=done), (0, 1))
    assert np.array_equal(run.q, full.q) and np.array_equal(run.returns, full.returns)


def test_tile_weights_too_large_are_refused_before_allocation():
    config = QLearningConfig(episodes=1, bins=40, low=CARTPOLE_BOUNDS[0],
                             high=CARTPOLE_BOUNDS[1], tilings=64)  # fmt: skip
    with pytest.raises(ValueError, match="64 seeds|GiB"):
        train("CartPole-v1", config, seeds=range(64))
