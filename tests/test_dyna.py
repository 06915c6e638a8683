"""Dyna-Q and Dyna-Q+ (rlcourse.core.dyna): the model, the step, the loop, the refusals.

The engines' agreement is tests/test_fast_dyna.py's; here, what the algorithm
does (Sutton & Barto 2nd ed., sections 8.2-8.3) and that planning_steps=0 is
today's Q-learning on both engines.
"""

import dataclasses
import re

import gymnasium as gym
import numpy as np
import pytest

import rlcourse  # noqa: F401  (registers MaximizationBias-v0)
from rlcourse import engines, train
from rlcourse.core import mazes
from rlcourse.core.config import QLearningConfig
from rlcourse.core.dyna import (
    DYNA_MAZE_CONFIG,
    Model,
    dyna_q_step,
    nondeterminism,
    planning_rng,
    train_dyna_episode,
)
from rlcourse.core.exploration import agent_rng
from rlcourse.core.training import train_one_episode
from rlcourse.core.update import q_update

mazes.register()


def through_dyna(env_id, config, seeds, **options):
    """Train through Dyna-Q's loop even with ``planning_steps=0`` (train's own path)."""
    return engines._train(env_id, config, seeds, True, **options)


CLIFF = QLearningConfig(
    episodes=30, alpha=0.5, gamma=1.0, epsilon_start=0.1, epsilon_end=0.1,
    epsilon_decay=1.0,
)  # fmt: skip
LAKE = QLearningConfig(episodes=200, alpha=0.5, gamma=0.9, epsilon_decay=0.98)


def same(a, b):
    """Two training results equal to the last bit."""
    assert np.array_equal(a.q, b.q)
    assert np.array_equal(a.returns, b.returns)
    assert np.array_equal(a.lengths, b.lengths)
    assert a.steps == b.steps


def unchanged(rng, seed):
    """Whether ``rng`` has drawn nothing since it was made from ``seed``."""
    return rng.bit_generator.state == planning_rng(seed).bit_generator.state


# ---------------------------------------------------------------------------
# The model and one step
# ---------------------------------------------------------------------------


def test_the_model_keeps_the_last_outcome_of_each_pair_in_order():
    model = Model(5, 3)
    model.learn(2, 1, 0.0, 3, False)
    model.learn(4, 0, 1.0, 0, True)
    model.learn(2, 2, -1.0, 2, False)
    model.learn(2, 1, 5.0, 4, False)  # the same pair again: the new outcome
    assert model.outcomes == {2: {1: (5.0, 4, False), 2: (-1.0, 2, False)},
                              4: {0: (1.0, 0, True)}}  # fmt: skip
    assert list(model.outcomes) == [2, 4] and list(model.outcomes[2]) == [1, 2]
    assert model.steps == 4 and model.last_tried[2].tolist() == [0, 4, 3]


def test_sampling_draws_seen_states_then_their_tried_actions_only():
    model = Model(6, 4)
    for s, a in [(0, 1), (0, 3), (5, 2)]:
        model.learn(s, a, 0.0, 1, False)
    rng = np.random.default_rng(1)
    drawn = [model.sample(rng) for _ in range(3000)]
    counts = {pair: drawn.count(pair) for pair in set(drawn)}
    assert set(counts) == {(0, 1), (0, 3), (5, 2)}
    # The book's box: a state at random (1/2 each), then one of its actions.
    assert abs(counts[(5, 2)] / 3000 - 0.5) < 0.05
    assert abs(counts[(0, 1)] / 3000 - 0.25) < 0.05


def test_one_pair_seen_means_no_draw():
    model = Model(3, 2)
    model.learn(1, 0, 0.0, 2, False)
    rng = planning_rng(7)
    assert [model.sample(rng) for _ in range(5)] == [(1, 0)] * 5
    assert unchanged(rng, 7)


def test_dyna_q_plus_models_untried_actions_as_staying_with_reward_zero():
    model = Model(4, 3, untried=True)
    model.learn(2, 1, 1.0, 3, True)
    assert model.outcomes == {2: {0: (0.0, 2, False), 1: (1.0, 3, True),
                                  2: (0.0, 2, False)}}  # fmt: skip
    for _ in range(8):
        model.learn(3, 0, 0.0, 3, False)
    # tau: 9 steps for the never-tried (2, 0), 8 since (2, 1) was tried
    assert model.bonus(2, 0, 0.5) == 0.5 * 3.0
    assert model.bonus(2, 1, 0.5) == 0.5 * np.sqrt(8.0)
    assert model.bonus(3, 0, 0.5) == 0.0


