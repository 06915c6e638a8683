"""Tiny scripted worlds for checking a whole learning loop, whatever the order
of its random draws; each stops a loop that steps before ``reset`` or after an
episode ended, sends a bad action, or takes too many steps, with a hint.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

from rlcourse.checks._framework import Case, _is_int


class TableEnv(gym.Env):
    """A deterministic world of tables ``[s][a]``, and its toy-text ``P``;
    episode ``k`` starts in ``starts[k % len(starts)]``. It records the
    ``actions`` of each episode, how each ended (``endings``) and every
    ``(s, a, r, s2, terminated)`` (``transitions``).

    Example:
        >>> env = TableEnv("demo", "a chain", [[1], [0]], [[1.0], [2.0]], [[0], [1]])
        >>> env.reset(), env.step(0)[:3], env.step(0)[:3], env.endings
        ((0, {}), (1, 1.0, False), (0, 2.0, True), ['terminated'])
    """

    observation_space: spaces.Discrete
    action_space: spaces.Discrete
    spec: EnvSpec

    def __init__(
        self,
        name: str,
        case: str,
        next_states: Any,
        rewards: Any,
        terminal: Any,
        max_episode_steps: int | None = None,
        max_total_steps: int = 10_000,
        starts: Sequence[int] = (0,),
    ):
        self._next = np.array(next_states, dtype=np.int64)
        self._reward = np.array(rewards, dtype=np.float64)
        self._terminal = np.array(terminal, dtype=bool)
        n_states, n_actions = self._next.shape
        self.observation_space = spaces.Discrete(n_states)
        self.action_space = spaces.Discrete(n_actions)
        self.action_space.seed(0)
        env_id, limit = "rlcourse-check/TableEnv-v0", max_episode_steps
        self.spec = EnvSpec(env_id, None, max_episode_steps=limit)
        self.P = {
            s: {a: [(1.0, *self._move(s, a))] for a in range(n_actions)}
            for s in range(n_states)
        }
        self.actions: list[list[int]] = []
        self.endings: list[str] = []
        self.transitions: list[tuple[int, int, float, int, bool]] = []
        self._case, self._starts = Case(name, case), starts
        self._max_total_steps, self._total_steps = max_total_steps, 0
        self._state, self._ended = 0, ""

    def _move(self, state: int, action: int) -> tuple[int, float, bool]:
        return (
            int(self._next[state, action]),
            float(self._reward[state, action]),
            bool(self._terminal[state, action]),
        )

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> Any:
        super().reset(seed=seed)
        self._state = self._starts[len(self.actions) % len(self._starts)]
        self.actions.append([])
        self._ended = ""
        return self._state, {}

    def step(self, action: Any) -> Any:
        self._case.given = f"{self.spec.id}, episode {len(self.actions)}"
        self._case.require(
            bool(self.actions),
            "env.reset() before the first env.step()",
            "env.step() with no reset",
            "start every episode with `state, _ = env.reset()`",
        )
        if self._ended == "truncated":
            hint = "the episode went on after `truncated` was True. Reaching the time "
            hint += "limit ends the episode too: stop when `terminated or truncated` "
            hint += "(but bootstrap the update unless `terminated`)"
        else:
            hint = "never resetting between episodes? Every episode must start with "
            hint += "`state, _ = env.reset()` (and end when `terminated or truncated`)"
        self._case.require(
            not self._ended,
            "env.reset() before stepping again",
            f"env.step() after the episode had {self._ended}, with no reset",
            hint,
        )
        n = int(self.action_space.n)
        self._case.require(
            _is_int(action) and 0 <= action < n,
            f"an action in range({n}), an int",
            repr(action),
            "an action is an int: a random one from rng.integers(n_actions), the "
            "greedy one from int(np.argmax(q[state]))",
        )
        self._total_steps += 1
        hint = "run exactly config.episodes episodes, each ending when `terminated or "
        self._case.within(
            self._total_steps, self._max_total_steps, "steps", hint + "truncated`"
        )
        episode = self.actions[-1]
        episode.append(int(action))
        next_state, reward, terminated = self._move(self._state, int(action))
        limit = self.spec.max_episode_steps
        truncated = not terminated and limit is not None and len(episode) >= limit
        if terminated or truncated:
            self._ended = "terminated" if terminated else "truncated"
            self.endings.append(self._ended)
        self.transitions.append(
            (self._state, int(action), reward, next_state, terminated)
        )
        self._state = next_state
        return next_state, float(reward), terminated, truncated, {}


def context_env(name: str, case: str, n_states: int, n_actions: int) -> TableEnv:
    """One-step episodes from state ``k % n_states``; action ``a`` pays ``10s + a``."""
    states = np.repeat(np.arange(n_states)[:, None], n_actions, axis=1)
    rewards = 10.0 * states + np.arange(n_actions)
    ends, starts = np.ones_like(states), range(n_states)
    return TableEnv(name, case, states, rewards, ends, 10, starts=starts)
