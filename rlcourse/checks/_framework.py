"""The machinery shared by every exercise check.

A check is a list of *cases*, functions of no arguments that each call the
student's function on one known input and judge it (:class:`Case`), run by
:func:`_run_check`; :func:`_diagnose` names a mistake by the buggy function
that gives the same answer.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import inspect
import math
import numbers
import os
import signal
import sys
import threading
import types
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any, NoReturn

import gymnasium as gym
import numpy as np

from rlcourse.checks._feedback import _PACKAGE_DIR, ExerciseError, _is_checks_frame


class _NotWritten(Exception):
    """Internal: the student's function raised NotImplementedError."""


#: Each case of a check must finish within this many seconds.
CASE_TIME_LIMIT_S = 10.0


@dataclasses.dataclass(frozen=True)
class Verdict:
    """What a check found: true when every case passed, false when not written.

    Shown as printed text, not as a cell's value ``True`` (nbgrader warns then).

    Example:
        >>> verdict = Verdict(True, "✓ f passes all 3 checks")
        >>> bool(verdict), verdict
        (True, ✓ f passes all 3 checks)
    """

    __module__ = "rlcourse.checks"

    passed: bool
    line: str

    def __bool__(self) -> bool:
        return self.passed

    def __repr__(self) -> str:
        return self.line

    def _ipython_display_(self) -> None:  # the cell's output: this line, as text
        print(self.line)


def _run_check(
    name: str,
    fn: Callable[..., Any],
    cases: Sequence[Callable[[], object]],
    *,
    check: str | None = None,
    answers: Iterable[object] = (),
) -> Verdict:
    """Run the cases in order, each under a time limit, refusing ``answers``."""
    check = check or f"check_{name}"
    if not callable(fn):
        raise TypeError(
            f"{check} needs your function itself: call {check}({name}), "
            f"not {name}(...); got {type(fn).__name__}: {fn!r}"
        )
    found = _package_answer(fn, name, tuple(answers), _UNWRAP_DEPTH, set())
    if found is not None:
        raise ExerciseError(
            f"{name}: this is rlcourse's own {found}, not your {name}: the "
            f"exercise is to write it yourself (the package's version is "
            f"there to compare with afterwards)"
        )
    try:
        for number, case in enumerate(cases):
            _CURRENT_CASE.pop(name, None)
            with _time_limit(CASE_TIME_LIMIT_S, name, number):
                case()
    except _NotWritten:
        message = f"✗ {name} is not written yet: "
        message += "replace the `raise NotImplementedError` in the exercise cell"
        # nbgrader (which sets NBGRADER_EXECUTION) gives full marks to a cell
        # that does not raise.
        if os.environ.get("NBGRADER_EXECUTION"):
            raise ExerciseError(message) from None
        return Verdict(False, message)
    count = len(cases)
    passes = "passes its 1 check" if count == 1 else f"passes all {count} checks"
    return Verdict(True, f"✓ {name} {passes}")


def _run_table(
    name: str,
    fn: Callable[..., Any],
    case: Callable[..., None],
    rows: Iterable[Sequence[Any]],
    **kwargs: Any,
) -> Verdict:
    """:func:`_run_check` with one case per row of a table: ``case(fn, *row)``."""
    cases = [functools.partial(case, fn, *row) for row in rows]
    return _run_check(name, fn, cases, **kwargs)


_UNWRAP_DEPTH = 4  # how deep _package_answer follows wrappers


