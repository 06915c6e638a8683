"""The maximization-bias env: Gymnasium's checker, dynamics, seeding, reward law."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlcourse  # noqa: F401  (registers the env)
from rlcourse.core.maximization_bias import (
    ENV_ID,
    LEFT,
    MAX_EPISODE_STEPS,
    RIGHT,
    A,
    B,
    MaximizationBiasEnv,
    true_q,
)


def test_gymnasiums_env_checker_passes():
    check_env(MaximizationBiasEnv(), skip_render_check=True)
    check_env(gym.make(ENV_ID).unwrapped, skip_render_check=True)


def test_registered_on_import_with_a_time_limit():
    spec = gym.spec(ENV_ID)
    assert spec.max_episode_steps == MAX_EPISODE_STEPS
    env = gym.make(ENV_ID)
    assert env.observation_space == gym.spaces.Discrete(2)
    assert env.action_space == gym.spaces.Discrete(10)


def test_a_offers_left_and_right_only_through_the_action_mask():
    env = gym.make(ENV_ID)
    obs, info = env.reset(seed=0)
    assert obs == A
    mask = info["action_mask"]
    assert mask.dtype == np.int8 and mask.shape == (10,)
    assert np.flatnonzero(mask).tolist() == [LEFT, RIGHT] == [0, 1]
    obs, reward, terminated, truncated, info = env.step(LEFT)
    assert (obs, reward, terminated, truncated) == (B, 0.0, False, False)
    assert info["action_mask"].tolist() == [1] * 10  # B: all of its actions
    env.reset()
    obs, reward, terminated, truncated, _ = env.step(RIGHT)
    assert (obs, reward, terminated, truncated) == (A, 0.0, True, False)


@pytest.mark.parametrize("action", range(2, 10))
def test_an_action_a_does_not_have_is_a_no_op_as_in_taxi(action):
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(action)
    assert (obs, reward, terminated, truncated) == (A, 0.0, False, False)
    assert np.flatnonzero(info["action_mask"]).tolist() == [0, 1]


def test_a_learner_ignoring_the_mask_is_stopped_by_the_time_limit():
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    for _ in range(MAX_EPISODE_STEPS):
        _, _, terminated, truncated, _ = env.step(5)
    assert truncated and not terminated


def test_the_masks_and_the_true_values():
    assert MaximizationBiasEnv().masks.tolist() == [[1, 1] + [0] * 8, [1] * 10]
    q = true_q()
    assert (q[B] == -0.1).all() and q[A, LEFT] == -0.1
    assert (q[A, RIGHT:] == 0.0).all()


def test_bs_rewards_have_the_mean_and_the_spread_asked_for():
    env = MaximizationBiasEnv(std=0.01)
    env.reset(seed=0)
    rewards = []
    for action in (0, 1, 9):
        env.reset()
        env.step(LEFT)
        rewards.append(env.step(action)[1])
    assert np.allclose(rewards, -0.1, atol=0.05)
    check_env(env, skip_render_check=True)


@pytest.mark.parametrize("action", range(10))
def test_every_action_from_b_ends_the_episode(action):
    env = gym.make(ENV_ID)
    env.reset(seed=1)
    env.step(0)
    obs, reward, terminated, truncated, _ = env.step(action)
    assert obs == B and terminated and not truncated
    assert isinstance(reward, float) and reward != 0.0


def test_stepping_after_the_end_is_refused():
    env = MaximizationBiasEnv()
    env.reset(seed=0)
    env.step(1)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


def test_bad_actions_and_arguments_are_refused():
    env = MaximizationBiasEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(10)
    with pytest.raises(ValueError, match="std"):
        MaximizationBiasEnv(std=0.0)


def _rewards_from_b(env, n):
    rewards = []
    for _ in range(n):
        env.reset()
        env.step(0)
        rewards.append(env.step(3)[1])
    return np.array(rewards)


def test_same_seed_same_rewards_other_seed_other_rewards():
    runs = []
    for seed in (7, 7, 8):
        env = gym.make(ENV_ID)
        env.reset(seed=seed)
        runs.append(_rewards_from_b(env, 20))
    assert np.array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])


def test_rewards_are_the_seeded_np_random_normal_draws():
    # One np_random.normal(-0.1, 1) per step in B, and no other draw, so
    # a Generator seeded like Gymnasium's reproduces them.
    env = gym.make(ENV_ID)
    env.reset(seed=123)
    rewards = _rewards_from_b(env, 50)
    expected = np.random.default_rng(123).normal(-0.1, 1.0, size=50)
    assert np.array_equal(rewards, expected)


def test_going_right_draws_nothing():
    env = gym.make(ENV_ID)
    env.reset(seed=5)
    for _ in range(5):  # right, five times: no random draw
        env.step(1)
        env.reset()
    env.step(0)
    first_b = env.step(0)[1]
    assert first_b == np.random.default_rng(5).normal(-0.1, 1.0)


def test_reward_from_b_has_mean_minus_0_1_and_std_1():
    env = gym.make(ENV_ID)
    env.reset(seed=2024)
    n = 20_000
    rewards = _rewards_from_b(env, n)
    # Standard error of the mean 1/sqrt(n) = 0.007: 5 of them is 0.035.
    assert abs(rewards.mean() - (-0.1)) < 5 / np.sqrt(n)
    # The sample std of n normals has standard error about 1/sqrt(2n) = 0.005.
    assert abs(rewards.std() - 1.0) < 5 / np.sqrt(2 * n)


def test_greedy_evaluation_takes_only_the_actions_a_has():
    # Started at +1, the entries of the actions A lacks stay at 1 (never
    # updated) above every learned value; a plain argmax would pick one of
    # them, a no-op, until the time limit.
    import dataclasses

    from rlcourse.core.double_q import BOOK_CONFIG
    from rlcourse.engines import evaluate, train

    config = dataclasses.replace(BOOK_CONFIG, q_init=1.0)
    result = train(ENV_ID, config, seeds=(0, 1))
    assert (result.q[:, A, 2:] == 1.0).all()
    evaluation = evaluate(result, episodes=20)
    assert evaluation.terminated.all() and (evaluation.lengths <= 2).all()
