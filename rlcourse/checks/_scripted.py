"""Tiny scripted worlds for checking a whole learning loop, whatever the order
of its random draws; each stops a loop that steps before ``reset`` or after an
episode ended, sends a bad action, or takes too many steps, with a hint.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

from rlcourse.checks._framework import Case, _is_int


class ScriptedEnv(gym.Env):
    """A Discrete world (``_start``, ``_move``) recording ``actions``, ``endings``
    and ``transitions``."""

    observation_space: spaces.Discrete
    action_space: spaces.Discrete
    spec: EnvSpec

    def __init__(
        self,
        name: str,
        case: str,
        n_states: int,
        n_actions: int,
        max_episode_steps: int | None,
        max_total_steps: int,
    ):
        self.observation_space = spaces.Discrete(n_states)
        self.action_space = spaces.Discrete(n_actions)
        self.action_space.seed(0)
        env_id = f"rlcourse-check/{type(self).__name__}-v0"
        self.spec = EnvSpec(env_id, None, max_episode_steps=max_episode_steps)
        self.actions: list[list[int]] = []
        self.endings: list[str] = []
        self.transitions: list[tuple[int, int, float, int, bool]] = []
        self._case = Case(name, case)
        self._max_total_steps, self._total_steps = max_total_steps, 0
        self._state, self._ended = 0, ""

    def _start(self) -> int:
        raise NotImplementedError

    def _move(self, state: int, action: int) -> tuple[int, float, bool]:
        raise NotImplementedError

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> Any:
        super().reset(seed=seed)
        self.actions.append([])
        self._ended = ""
        self._state = self._start()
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


class TableEnv(ScriptedEnv):
    """A deterministic world of tables ``[s][a]`` from state 0, and its toy-text ``P``.

    Example:
        >>> env = TableEnv("demo", "a chain", [[1], [0]], [[1.0], [2.0]], [[0], [1]])
        >>> env.reset(), env.step(0)[:3], env.step(0)[:3], env.endings
        ((0, {}), (1, 1.0, False), (0, 2.0, True), ['terminated'])
    """

    def __init__(
        self,
        name: str,
        case: str,
        next_states: Any,
        rewards: Any,
        terminal: Any,
        max_episode_steps: int | None = None,
        max_total_steps: int = 10_000,
    ):
        self._next = np.array(next_states, dtype=np.int64)
        self._reward = np.array(rewards, dtype=np.float64)
        self._terminal = np.array(terminal, dtype=bool)
        n_states, n_actions = self._next.shape
        super().__init__(
            name, case, n_states, n_actions, max_episode_steps, max_total_steps
        )
        self.P = {
            s: {a: [(1.0, *self._move(s, a))] for a in range(n_actions)}
            for s in range(n_states)
        }

    def _start(self) -> int:
        return 0

    def _move(self, state: int, action: int) -> tuple[int, float, bool]:
        return (
            int(self._next[state, action]),
            float(self._reward[state, action]),
            bool(self._terminal[state, action]),
        )


class ContextEnv(ScriptedEnv):
    """One-step episodes from state ``k % n_states``; action ``a`` pays ``10s + a``."""

    def __init__(self, name: str, case: str, n_states: int, n_actions: int):
        super().__init__(name, case, n_states, n_actions, 10, 10_000)

    def _start(self) -> int:
        return (len(self.actions) - 1) % int(self.observation_space.n)

    def _move(self, state: int, action: int) -> tuple[int, float, bool]:
        return state, 10.0 * state + action, True


class BanditEnv(ScriptedEnv):
    """One state; action 0 pays 1, the others 0; episodes end after ``length`` steps."""

    def __init__(
        self, name: str, case: str, n_actions: int, length: int, max_total_steps: int
    ):
        super().__init__(name, case, 1, n_actions, 2 * length, max_total_steps)
        self.length = length

    def _start(self) -> int:
        return 0

    def _move(self, state: int, action: int) -> tuple[int, float, bool]:
        return 0, float(action == 0), len(self.actions[-1]) >= self.length