def _package_answer(
    obj: object, name: str, answers: tuple[object, ...], depth: int, seen: set[int]
) -> str | None:
    """The package function that ``obj`` is or wraps, named; else None."""
    if depth < 0 or id(obj) in seen:
        return None
    seen.add(id(obj))
    inner = [
        getattr(obj, attribute, None)
        for attribute in ("func", "__wrapped__", "__func__", "__self__", "py_func")
    ]
    if not isinstance(obj, (types.FunctionType, type, types.ModuleType)):
        calls = [
            vars(k)["__call__"] for k in type(obj).__mro__ if "__call__" in vars(k)
        ]
        inner += calls[:1]  # a callable object: its class's __call__
    for item in inner:
        if item is not None and item is not obj:
            found = _package_answer(item, name, answers, depth - 1, seen)
            if found is not None:
                return found
    code = getattr(obj, "__code__", None)
    if not isinstance(code, types.CodeType):
        return None
    if _in_package(code) or any(code is getattr(a, "__code__", None) for a in answers):
        return _qualified_name(obj)
    for used in _referenced(obj):
        if _is_answer(used, name, answers):
            return _qualified_name(used)
        if isinstance(used, types.FunctionType) and not _in_package(used.__code__):
            found = _package_answer(used, name, answers, depth - 1, seen)
            if found is not None:
                return found
    return None


def _in_package(code: types.CodeType) -> bool:
    return os.path.abspath(code.co_filename).startswith(_PACKAGE_DIR + os.sep)


def _is_answer(obj: object, name: str, answers: tuple[object, ...]) -> bool:
    if any(obj is a or (isinstance(a, type) and isinstance(obj, a)) for a in answers):
        return True
    code = getattr(obj, "__code__", None)
    return (
        isinstance(code, types.CodeType)
        and _in_package(code)
        and getattr(obj, "__name__", None) == name
    )


def _referenced(fn: Any) -> list[Any]:
    """``fn``'s closure and the globals its code names (and their attributes)."""
    found = []
    for cell in fn.__closure__ or ():
        with contextlib.suppress(ValueError):  # an empty cell
            found.append(cell.cell_contents)
    names: set[str] = set()
    codes = [fn.__code__]
    while codes:
        code = codes.pop()
        names.update(code.co_names)
        codes += [c for c in code.co_consts if isinstance(c, types.CodeType)]
    namespace = fn.__globals__
    for used in [namespace[n] for n in names if n in namespace] + found[:]:
        found.append(used)
        found += [getattr(used, n) for n in names if _has(used, n)]
    return found


def _has(obj: object, attribute: str) -> bool:
    try:
        return attribute in vars(obj)
    except TypeError:
        return False


def _qualified_name(obj: Any) -> str:
    if not hasattr(obj, "__qualname__"):
        obj = type(obj)
    module = getattr(obj, "__module__", None) or "rlcourse"
    return f"{module}.{obj.__qualname__}"


class _TimedOut(BaseException):
    """A case ran out of time; a BaseException, so ``except Exception`` misses it."""


#: Once the student's code has caught a time-out, retry this often (seconds).
RETRY_INTERVAL_S = 0.01

#: After this many caught time-outs the check says it cannot stop the code.
GIVE_UP_AFTER = 300

_BARE_EXCEPT = "a bare `except:` (or `except BaseException:`) catches the time-out "
_BARE_EXCEPT += "and Ctrl-C too"
_CATCH_FEWER = "catch only the exceptions you expect (`except ValueError:`)"
_GIVE_UP = "✗ {name}: your function has caught the check's time-out {n} times and "
_GIVE_UP += f"goes on running: {_BARE_EXCEPT}, so neither this check nor 'Interrupt "
_GIVE_UP += "the kernel' can stop it. Restart the kernel (Kernel > Restart Kernel), "
_GIVE_UP += f"then {_CATCH_FEWER}"


