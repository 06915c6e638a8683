"""The compiled agent pieces equal the core's reference functions exactly.

Same observation -> same state index as :class:`Discretizer`; same Generator
-> same epsilon-greedy actions *and* the same draws left in the stream; same
transitions -> bit-identical Q-tables and TD errors.
"""

from __future__ import annotations

import numpy as np
import pytest

from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import CARTPOLE_BOUNDS
from rlcourse.core.exploration import epsilon_greedy
from rlcourse.core.update import q_update
from rlcourse.fast import agent

DISCRETIZERS = [
    Discretizer(*CARTPOLE_BOUNDS, (3, 3, 8, 12)),
    Discretizer([-4.8, -4.0, -0.42, -4.0], [4.8, 4.0, 0.42, 4.0], 20),
    Discretizer(
        np.array([-1.2, -0.07], dtype=np.float32),  # MountainCar's float32 box
        np.array([0.6, 0.07], dtype=np.float32),
        (80, 80),
    ),
    Discretizer([0.0, -1.0, 5.0], [1.0, 1.0, 6.0], (1, 2, 7)),  # a 1-bin dimension
]


def packed(disc):
    return agent.pack_edges(disc.edges, disc.bins)


@pytest.mark.parametrize("disc", DISCRETIZERS, ids=repr)
def test_state_index_matches_discretizer(disc):
    rng = np.random.default_rng(0)
    span = disc.high - disc.low
    obs = rng.uniform(
        disc.low - 0.2 * span, disc.high + 0.2 * span, (5000, disc.low.size)
    )
    # Values exactly on (float32-rounded) edges and on the bounds, too.
    for i, edges in enumerate(disc.edges):
        if edges.size:
            obs[: edges.size, i] = edges
            obs[edges.size : 2 * edges.size, i] = np.nextafter(edges, -np.inf)
    obs[-1], obs[-2] = disc.low, disc.high
    obs = obs.astype(np.float32)  # what environments return
    edges, n_edges, strides = packed(disc)
    got = [agent.state_index(o, edges, n_edges, strides) for o in obs]
    assert got == [disc(o) for o in obs]
    assert min(got) >= 0 and max(got) < disc.n_states


def test_pack_edges_pads_and_strides():
    disc = DISCRETIZERS[3]
    table, counts, strides = packed(disc)
    assert counts.tolist() == [0, 1, 6]
    assert strides.tolist() == [14, 7, 1]
    assert np.isinf(table[0]).all()


@pytest.mark.parametrize("epsilon", [0.0, 0.1, 0.5, 1.0])
def test_epsilon_greedy_draws_equal_the_reference(epsilon):
    """Same actions from the same Generator, including random tie-breaks."""
    values = np.random.default_rng(1).integers(0, 3, (400, 4)).astype(np.float64)
    values[:50] = 0.0  # all four tied
    ours, theirs = np.random.default_rng(42), np.random.default_rng(42)
    got = [agent.epsilon_greedy(values, i, epsilon, ours) for i in range(len(values))]
    expected = [epsilon_greedy(v, epsilon, theirs) for v in values]
    assert got == expected
    assert ours.random() == theirs.random()  # and the streams are still in step


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 1000, 2**31 + 1, 2**32 - 1])
def test_integer_below_draws_what_numpys_integers_draws(n):
    # 2**31 + 1 redraws about half the time (Lemire's rejection); random() in
    # between takes the other half of a 64-bit output that a 32-bit draw left.
    ours, numpys = np.random.default_rng(n), np.random.default_rng(n)
    for _ in range(2000):
        assert agent.integer_below(ours, n) == int(numpys.integers(0, n))
        assert ours.random() == numpys.random()
    assert ours.bit_generator.state == numpys.bit_generator.state


def test_epsilon_greedy_with_two_and_three_actions():
    for n_actions in (2, 3):
        values = np.zeros((300, n_actions))
        values[100:200, 0] = 1.0  # a clear best
        values[200:, -1] = -1.0  # a tie among the others
        ours, theirs = np.random.default_rng(3), np.random.default_rng(3)
        got = [agent.epsilon_greedy(values, i, 0.2, ours) for i in range(len(values))]
        assert got == [epsilon_greedy(v, 0.2, theirs) for v in values]


def test_greedy_action_is_first_argmax():
    values = np.array([[1.0, 3.0, 3.0], [0.0, 0.0, 0.0], [-1.0, -2.0, -1.0]])
    assert [agent.greedy_action(values, i) for i in range(3)] == [1, 0, 0]
    assert [agent.best_value(values, i) for i in range(3)] == [3.0, 0.0, -1.0]


def test_q_update_gives_identical_tables():
    """Fed the same 20,000 transitions, both updates give the same bits."""
    rng = np.random.default_rng(7)
    n_states, n_actions = 50, 3
    states = rng.integers(0, n_states, 20_000)
    actions = rng.integers(0, n_actions, 20_000)
    rewards = rng.choice([-1.0, 1.0, 0.5], 20_000)
    next_states = rng.integers(0, n_states, 20_000)
    terminated = rng.random(20_000) < 0.1
    q_fast = np.zeros((n_states, n_actions))
    q_ref = np.zeros((n_states, n_actions))
    for t in range(20_000):
        args = (
            int(states[t]),
            int(actions[t]),
            float(rewards[t]),
            int(next_states[t]),
            bool(terminated[t]),
            0.2,
            0.99,
        )
        td_fast = agent.q_update(q_fast, *args)
        td_ref = q_update(q_ref, *args)
        assert td_fast == td_ref
    np.testing.assert_array_equal(q_fast, q_ref)
    assert np.count_nonzero(q_ref) > 100


def test_q_update_does_not_bootstrap_a_terminal_step():
    q = np.zeros((2, 2))
    q[1] = 10.0
    assert agent.q_update(q, 0, 0, 1.0, 1, True, 0.5, 0.9) == 1.0
    assert agent.q_update(q, 0, 1, 1.0, 1, False, 0.5, 0.9) == 10.0


# ---------------------------------------------------------------------------
# Action masks: the compiled functions honour an `allowed` table as the
# reference honours `mask`, draw for draw
# ---------------------------------------------------------------------------


def random_masks(rng, n_states, n_actions):
    allowed = (rng.random((n_states, n_actions)) < 0.5).astype(np.int8)
    allowed[np.arange(n_states), rng.integers(0, n_actions, n_states)] = 1  # >= 1
    return allowed


@pytest.mark.parametrize("epsilon", [0.0, 0.3, 1.0])
def test_masked_epsilon_greedy_draws_equal_the_reference(epsilon):
    rng = np.random.default_rng(5)
    values = rng.integers(0, 3, (500, 6)).astype(np.float64)
    values[:60] = 0.0  # all tied
    allowed = random_masks(rng, 500, 6)
    ours, theirs = np.random.default_rng(9), np.random.default_rng(9)
    got = [agent.epsilon_greedy(values, i, epsilon, ours, allowed) for i in range(500)]
    expected = [
        epsilon_greedy(values[i], epsilon, theirs, allowed[i]) for i in range(500)
    ]
    assert got == expected
    assert all(allowed[i, a] for i, a in enumerate(got))  # never a masked action
    assert ours.random() == theirs.random()


def test_masked_greedy_action_and_best_value():
    values = np.array([[1.0, 3.0, 3.0], [5.0, 0.0, 0.0], [-1.0, -2.0, -1.0]])
    allowed = np.array([[1, 0, 1], [0, 1, 1], [0, 1, 0]], dtype=np.int8)
    assert [agent.greedy_action(values, i, allowed) for i in range(3)] == [2, 1, 1]
    assert [agent.best_value(values, i, allowed) for i in range(3)] == [3.0, 0.0, -2.0]


def test_masked_q_update_gives_identical_tables():
    rng = np.random.default_rng(11)
    n_states, n_actions, n = 20, 4, 5000
    allowed = random_masks(rng, n_states, n_actions)
    q_fast = rng.normal(size=(n_states, n_actions))
    q_ref = q_fast.copy()
    for _ in range(n):
        s, a, s2 = (
            int(rng.integers(n_states)),
            int(rng.integers(n_actions)),
            int(rng.integers(n_states)),
        )
        r, done = float(rng.normal()), bool(rng.random() < 0.1)
        td_fast = agent.q_update(q_fast, s, a, r, s2, done, 0.3, 0.9, allowed)
        td_ref = q_update(q_ref, s, a, r, s2, done, 0.3, 0.9, next_mask=allowed[s2])
        assert td_fast == td_ref
    np.testing.assert_array_equal(q_fast, q_ref)
