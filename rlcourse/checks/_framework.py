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

import contextlib
import math
import os
import signal
import threading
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


#: Each case of a check must finish within this many seconds (see
#: :func:`_time_limit`); a student's endless loop is stopped with a message.
CASE_TIME_LIMIT_S = 10.0


def graded_by_nbgrader() -> bool:
    """Whether nbgrader is executing the notebook (``nbgrader autograde``/``validate``).

    nbgrader sets the environment variable ``NBGRADER_EXECUTION`` (to
    ``"autograde"`` or ``"validate"``) around the kernel it starts; see
    ``nbgrader/converters/autograde.py`` and ``nbgrader/validator.py``.
    """
    return bool(os.environ.get("NBGRADER_EXECUTION"))


def _run_check(
    name: str,
    fn: Callable,
    cases: list[Callable[[], None]],
    *,
    check: str | None = None,
) -> bool:
    """Run every case in order, each under a time limit; print one line.

    Args:
        name: The student's function's name (``"q_update"``).
        fn: The student's function.
        cases: The cases, each a function of no arguments.
        check: The name of the public check (``"check_q_update"``), quoted
            when ``fn`` is not a function.

    Returns:
        True if every case passes. False if ``fn`` is not written yet (it
        raises ``NotImplementedError``), after one friendly line; under
        nbgrader that raises :class:`ExerciseError` instead, since nbgrader
        gives full marks to a graded cell that does not raise.
    """
    if not callable(fn):
        call = f"{check}({name})" if check else f"the check with {name}"
        raise TypeError(
            f"{check or 'this check'} needs your function itself: call {call}, "
            f"not {name}(...); got {type(fn).__name__}: {fn!r}"
        )
    try:
        for number, case in enumerate(cases):
            _CURRENT_CASE.pop(name, None)
            with _time_limit(CASE_TIME_LIMIT_S, name, number):
                case()
    except _NotWritten:
        message = (
            f"✗ {name} is not written yet: replace the `raise NotImplementedError` "
            f"in the exercise cell"
        )
        if graded_by_nbgrader():
            raise ExerciseError(message) from None
        print(message)
        return False
    print(f"✓ {name} passes all {len(cases)} checks")
    return True


class _TimedOut(BaseException):
    """Internal: a case ran out of time. A BaseException, like KeyboardInterrupt,
    so that a student's ``except Exception`` cannot swallow it."""


@contextlib.contextmanager
def _time_limit(seconds: float, name: str, case: int):
    """Stop the block after ``seconds`` with an :class:`ExerciseError`.

    Uses ``SIGALRM`` (``signal.setitimer``), so it works in the main thread
    on POSIX systems, which is where a Jupyter kernel runs its cells. The
    previous handler and timer are restored. Elsewhere (Windows, or another
    thread) there is no time limit; the checks' environments still cap the
    number of steps and resets, so a loop that steps them cannot run forever.

    Once the time is up, the alarm repeats every ``seconds`` until the block
    has stopped: library code that catches every exception (numba compiling
    a kernel on its first call, say) may swallow one time-out, but not all.
    """
    usable = (
        hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    if not usable:
        yield
        return

    armed = [True]  # cleared as soon as the block has stopped

    def stop(signum, frame):
        if armed[0]:
            raise _TimedOut()

    previous = signal.signal(signal.SIGALRM, stop)
    before = signal.setitimer(signal.ITIMER_REAL, seconds, seconds)
    try:
        yield
    except _TimedOut:
        armed[0] = False
        raise ExerciseError(
            f"{name}: your function did not return within {seconds:g} s on case "
            f"{case + 1} ({_CURRENT_CASE.get(name, 'see the check')}); it was "
            f"stopped. Look for a loop that never ends: an episode loop must stop "
            f"when `terminated or truncated` is True"
        ) from None
    finally:
        armed[0] = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if before[0] > 0:  # someone else's timer: give it its remaining time back
            signal.setitimer(signal.ITIMER_REAL, *before)


#: The description of the case now running, per exercise, for the time-out
#: message (set by :func:`_call`).
_CURRENT_CASE: dict[str, str] = {}


def _call(name: str, case: str, fn: Callable, *args, **kwargs):
    """Call the student's ``fn``; report its crashes as the case that caused them."""
    _CURRENT_CASE[name] = repr(case)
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

    def __init__(self, env, name, case, max_steps=100_000, max_resets=10_000):
        super().__init__(env)
        self._name, self._case = name, case
        self.reset_seeds: list[int | None] = []
        self._over = True
        self._steps = 0
        self._max_steps = max_steps
        self._max_resets = max_resets

    def reset(self, *, seed=None, options=None):
        if len(self.reset_seeds) >= self._max_resets:
            _fail(
                self._name,
                self._case,
                f"{self.env.spec.id}",
                f"at most {self._max_resets} env.reset calls in this case",
                "more resets than that: the loop keeps starting new episodes",
            )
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