@contextlib.contextmanager
def _time_limit(seconds: float, name: str, case: int) -> Iterator[None]:
    """Stop the block after ``seconds`` (``SIGALRM``: POSIX, main thread only)."""
    main_thread = threading.current_thread() is threading.main_thread()
    if not (hasattr(signal, "setitimer") and main_thread):
        yield
        return

    # armed: cleared once the block has stopped; fired: time-outs raised.
    state = types.SimpleNamespace(armed=True, fired=0, traced=False)

    def raise_on_next_line(frame: types.FrameType, event: str, arg: object) -> Any:
        if not state.armed or _is_checks_frame(frame):
            return None
        if event == "line":
            raise _TimedOut()
        return raise_on_next_line

    def stop(signum: int, frame: types.FrameType | None) -> None:
        if not state.armed:
            return
        state.fired += 1
        caught = state.fired - 1  # all time-outs but the last were caught
        if caught:
            if caught == 1:
                signal.setitimer(signal.ITIMER_REAL, RETRY_INTERVAL_S, RETRY_INTERVAL_S)
            elif caught == GIVE_UP_AFTER:
                print(_GIVE_UP.format(name=name, n=caught), flush=True)
                signal.setitimer(signal.ITIMER_REAL, seconds, seconds)
            # Trace the frames between the check and this line, and new ones.
            while frame is not None and frame.f_code is not _run_check.__code__:
                if not _is_checks_frame(frame):
                    frame.f_trace = raise_on_next_line
                    frame.f_trace_lines = True
                frame = frame.f_back
            state.traced = True
            sys.settrace(raise_on_next_line)
        raise _TimedOut()

    previous_trace = sys.gettrace()
    previous = signal.signal(signal.SIGALRM, stop)
    before = signal.setitimer(signal.ITIMER_REAL, seconds, seconds)
    try:
        yield
    except _TimedOut:
        state.armed = False
        message = f"{name}: your function did not return within {seconds:g} s on case "
        message += f"{case + 1} ({_CURRENT_CASE.get(name, 'see the check')}); it was "
        message += "stopped. Look for a loop that never ends: an episode loop must "
        message += "stop when `terminated or truncated` is True"
        if state.fired > 1:
            caught = state.fired - 1
            message += f". Something in it caught the check's time-out {caught} "
            message += f"time(s) first: {_BARE_EXCEPT}; {_CATCH_FEWER}"
        raise ExerciseError(message) from None
    finally:
        state.armed = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if state.traced:
            sys.settrace(previous_trace)
        if before[0] > 0:  # someone else's timer: give it its remaining time back
            signal.setitimer(signal.ITIMER_REAL, *before)


#: The case now running, per exercise, for the time-out message.
_CURRENT_CASE: dict[str, str] = {}


@dataclasses.dataclass
class Case:
    """One case of a check: the exercise, the case's name and the input shown.

    Example:
        >>> case = Case("f", "a zero table", "f(q=[[0, 0]])")
        >>> case.require(1 + 1 == 2, "2", "2")  # passes: nothing happens
        >>> case.fail("q[0, 0] == 1", "q[0, 0] == 0", "add one")
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: f, case 'a zero table':
          input:    f(q=[[0, 0]])
          expected: q[0, 0] == 1
          got:      q[0, 0] == 0
          hint: add one
    """

    exercise: str
    name: str
    given: str = ""

    def call(
        self,
        fn: Callable[..., Any],
        *args: Any,
        crash_hint: Callable[[Exception], str | None] | None = None,
        **kwargs: Any,
    ) -> Any:
        """``fn(*args, **kwargs)``; a crash fails this case, hint ``crash_hint(it)``."""
        name, case = self.exercise, self.name
        _CURRENT_CASE[name] = repr(case)
        try:
            return fn(*args, **kwargs)
        except NotImplementedError:
            raise _NotWritten() from None
        except ExerciseError:
            raise
        except Exception as exc:
            hint = crash_hint(exc) if crash_hint else None
            shown = [_short(a) for a in args]
            shown += [f"{k}={_short(v)}" for k, v in kwargs.items()]
            raise ExerciseError(
                f"{name}, case {case!r}: your function raised "
                f"{type(exc).__name__}: {exc}\n"
                f"  called as: {name}({', '.join(shown)})\n"
                f"  (the traceback above shows the line in your code)"
                + (f"\n  hint: {hint}" if hint else "")
            ) from exc

    def fail(self, expected: object, got: object, hint: str = "") -> NoReturn:
        """Raise the :class:`ExerciseError` for a wrong answer in this case."""
        message = f"{self.exercise}, case {self.name!r}:\n  input:    {self.given}\n"
        message += f"  expected: {expected}\n  got:      {got}"
        raise ExerciseError(message + (f"\n  hint: {hint}" if hint else ""))

    def require(self, ok: bool, expected: object, got: object, hint: str = "") -> None:
        """:meth:`fail` unless ``ok``."""
        if not ok:
            self.fail(expected, got, hint)

    def within(self, count: int, limit: int, what: str, hint: str = "") -> None:
        """Fail once ``count`` (of steps, resets, ...) goes over ``limit``."""
        self.require(
            count <= limit,
            f"at most {limit} {what} in this case",
            f"more {what} than that",
            hint,
        )

    def number(self, value: object, expected: str, hint: str = "") -> float:
        """``value`` as a float if it is one real number (:func:`_real`), else fail."""
        got = _real(value)
        if got is None:
            self.fail(expected, repr(value), hint)
        return got


