"""The Q-learning update rule (Sutton & Barto, 2nd ed., section 6.5), step by step.

.. math::

    Q(s, a) \\leftarrow Q(s, a) + \\alpha \\bigl[r + \\gamma \\max_{a'} Q(s', a')
    \\cdot (1 - \\text{terminated}) - Q(s, a)\\bigr]

The bracket is the *TD error*, from the old estimate to the TD target
``r + gamma * max Q[s']``. Only a *terminal* transition has no future: an episode
cut by a time limit is *truncated* and still bootstraps (treating it as terminal,
``truncation_is_terminal=True``, teaches that step 500 of CartPole is a cliff).
"""

from __future__ import annotations

from operator import index

import numpy as np

from rlcourse.core.validation import check_int, check_range


def q_update(
    q: np.ndarray,
    state: int, action: int, reward: float, next_state: int, terminated: bool,
    alpha: float, gamma: float,
    next_mask: np.ndarray | None = None,
) -> float:  # fmt: skip
    """Apply one Q-learning update to ``q[state, action]``, in place.

    Args:
        q: The Q-table, a float array of shape ``(n_states, n_actions)``.
        state, action, reward, next_state: The transition ``(s, a, r, s')``.
        terminated: True if ``s'`` is terminal (no bootstrapping). Pass
            ``terminated``, never ``terminated or truncated``.
        alpha, gamma: The learning rate in (0, 1] and discount in [0, 1].
        next_mask: None, or the action mask of ``s'`` (nonzero = allowed)
            over which the max is taken.

    Returns:
        The TD error ``target - Q(s, a)``, with Q(s, a) as it was before.

    Raises:
        TypeError, ValueError: For an int table (it would truncate every
            update), a state outside the table (``state=-1`` would update the
            last row), or an ``alpha`` or ``gamma`` out of range.

    Example:
        >>> q = np.zeros((2, 2))
        >>> q[1] = [1.0, 3.0]
        >>> q_update(q, state=0, action=1, reward=1.0, next_state=1,
        ...          terminated=False, alpha=0.5, gamma=0.9)  # 1 + 0.9 * 3 - 0
        3.7
        >>> float(q[0, 1])  # 0 + 0.5 * 3.7
        1.85
    """
    check_step(q, state, action, next_state, alpha, gamma)
    if terminated:
        target = reward
    elif next_mask is None:
        target = reward + gamma * q[next_state].max()
    else:
        target = reward + gamma * q[next_state, np.flatnonzero(next_mask)].max()
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return float(td_error)


def check_step(
    q: np.ndarray,
    state: int,
    action: int,
    next_state: int,
    alpha: float,
    gamma: float,
    *,
    next_action: int = 0,
    epsilon: float = 0.0,
) -> None:
    """Refuse an update that would corrupt ``q`` silently, at O(1) when fine."""
    try:
        rows, columns = q.shape
        fine = (
            q.dtype.kind == "f"
            and 0 <= index(state) < rows
            and 0 <= index(next_state) < rows
            and 0 <= index(action) < columns
            and 0 <= index(next_action) < columns
            and 0.0 < alpha <= 1.0
            and 0.0 <= gamma <= 1.0
            and 0.0 <= epsilon <= 1.0
        )
    except (AttributeError, TypeError, ValueError):  # not an array, not numbers
        fine = False
    if fine:
        return
    if not isinstance(q, np.ndarray) or q.ndim != 2:
        shape = getattr(q, "shape", None)
        raise TypeError(
            f"`q` must be a 2-D numpy array (n_states, n_actions), got "
            f"{type(q).__name__}{'' if shape is None else f' of shape {shape}'}"
        )
    if q.dtype.kind != "f":
        raise TypeError(
            f"`q` must be a float array (an int table truncates every update), "
            f"got dtype {q.dtype}"
        )
    rows, columns = q.shape
    check_int("state", state, 0, rows - 1)
    check_int("next_state", next_state, 0, rows - 1)
    check_int("action", action, 0, columns - 1)
    check_int("next_action", next_action, 0, columns - 1)
    check_range("alpha", alpha, 0, 1, low_open=True)
    check_range("gamma", gamma, 0, 1)
    check_range("epsilon", epsilon, 0, 1)


def step_size(alpha: float, n: float, omega: float | None) -> float:
    """The step size of the ``n``-th update (this one included) of a pair.

    .. math:: \\alpha_n = \\alpha / n^{\\omega}

    ``omega=None`` keeps it at ``alpha``, so in a stochastic world the estimate
    keeps jittering. With ``omega`` in (0.5, 1] the steps' sum diverges while
    their squares' sum converges: the Robbins-Monro conditions under which
    Q-learning converges (Sutton & Barto, section 2.5).

    Example:
        >>> step_size(1.0, 4.0, 1.0), step_size(1.0, 4.0, 0.5)  # 1/4, 1/sqrt(4)
        (0.25, 0.5)
    """
    if omega is None:
        return alpha
    return alpha / n**omega


def sarsa_update(
    q: np.ndarray,
    state: int, action: int, reward: float, next_state: int, next_action: int,
    terminated: bool, alpha: float, gamma: float,
) -> float:  # fmt: skip
    """Apply one SARSA update to ``q[state, action]`` in place; return the TD error.

    SARSA (Sutton & Barto, section 6.4) bootstraps from the action the agent
    really takes next, ``r + gamma * Q(s', a')``, so it learns the values of
    the policy it follows, exploration included (``a'`` already honours a mask).

    The arguments are :func:`q_update`'s, and ``next_action``, the ``a'``.

    Example:
        >>> q = np.zeros((2, 2))
        >>> q[1] = [1.0, 3.0]
        >>> sarsa_update(q, state=0, action=1, reward=1.0, next_state=1,
        ...              next_action=0, terminated=False, alpha=0.5, gamma=0.9)
        1.9
        >>> float(q[0, 1])  # 1 + 0.9 * Q(1, 0), not the max Q(1, 1) = 3
        0.95
    """
    # After an ending no a' is drawn (it may be None), and none is used.
    check_step(q, state, action, next_state, alpha, gamma,
               next_action=0 if terminated else next_action)  # fmt: skip
    target = reward if terminated else reward + gamma * q[next_state, next_action]
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return float(td_error)


def expected_sarsa_update(
    q: np.ndarray,
    state: int, action: int, reward: float, next_state: int, terminated: bool,
    alpha: float, gamma: float, epsilon: float,
) -> float:  # fmt: skip
    """Apply one Expected Sarsa update to ``q[s, a]`` in place; return the TD error.

    Expected Sarsa (Sutton & Barto, section 6.6, equation 6.9) bootstraps
    from the *expected* next value under the policy the agent follows:

    .. math::

        Q(s, a) \\leftarrow Q(s, a) + \\alpha \\bigl[r + \\gamma
        \\textstyle\\sum_{a'} \\pi(a' \\mid s') Q(s', a') - Q(s, a)\\bigr]

    Under epsilon-greedy the sum is ``epsilon * mean(q[s']) + (1 - epsilon) *
    max(q[s'])`` (the tied best share ``1 - epsilon``). It removes the noise of
    SARSA's sampled ``a'``; with ``epsilon = 0`` it is Q-learning's target.

    The arguments are :func:`q_update`'s, and the policy's ``epsilon``.

    Example:
        >>> q = np.zeros((2, 2))
        >>> q[1] = [1.0, 3.0]
        >>> expected_sarsa_update(q, 0, 1, reward=1.0, next_state=1,
        ...     terminated=False, alpha=0.5, gamma=1.0, epsilon=0.5)
        3.5
        >>> float(q[0, 1])  # 1 + 0.25 * 1 + 0.75 * 3 = 3.5, half of it
        1.75
    """
    check_step(q, state, action, next_state, alpha, gamma, epsilon=epsilon)
    if terminated:
        target = reward
    else:
        row = q[next_state]
        expected = (1 - epsilon) * row.max()  # the best share 1 - epsilon
        for value in row:  # and every action has epsilon / n
            expected += epsilon / row.size * value
        target = reward + gamma * expected
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return float(td_error)
