"""The maximization-bias world of Sutton & Barto, Example 6.7, as a Gymnasium env.

Two non-terminal states, **A = 0** (where every episode starts) and **B = 1**::

        end  <--any of B's-- B <--left-- A --right--> end
             N(-0.1, 1)                0            0

B has *many* actions (10 here, as in ShangtongZhang's reproduction). Left is
worth -0.1, right 0, but ``max_a Q(B, a)`` picks whichever of B's actions paid
well so far, so Q-learning goes left far too often (Figure 6.5; see
:mod:`rlcourse.core.double_q`). A's mask allows only :data:`LEFT` and :data:`RIGHT`.

Example:
    >>> import rlcourse  # registers the environment
    >>> env = gym.make("rlcourse/MaximizationBias-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs, info["action_mask"].tolist()  # in A: left and right only
    (0, [1, 1, 0, 0, 0, 0, 0, 0, 0, 0])
    >>> env.step(LEFT)[:3], env.step(7)[2]  # left to B; any of B's actions ends it
    ((1, 0.0, False), True)
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rlcourse.core.validation import check_env_step, check_range

#: The observations of A (the start) and B, and A's two actions.
A, B = 0, 1
LEFT, RIGHT = 0, 1
ENV_ID = "rlcourse/MaximizationBias-v0"
#: The registered time limit (episodes last one or two steps).
MAX_EPISODE_STEPS = 10
#: The number of B's actions, and so of the action space, and their mean reward.
N_ACTIONS, MEAN = 10, -0.1


def true_q() -> np.ndarray:
    """The true action values ``q*`` (``gamma = 1``), ``(2, N_ACTIONS)``: B's
    mean reward, for ``(A, left)`` too, 0 for A's others. Starting a learner at
    ``q*`` leaves nothing to optimism: any drift left is the bias alone.

    Example:
        >>> true_q()[:, :3].tolist()
        [[-0.1, 0.0, 0.0], [-0.1, -0.1, -0.1]]
    """
    q = np.zeros((2, N_ACTIONS))
    q[B] = MEAN
    q[A, LEFT] = MEAN  # left leads to B
    return q


class MaximizationBiasEnv(gym.Env):
    """Sutton & Barto's Example 6.7: start in A; left leads to B and a noisy end.

    Args:
        std: The standard deviation of B's rewards, > 0 (the book: 1).
    """

    metadata = {"render_modes": []}

    def __init__(self, std: float = 1.0):
        std = check_range("std", std, 0, np.inf, low_open=True, high_open=True)
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(N_ACTIONS)
        #: B's mean reward for each action, float64 ``(N_ACTIONS,)``.
        self.means = np.full(N_ACTIONS, MEAN)
        self.std = std
        #: Every state's action mask, int8 ``(2, N_ACTIONS)``: A allows 0 and 1.
        self.masks = np.ones((2, N_ACTIONS), dtype=np.int8)
        self.masks[A, 2:] = 0
        self.state: int | None = None

    def action_mask(self, state: int) -> np.ndarray:
        """The action mask of ``state`` (1 = allowed), as Taxi's ``action_mask``."""
        return self.masks[state].copy()

    def _info(self, state: int) -> dict:
        return {"action_mask": self.action_mask(state)}

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[int, dict]:
        super().reset(seed=seed)  # seeds self.np_random when a seed is given
        self.state = A
        return A, self._info(A)

    def step(self, action: int) -> tuple[int, float, bool, bool, dict]:
        here, action = check_env_step(self.action_space, self.state, action)
        if here == A and action == LEFT:
            self.state = B
            return B, 0.0, False, False, self._info(B)
        if here == A and action != RIGHT:  # not in A's mask: a no-op, as in Taxi
            return A, 0.0, False, False, self._info(A)
        if here == A:  # right: the episode ends at once, with nothing paid
            reward = 0.0
        else:  # from B, every action ends the episode with a noisy reward
            reward = float(self.np_random.normal(self.means[action], self.std))
        self.state = None
        return here, reward, True, False, self._info(here)


def register() -> None:
    """Register :data:`ENV_ID` with Gymnasium, once (``import rlcourse`` does)."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="rlcourse.core.maximization_bias:MaximizationBiasEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )
