"""Double Q-learning: the update, the readable loop, and the many-seed runs."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import rlcourse
from rlcourse.core.double_q import (
    BOOK_CONFIG,
    double_q_update,
    max_estimates,
    train_double_q,
)
from rlcourse.core.exploration import agent_rng, epsilon_greedy
from rlcourse.core.maximization_bias import ENV_ID, LEFT, A, B, true_q
from rlcourse.fast import maximization_bias_runs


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


SEEDS = (0, 1, 7, 12)


@pytest.mark.parametrize("method", ["q_learning", "double_q"])
@pytest.mark.parametrize("q_init", [0.0, -5.0, 1.0])
def test_each_row_is_the_reference_learner_bit_for_bit(method, q_init):
    config = dataclasses.replace(BOOK_CONFIG, episodes=150, q_init=q_init)
    runs = maximization_bias_runs(method, config, SEEDS)
    if method == "q_learning":
        ref = rlcourse.train(ENV_ID, config, SEEDS, engine="gymnasium")
        assert np.array_equal(runs.q[:, 0], ref.q)
        assert np.array_equal(runs.left, ref.lengths == 2)
    else:
        for i, seed in enumerate(SEEDS):
            ref = train_double_q(ENV_ID, config, seed=seed)
            assert np.array_equal(runs.q[i, 0], ref.q1)
            assert np.array_equal(runs.q[i, 1], ref.q2)
            assert np.array_equal(runs.left[i], ref.lengths == 2)
    assert runs.left[:, :20].any() and not runs.left.all()


def _reference_from(table, method, seed, config):
    """The reference loop started from any table (one per Double Q table)."""
    env = gym.make(ENV_ID)
    rng = agent_rng(seed)
    q = np.array([table] * (2 if method == "double_q" else 1), dtype=float)
    left = []
    for k in range(config.episodes):
        state, info = env.reset(seed=seed if k == 0 else None)
        mask = info["action_mask"]
        went_left = False
        while True:
            action = epsilon_greedy(q[:, state].sum(axis=0), 0.1, rng, mask)
            went_left |= state == A and action == LEFT
            next_state, reward, terminated, _, info = env.step(action)
            args = (state, action, reward, next_state, terminated, 0.1, 1.0)
            if method == "double_q":
                double_q_update(q[0], q[1], *args, rng, info["action_mask"])
            else:
                rlcourse.q_update(q[0], *args, next_mask=info["action_mask"])
            state, mask = next_state, info["action_mask"]
            if terminated:
                break
        left.append(went_left)
    return np.array(left), q


@pytest.mark.parametrize("method", ["q_learning", "double_q"])
def test_a_per_pair_start_is_the_reference_loop_from_that_table(method):
    config = dataclasses.replace(BOOK_CONFIG, episodes=80)
    start = true_q()
    runs = maximization_bias_runs(method, config, (3, 4), q_init=start)
    for i, seed in enumerate((3, 4)):
        left, q = _reference_from(start, method, seed, config)
        assert np.array_equal(runs.left[i], left)
        assert np.array_equal(runs.q[i], q)


def test_another_spread_in_b_is_the_reference_too():
    kwargs = {"std": 2.0}
    config = dataclasses.replace(BOOK_CONFIG, episodes=80)
    runs = maximization_bias_runs("q_learning", config, (0, 5), env_kwargs=kwargs)
    ref = rlcourse.train(ENV_ID, config, (0, 5), env_kwargs=kwargs, engine="gymnasium")
    assert np.array_equal(runs.q[:, 0], ref.q)


def test_the_learners_never_take_an_action_a_does_not_have():
    config = dataclasses.replace(BOOK_CONFIG, episodes=300, epsilon_start=0.5,
                                 epsilon_end=0.5)  # fmt: skip
    for method in ("q_learning", "double_q"):
        runs = maximization_bias_runs(method, config, range(20))
        assert (runs.q[:, :, A, 2:] == 0.0).all()  # never tried, never updated
        assert (runs.q[:, :, A, LEFT] != 0.0).all()  # (right's target is 0)
    # ...and the reference loop gives every episode one or two steps only.
    ref = rlcourse.train(ENV_ID, config, range(5), engine="gymnasium")
    assert set(np.unique(ref.lengths)) == {1, 2}


def test_a_row_depends_only_on_its_seed_not_on_the_others():
    config = dataclasses.replace(BOOK_CONFIG, episodes=60)
    together = maximization_bias_runs("double_q", config, (5, 6, 7))
    alone = maximization_bias_runs("double_q", config, 6)
    assert np.array_equal(together.left[1], alone.left[0])
    assert np.array_equal(together.q[1], alone.q[0])


def test_figure_6_5_over_1000_runs():
    # Sutton & Barto, Figure 6.5; an independent reproduction with the book's
    # dynamics (1,000 runs) gave Q-learning 52% left at episode 1, a peak of
    # 95% near episode 25, 46% at 100 and 12% at 300; Double Q 50%, 12% at
    # 50 and 7% at 300. A share over 1,000 runs has a standard error of at
    # most 1.6 points; the bands below are 4 of them (6.5 points).
    q = maximization_bias_runs("q_learning").left_share  # seeds 0-999
    dq = maximization_bias_runs("double_q").left_share
    band = 0.065
    assert abs(q[0] - 0.52) < band and abs(dq[0] - 0.50) < band
    assert abs(q[10:40].max() - 0.95) < band and 15 <= q.argmax() + 1 <= 35
    assert abs(q[99] - 0.46) < band and abs(q[299] - 0.12) < band
    assert abs(dq[49] - 0.12) < band and abs(dq[299] - 0.07) < band
    assert (q[5:100] > dq[5:100]).all()


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="method"):
        maximization_bias_runs("sarsa")
    with pytest.raises(TypeError, match="config"):
        maximization_bias_runs("double_q", {"alpha": 0.1})
    with pytest.raises(ValueError, match="seeds"):
        maximization_bias_runs("double_q", seeds=(1, 1))
    with pytest.raises(ValueError, match="q_init"):
        maximization_bias_runs("double_q", seeds=1, q_init=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="q_init"):
        maximization_bias_runs("double_q", seeds=1, q_init=float("nan"))
    with_schedule = dataclasses.replace(BOOK_CONFIG, omega=0.8)
    with pytest.raises(ValueError, match="omega"):
        maximization_bias_runs("q_learning", with_schedule)
    with pytest.raises(ValueError, match="omega"):
        train_double_q(ENV_ID, with_schedule)


# ---------------------------------------------------------------------------
# The single and the double estimator of max_a q(a) (van Hasselt 2010)
# ---------------------------------------------------------------------------


def test_equal_means_single_overestimates_double_is_unbiased():
    e = max_estimates([-0.1] * 10, samples=4, trials=50_000)
    assert e.single > e.true_max + 10 * e.single_se
    assert abs(e.double - e.true_max) < 4 * e.double_se


def test_differing_means_double_underestimates_the_max():
    e = max_estimates([0.0, -0.1, -0.2], samples=10, trials=100_000)
    assert e.true_max == 0.0
    assert e.double < e.true_max - 10 * e.double_se  # below the best value...
    assert e.single > e.true_max + 10 * e.single_se  # ...the single one above it
    # The double estimate is the mean of the picked action's true value:
    # between the worst and the best.
    assert -0.2 < e.double < 0.0


def test_max_estimates_refuses_bad_input():
    with pytest.raises(ValueError, match="means"):
        max_estimates([1.0])
    with pytest.raises(ValueError, match="samples"):
        max_estimates([0.0, 1.0], samples=0)


def test_the_state_constants():
    assert (A, B) == (0, 1)


def test_a_mask_limits_double_qs_pick_to_the_allowed_actions():
    q1, q2 = tables()  # q1 picks action 1 in state 1 unless it is masked
    td = double_q_update(
        q1, q2, 0, 0, 0.0, 1, False, 1.0, 1.0, Coin(0.2), np.array([1, 0])
    )
    assert td == 5.0  # q1's best allowed is action 0, which q2 rates 5


def test_train_double_q_starts_both_tables_at_q_init():
    config = dataclasses.replace(BOOK_CONFIG, episodes=1, q_init=-3.0)
    result = train_double_q(ENV_ID, config, seed=0)
    assert (result.q1[:, 2:] == -3.0).all() and (result.q2[:, 2:] == -3.0).all()
    changed = (result.q1 != -3.0).sum() + (result.q2 != -3.0).sum()
    assert changed == result.lengths[0]  # one entry per step, all else at -3


def test_train_double_q_can_make_the_tutorials_truncation_error():
    # A cliff walk cut at 25 steps: treating the cut as an end changes the tables.
    config = rlcourse.QLearningConfig(
        episodes=40, alpha=0.5, gamma=1.0, epsilon_start=0.1, epsilon_decay=1.0
    )
    kwargs = {"env_kwargs": {"max_episode_steps": 25}, "seed": 0}
    right = train_double_q("CliffWalking-v1", config, **kwargs)
    wrong = train_double_q(
        "CliffWalking-v1",
        dataclasses.replace(config, truncation_is_terminal=True),
        **kwargs,
    )
    assert (right.lengths == 25).any()  # some episodes are cut
    assert not np.array_equal(right.q, wrong.q)
