"""The maximization-bias world of Sutton & Barto, Example 6.7, as a Gymnasium env.

Two non-terminal states, A (where every episode starts) and B::

        end  <--any of B's-- B <--left-- A --right--> end
             N(-0.1, 1)                0            0

* **A** offers exactly two actions: :data:`LEFT` (action 0) moves to B with
  reward 0; :data:`RIGHT` (action 1) ends the episode with reward 0.
* **B** offers *many* actions, every one of which ends the episode with a
  reward drawn from a normal distribution with mean -0.1 and standard
  deviation 1 (Sutton & Barto 2nd ed., section 6.7, Example 6.7).

Going left is a mistake: it is worth -0.1 on average, going right 0. But
*some* of B's actions will have paid well in the few samples seen so far,
and ``max_a Q(B, a)`` picks exactly those: Q-learning believes that left
pays and goes there far more often than it should (Figure 6.5). Double
Q-learning (:mod:`rlcourse.double_q`) is unbiased for the value of the
action it picks.

**How many actions B has.** The book says only "many". 10 is what the widely
used reproduction of the book's figures takes (Shangtong Zhang et al.,
github.com/ShangtongZhang/reinforcement-learning-an-introduction,
``chapter06/maximization_bias.py``: "possible actions in B, maybe 10
actions", ``ACTIONS_B = range(0, 10)``), and the default here.

**State-dependent actions, Gymnasium's way.** The action space is
``Discrete(n_actions)`` in both states (a Gymnasium space cannot change with
the state), and ``reset`` and ``step`` return ``info["action_mask"]``, an
``np.int8`` array with one entry per action, 1 = allowed, as Taxi does: in A
it allows actions 0 and 1 only, in B all of them. Every learner of the
course honours this mask, when acting and in its max
(:func:`rlcourse.exploration.masks_actions` is True for this env). An action
the mask forbids is, as in Taxi, a no-op: it stays in A with reward 0 (so
Gymnasium's ``check_env``, which steps with ``action_space.sample()``,
passes).

Observations are ``Discrete(2)``: **0 is A and 1 is B** (:data:`A`,
:data:`B`). The episode ends on the step that leaves A to the right or
leaves B; that step returns the observation of the state it was taken in
(there is no terminal state to observe, and ``terminated=True`` says that
nothing follows).

The reward noise comes from the environment's own ``np_random``, seeded by
``reset(seed=...)`` as in every Gymnasium environment: one
``np_random.normal(mean, std)`` per step taken in B, and no other draw.

Importing :mod:`rlcourse` registers the env as ``rlcourse/MaximizationBias-v0``
with a time limit of :data:`MAX_EPISODE_STEPS` steps (an episode that honours
the mask has at most two, so the limit never binds; it is there so that
nothing can hang).

Example:
    >>> import gymnasium as gym
    >>> import rlcourse  # registers the environment
    >>> env = gym.make("rlcourse/MaximizationBias-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs, info["action_mask"].tolist()  # in A: left and right only
    (0, [1, 1, 0, 0, 0, 0, 0, 0, 0, 0])
    >>> env.step(RIGHT)[:3]  # right: the end
    (0, 0.0, True)
    >>> env.reset()[0], env.step(LEFT)[:3]  # left, to B
    (0, (1, 0.0, False))
    >>> _, reward, terminated, _, _ = env.step(7)  # any action from B ends it
    >>> terminated, round(reward, 3)
    (True, 0.026)
"""

from __future__ import annotations

from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rlcourse.validation import check_int

#: The observation of state A, where every episode starts.
A = 0
#: The observation of state B, reached by going left from A.
B = 1
#: The action that goes left in A (to B).
LEFT = 0
#: The action that goes right in A (the end).
RIGHT = 1
#: The registered id.
ENV_ID = "rlcourse/MaximizationBias-v0"
#: The time limit of the registered env (episodes last one or two steps).
MAX_EPISODE_STEPS = 10
#: The number of B's actions, and so of the action space, by default.
N_ACTIONS = 10


