"""The compiled Dyna-Q (rlcourse.fast.dyna) against the readable one, bit for bit.

Same seed, same world: the same Q-tables, returns and lengths, on the three
mazes (across their change) and on worlds made by gym.make, for Dyna-Q and
Dyna-Q+.
"""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from rlcourse import engines, train
from rlcourse.core import mazes
from rlcourse.core.config import QLearningConfig
from rlcourse.core.dyna import DYNA_MAZE_CONFIG
from rlcourse.core.exploration import epsilon_schedule
from rlcourse.fast import dyna as kernel

mazes.register()


def through_dyna(env_id, config, seeds, **options):
    """Train through Dyna-Q's loop even with ``planning_steps=0`` (train's own path)."""
    return engines._train(env_id, config, seeds, True, **options)


BOOK = dataclasses.replace(DYNA_MAZE_CONFIG, planning_steps=5)
CLIFF = QLearningConfig(
    episodes=30, alpha=0.5, gamma=1.0, epsilon_start=0.1, epsilon_end=0.1,
    epsilon_decay=1.0, planning_steps=5,
)  # fmt: skip
TAXI = QLearningConfig(episodes=30, alpha=0.5, gamma=0.99, epsilon_decay=0.9,
                       planning_steps=5)  # fmt: skip

# (env id, env_kwargs, config, the fewest real steps each seed must take)
WORLDS = [
    ("rlcourse/DynaMaze-v0", None, dataclasses.replace(BOOK, episodes=15), 0),
    # past the change at 1000 and 3000 steps
    ("rlcourse/BlockingMaze-v0", None, dataclasses.replace(BOOK, episodes=60), 1000),
    ("rlcourse/ShortcutMaze-v0", None, dataclasses.replace(BOOK, episodes=250), 3000),
    ("CliffWalking-v1", None, CLIFF, 0),
    ("FrozenLake-v1", {"is_slippery": False}, dataclasses.replace(CLIFF, gamma=0.9), 0),
    ("FrozenLake8x8-v1", {"is_slippery": False}, dataclasses.replace(
        CLIFF, gamma=0.9, episodes=100, q_init=1.0), 0),  # optimism explores
    ("Taxi-v4", None, TAXI, 0),  # random starts: the world's own stream
]  # fmt: skip
IDS = [f"{w[0]}{'-' + str(w[1]) if w[1] else ''}" for w in WORLDS]


def same(a, b):
    assert np.array_equal(a.q, b.q)
    assert np.array_equal(a.returns, b.returns)
    assert np.array_equal(a.lengths, b.lengths)
    assert a.steps == b.steps == int(a.lengths.sum())


@pytest.mark.parametrize("kappa", [None, 1e-3], ids=["Dyna-Q", "Dyna-Q+"])
@pytest.mark.parametrize(("env_id", "env_kwargs", "config", "at_least"), WORLDS,
                         ids=IDS)  # fmt: skip
def test_both_engines_agree_bit_for_bit(env_id, env_kwargs, config, at_least, kappa):
    config = dataclasses.replace(config, kappa=kappa)
    seeds = (0, 7)
    reference = train(env_id, config, seeds, env_kwargs=env_kwargs,
                      engine="gymnasium")  # fmt: skip
    fast = train(env_id, config, seeds, env_kwargs=env_kwargs, engine="fast")
    assert (reference.engine, fast.engine) == ("gymnasium", "fast")
    same(reference, fast)
    assert reference.lengths.sum(axis=1).min() > at_least
    assert (reference.q != config.q_init).any()  # something was learned
    assert reference.returns.any()  # a reward was reached


@pytest.mark.parametrize("env_id", ["rlcourse/BlockingMaze-v0", "CliffWalking-v1"])
def test_n_0_on_the_kernel_is_q_learning(env_id):
    config = dataclasses.replace(BOOK if "Maze" in env_id else CLIFF,
                                 planning_steps=0, episodes=60)  # fmt: skip
    seeds = (3, 4)
    reference = train(env_id, config, seeds, engine="gymnasium")
    same(reference, through_dyna(env_id, config, seeds, engine="fast"))


def test_a_time_limit_from_env_kwargs_is_kept():
    kwargs = {"max_episode_steps": 60}
    reference = train("rlcourse/DynaMaze-v0", BOOK, (1, 2), env_kwargs=kwargs,
                      engine="gymnasium")  # fmt: skip
    fast = train("rlcourse/DynaMaze-v0", BOOK, (1, 2), env_kwargs=kwargs,
                 engine="fast")  # fmt: skip
    same(reference, fast)
    assert reference.lengths.max() == 60 and (reference.returns == 0).any()