def test_n_0_is_the_q_learning_update_and_draws_nothing():
    q = np.arange(12.0).reshape(4, 3) / 7
    expected = q.copy()
    td = q_update(expected, 1, 2, 0.5, 3, False, 0.3, 0.9)
    model, rng = Model(4, 3), planning_rng(3)
    model.learn(0, 0, 1.0, 1, False)
    got = dyna_q_step(q, model, 1, 2, 0.5, 3, False, 0, 0.3, 0.9, rng)
    assert np.array_equal(q, expected) and got == td
    assert model.outcomes[1] == {2: (0.5, 3, False)} and unchanged(rng, 3)


def test_planning_comes_after_the_model_learns_the_step():
    q, model = np.zeros((3, 2)), Model(3, 2)
    dyna_q_step(q, model, 0, 1, 1.0, 2, True, 3, 0.5, 0.9, planning_rng(0))
    assert q[0, 1] == 1 - 0.5**4  # the real update and 3 replays of it
    assert np.count_nonzero(q) == 1


def test_planning_updates_seen_pairs_only_with_their_model_outcomes():
    q = np.full((4, 3), 7.0)
    model = Model(4, 3)
    for s, a, r in [(0, 0, 1.0), (0, 2, 2.0), (1, 1, 3.0)]:
        model.learn(s, a, r, 3, True)
    dyna_q_step(q, model, 2, 0, 4.0, 3, True, 300, 1.0, 0.9, planning_rng(0))
    expected = np.full((4, 3), 7.0)
    expected[0, 0], expected[0, 2], expected[1, 1], expected[2, 0] = 1, 2, 3, 4
    assert np.array_equal(q, expected)


def test_dyna_q_plus_adds_the_bonus_in_planning_not_in_the_real_update():
    q, model = np.zeros((2, 2)), Model(2, 2, untried=True)
    dyna_q_step(q, model, 0, 0, 0.0, 1, True, 0, 1.0, 0.5, planning_rng(0), 0.25)
    assert q.tolist() == [[0.0, 0.0], [0.0, 0.0]]  # the real step: no bonus
    for _ in range(15):  # 15 more steps elsewhere: (0, 1) untried for 16
        model.learn(1, 0, 0.0, 1, False)
    r, s2, ended = model.outcomes[0][1]
    assert (r, s2, ended) == (0.0, 0, False)
    expected = q.copy()
    q_update(expected, 0, 1, 0.25 * 4.0, 0, False, 1.0, 0.5)
    planned = q.copy()
    q_update(planned, 0, 1, r + model.bonus(0, 1, 0.25), s2, ended, 1.0, 0.5)
    assert np.array_equal(planned, expected) and planned[0, 1] == 1.0


# ---------------------------------------------------------------------------
# planning_steps = 0 is today's Q-learning
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ["gymnasium", "fast"])
@pytest.mark.parametrize(
    ("env_id", "env_kwargs", "config"),
    [
        ("CliffWalking-v1", None, CLIFF),
        ("FrozenLake-v1", {"is_slippery": False}, LAKE),
        ("FrozenLake-v1", None, LAKE),  # stochastic: fine for Q-learning
        ("rlcourse/DynaMaze-v0", None, dataclasses.replace(DYNA_MAZE_CONFIG,
                                                           episodes=15)),
    ],
)  # fmt: skip
def test_planning_steps_0_is_todays_q_learning_bit_for_bit(
    engine, env_id, env_kwargs, config
):
    seeds = (0, 1, 2)
    today = train(env_id, config, seeds, env_kwargs=env_kwargs, engine=engine)
    planned = through_dyna(env_id, config, seeds, env_kwargs=env_kwargs, engine=engine)
    same(today, planned)
    assert today.engine == planned.engine == engine


def test_the_readable_episode_with_n_0_is_train_one_episode():
    env_a, env_b = gym.make("CliffWalking-v1"), gym.make("CliffWalking-v1")
    q_a, q_b = np.zeros((48, 4)), np.zeros((48, 4))
    rng_a, rng_b = agent_rng(5), agent_rng(5)
    for k in range(20):
        seed = 5 if k == 0 else None
        a = train_one_episode(env_a, int, q_a, 0.1, 0.5, 1.0, rng_a, seed)
        b = train_dyna_episode(env_b, q_b, Model(48, 4), 0.1, 0.5, 1.0, 0,
                               rng_b, planning_rng(5), seed)  # fmt: skip
        assert a == b
    assert np.array_equal(q_a, q_b)