#: A mistake: a small buggy version of the answer, and the hint for it.
Mistake = tuple[Callable[..., Any], str]


def _diagnose(
    mistakes: Iterable[Mistake],
    matches: Callable[[Callable[..., Any]], bool],
    default: str,
) -> str:
    """The hint of the first mistake whose buggy function ``matches`` the answer."""
    for buggy, hint in mistakes:
        with contextlib.suppress(Exception):
            if matches(buggy):
                return hint
    return default


def _replaced(fn: Callable[..., Any], **swaps: Any) -> Callable[..., Any]:
    """``fn`` with arguments replaced by values or by functions of all of them."""
    signature = inspect.signature(fn)

    def buggy(*args: Any) -> Any:
        given = signature.bind(*args).arguments
        made = {k: swap(given) if callable(swap) else swap for k, swap in swaps.items()}
        return fn(**given | made)

    return buggy


def _run_update_check(
    fn: Callable[..., Any],
    rows: Iterable[Sequence[Any]],
    reference: Callable[..., Any],
    mistakes: Iterable[Mistake],
    rule: str,
    *,
    name: str = "",
    label: str = "q",
    one_entry: bool = True,
) -> Verdict:
    """Check an in-place update returning its TD error: a case per ``(title, table,
    *args)``, judged by :func:`_judge_table` against ``reference``."""
    name = name or reference.__name__

    def run(title: str, rows: Any, *args: Any) -> None:
        start = np.array(rows, dtype=np.float64)
        case = Case(name, title, _arguments(reference, start, *args))
        expected = start.copy()
        answer = expected, reference(expected, *args)
        table = start.copy()
        td = case.call(fn, table, *args)

        def same(buggy: Callable[..., Any]) -> bool:
            replayed = start.copy()
            buggy(replayed, *args)
            return np.allclose(replayed, table, rtol=1e-9, atol=1e-12)

        hint = functools.partial(_diagnose, mistakes, same)
        entry = tuple(args[:2]) if one_entry else None
        _judge_table(case, start, table, td, answer, hint, rule, entry, label)

    cases = [functools.partial(run, *row) for row in rows]
    return _run_check(name, fn, cases, answers=[reference])


def _judge_table(
    case: Case,
    start: np.ndarray,
    table: np.ndarray,
    td: object,
    answer: tuple[np.ndarray, float],
    hint: Callable[[str], str],
    default: str,
    entry: tuple[int, ...] | None,
    label: str,
) -> None:
    """Judge ``table`` (from ``start``) and ``td`` against the ``answer`` pair."""
    expected, expected_td = answer
    where = f"{label}[{', '.join(map(str, entry))}]" if entry else label
    case.require(
        not (isinstance(td, np.ndarray) and td.shape == table.shape),
        f"the TD error {expected_td:g} (a number), with {label} changed in place",
        "an array of the table's shape",
        f"update {where} in place and `return td_error`, not the table",
    )
    if np.array_equal(table, start) and not np.array_equal(expected, start):
        first = tuple(int(i) for i in np.argwhere(expected != start)[0])
        case.fail(
            f"{label}[{', '.join(map(str, first))}] changed in place to "
            f"{expected[first]:g}",
            f"{label} unchanged: {start.tolist()}",
            f"write into the table you were given ({label}[...] += ...); a copy "
            f"does not reach the caller",
        )
    wrong = np.argwhere(~np.isclose(table, expected, rtol=1e-9, atol=1e-12))
    if wrong.size:
        first = tuple(int(i) for i in wrong[0])
        if entry and first != entry:
            default = f"only {where} may change"
        shown = f"{label}[{', '.join(map(str, first))}]"
        case.fail(
            f"{shown} == {expected[first]:g} afterwards",
            f"{shown} == {table[first]:g}",
            hint(default),
        )
    got = case.number(
        td,
        f"the TD error returned: {expected_td:g} (one number)",
        f"end with `return td_error`, where td_error = target - "
        f"{label}[state, action] computed before the update",
    )
    case.require(
        _close(got, expected_td),
        f"TD error {expected_td:g}"
        + (f" (of {label}, which was updated)" * (label != "q")),
        f"{got:g}",
        f"return target - {label}[state, action], with the value BEFORE the update",
    )


