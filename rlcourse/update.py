"""The Q-learning update rule, one transition at a time.

.. math::

    Q(s, a) \\leftarrow Q(s, a) + \\alpha \\bigl[r + \\gamma \\max_{a'} Q(s', a')
    \\cdot (1 - \\text{terminated}) - Q(s, a)\\bigr]

The bracket is the *temporal-difference (TD) error*: how far the new estimate
``r + gamma * max Q[s']`` (the TD target) lies from the old one.

Only a *terminal* transition (the pole fell, the car reached the flag) has no
future to bootstrap from. An episode cut short by a time limit is *truncated*:
the state it stopped in still has a future, so its value is bootstrapped. The
seed tutorial multiplies by ``not (terminated or truncated)`` and so teaches
the agent that step 500 of CartPole is a cliff
(``QLearningConfig(truncation_is_terminal=True)`` reproduces that error, so
that its cost can be measured).
"""

from __future__ import annotations

import numpy as np


def q_update(
    q: np.ndarray,
    state: int,
    action: int,
    reward: float,
    next_state: int,
    terminated: bool,
    alpha: float,
    gamma: float,
    next_mask: np.ndarray | None = None,
) -> float:
    """Apply one Q-learning update to ``q[state, action]``, in place.

    Args:
        q: The Q-table, a float array of shape ``(n_states, n_actions)``.
        state: The state ``s`` the action was taken in.
        action: The action ``a``.
        reward: The reward ``r`` received.
        next_state: The state ``s'`` the environment moved to.
        terminated: True if ``s'`` is terminal (no bootstrapping). Pass
            ``terminated``, never ``terminated or truncated``.
        alpha: The learning rate, in (0, 1].
        gamma: The discount factor, in [0, 1].
        next_mask: None, or the action mask of ``s'`` (nonzero = allowed):
            the max is then taken over the allowed actions only.

    Returns:
        The TD error ``target - Q(s, a)`` before the update.

    Example:
        >>> q = np.zeros((2, 2))
        >>> q[1] = [1.0, 3.0]
        >>> q_update(q, state=0, action=1, reward=1.0, next_state=1,
        ...          terminated=False, alpha=0.5, gamma=0.9)  # 1 + 0.9 * 3 - 0
        3.7
        >>> float(q[0, 1])  # 0 + 0.5 * 3.7
        1.85
        >>> q_update(q, 0, 0, 1.0, 1, False, 0.5, 0.9, next_mask=np.array([1, 0]))
        1.9
    """
    if terminated:
        target = reward
    elif next_mask is None:
        target = reward + gamma * q[next_state].max()
    else:
        target = reward + gamma * q[next_state, np.flatnonzero(next_mask)].max()
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return float(td_error)


def step_size(alpha: float, n: float, omega: float | None) -> float:
    """The step size of the ``n``-th update of one state-action pair.

    .. math:: \\alpha_n = \\alpha / n^{\\omega}

    ``omega=None`` keeps the step constant at ``alpha``: recent targets
    weigh most, so in a stochastic world the estimate keeps jittering around
    the true value. With ``omega`` in (0.5, 1] the steps shrink: their sum
    still diverges (every value can be reached) while the sum of their
    squares converges (the noise averages out). These are the Robbins-Monro
    conditions under which Q-learning converges (Sutton & Barto, section 2.5).

    Args:
        alpha: The first step, in (0, 1].
        n: How many times the pair has been updated, this update included
            (a float >= 1; the engines count in float64).
        omega: The decay exponent, or None for a constant step.

    Example:
        >>> step_size(0.5, 4.0, None)  # constant
        0.5
        >>> step_size(1.0, 4.0, 1.0), step_size(1.0, 4.0, 0.5)  # 1/4, 1/sqrt(4)
        (0.25, 0.5)
    """
    if omega is None:
        return alpha
    return alpha / n**omega


def sarsa_update(
    q: np.ndarray,
    state: int,
    action: int,
    reward: float,
    next_state: int,
    next_action: int,
    terminated: bool,
    alpha: float,
    gamma: float,
) -> float:
    """Apply one SARSA update to ``q[state, action]``, in place.

    SARSA is Q-learning's on-policy twin: its target bootstraps from the
    action the agent really takes next, ``r + gamma * Q(s', a')``, not from
    the best one, so it learns the values of the policy it follows,
    exploration included. It needs no action mask: ``a'`` was chosen among
    the allowed actions (``epsilon_greedy(..., mask)``), so the target
    honours the mask already.

    Args:
        q: The Q-table, a float array of shape ``(n_states, n_actions)``.
        state: The state ``s`` the action was taken in.
        action: The action ``a``.
        reward: The reward ``r`` received.
        next_state: The state ``s'`` the environment moved to.
        next_action: The action ``a'`` chosen in ``s'`` (by the same policy).
        terminated: True if ``s'`` is terminal (no bootstrapping).
        alpha: The learning rate, in (0, 1].
        gamma: The discount factor, in [0, 1].

    Returns:
        The TD error ``target - Q(s, a)`` before the update.

    Example:
        >>> q = np.zeros((2, 2))
        >>> q[1] = [1.0, 3.0]
        >>> sarsa_update(q, state=0, action=1, reward=1.0, next_state=1,
        ...              next_action=0, terminated=False, alpha=0.5, gamma=0.9)
        1.9
        >>> float(q[0, 1])  # 1 + 0.9 * Q(1, 0), not the max Q(1, 1) = 3
        0.95
    """
    if terminated:
        target = reward
    else:
        target = reward + gamma * q[next_state, next_action]
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return float(td_error)


def expected_sarsa_update(
    q: np.ndarray,
    state: int,
    action: int,
    reward: float,
    next_state: int,
    terminated: bool,
    alpha: float,
    gamma: float,
    epsilon: float,
) -> float:
    """Apply one Expected Sarsa update to ``q[state, action]``, in place.

    Expected Sarsa (Sutton & Barto, section 6.6, equation 6.9) bootstraps
    from the *expected* next value under the policy the agent follows:

    .. math::

        Q(s, a) \\leftarrow Q(s, a) + \\alpha \\bigl[r + \\gamma
        \\textstyle\\sum_{a'} \\pi(a' \\mid s') Q(s', a') - Q(s, a)\\bigr]

    Under the course's epsilon-greedy, :math:`\\pi` gives ``epsilon / n`` to
    each of the ``n`` actions and shares ``1 - epsilon`` among the tied best
    ones. The tied best all have the value ``max(q[s'])``, so the sum is
    ``epsilon * mean(q[s']) + (1 - epsilon) * max(q[s'])``. It removes the
    noise of SARSA's sampled ``a'``; with a *greedy* target policy
    (``epsilon = 0``) it is Q-learning's target (section 6.6).

    Args:
        q, state, action, reward, next_state, terminated, alpha, gamma: As
            for :func:`q_update`.
        epsilon: The exploration probability of the policy, in [0, 1].

    Returns:
        The TD error ``target - Q(s, a)`` before the update.

    Example:
        >>> q = np.zeros((2, 2))
        >>> q[1] = [1.0, 3.0]
        >>> expected_sarsa_update(q, 0, 1, reward=1.0, next_state=1,
        ...     terminated=False, alpha=0.5, gamma=1.0, epsilon=0.5)
        3.5
        >>> float(q[0, 1])  # 1 + 0.25 * 1 + 0.75 * 3 = 3.5, half of it
        1.75
    """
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