def test_the_default_config_plans_nothing():
    assert QLearningConfig().planning_steps == 0 and QLearningConfig().kappa is None


# ---------------------------------------------------------------------------
# What planning buys (Figure 8.2) and what the bonus finds (Figure 8.5)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ["gymnasium", "fast"])
def test_the_first_episode_is_the_same_for_every_n(engine):
    # S&B, Example 8.1: the seed held constant, "the first episode was exactly
    # the same ... for all values of n": planning draws from its own stream,
    # and nothing is learned before the first reward.
    firsts = []
    for n in (0, 5, 50):
        cfg = dataclasses.replace(DYNA_MAZE_CONFIG, episodes=2, planning_steps=n)
        result = train("rlcourse/DynaMaze-v0", cfg, (0, 1, 2), engine=engine)
        firsts.append(result.lengths[:, 0])
    assert all(np.array_equal(firsts[0], f) for f in firsts)


def test_more_planning_reaches_the_short_path_sooner_figure_8_2():
    means = {}
    for n in (0, 5, 50):
        cfg = dataclasses.replace(DYNA_MAZE_CONFIG, planning_steps=n)
        result = train("rlcourse/DynaMaze-v0", cfg, range(30), engine="fast")
        means[n] = result.lengths[:, 1:10].mean(axis=1)  # episodes 2-10, per run
    m = {n: v.mean() for n, v in means.items()}
    se = {n: v.std(ddof=1) / np.sqrt(v.size) for n, v in means.items()}
    assert m[50] + 2 * (se[50] + se[5]) < m[5]
    assert m[5] + 2 * (se[5] + se[0]) < m[0]


def test_dyna_q_plus_finds_the_shortcut_and_dyna_q_does_not_figure_8_5():
    # alpha 1, n 50, kappa 1e-3: the settings of the ShangtongZhang
    # reproduction (the book gives none). In steps 5001-6000 the old path pays
    # at most one goal per 16 steps: more than 1000 / 16 needs the shortcut.
    old = mazes.shortest_path(mazes.SHORTCUT_MAZE)
    limit = 1000 / old
    taken = {}
    for kappa in (None, 1e-3):
        cfg = dataclasses.replace(DYNA_MAZE_CONFIG, alpha=1.0, planning_steps=50,
                                  kappa=kappa, episodes=700)  # fmt: skip
        result = train("rlcourse/ShortcutMaze-v0", cfg, range(8), engine="fast")
        gathered = mazes.cumulative_reward(result.returns, result.lengths, 6000)
        taken[kappa] = int(((gathered[:, -1] - gathered[:, 4999]) > limit).sum())
    assert taken[1e-3] >= 7 and taken[None] <= 1, taken


# ---------------------------------------------------------------------------
# Refusals
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("env_id", "env_kwargs", "match"),
    [
        ("FrozenLake-v1", None, r"state 0, action 0 has 2 outcomes"),
        ("CliffWalking-v1", {"is_slippery": True}, "outcomes"),
        ("Taxi-v4", {"is_rainy": True}, "outcomes"),
        ("Taxi-v4", {"fickle_passenger": True}, "fickle passenger"),
        ("rlcourse/MaximizationBias-v0", None, "no transition table P"),
    ],
)
@pytest.mark.parametrize("engine", ["auto", "gymnasium"])
def test_a_stochastic_world_is_refused_saying_what_the_model_keeps(
    env_id, env_kwargs, match, engine
):
    cfg = dataclasses.replace(LAKE, planning_steps=5)
    with pytest.raises(ValueError) as info:
        train(env_id, cfg, env_kwargs=env_kwargs, engine=engine)
    message = str(info.value)
    assert "keeps only the last outcome of each (state, action) pair" in message
    assert "planning_steps=0" in message and env_id in message
    assert re.search(match, message), message