def goes_left(action: int) -> bool:
    """Whether ``action`` taken in A goes left, to B: :data:`LEFT` only.

    Example:
        >>> [goes_left(a) for a in range(3)]
        [True, False, False]
    """
    return action == LEFT


def action_masks(n_actions: int = N_ACTIONS) -> np.ndarray:
    """Every state's action mask, ``(2, n_actions)`` int8: row A allows 0 and 1.

    Example:
        >>> action_masks(4).tolist()
        [[1, 1, 0, 0], [1, 1, 1, 1]]
    """
    masks = np.ones((2, n_actions), dtype=np.int8)
    masks[A, 2:] = 0
    return masks


def true_q(
    n_actions: int = N_ACTIONS, mean: float | Sequence[float] = -0.1
) -> np.ndarray:
    """The true action values ``q*`` (``gamma = 1``), ``(2, n_actions)``.

    ``q*(B, b)`` is B's mean reward for action ``b``; ``q*(A, left)`` is the
    best of them, ``q*(A, right)`` is 0. The entries of the actions A does
    not have are 0 (no learner that honours the mask reads them). Starting a
    learner at ``q*`` leaves nothing to optimism: any drift towards left is
    the maximization bias alone.

    Example:
        >>> true_q(3).tolist()
        [[-0.1, 0.0, 0.0], [-0.1, -0.1, -0.1]]
    """
    means = np.broadcast_to(np.asarray(mean, dtype=np.float64), (n_actions,))
    q = np.zeros((2, n_actions))
    q[B] = means
    q[A, LEFT] = means.max()
    q[A, RIGHT] = 0.0
    return q


class MaximizationBiasEnv(gym.Env):
    """Sutton & Barto's Example 6.7: start in A; left leads to B and a noisy end.

    Args:
        n_actions: The number of B's actions, an int >= 2: the size of the
            action space (A allows actions 0 and 1 of it). Default 10, as in
            the reproduction code the module docstring names.
        mean: The mean of the reward paid on leaving B (the book: -0.1), one
            number for every action or one per action (to give B's actions
            different true values).
        std: Its standard deviation, > 0 (the book: 1).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        n_actions: int = N_ACTIONS,
        mean: float | Sequence[float] = -0.1,
        std: float = 1.0,
    ):
        n_actions = check_int("n_actions", n_actions, minimum=2)
        try:
            means = np.asarray(mean, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(
                f"`mean` must be a number or {n_actions} numbers, got {mean!r}"
            ) from None
        if means.ndim > 1 or (means.ndim == 1 and means.size != n_actions):
            raise ValueError(
                f"`mean` must be a number or {n_actions} numbers (one per "
                f"action), got {mean!r}"
            )
        if not np.isfinite(means).all():
            raise ValueError(f"`mean` must be finite, got {mean!r}")
        if not (np.isfinite(std) and std > 0):
            raise ValueError(f"`std` must be a finite number > 0, got {std!r}")
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(int(n_actions))
        #: B's mean reward for each action, float64 ``(n_actions,)``.
        self.means = np.broadcast_to(means, (int(n_actions),)).copy()
        self.mean = float(means) if means.ndim == 0 else self.means.copy()
        self.std = float(std)
        self.masks = action_masks(int(n_actions))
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
        if self.state is None:
            raise RuntimeError("call reset() before step(), and after an episode ends")
        if not self.action_space.contains(action):
            raise ValueError(
                f"`action` must be an int in 0..{len(self.means) - 1}, got {action!r}"
            )
        action = int(action)
        here = self.state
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
    """Register :data:`ENV_ID` with Gymnasium (done by ``import rlcourse``).

    Registering again is harmless: an id already registered is left alone.
    """
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="rlcourse.maximization_bias:MaximizationBiasEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )
