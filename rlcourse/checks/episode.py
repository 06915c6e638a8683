"""The check of notebook 01's exercise: the episode loop, ``run_episode``.

Scripted environments (:data:`CASES`), then a real CartPole-v1 episode.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from rlcourse.checks._framework import (
    Case,
    Verdict,
    _close,
    _is_int,
    _run_check,
    _WatchedEnv,
)
from rlcourse.core.evaluation import greedy_episode, run_policy

NAME, CHECK = "run_episode", "check_episode_return"

# (case, rewards, terminated, truncated, seed)
CASES = [
    ("three steps, then the pole falls", [1.0, 1.0, 1.0], True, False, 0),
    ("rewards that are not all 1 (the last one counts too)",
     [0.5, -2.0, 4.0, 10.0], True, False, 1),
    ("cut by a time limit: truncated, not terminated", [1.0] * 5, False, True, 2),
    ("terminated and truncated on the same last step", [1.0] * 4, True, True, 3),
    ("a long episode of 600 steps", [1.0] * 600, True, False, 4),
    ("the seed must reach env.reset", [2.0, 2.0], True, False, 1234),
]  # fmt: skip

_HINTS = {
    "episode_return": "add every reward, including the last step's; the return is the "
    "sum of rewards, which is not always the number of steps",
    "steps": "count one per env.step call, and loop until the episode ends, not for a "
    "fixed number of steps (CartPole-v1 allows 500)",
    "terminated": "return the last step's `terminated`, not `terminated or truncated`: "
    "a time limit is not a termination",
}


class _Script(gym.Env):
    """Plays ``rewards`` (observation ``[t]``), the end ``flags`` on the last step."""

    observation_space = gym.spaces.Box(0, 10_000, shape=(1,), dtype=np.int64)
    action_space = gym.spaces.Discrete(2)

    def __init__(self, rewards: list[float], *flags: bool):
        self.rewards, self.flags, self.t = rewards, flags, 0

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> Any:
        self.t = 0
        return np.array([0]), {}

    def step(self, action: Any) -> Any:
        self.t += 1
        over = self.t == len(self.rewards)
        terminated, truncated = self.flags if over else (False, False)
        return np.array([self.t]), self.rewards[self.t - 1], terminated, truncated, {}


def _alternating_policy(obs: Any) -> int:
    """Action ``t % 2`` at step ``t``: lets the scripted env see stale observations."""
    return int(np.asarray(obs).reshape(-1)[0]) % 2


def _cartpole_policy(obs: Any) -> int:
    """Push the cart the way the pole is falling: a simple fixed policy."""
    return int(obs[3] > 0)


def check_episode_return(fn: Callable[..., Any]) -> Verdict:
    """Check ``run_episode(env, policy, seed) -> (episode_return, steps, terminated)``.

    Example:
        >>> wrong = lambda env, policy, seed: (0.0, 0, False)
        >>> check_episode_return(wrong)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: run_episode, case 'three steps, then the ...
        ...
          hint: call env.reset(seed=seed) with the seed you were given
    """
    cases = [functools.partial(_script_case, fn, *row) for row in CASES]
    cases.append(functools.partial(_cartpole_case, fn))
    answers = [run_policy, greedy_episode]
    return _run_check(NAME, fn, cases, check=CHECK, answers=answers)


def _script_case(fn: Callable[..., Any], name: str, *row: Any) -> None:
    rewards, terminated, truncated, seed = row
    paid = f"{rewards[0]} each" if len(set(rewards)) == 1 else str(rewards)[1:-1]
    given = f"run_episode(env, policy, seed={seed}) on a scripted env whose "
    given += f"{len(rewards)} steps pay {paid}, the last with terminated="
    case = Case(NAME, name, given + f"{terminated}, truncated={truncated}")
    script = _Script(rewards, terminated, truncated)
    env = _WatchedEnv(script, case, max_steps=100 * len(rewards), max_resets=100)
    got = _episode_tuple(case, case.call(fn, env, _alternating_policy, seed))
    case.require(
        env.reset_seeds[:1] == [seed],
        f"env.reset(seed={seed}) first",
        f"the first reset got seed={env.reset_seeds[0]!r}"
        if env.reset_seeds
        else "no env.reset call",
        "call env.reset(seed=seed) with the seed you were given",
    )
    case.require(
        len(env.reset_seeds) == 1, "one env.reset", f"{len(env.reset_seeds)} resets"
    )
    stale = [t for t, a in enumerate(env.actions) if a != t % 2][:1]
    for t in stale:
        case.fail(
            f"at step {t} the action policy(obs) gives for the newest obs: {t % 2}",
            f"action {env.actions[t]!r}",
            "after each step, keep the new observation (obs, reward, ... = "
            "env.step(action)) and give that to the policy",
        )
    _compare(case, (float(sum(rewards)), len(rewards), terminated), got)


def _cartpole_case(fn: Callable[..., Any]) -> None:
    name = "a real CartPole-v1 episode with seed 42"
    given = "run_episode(gym.make('CartPole-v1'), policy, seed=42), with the policy "
    case = Case(
        NAME, name, given + "'push right when the pole's angular velocity is positive'"
    )
    env = _WatchedEnv(gym.make("CartPole-v1"), case, max_steps=600)
    reference_env = gym.make("CartPole-v1")
    try:
        result = case.call(fn, env, _cartpole_policy, 42)
        expected = run_policy(reference_env, _cartpole_policy, 42)
    finally:
        env.close()
        reference_env.close()
    _compare(case, expected, _episode_tuple(case, result))


def _episode_tuple(case: Case, result: Any) -> tuple[float, int, bool]:
    case.require(
        isinstance(result, (tuple, list)) and len(result) == 3,
        "(episode_return, steps, terminated)",
        repr(result),
        "return a tuple: return episode_return, steps, terminated",
    )
    episode_return, steps, terminated = result
    total = case.number(episode_return, "a number as episode_return")
    case.require(_is_int(steps), "an int as steps", repr(steps))
    case.require(
        isinstance(terminated, (bool, np.bool_)),
        "True or False as terminated",
        repr(terminated),
        "return the `terminated` flag of the last step",
    )
    return total, int(steps), bool(terminated)


def _compare(case: Case, expected: tuple[Any, ...], got: tuple[Any, ...]) -> None:
    for (label, hint), want, have in zip(_HINTS.items(), expected, got, strict=True):
        same = _close(want, have) if label == "episode_return" else want == have
        case.require(same, f"{label}={want!r}", f"{label}={have!r}", hint)