@pytest.mark.parametrize(
    ("env_id", "env_kwargs"),
    [
        ("FrozenLake-v1", {"is_slippery": False}),
        ("FrozenLake8x8-v1", {"is_slippery": False}),
        ("CliffWalking-v1", None),
        ("Taxi-v4", None),
        ("rlcourse/BlockingMaze-v0", None),
    ],
)
def test_deterministic_worlds_are_accepted(env_id, env_kwargs):
    assert nondeterminism(gym.make(env_id, **(env_kwargs or {}))) is None


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"algorithm": "sarsa"}, "use algorithm='q_learning', not 'sarsa'"),
        ({"algorithm": "expected_sarsa"}, "not 'expected_sarsa'"),
        ({"bins": 4}, r"needs a table of Discrete states \(bins=None"),
        ({"bins": 4, "tilings": 4}, "tilings=4"),
        ({"omega": 0.8}, "give omega=None, not 0.8"),
        ({"truncation_is_terminal": True}, "truncation_is_terminal=False"),
    ],
)
def test_configs_a_model_cannot_replay_are_refused_by_name(fields, match):
    with pytest.raises(ValueError, match=r"`planning_steps`=3 \(Dyna-Q\) .*" + match):
        QLearningConfig(planning_steps=3, **fields)
    QLearningConfig(planning_steps=0, **fields)  # Q-learning: as before


def test_planning_on_a_box_world_is_refused():
    with pytest.raises((TypeError, ValueError), match="bins"):
        train("CartPole-v1", QLearningConfig(planning_steps=2))


def test_the_fast_engine_names_what_it_cannot_run():
    with pytest.raises(ValueError, match="engine='fast' cannot run 'CartPole-v1'"):
        through_dyna("CartPole-v1", QLearningConfig(episodes=2), (0,), engine="fast")


def test_kappa_without_planning_is_q_learning():
    cfg = dataclasses.replace(CLIFF, kappa=0.01)
    same(train("CliffWalking-v1", cfg, engine="gymnasium"),
         train("CliffWalking-v1", CLIFF, engine="gymnasium"))  # fmt: skip


def test_the_planning_stream_is_its_own():
    streams = (planning_rng(0), agent_rng(0), np.random.default_rng(0))
    draws = [g.integers(2**62, size=4).tolist() for g in streams]
    assert len({tuple(d) for d in draws}) == 3


def test_an_interrupted_reference_run_returns_the_episodes_every_seed_finished(
    monkeypatch,
):
    from rlcourse.core import dyna

    calls = []
    real = dyna.train_dyna_episode

    def stop_in_episode_3(*args, **kwargs):
        calls.append(1)
        if len(calls) == 5:  # episode 3 of seed 0 (two seeds take turns)
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(dyna, "train_dyna_episode", stop_in_episode_3)
    cfg = dataclasses.replace(CLIFF, planning_steps=2)
    with pytest.warns(UserWarning, match="the 2 of 30 episodes"):
        result = train("CliffWalking-v1", cfg, (0, 1), engine="gymnasium")
    assert result.interrupted and result.returns.shape == (2, 2)
    assert result.steps == int(result.lengths.sum())


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda m, q: Model(0, 2), ValueError, "`n_states` must be an int >= 1, got 0"),
        (lambda m, q: Model(3, 1.5), TypeError, "`n_actions` must be an int"),
        (lambda m, q: m.sample(planning_rng(0)), ValueError, "the model is empty"),
        (lambda m, q: m.learn(-1, 0, 0.0, 1, False), ValueError,
         r"`state` must be an int in \[0, 2\], got -1"),
        (lambda m, q: m.learn(0, 2, 0.0, 1, False), ValueError, "`action`"),
        (lambda m, q: m.learn(0, 0, 0.0, 3, False), ValueError, "`next_state`"),
        (lambda m, q: dyna_q_step(q, m, 0, 0, 1.0, 1, False, -1, 0.5, 0.9,
                                  planning_rng(0)), ValueError, "`n` must be an int"),
        (lambda m, q: dyna_q_step(q, m, 0, 0, 1.0, 1, False, 2.0, 0.5, 0.9,
                                  planning_rng(0)), TypeError, "`n` must be an int"),
        (lambda m, q: dyna_q_step(q, m, 0, 0, 1.0, 1, False, 2, 0.5, 0.9,
                                  planning_rng(0), float("nan")), ValueError,
         r"`kappa` must be in \[0, inf\], got nan"),
        (lambda m, q: dyna_q_step(q, m, 0, 0, 1.0, 1, False, 2, 0.5, 0.9,
                                  planning_rng(0), "x"), TypeError, "`kappa`"),
        (lambda m, q: dyna_q_step(q, m, -1, 0, 1.0, 1, False, 2, 0.5, 0.9,
                                  planning_rng(0)), ValueError, "`state`"),
    ],
)  # fmt: skip
def test_bad_arguments_are_refused_by_name(call, error, match):
    model, q = Model(3, 2), np.zeros((3, 2))
    with pytest.raises(error, match=match):
        call(model, q)
    assert model.steps == 0 and not q.any()  # nothing was learned first
