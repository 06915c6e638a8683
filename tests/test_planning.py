"""Value iteration checked against facts found another way.

Shortest paths are counted by breadth-first search on the map, a policy's
value is found by solving its linear Bellman system, and the greedy policy is
played on the real environment.
"""

from collections import deque

import gymnasium as gym
import numpy as np
import pytest

from rlcourse.core.exploration import greedy_actions
from rlcourse.core.planning import (
    q_error,
    reachable_states,
    start_distribution,
    start_value,
    transition_arrays,
    value_iteration,
)
from tests.test_presets import optimal_taxi_return


def policy_value(env, policy, gamma):
    """Solve v = r_pi + gamma * P_pi v for a deterministic policy, from env.P."""
    P = env.unwrapped.P
    n = len(P)
    a_matrix, b = np.eye(n), np.zeros(n)
    for s in range(n):
        for p, s2, r, terminated in P[s][int(policy[s])]:
            b[s] += p * r
            if not terminated:
                a_matrix[s, s2] -= gamma * p
    return np.linalg.solve(a_matrix, b)


def shortest_path_steps(desc):
    """Steps from S to G on a FrozenLake map, avoiding holes (breadth-first)."""
    rows, cols = len(desc), len(desc[0])
    start = next((r, c) for r in range(rows) for c in range(cols) if desc[r][c] == b"S")
    steps, queue = {start: 0}, deque([start])
    while queue:
        r, c = queue.popleft()
        if desc[r][c] == b"G":
            return steps[(r, c)]
        for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            cell = (r + dr, c + dc)
            if (
                0 <= cell[0] < rows
                and 0 <= cell[1] < cols
                and cell not in steps
                and desc[cell[0]][cell[1]] != b"H"
            ):
                steps[cell] = steps[(r, c)] + 1
                queue.append(cell)
    raise AssertionError("no path")