def test_a_maze_of_ones_own_keywords_runs_on_both():
    kwargs = {"change_at": 200}  # the blocking maze, changing sooner
    config = dataclasses.replace(BOOK, episodes=40, kappa=1e-3)
    reference = train("rlcourse/BlockingMaze-v0", config, (0,), env_kwargs=kwargs,
                      engine="gymnasium")  # fmt: skip
    fast = train("rlcourse/BlockingMaze-v0", config, (0,), env_kwargs=kwargs,
                 engine="fast")  # fmt: skip
    same(reference, fast)
    assert not np.array_equal(
        fast.q, train("rlcourse/BlockingMaze-v0", config, (0,), engine="fast").q
    )


def test_the_world_holds_both_maps_and_the_change():
    blocking = kernel.world("rlcourse/BlockingMaze-v0", {})
    assert blocking.change_at == 1000 and blocking.time_limit == mazes.MAX_EPISODE_STEPS
    # The gap (3, 8) closes and (3, 0) opens: only moves into them change.
    moved = np.argwhere(
        blocking.next_states[0, :, :, 0] != blocking.next_states[1, :, :, 0]
    )
    into_the_gaps = {(2, 0), (4, 0), (3, 1), (2, 8), (4, 8), (3, 7)}
    assert {divmod(int(cell), 9) for cell, _ in moved} == into_the_gaps
    assert blocking.initial.argmax() == 5 * 9 + 3 and blocking.initial.sum() == 1
    cliff = kernel.world("CliffWalking-v1", {})
    assert cliff.change_at == 2**63 - 1
    assert np.array_equal(cliff.next_states[0], cliff.next_states[1])


def test_results_do_not_depend_on_chunks_or_threads():
    eps = epsilon_schedule(BOOK)
    seeds = [0, 1, 2]
    one = kernel.train_seeds("rlcourse/DynaMaze-v0", {}, BOOK, seeds, eps,
                             n_threads=1)  # fmt: skip
    many = kernel.train_seeds("rlcourse/DynaMaze-v0", {}, BOOK, seeds, eps,
                              n_threads=2, chunk_seconds=1e-9)  # fmt: skip
    assert np.array_equal(one.q, many.q) and np.array_equal(one.lengths, many.lengths)
    assert one.episodes_done == many.episodes_done == BOOK.episodes


def test_a_ctrl_c_between_chunks_returns_the_episodes_done():
    chunks = []

    def interrupt_after_the_first(k):
        chunks.append(k)
        raise KeyboardInterrupt

    eps = epsilon_schedule(BOOK)
    run = kernel.train_seeds("rlcourse/DynaMaze-v0", {}, BOOK, [0, 1], eps,
                             interrupt_after_the_first)  # fmt: skip
    assert run.episodes_done == chunks[0] // 2 == 8  # the first chunk: 8 episodes
    assert run.returns.shape == (2, 8) and run.steps == int(run.lengths.sum())


def test_worlds_it_cannot_run_fall_back_or_are_refused():
    if "test-dyna/MyMaze-v0" not in gym.registry:
        gym.register("test-dyna/MyMaze-v0", entry_point="rlcourse.core.mazes:MazeEnv",
                     kwargs={"before": ("S..", ".#.", "..G")},
                     max_episode_steps=50)  # fmt: skip
    config = dataclasses.replace(BOOK, episodes=5)
    auto = train("test-dyna/MyMaze-v0", config, (0,))
    assert auto.engine == "gymnasium"
    same(auto, train("test-dyna/MyMaze-v0", config, (0,), engine="gymnasium"))
    with pytest.raises(ValueError, match="neither a maze of rlcourse.core.mazes"):
        train("test-dyna/MyMaze-v0", config, (0,), engine="fast")
    with pytest.raises(ValueError, match="engine='fast' cannot run 'CartPole-v1'"):
        kernel.train_seeds("CartPole-v1", {}, config, [0], epsilon_schedule(config))


def test_bad_epsilons_are_refused():
    with pytest.raises(ValueError, match="one entry per episode"):
        kernel.train_seeds("rlcourse/DynaMaze-v0", {}, BOOK, [0], np.zeros(3))


@pytest.mark.parametrize("change_at", range(1, 13))
def test_both_engines_change_the_world_at_the_same_step(change_at):
    # A corridor whose middle becomes a wall: nearly every step goes right into
    # it, so a world changed one step early or late takes another path.
    kwargs = {"before": ("S.G",), "after": ("S#G",), "change_at": change_at,
              "max_episode_steps": 6}  # fmt: skip
    config = dataclasses.replace(BOOK, episodes=6, planning_steps=2, q_init=1.0)
    reference = train("rlcourse/BlockingMaze-v0", config, (0,), env_kwargs=kwargs,
                      engine="gymnasium")  # fmt: skip
    same(reference, train("rlcourse/BlockingMaze-v0", config, (0,),
                          env_kwargs=kwargs, engine="fast"))  # fmt: skip
    assert reference.returns[0, -1] == 0  # the goal cut off at the end