def _frequencies(
    case: Case, draw: Callable[[], Any], shares: Sequence[float], calls: int, hint: str
) -> tuple[np.ndarray, bool]:
    """Count ``calls`` draws' int actions; each within 5 binomial std of its share?"""
    p = np.asarray(shares, dtype=float)
    counts = np.zeros(p.size, dtype=int)
    for _ in range(calls):
        action = draw()
        case.require(
            _is_int(action) and 0 <= int(action) < p.size,
            f"an int action in 0..{p.size - 1}",
            repr(action),
            hint,
        )
        counts[int(action)] += 1
    width = 5 * np.sqrt(calls * p * (1 - p)) + 1e-9 * calls
    return counts, bool(np.all(np.abs(counts - calls * p) <= width))


def _observations(env_id: str, seed: int, steps: int = 200) -> list[np.ndarray]:
    """The observations of one episode of random actions, seeded."""
    with gym.make(env_id) as env:
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        observations = [obs]
        for _ in range(steps):
            obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
            observations.append(obs)
            if terminated or truncated:
                break
    return observations


def _arguments(fn: Callable[..., Any], *values: Any) -> str:
    """``name=value, ...``: ``values`` under the names of ``fn``'s parameters."""
    names = inspect.signature(fn).parameters
    return ", ".join(f"{k}={_short(v)}" for k, v in zip(names, values, strict=False))


def _short(value: object) -> str:
    if isinstance(value, np.ndarray):
        if value.size <= 100 and value.dtype.kind in "iuf":  # on one line
            return repr(np.round(value, 4).tolist())
        return np.array2string(value, precision=4, separator=", ", threshold=20)
    if isinstance(value, gym.Env):
        return f"<{value.spec.id if value.spec else type(value).__name__} env>"
    if isinstance(value, np.random.Generator):
        return "rng"
    if callable(value):
        return getattr(value, "__name__", "a function")
    return repr(value)


def _is_int(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _close(a: float, b: float) -> bool:
    return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)


def _real(value: object) -> float | None:
    """``value`` as a float if one real number (size-1 array, not bool), else None."""
    if isinstance(value, np.ndarray):
        if value.size != 1 or value.dtype.kind not in "iuf":
            return None
        value = value.reshape(()).item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None
    return float(value)


class _ReadOnlyModule(types.ModuleType):
    """A module whose names cannot be given new values (see :func:`_read_only`)."""

    def __setattr__(self, attribute: str, value: object) -> None:
        raise self._refused(attribute)

    def __delattr__(self, attribute: str) -> None:
        raise self._refused(attribute)

    def _refused(self, attribute: str) -> AttributeError:
        return AttributeError(
            f"{self.__name__}.{attribute} cannot be replaced: the checks compare "
            f"your functions with the package's own, and keep them as they were "
            f"imported. Define your own names in the notebook instead"
        )


def _read_only(*modules: types.ModuleType) -> None:
    """Make ``modules`` refuse assignments, which could swap an answer for a bug."""
    for module in modules:
        if not isinstance(module, _ReadOnlyModule):
            module.__class__ = _ReadOnlyModule
