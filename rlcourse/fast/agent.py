"""The agent's half of the loop, compiled: state index, action choice, update.

Each function is the numba twin of one in the core (``Discretizer``,
``epsilon_greedy``, ``q_update`` ...), with the same arithmetic and random
draws; an optional ``allowed`` table ``(n_states, n_actions)`` holds the action
masks. Functions take the whole table and a row number: a view ``q[state]``
per step would cost more than the rest of the work.

Example:
    >>> packed = pack_edges([np.array([0.0]), np.array([2.0, 4.0, 6.0, 8.0])], (2, 5))
    >>> state_index(np.array([0.5, 3.0], dtype=np.float32), *packed)
    6
    >>> q = np.zeros((10, 2))
    >>> q_update(q, 6, 1, 1.0, 7, False, 0.5, 0.9)
    1.0
    >>> float(q[6, 1]), greedy_action(q, 6)
    (0.5, 1)
    >>> epsilon_greedy(q, 6, 0.0, np.random.default_rng(0))  # epsilon 0: the best
    1
    >>> ours, numpys = np.random.default_rng(3), np.random.default_rng(3)
    >>> [integer_below(ours, 3) for _ in range(8)] == [
    ...     int(numpys.integers(0, 3)) for _ in range(8)]
    True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rlcourse.core import double_q
from rlcourse.core.discretization import row_major_strides
from rlcourse.fast._jit import integer_below, jit


def pack_edges(
    edges: Sequence[np.ndarray], bins: Sequence[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A Discretizer's ``edges`` and ``bins`` as ``(table, counts, strides)``: the
    edges in rows padded with ``+inf``, their number per row, and each
    dimension's row-major stride."""
    n_dims = len(bins)
    width = max(1, max(len(e) for e in edges))
    table = np.full((n_dims, width), np.inf)
    counts = np.zeros(n_dims, dtype=np.int64)
    for i, row in enumerate(edges):
        table[i, : len(row)] = np.asarray(row, dtype=np.float64)
        counts[i] = len(row)
    strides = np.array(row_major_strides(tuple(bins)), dtype=np.int64)
    return table, counts, strides


@jit
def state_index(
    obs: np.ndarray, edges: np.ndarray, n_edges: np.ndarray, strides: np.ndarray
) -> int:
    """Flat state number of one observation (see :func:`pack_edges`).

    A dimension's bin is the number of its edges ``<= obs[i]`` (as
    ``np.searchsorted(..., side="right")``), combined in row-major order.
    """
    state = 0
    for i in range(obs.size):
        x = np.float64(obs[i])  # float32 -> float64 is exact
        bin_i = 0
        for j in range(n_edges[i]):
            bin_i += edges[i, j] <= x
        state += bin_i * strides[i]
    return state


@jit
def best_value(q: np.ndarray, state: int, allowed: np.ndarray | None = None) -> float:
    """``q[state].max()``, over the ``allowed`` actions if given."""
    if allowed is None:
        best = q[state, 0]
        for a in range(1, q.shape[1]):
            if q[state, a] > best:
                best = q[state, a]
        return best
    best = -np.inf
    for a in range(q.shape[1]):
        if allowed[state, a] and q[state, a] > best:
            best = q[state, a]
    return best


@jit
def greedy_action(q: np.ndarray, state: int, allowed: np.ndarray | None = None) -> int:
    """``np.argmax(q[state])``, the first best action (of the ``allowed`` ones)."""
    if allowed is None:
        best = 0
        for a in range(1, q.shape[1]):
            if q[state, a] > q[state, best]:
                best = a
        return best
    best = -1
    for a in range(q.shape[1]):
        if allowed[state, a] and (best < 0 or q[state, a] > q[state, best]):
            best = a
    return best


@jit
def epsilon_greedy(
    q: np.ndarray,
    state: int,
    epsilon: float,
    rng: np.random.Generator,
    allowed: np.ndarray | None = None,
) -> int:
    """Explore with probability ``epsilon``, else take a best action of ``state``.

    The reference's draws: one ``rng.random()``, then ``rng.integers(0,
    n_allowed)`` to explore, or ``rng.integers(0, n_tied)`` only on a tie
    (each by :func:`~rlcourse.fast._jit.integer_below`).
    """
    n_actions = q.shape[1]
    if rng.random() < epsilon:
        if allowed is None:
            return integer_below(rng, n_actions)
        n_allowed = 0
        for a in range(n_actions):
            if allowed[state, a]:
                n_allowed += 1
        pick = integer_below(rng, n_allowed)  # which allowed action
        for a in range(n_actions):
            if allowed[state, a]:
                if pick == 0:
                    return a
                pick -= 1
        return -1  # unreachable
    best = best_value(q, state, allowed)
    n_best = 0
    for a in range(n_actions):
        if allowed is not None and not allowed[state, a]:
            continue
        if q[state, a] == best:
            n_best += 1
    pick = 0 if n_best == 1 else integer_below(rng, n_best)
    for a in range(n_actions):
        if allowed is not None and not allowed[state, a]:
            continue
        if q[state, a] == best:
            if pick == 0:
                return a
            pick -= 1
    return -1  # unreachable


@jit
def q_update(q: np.ndarray, state: int, action: int, reward: float, next_state: int,
             terminated: bool, alpha: float, gamma: float,
             allowed: np.ndarray | None = None) -> float:  # fmt: skip
    """One Q-learning update of ``q[state, action]``, in place.

    ``target = r`` if terminated, else ``r + gamma * max_a' Q(s', a')`` (a
    truncation still bootstraps); returns the TD error before the update.
    """
    if terminated:
        target = reward
    else:
        target = reward + gamma * best_value(q, next_state, allowed)
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return td_error


@jit
def td_step(algorithm, q, state, action, reward, next_state, terminated, alpha,
            gamma, epsilon, rng) -> int:  # fmt: skip
    """The update of ``config.algorithm``, by its index in ``ALGORITHMS``.

    0 is :func:`q_update`; 1 SARSA, returning the ``a'`` it draws (-1 if
    none); 2 Expected Sarsa, summed in the reference's order.
    """
    next_action = -1
    if algorithm == 0:
        q_update(q, state, action, reward, next_state, terminated, alpha, gamma)
        return next_action
    if terminated:
        target = reward
    elif algorithm == 1:
        next_action = epsilon_greedy(q, next_state, epsilon, rng)
        target = reward + gamma * q[next_state, next_action]
    else:
        n = q.shape[1]
        expected = (1 - epsilon) * best_value(q, next_state)
        for a in range(n):
            expected += epsilon / n * q[next_state, a]
        target = reward + gamma * expected
    q[state, action] += alpha * (target - q[state, action])
    return next_action


@jit
def visit_step(
    counts: np.ndarray, state: int, action: int, alpha: float, omega: float
) -> float:
    """Count an update of ``(state, action)``; return ``alpha / n**omega``.

    As :func:`rlcourse.core.update.step_size`; ``omega == 0`` (a constant step)
    counts nothing.
    """
    if omega == 0.0:
        return alpha
    counts[state, action] += 1.0
    return alpha / counts[state, action] ** omega


#: Double Q-learning's update is the core's own function, compiled, not a twin
#: (compiled, ``update.q_update``'s ``q[s].max()`` runs 3x slower than a loop).
double_q_update = jit(double_q.double_q_update)
