"""Double Q-learning: the update, the readable loop, and the many-seed runs."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import rlcourse
from rlcourse.double_q import (
    BOOK_CONFIG,
    double_q_update,
    maximization_bias_runs,
    train_double_q,
)
from rlcourse.exploration import agent_rng
from rlcourse.maximization_bias import ENV_ID, A, B


class Coin:
    """A stand-in generator whose ``random()`` returns a fixed value."""

    def __init__(self, value):
        self.value = value
        self.calls = 0

    def random(self):
        self.calls += 1
        return self.value


def tables():
    q1 = np.array([[0.0, 0.0], [1.0, 3.0]])
    q2 = np.array([[0.0, 0.0], [5.0, 0.5]])
    return q1, q2


def test_heads_updates_q1_with_q2_rating_q1s_best_action():
    q1, q2 = tables()
    coin = Coin(0.2)  # < 0.5: update q1
    td = double_q_update(q1, q2, 0, 1, 1.0, 1, False, 0.5, 0.9, coin)
    # q1 picks action 1 in state 1 (3 > 1); q2 rates it 0.5: target 1 + 0.45.
    assert coin.calls == 1
    assert td == pytest.approx(1.45)
    assert q1[0, 1] == pytest.approx(0.725)
    assert np.array_equal(q2, tables()[1])  # the other table is untouched


def test_tails_updates_q2_with_q1_rating_q2s_best_action():
    q1, q2 = tables()
    td = double_q_update(q1, q2, 0, 0, 0.0, 1, False, 1.0, 1.0, Coin(0.7))
    # q2 picks action 0 in state 1 (5 > 0.5); q1 rates it 1.
    assert td == pytest.approx(1.0)
    assert q2[0, 0] == pytest.approx(1.0)
    assert np.array_equal(q1, tables()[0])


def test_terminal_transition_does_not_bootstrap():
    q1, q2 = tables()
    td = double_q_update(q1, q2, 0, 0, -2.0, 1, True, 0.5, 1.0, Coin(0.1))
    assert td == -2.0 and q1[0, 0] == -1.0


def test_the_coin_is_fair_over_many_updates():
    rng = np.random.default_rng(0)
    q1, q2 = np.zeros((1, 1)), np.zeros((1, 1))
    for _ in range(2000):
        double_q_update(q1, q2, 0, 0, 1.0, 0, True, 1.0, 1.0, rng)
    assert q1[0, 0] == 1.0 and q2[0, 0] == 1.0  # both were updated
    rng = np.random.default_rng(0)
    heads = sum(rng.random() < 0.5 for _ in range(2000))
    assert 900 < heads < 1100


def test_train_double_q_is_deterministic_per_seed():
    a = train_double_q(ENV_ID, BOOK_CONFIG, seed=3)
    b = train_double_q(ENV_ID, BOOK_CONFIG, seed=3)
    c = train_double_q(ENV_ID, BOOK_CONFIG, seed=4)
    assert np.array_equal(a.q1, b.q1) and np.array_equal(a.q2, b.q2)
    assert not np.array_equal(a.q1, c.q1)
    assert a.q.shape == (2, 10) and np.array_equal(a.q, a.q1 + a.q2)
    assert set(np.unique(a.lengths)) <= {1, 2}


def test_train_double_q_learns_frozen_lake():
    config = rlcourse.QLearningConfig(
        episodes=300, alpha=0.5, gamma=0.9, epsilon_start=1.0, epsilon_decay=0.98
    )
    result = train_double_q(
        "FrozenLake-v1", config, seed=0, env_kwargs={"is_slippery": False}
    )
    # The greedy policy on q1 + q2 walks the 6 steps to the goal.
    env = gym.make("FrozenLake-v1", is_slippery=False)
    state, _ = env.reset(seed=0)
    for _ in range(6):
        state, reward, terminated, _, _ = env.step(int(np.argmax(result.q[state])))
    assert terminated and reward == 1.0


def test_train_double_q_refuses_a_continuous_observation_space():
    with pytest.raises(TypeError, match="Discrete observation space"):
        train_double_q("CartPole-v1", BOOK_CONFIG)


def _replica(method, seed, config):
    """One seed of maximization_bias_runs, step by step, on the real environment.

    It reads the agent's random numbers in the documented order (6 uniforms
    per episode from agent_rng(seed)) and updates with the package's own
    q_update / double_q_update, the coin coming from those uniforms.
    """
    env = gym.make(ENV_ID)
    agent = agent_rng(seed)
    q = np.zeros((2 if method == "double_q" else 1, 2, 10))
    left = []
    for k in range(config.episodes):
        u = agent.random((2, 3))
        state, _ = env.reset(seed=seed if k == 0 else None)
        for step in range(2):
            values = q[:, state].sum(axis=0)
            if u[step, 0] < config.epsilon_start:
                action = int(np.floor(u[step, 1] * 10))
            else:
                ties = np.flatnonzero(values == values.max())
                action = int(ties[int(np.floor(u[step, 1] * ties.size))])
            if step == 0:
                left.append(action % 2 == 0)
            next_state, reward, terminated, _, _ = env.step(action)
            args = (state, action, reward, next_state, terminated)
            if method == "double_q":
                double_q_update(
                    q[0], q[1], *args, config.alpha, config.gamma, Coin(u[step, 2])
                )
            else:
                rlcourse.q_update(q[0], *args, config.alpha, config.gamma)
            state = next_state
            if terminated:
                break
    return np.array(left), q


@pytest.mark.parametrize("method", ["q_learning", "double_q"])
def test_each_row_is_the_real_environment_step_by_step(method):
    config = dataclasses.replace(BOOK_CONFIG, episodes=120)
    seeds = (0, 1, 7)
    runs = maximization_bias_runs(method, config, seeds, chunk=13)
    for i, seed in enumerate(seeds):
        left, q = _replica(method, seed, config)
        assert np.array_equal(runs.left[i], left)
        assert np.array_equal(runs.q[i], q)  # bit for bit


def test_a_row_depends_only_on_its_seed_not_on_the_others_or_the_chunks():
    config = dataclasses.replace(BOOK_CONFIG, episodes=60)
    together = maximization_bias_runs("double_q", config, (5, 6, 7), chunk=7)
    alone = maximization_bias_runs("double_q", config, 6, chunk=60)
    assert np.array_equal(together.left[1], alone.left[0])
    assert np.array_equal(together.q[1], alone.q[0])


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="method"):
        maximization_bias_runs("sarsa")
    with pytest.raises(TypeError, match="config"):
        maximization_bias_runs("double_q", {"alpha": 0.1})
    with pytest.raises(ValueError, match="chunk"):
        maximization_bias_runs("double_q", chunk=0)
    with pytest.raises(ValueError, match="seeds"):
        maximization_bias_runs("double_q", seeds=(1, 1))
    with_schedule = dataclasses.replace(BOOK_CONFIG, omega=0.8)
    with pytest.raises(ValueError, match="omega"):
        maximization_bias_runs("q_learning", with_schedule)
    with pytest.raises(ValueError, match="omega"):
        train_double_q(ENV_ID, with_schedule)


def test_many_seed_runs_agree_with_the_reference_loops_in_distribution():
    # Different random numbers, the same algorithm: the share of left actions
    # over 200 seeds must agree within sampling error. A seed's mean over 30
    # episodes has a standard deviation below 0.5, so 200 seeds give a
    # standard error below 0.035 each and 0.05 for a difference; 0.15 is 3.
    config = dataclasses.replace(BOOK_CONFIG, episodes=60)
    seeds = range(200)
    q_fast = maximization_bias_runs("q_learning", config, seeds).left
    q_ref = rlcourse.train(ENV_ID, config, seeds, engine="gymnasium").lengths == 2
    dq_fast = maximization_bias_runs("double_q", config, seeds).left
    dq_ref = np.array(
        [train_double_q(ENV_ID, config, seed=s).lengths == 2 for s in seeds]
    )
    for fast, ref in ((q_fast, q_ref), (dq_fast, dq_ref)):
        assert abs(fast[:, :30].mean() - ref[:, :30].mean()) < 0.15
        assert abs(fast[:, 30:].mean() - ref[:, 30:].mean()) < 0.15
    # ...and the difference between the methods is far larger than that.
    assert q_ref[:, :30].mean() - dq_ref[:, :30].mean() > 0.25
    assert q_fast[:, :30].mean() - dq_fast[:, :30].mean() > 0.25


def test_the_state_constants():
    assert (A, B) == (0, 1)
