"""The machinery shared by every exercise check.

A check is a list of *cases*: functions of no arguments, each of which calls
the student's function on one known input and compares the answer.

* :func:`_run_check` runs the cases in order, prints the one-line verdict
  and returns it;
* :func:`_call` calls the student's function: ``NotImplementedError`` (the
  stub of a student copy) becomes the quiet "not written yet" line, any other
  crash an :class:`ExerciseError` that names the case and the call;
* :func:`_fail` raises the :class:`ExerciseError` for a wrong answer, always
  in the same shape: input, expected, got, and a hint;
* :class:`_WatchedEnv` wraps a real environment for the checks that let the
  student's loop play episodes (:mod:`rlcourse.checks.episode`,
  :mod:`rlcourse.checks.evaluation`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import gymnasium as gym
import numpy as np


class ExerciseError(AssertionError):
    """A student's function gave a wrong answer on one of a check's cases.

    The message names the exercise, the case, the input, what was expected,
    what came back, and a hint.
    """

    # Students import it from rlcourse.checks, and tracebacks say so.
    __module__ = "rlcourse.checks"


class _NotWritten(Exception):
    """Internal: the student's function raised NotImplementedError."""


def _run_check(name: str, fn: Callable, cases: list[Callable[[], None]]) -> bool:
    """Run every case in order; print one line and return the verdict."""
    if not callable(fn):
        raise TypeError(
            f"check_{name} needs your function itself, e.g. check_{name}({name}), "
            f"but got {type(fn).__name__}: {fn!r}"
        )
    try:
        for case in cases:
            case()
    except _NotWritten:
        print(
            f"✗ {name} is not written yet: replace the `raise NotImplementedError` "
            f"in the exercise cell"
        )
        return False
    print(f"✓ {name} passes all {len(cases)} checks")
    return True


def _call(name: str, case: str, fn: Callable, *args, **kwargs):
    """Call the student's ``fn``; report its crashes as the case that caused them."""
    try:
        return fn(*args, **kwargs)
    except NotImplementedError:
        raise _NotWritten() from None
    except ExerciseError:
        raise
    except Exception as exc:
        raise ExerciseError(
            f"{name}, case {case!r}: your function raised "
            f"{type(exc).__name__}: {exc}\n"
            f"  called as: {_describe_call(name, args, kwargs)}\n"
            f"  (the traceback above shows the line in your code)"
        ) from exc


def _fail(name: str, case: str, given: str, expected, got, hint: str = "") -> None:
    message = (
        f"{name}, case {case!r}:\n"
        f"  input:    {given}\n"
        f"  expected: {expected}\n"
        f"  got:      {got}"
    )
    if hint:
        message += f"\n  hint: {hint}"
    raise ExerciseError(message)


def _describe_call(name: str, args: tuple, kwargs: dict) -> str:
    parts = [_short(a) for a in args] + [f"{k}={_short(v)}" for k, v in kwargs.items()]
    return f"{name}({', '.join(parts)})"


def _short(value) -> str:
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=4, separator=", ")
    if isinstance(value, gym.Env):
        return f"<{value.spec.id if value.spec else type(value).__name__} env>"
    if isinstance(value, np.random.Generator):
        return "rng"
    if callable(value):
        return getattr(value, "__name__", "a function")
    return repr(value)


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(
        value, (bool, np.bool_)
    )


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def _close(a: float, b: float) -> bool:
    return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)


class _WatchedEnv(gym.Wrapper):
    """Wraps a real environment: records resets, refuses steps after the end."""

    def __init__(self, env, name, case, max_steps=100_000):
        super().__init__(env)
        self._name, self._case = name, case
        self.reset_seeds: list[int | None] = []
        self._over = True
        self._steps = 0
        self._max_steps = max_steps

    def reset(self, *, seed=None, options=None):
        self.reset_seeds.append(seed)
        self._over = False
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        if self._over:
            _fail(
                self._name,
                self._case,
                f"{self.env.spec.id}",
                "env.reset() after an episode ends (terminated or truncated), "
                "before stepping again",
                "env.step was called on an episode that had already ended",
                "stop each episode when `terminated or truncated` is True",
            )
        self._steps += 1
        if self._steps > self._max_steps:
            _fail(
                self._name,
                self._case,
                f"{self.env.spec.id}",
                f"at most {self._max_steps} steps in this case",
                "more steps than that: the loop never stops",
            )
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._over = bool(terminated or truncated)
        return obs, reward, terminated, truncated, info
