"""The maximization-bias world of Sutton & Barto, Example 6.7, as a Gymnasium env.

Two non-terminal states, A (where every episode starts) and B::

        end  <--left-- B <--left-- A --right--> end
     N(-0.1, 1)                 0             0

* From **A**, an *even* action goes **left** to B with reward 0, and an *odd*
  action goes **right** and ends the episode with reward 0. A uniformly
  random action therefore goes left half the time, as in the book.
* From **B**, every action ends the episode with a reward drawn from a
  normal distribution with mean -0.1 and standard deviation 1.

Going left is a mistake: it is worth -0.1 on average, going right 0. But
*some* of B's ten actions will have paid well in the few samples seen so
far, and ``max_a Q(B, a)`` picks exactly those: Q-learning believes that
left pays and goes there far more often than it should. Double Q-learning
(:mod:`rlcourse.double_q`) removes that bias.

Observations are ``Discrete(2)``: **0 is A and 1 is B** (:data:`A`,
:data:`B`). The episode ends on the step that leaves A to the right or
leaves B; that step returns the observation of the state it was taken in
(there is no terminal state to observe, and ``terminated=True`` says that
nothing follows). Actions are ``Discrete(10)`` everywhere: B has ten actions
and A uses the same space, split into even (left) and odd (right).

The reward noise comes from the environment's own ``np_random``, seeded by
``reset(seed=...)`` as in every Gymnasium environment: one
``np_random.normal(-0.1, 1.0)`` per step taken in B, and no other draw.

Importing :mod:`rlcourse` registers the env as ``rlcourse/MaximizationBias-v0``
with a time limit of :data:`MAX_EPISODE_STEPS` steps (an episode has at most
two, so the limit never binds; it is there so that nothing can hang).

Example:
    >>> import gymnasium as gym
    >>> import rlcourse  # registers the environment
    >>> env = gym.make("rlcourse/MaximizationBias-v0")
    >>> env.reset(seed=0)
    (0, {})
    >>> env.step(1)[:3]  # an odd action from A: right, the end
    (0, 0.0, True)
    >>> env.reset()[0], env.step(4)[:3]  # an even action from A: left, to B
    (0, (1, 0.0, False))
    >>> _, reward, terminated, _, _ = env.step(7)  # any action from B ends it
    >>> terminated, round(reward, 3)
    (True, 0.026)
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

#: The observation of state A, where every episode starts.
A = 0
#: The observation of state B, reached by going left from A.
B = 1
#: The registered id.
ENV_ID = "rlcourse/MaximizationBias-v0"
#: The time limit of the registered env (episodes last one or two steps).
MAX_EPISODE_STEPS = 10


def goes_left(action: int) -> bool:
    """Whether ``action`` taken in A goes left, to B: the even actions.

    Example:
        >>> [goes_left(a) for a in range(4)]
        [True, False, True, False]
    """
    return action % 2 == 0


class MaximizationBiasEnv(gym.Env):
    """Sutton & Barto's Example 6.7: start in A; left leads to B and a noisy end.

    Args:
        n_actions: The number of actions, an even int >= 2 (B's actions; in A,
            the even ones go left, the odd ones right). The book's figure uses
            10.
        mean: The mean of the reward paid on leaving B (the book: -0.1).
        std: Its standard deviation, > 0 (the book: 1).
    """

    metadata = {"render_modes": []}

    def __init__(self, n_actions: int = 10, mean: float = -0.1, std: float = 1.0):
        if isinstance(n_actions, bool) or not isinstance(n_actions, (int, np.integer)):
            raise TypeError(f"`n_actions` must be an even int >= 2, got {n_actions!r}")
        if n_actions < 2 or n_actions % 2:
            raise ValueError(f"`n_actions` must be an even int >= 2, got {n_actions!r}")
        if not np.isfinite(mean):
            raise ValueError(f"`mean` must be a finite number, got {mean!r}")
        if not (np.isfinite(std) and std > 0):
            raise ValueError(f"`std` must be a finite number > 0, got {std!r}")
        self.observation_space = spaces.Discrete(2)
        self.action_space = spaces.Discrete(int(n_actions))
        self.mean = float(mean)
        self.std = float(std)
        self.state: int | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)  # seeds self.np_random when a seed is given
        self.state = A
        return A, {}

    def step(self, action):
        if self.state is None:
            raise RuntimeError("call reset() before step(), and after an episode ends")
        if not self.action_space.contains(action):
            raise ValueError(
                f"`action` must be an int in 0..{self.action_space.n - 1}, "
                f"got {action!r}"
            )
        here = self.state
        if here == A and goes_left(int(action)):
            self.state = B
            return B, 0.0, False, False, {}
        if here == A:  # right: the episode ends at once, with nothing paid
            reward = 0.0
        else:  # from B, every action ends the episode with a noisy reward
            reward = float(self.np_random.normal(self.mean, self.std))
        self.state = None
        return here, reward, True, False, {}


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
