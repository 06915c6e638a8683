"""Double Q-learning (Sutton & Barto, section 6.7), and the maximization bias.

Q-learning's target ``r + gamma * max_a' Q(s', a')`` picks and values the next
action with the *same* noisy estimates, so whichever is too high wins: the
*maximization bias*. Double Q-learning keeps two tables, one picks while the
other evaluates; a coin chooses which to update:

.. math::

    a^* = \\arg\\max_{a'} Q_1(s', a'), \\qquad
    Q_1(s, a) \\leftarrow Q_1(s, a) + \\alpha \\bigl[r + \\gamma\\, Q_2(s', a^*)
    \\cdot (1 - \\text{terminated}) - Q_1(s, a)\\bigr]

and the same with 1 and 2 swapped (equation 6.10). :func:`max_estimates` shows
the bias, and the double target's underestimate.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import config_or_preset, make_env
from rlcourse.core.exploration import (
    action_mask,
    agent_rng,
    epsilon_greedy,
    epsilon_schedule,
    masks_actions,
)
from rlcourse.core.validation import (
    check_action_space,
    check_env_kwargs,
    check_int,
    check_seeds,
)

#: The settings of Sutton & Barto's Figure 6.5: 300 episodes, alpha 0.1, no
#: discounting, and a constant epsilon of 0.1.
BOOK_CONFIG = QLearningConfig(
    episodes=300, alpha=0.1, gamma=1.0,
    epsilon_start=0.1, epsilon_end=0.1, epsilon_decay=1.0,
)  # fmt: skip

#: The methods of Figure 6.5.
METHODS = ("q_learning", "double_q")


def double_q_update(
    q1: np.ndarray, q2: np.ndarray,
    state: int, action: int, reward: float, next_state: int, terminated: bool,
    alpha: float, gamma: float, rng: np.random.Generator,
    next_mask: np.ndarray | None = None,
) -> float:  # fmt: skip
    """Apply one Double Q-learning update to ``q1`` or ``q2``; return its TD error.

    A fair coin (``rng.random() < 0.5``: update ``q1``) chooses the table to
    update. Its argmax picks the next action (ties: lowest index; with
    ``next_mask``, allowed actions only); the *other* table says what it is
    worth. The other arguments are :func:`~rlcourse.core.update.q_update`'s.

    Example:
        >>> q1, q2 = np.zeros((2, 2)), np.zeros((2, 2))
        >>> q1[1], q2[1] = [1.0, 3.0], [5.0, 0.0]
        >>> rng = np.random.default_rng(0)  # first draw 0.64: update q2
        >>> double_q_update(q1, q2, 0, 0, 1.0, 1, False, 0.5, 1.0, rng)
        2.0
        >>> q2[0].tolist()  # q2 picks action 0 in state 1, q1 rates it 1: 1 + 1
        [1.0, 0.0]
    """
    if rng.random() < 0.5:
        update, evaluate = q1, q2
    else:
        update, evaluate = q2, q1
    if terminated:
        target = reward
    else:
        # The allowed actions, inline: the fast engine compiles this.
        if next_mask is None:
            actions = np.arange(update.shape[1])
        else:
            actions = np.flatnonzero(next_mask)
        best = actions[np.argmax(update[next_state, actions])]
        target = reward + gamma * evaluate[next_state, best]
    td_error = target - update[state, action]
    update[state, action] += alpha * td_error
    return float(td_error)


@dataclasses.dataclass(frozen=True, eq=False)
class DoubleQResult:
    """What :func:`train_double_q` learned from one seed.

    Attributes:
        q1, q2: The two tables, shape ``(n_states, n_actions)``.
        returns, lengths: The return and step count of each episode of ``seed``.
    """

    q1: np.ndarray
    q2: np.ndarray
    returns: np.ndarray
    lengths: np.ndarray
    seed: int

    @property
    def q(self) -> np.ndarray:
        """The table the agent acts on: ``q1 + q2``."""
        return self.q1 + self.q2


def train_double_q(
    env_id: str,
    config: QLearningConfig | None = None,
    seed: int = 0,
    *,
    env_kwargs: dict | None = None,
) -> DoubleQResult:
    """Train Double Q-learning for one seed, on the real Gymnasium environment.

    The loop of :func:`rlcourse.core.training.train_one_episode` with two tables
    starting at ``config.q_init``: act epsilon-greedily on ``q1 + q2``, then
    :func:`double_q_update`. ``seed`` seeds the first ``reset`` and
    :func:`~rlcourse.core.exploration.agent_rng` (actions and coins).

    Example:
        >>> result = train_double_q("rlcourse/MaximizationBias-v0", BOOK_CONFIG)
        >>> result.q1.shape, result.returns.shape
        ((2, 10), (300,))
    """
    env_id, config = config_or_preset(env_id, config)
    check_constant_step(config)
    (seed,) = check_seeds(seed)
    masked = masks_actions(env_id)
    rng = agent_rng(seed)
    returns = np.zeros(config.episodes)
    lengths = np.zeros(config.episodes, dtype=np.int64)
    epsilons = epsilon_schedule(config)
    with make_env(env_id, check_env_kwargs(env_kwargs)) as env:
        space = env.observation_space
        if not isinstance(space, spaces.Discrete) or int(space.start) != 0:
            raise TypeError(
                f"train_double_q needs a Discrete observation space starting at 0, "
                f"but {env_id} has {space!r}"
            )
        q1 = np.full(
            (int(space.n), check_action_space(env.action_space)), config.q_init
        )
        q2 = q1.copy()
        for k in range(config.episodes):
            state, info = env.reset(seed=seed if k == 0 else None)
            mask = action_mask(info, q1.shape[1]) if masked else None
            while True:
                action = epsilon_greedy(q1[state] + q2[state], epsilons[k], rng, mask)
                next_state, reward, terminated, truncated, info = env.step(action)
                next_mask = action_mask(info, q1.shape[1]) if masked else None
                ended = terminated or (config.truncation_is_terminal and truncated)
                double_q_update(q1, q2, state, action, float(reward), next_state,
                                ended, config.alpha, config.gamma, rng,
                                next_mask)  # fmt: skip
                returns[k] += reward
                lengths[k] += 1
                state, mask = next_state, next_mask
                if terminated or truncated:
                    break
    return DoubleQResult(q1=q1, q2=q2, returns=returns, lengths=lengths, seed=seed)


def check_constant_step(config: QLearningConfig) -> None:
    """Double Q-learning here uses a constant step: refuse a step-size schedule."""
    if config.omega is not None:
        raise ValueError(
            f"`config.omega`={config.omega!r}: the Double Q-learning of this module "
            f"uses the constant step `alpha`; pass a config with omega=None"
        )


@dataclasses.dataclass(frozen=True)
class MaxEstimates:
    """Two estimates of ``max_a q(a)`` from samples (see :func:`max_estimates`).

    Attributes:
        true_max: ``max_a q(a)``, the quantity estimated.
        single: The mean over trials of ``max_a mean_1(a)`` (Q-learning's).
        double: The mean of ``mean_2(argmax_a mean_1(a))`` (Double Q-learning's).
        single_se, double_se: Their standard errors over the trials.
    """

    true_max: float
    single: float
    double: float
    single_se: float
    double_se: float


def max_estimates(
    means: Sequence[float],
    samples: int = 10,
    trials: int = 100_000,
    rng: np.random.Generator | None = None,
) -> MaxEstimates:
    """Estimate ``max_a q(a)`` the single way and the double way, over many trials.

    Each trial draws two sets of ``samples`` rewards ``N(means[a], 1)`` per
    action. The *single estimator* ``max_a mean_1(a)`` picks and values with the
    same averages: ``E[single] >= max_a q(a)`` (S&B section 6.7). The *double
    estimator* ``mean_2(argmax_a mean_1(a))`` is unbiased for the action it
    picks, not always the best: ``E[double] <= max_a q(a)`` (van Hasselt 2010).
    ``rng`` None is ``np.random.default_rng(0)``.

    Example:
        >>> e = max_estimates([0.0, -0.1], samples=10, trials=20_000)
        >>> e.true_max, bool(e.single > 0 > e.double)  # over, and under
        (0.0, True)
    """
    true = np.asarray(means, dtype=np.float64)
    if true.ndim != 1 or true.size < 2 or not np.isfinite(true).all():
        raise ValueError(f"`means` must be two or more finite numbers, got {means!r}")
    samples = check_int("samples", samples, minimum=1)
    trials = check_int("trials", trials, minimum=2)
    rng = np.random.default_rng(0) if rng is None else rng
    # The mean of `samples` normal draws is N(mean, 1 / sqrt(samples)).
    scale = 1 / np.sqrt(samples)
    first = rng.normal(true, scale, size=(trials, true.size))
    second = rng.normal(true, scale, size=(trials, true.size))
    single = first.max(axis=1)
    double = second[np.arange(trials), first.argmax(axis=1)]
    root = np.sqrt(trials)
    return MaxEstimates(
        true_max=float(true.max()),
        single=float(single.mean()),
        double=float(double.mean()),
        single_se=float(single.std(ddof=1) / root),
        double_se=float(double.std(ddof=1) / root),
    )
