"""A tiny deterministic environment, so training tests run in milliseconds."""

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class Corridor(gym.Env):
    """Walk right along ``length`` cells; reaching the end pays +1 and ends.

    Action 1 moves right, action 0 moves left (not below 0). Every other
    step pays 0. With a time limit the episode may instead be truncated.
    """

    def __init__(self, length: int = 5, continuous: bool = False):
        self.length = length
        self.continuous = continuous
        self.action_space = spaces.Discrete(2)
        if continuous:
            self.observation_space = spaces.Box(0.0, float(length), (1,), np.float32)
        else:
            self.observation_space = spaces.Discrete(length + 1)
        self.position = 0

    def _obs(self):
        if self.continuous:
            return np.array([self.position + 0.5], dtype=np.float32)
        return self.position

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position = 0
        return self._obs(), {}

    def step(self, action):
        self.position = max(0, self.position + (1 if action == 1 else -1))
        terminated = self.position == self.length
        return self._obs(), float(terminated), terminated, False, {}


gym.register("Corridor-v0", entry_point=Corridor, max_episode_steps=50)
gym.register("ShortCorridor-v0", entry_point=Corridor, max_episode_steps=3)