def play_greedy(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, _ = env.step(int(policy[obs]))
        total += reward
        if terminated or truncated:
            return total


def test_cliffwalking_undiscounted_optimum_is_the_13_step_path():
    env = gym.make("CliffWalking-v1", max_episode_steps=100)
    q_star = value_iteration(env, gamma=1.0)
    # Up, 11 steps right along the cliff's edge, down: 13 steps of -1.
    assert start_value(env, q_star) == -13
    assert play_greedy(env, greedy_actions(q_star), seed=0) == -13


@pytest.mark.parametrize("map_name", ["4x4", "8x8"])
@pytest.mark.parametrize("gamma", [1.0, 0.9])
def test_deterministic_frozenlake_optimum_is_the_discounted_shortest_path(
    map_name, gamma
):
    env = gym.make("FrozenLake-v1", map_name=map_name, is_slippery=False)
    steps = shortest_path_steps(env.unwrapped.desc)
    assert steps == (6 if map_name == "4x4" else 14)
    # The reward 1 comes on the last step, discounted steps - 1 times.
    value = start_value(env, value_iteration(env, gamma))
    assert value == pytest.approx(gamma ** (steps - 1), rel=1e-12)


@pytest.mark.parametrize("map_name", ["4x4", "8x8"])
def test_slippery_frozenlake_greedy_policy_is_worth_what_value_iteration_says(
    map_name,
):
    env = gym.make("FrozenLake-v1", map_name=map_name, is_slippery=True)
    gamma = 0.99
    q_star = value_iteration(env, gamma)
    policy = greedy_actions(q_star)
    np.testing.assert_allclose(
        policy_value(env, policy, gamma), q_star.max(axis=1), atol=1e-8
    )


def test_no_policy_beats_the_slippery_frozenlake_optimum():
    env = gym.make("FrozenLake-v1", is_slippery=True)
    gamma = 0.99
    v_star = value_iteration(env, gamma).max(axis=1)
    rng = np.random.default_rng(0)
    best_policy = greedy_actions(value_iteration(env, gamma))
    for _ in range(200):
        policy = rng.integers(0, 4, size=16)
        assert (policy_value(env, policy, gamma) <= v_star + 1e-8).all()
    # Nor does changing the optimal policy's action in any one state.
    for s in range(16):
        for a in range(4):
            policy = best_policy.copy()
            policy[s] = a
            assert (policy_value(env, policy, gamma) <= v_star + 1e-8).all()


def test_slippery_frozenlake_success_probability_matches_play():
    # Undiscounted, the start value is the probability of reaching the goal.
    env = gym.make("FrozenLake-v1", is_slippery=True, max_episode_steps=1000)
    q_star = value_iteration(env, gamma=1.0)
    policy = greedy_actions(q_star)
    wins = np.mean([play_greedy(env, policy, seed) for seed in range(2000)])
    # 2000 Bernoulli trials: standard error below 0.01.
    assert wins == pytest.approx(start_value(env, q_star), abs=0.03)


def test_taxi_best_expected_return_from_its_start_states():
    env = gym.make("Taxi-v4")
    value = start_value(env, value_iteration(env, gamma=1.0))
    assert value == pytest.approx(optimal_taxi_return(), abs=1e-9)
    assert value == pytest.approx(7.93, abs=0.005)


def test_q_star_satisfies_the_bellman_optimality_equation():
    env = gym.make("Taxi-v4")
    gamma = 0.95
    q = value_iteration(env, gamma)
    P = env.unwrapped.P
    for s in (0, 17, 328, 499):
        for a in range(6):
            backup = sum(
                p * (r + (0.0 if done else gamma * q[s2].max()))
                for p, s2, r, done in P[s][a]
            )
            assert q[s, a] == pytest.approx(backup, abs=1e-8)


def test_transition_arrays_split_reward_and_non_terminal_moves():
    env = gym.make("CliffWalking-v1")
    reward, moves = transition_arrays(env)
    assert reward[36, 1] == -100  # stepping into the cliff
    assert moves[36, 1, 36] == 1  # ... sends the agent back to the start
    assert reward[35, 2] == -1 and moves[35, 2].sum() == 0  # down to the goal ends


def test_reachable_states():
    assert len(reachable_states(gym.make("FrozenLake-v1"))) == 16 - 4 - 1
    cliff = reachable_states(gym.make("CliffWalking-v1"))
    assert set(range(37, 48)).isdisjoint(cliff) and len(cliff) == 37


def test_q_error_over_states_and_seeds():
    env = gym.make("CliffWalking-v1")
    q_star = value_iteration(env, gamma=1.0)
    zeros = np.zeros((3, 48, 4))
    all_states = q_error(zeros, q_star)
    reachable = q_error(zeros, q_star, states=reachable_states(env))
    assert all_states.shape == (3,)
    assert (reachable <= all_states).all()
    assert q_error(q_star, q_star) == 0.0


def test_start_distribution_sums_to_one():
    for env_id in ("CliffWalking-v1", "FrozenLake-v1", "Taxi-v4"):
        assert start_distribution(gym.make(env_id)).sum() == pytest.approx(1.0)


def test_bad_input_is_refused_with_a_clear_message():
    env = gym.make("FrozenLake-v1")
    with pytest.raises(ValueError, match="`gamma` must be in"):
        value_iteration(env, gamma=1.5)
    with pytest.raises(ValueError, match="`tol`"):
        value_iteration(env, gamma=0.9, tol=0)
    with pytest.raises(ValueError, match="`max_iterations`"):
        value_iteration(env, gamma=0.9, max_iterations=0)
    with pytest.raises(RuntimeError, match="did not converge in `max_iterations`=3"):
        value_iteration(env, gamma=0.99, max_iterations=3)
    with pytest.raises(TypeError, match="env.unwrapped.P"):
        value_iteration(gym.make("CartPole-v1"), gamma=0.9)
    with pytest.raises(TypeError, match="initial_state_distrib"):
        start_distribution(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="sum to 1"):
        value_iteration({0: {0: [(0.5, 0, 1.0, True)]}}, gamma=0.9)
    with pytest.raises(ValueError, match="outside"):
        value_iteration({0: {0: [(1.0, 3, 1.0, True)]}}, gamma=0.9)
    with pytest.raises(ValueError, match="q_star"):
        q_error(np.zeros((2, 3)), np.zeros((2, 2)))
