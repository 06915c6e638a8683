"""The compiled CartPole and MountainCar agree bit for bit with ``gym.make``.

Each test drives the real environment and the compiled copy with the same
actions for more than 10,000 steps, resets included, and compares the
float32 observations (as bits), rewards, terminations and the time-limit
truncations. The actions mix random ones with a simple controller so that
episodes end in every way: falling or reaching the flag, hitting the time
limit, and (MountainCar) bumping into the left wall.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from rlcourse.fast import cartpole, mountaincar
from rlcourse.fast.engine import PHYSICS as SPECS


def cartpole_controller(obs: np.ndarray) -> int:
    """Push towards where the pole is falling: balances for 500 steps."""
    return int(obs[2] + 0.5 * obs[3] > 0)


def mountaincar_controller(obs: np.ndarray) -> int:
    """Push along the velocity, pumping energy until the car reaches the flag."""
    return 2 if obs[1] >= 0 else 0


def run_side_by_side(env_id, module, controller, n_steps, seed):
    """Step both copies with the same actions; return counts of what happened."""
    env = gym.make(env_id)
    env.action_space.seed(seed)
    chooser = np.random.default_rng([seed, 99])
    env_rng = np.random.default_rng(seed)  # what reset(seed=seed) makes
    time_limit = SPECS[env_id].time_limit
    state = np.empty(module.N_OBS)
    obs = np.empty(module.N_OBS, dtype=np.float32)
    counts = {"episodes": 0, "terminated": 0, "truncated": 0, "steps": 0}

    expected, _ = env.reset(seed=seed)
    module.reset(state, env_rng)
    module.observe(state, obs)
    elapsed = 0
    p_random = 1.0
    for _ in range(n_steps):
        assert expected.dtype == obs.dtype == np.float32
        np.testing.assert_array_equal(expected.view(np.uint32), obs.view(np.uint32))
        if chooser.random() < p_random:
            action = int(chooser.integers(0, module.N_ACTIONS))
        else:
            action = controller(expected)
        expected, reward, terminated, truncated, _ = env.step(action)
        got_reward, got_terminated = module.step(state, action)
        module.observe(state, obs)
        elapsed += 1
        assert got_reward == reward
        assert bool(got_terminated) == terminated
        assert (elapsed >= time_limit) == truncated
        counts["steps"] += 1
        counts["terminated"] += terminated
        counts["truncated"] += truncated
        if terminated or truncated:
            np.testing.assert_array_equal(expected.view(np.uint32), obs.view(np.uint32))
            counts["episodes"] += 1
            expected, _ = env.reset()
            module.reset(state, env_rng)
            module.observe(state, obs)
            elapsed = 0
            p_random = [1.0, 0.05, 0.3][counts["episodes"] % 3]
    env.close()
    return counts


@pytest.mark.parametrize("seed", [0, 7])
def test_cartpole_matches_gymnasium_step_for_step(seed):
    counts = run_side_by_side(
        "CartPole-v1", cartpole, cartpole_controller, 12_000, seed
    )
    assert counts["terminated"] >= 10
    assert counts["truncated"] >= 3  # the 500-step limit was reached


@pytest.mark.filterwarnings("ignore:.*CartPole-v0 is out of date")
def test_cartpole_v0_time_limit_is_200():
    counts = run_side_by_side("CartPole-v0", cartpole, cartpole_controller, 3000, 3)
    assert counts["truncated"] >= 3


@pytest.mark.parametrize("seed", [0, 5])
def test_mountaincar_matches_gymnasium_step_for_step(seed):
    counts = run_side_by_side(
        "MountainCar-v0", mountaincar, mountaincar_controller, 12_000, seed
    )
    assert counts["terminated"] >= 10  # the flag was reached
    assert counts["truncated"] >= 10  # and the 200-step limit too


def test_mountaincar_left_wall_stops_the_car():
    """Pushing left from rest reaches the wall, where velocity becomes 0."""
    env = gym.make("MountainCar-v0")
    expected, _ = env.reset(seed=1)
    state = np.empty(2)
    obs = np.empty(2, dtype=np.float32)
    mountaincar.reset(state, np.random.default_rng(1))
    hits = 0
    for t in range(150):
        action = 2 if 20 <= t < 60 else 0  # swing right, then fall to the wall
        expected, *_ = env.step(action)
        mountaincar.step(state, action)
        mountaincar.observe(state, obs)
        np.testing.assert_array_equal(expected, obs)
        hits += state[0] == mountaincar.MIN_POSITION
    assert hits > 0
    env.close()


@pytest.mark.filterwarnings("ignore:.*CartPole-v0 is out of date")
@pytest.mark.parametrize("env_id", sorted(SPECS))
def test_specs_match_gymnasium(env_id):
    env = gym.make(env_id)
    spec = SPECS[env_id]
    assert spec.time_limit == env.spec.max_episode_steps
    assert spec.n_actions == env.action_space.n
    assert (spec.n_obs,) == env.observation_space.shape
    env.close()


def test_trigonometry_matches_numpy_and_math():
    """The physics rests on compiled cos and sin agreeing to the bit.

    CartPole calls ``np.cos``/``np.sin`` on float64 scalars and MountainCar
    calls ``math.cos``; a compiled loop must give the same numbers.
    """
    numba = pytest.importorskip("numba")

    @numba.njit
    def cos_sin(angles):
        cos = np.empty_like(angles)
        sin = np.empty_like(angles)
        for i in range(angles.size):
            cos[i] = np.cos(angles[i])
            sin[i] = np.sin(angles[i])
        return cos, sin

    angles = np.random.default_rng(0).uniform(-4.0, 4.0, 100_000)
    cos, sin = cos_sin(angles)
    np.testing.assert_array_equal(cos, np.cos(angles))
    np.testing.assert_array_equal(sin, np.sin(angles))
    np.testing.assert_array_equal(cos[:5000], [math.cos(a) for a in angles[:5000]])
