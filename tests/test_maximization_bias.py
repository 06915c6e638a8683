"""The maximization-bias env: Gymnasium's checker, dynamics, seeding, reward law."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rlcourse  # noqa: F401  (registers the env)
from rlcourse.maximization_bias import (
    ENV_ID,
    MAX_EPISODE_STEPS,
    A,
    B,
    MaximizationBiasEnv,
    goes_left,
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


@pytest.mark.parametrize("action", range(10))
def test_from_a_even_goes_left_to_b_and_odd_goes_right_and_ends(action):
    env = gym.make(ENV_ID)
    obs, _ = env.reset(seed=0)
    assert obs == A
    obs, reward, terminated, truncated, _ = env.step(action)
    assert reward == 0.0 and not truncated
    if action % 2 == 0:
        assert goes_left(action)
        assert obs == B and not terminated
    else:
        assert not goes_left(action)
        assert obs == A and terminated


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
    with pytest.raises(ValueError, match="n_actions"):
        MaximizationBiasEnv(n_actions=3)
    with pytest.raises(TypeError, match="n_actions"):
        MaximizationBiasEnv(n_actions=2.0)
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
