"""Checks for the notebooks' exercises: run a student's function on known cases.

Each ``check_*`` function takes the function the student wrote, runs it on
several cases whose answers are known, and then either

* prints one line such as ``✓ q_update passes all 8 checks`` and returns
  True;
* raises :class:`ExerciseError` (an ``AssertionError``) whose message names
  the case, the exact input, what was expected and what came back, with a
  hint about the usual cause;
* or, when the function still raises ``NotImplementedError`` (the stub in a
  student copy of a notebook), prints one friendly line and returns False,
  with no traceback.

The expected answers come from the package itself (:func:`rlcourse.q_update`,
:func:`rlcourse.epsilon_greedy`, :func:`rlcourse.evaluate`,
:class:`rlcourse.Discretizer`, ...), so a function that passes a check can be
swapped for the package's own.

The exercises, and the exact signature each check expects:

======================================  =========================================
check                                   the student's function
======================================  =========================================
:func:`check_episode_return`            ``run_episode(env, policy, seed)``
:func:`check_q_update`                  ``q_update(q, state, action, reward,
                                        next_state, terminated, alpha, gamma)``
:func:`check_epsilon_greedy`            ``epsilon_greedy(q_values, epsilon, rng)``
:func:`check_epsilon_schedule`          ``epsilon_at(episode, epsilon_start,
                                        epsilon_end, epsilon_decay)``
:func:`check_evaluate_agent`            ``evaluate_agent(q_table, env, encode,
                                        n_episodes=100, seed=10_000)``
:func:`check_mountaincar_discretize`    ``discretize_mc(obs)``
======================================  =========================================
"""

from __future__ import annotations

import math
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from rlcourse.config import QLearningConfig
from rlcourse.discretization import Discretizer
from rlcourse.environments import make_env
from rlcourse.evaluation import evaluate
from rlcourse.exploration import epsilon_at
from rlcourse.training import TrainingResult
from rlcourse.update import q_update as reference_q_update

__all__ = [
    "ExerciseError",
    "check_episode_return",
    "check_epsilon_greedy",
    "check_epsilon_schedule",
    "check_evaluate_agent",
    "check_mountaincar_discretize",
    "check_q_update",
]


class ExerciseError(AssertionError):
    """A student's function gave a wrong answer on one of a check's cases.

    The message names the exercise, the case, the input, what was expected,
    what came back, and a hint.
    """


class _NotWritten(Exception):
    """Internal: the student's function raised NotImplementedError."""


# ---------------------------------------------------------------------------
# The machinery shared by every check
# ---------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------
# Environments that watch the student's loop
# ---------------------------------------------------------------------------


class _ScriptedEnv(gym.Env):
    """A tiny environment that plays a fixed script of rewards and endings.

    The observation is the step number ``t`` (an int array of one element).
    Step ``t`` pays ``rewards[t]``; the last step of the script reports
    ``terminated`` and ``truncated`` as given. The env records the seed of
    each reset and every action, and complains if it is stepped after the
    episode has ended.
    """

    observation_space = gym.spaces.Box(0, 10_000, shape=(1,), dtype=np.int64)
    action_space = gym.spaces.Discrete(2)

    def __init__(self, name, case, rewards, terminated, truncated):
        self._name, self._case = name, case
        self.rewards = list(rewards)
        self.end_flags = (terminated, truncated)
        self.reset_seeds: list[int | None] = []
        self.actions: list[int] = []
        self.t = 0
        self.over = True

    def reset(self, *, seed=None, options=None):
        self.reset_seeds.append(seed)
        self.t, self.over = 0, False
        self.actions = []
        return np.array([0]), {}

    def step(self, action):
        if not self.reset_seeds:
            _fail(
                self._name,
                self._case,
                "the scripted test environment",
                "env.reset(seed=seed) before the first env.step(...)",
                "env.step was called before any env.reset",
            )
        if self.over:
            _fail(
                self._name,
                self._case,
                f"an episode that ended after {len(self.rewards)} steps "
                f"(terminated={self.end_flags[0]}, truncated={self.end_flags[1]})",
                "the loop stops as soon as terminated OR truncated is True",
                f"env.step was called again after step {self.t}",
                "end the loop with `if terminated or truncated: break`; a time "
                "limit (truncated) ends the episode too",
            )
        self.actions.append(action)
        reward = self.rewards[self.t]
        self.t += 1
        last = self.t == len(self.rewards)
        terminated, truncated = self.end_flags if last else (False, False)
        self.over = last
        return np.array([self.t]), reward, terminated, truncated, {}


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


# ---------------------------------------------------------------------------
# Notebook 01: the episode loop
# ---------------------------------------------------------------------------


def _alternating_policy(obs) -> int:
    """Action ``t % 2`` at step ``t``: lets the scripted env see stale observations."""
    return int(np.asarray(obs).reshape(-1)[0]) % 2


def _cartpole_policy(obs) -> int:
    """Push the cart the way the pole is falling: a simple fixed policy."""
    return int(obs[3] > 0)


def _reference_episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            return total, steps, bool(terminated)


def check_episode_return(fn: Callable) -> bool:
    """Check ``run_episode(env, policy, seed) -> (episode_return, steps, terminated)``.

    The exercise of notebook 01. The student's function must

    1. start the episode with ``obs, info = env.reset(seed=seed)``;
    2. repeat ``action = policy(obs)`` and
       ``obs, reward, terminated, truncated, info = env.step(action)``, always
       giving the policy the newest observation;
    3. stop as soon as ``terminated or truncated`` is True;
    4. return a tuple ``(episode_return, steps, terminated)``: the sum of all
       rewards (as a number), the number of steps taken, and whether the
       episode ended by *termination* (the pole fell) rather than only by the
       time limit. ``terminated`` is the flag of the last step, not
       ``terminated or truncated``.

    The cases use scripted environments (rewards that are not all 1, a time
    limit, both flags at once, an episode longer than 500 steps, a seed that
    must reach ``reset``) and a real CartPole-v1 episode with a fixed policy.

    Args:
        fn: The student's ``run_episode``.

    Returns:
        True if every case passes; False if ``fn`` raises
        ``NotImplementedError`` (one line is printed instead).

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> def run_episode(env, policy, seed):
        ...     obs, info = env.reset(seed=seed)
        ...     episode_return, steps = 0.0, 0
        ...     while True:
        ...         obs, reward, terminated, truncated, info = env.step(policy(obs))
        ...         episode_return += reward
        ...         steps += 1
        ...         if terminated or truncated:
        ...             return episode_return, steps, terminated
        >>> check_episode_return(run_episode)
        ✓ run_episode passes all 7 checks
        True
    """
    name = "run_episode"
    scripts = [
        # (case, rewards, terminated, truncated, seed)
        ("three steps, then the pole falls", [1.0, 1.0, 1.0], True, False, 0),
        (
            "rewards that are not all 1 (the last one counts too)",
            [0.5, -2.0, 4.0, 10.0],
            True,
            False,
            1,
        ),
        ("cut by a time limit: truncated, not terminated", [1.0] * 5, False, True, 2),
        ("terminated and truncated on the same last step", [1.0] * 4, True, True, 3),
        ("a long episode of 600 steps", [1.0] * 600, True, False, 4),
        ("the seed must reach env.reset", [2.0, 2.0], True, False, 1234),
    ]
    cases = [lambda s=script: _episode_script_case(fn, name, *s) for script in scripts]
    cases.append(lambda: _episode_cartpole_case(fn, name))
    return _run_check(name, fn, cases)


def _episode_script_case(fn, name, case, rewards, terminated, truncated, seed):
    env = _ScriptedEnv(name, case, rewards, terminated, truncated)
    given = (
        f"run_episode(env, policy, seed={seed}) on a scripted env whose "
        f"{len(rewards)} steps pay {_rewards_text(rewards)}, the last with "
        f"terminated={terminated}, truncated={truncated}"
    )
    result = _call(name, case, fn, env, _alternating_policy, seed)
    expected = (float(sum(rewards)), len(rewards), terminated)
    got = _as_episode_tuple(name, case, given, result)
    if env.reset_seeds[:1] != [seed]:
        _fail(
            name,
            case,
            given,
            f"env.reset(seed={seed}) first",
            f"the first reset got seed={env.reset_seeds[0]!r}",
            "call env.reset(seed=seed) with the seed you were given",
        )
    if len(env.reset_seeds) != 1:
        _fail(name, case, given, "one env.reset", f"{len(env.reset_seeds)} resets")
    wanted_actions = [t % 2 for t in range(len(env.actions))]
    if env.actions != wanted_actions:
        t = next(
            i
            for i, (a, b) in enumerate(zip(env.actions, wanted_actions, strict=True))
            if a != b
        )
        _fail(
            name,
            case,
            given,
            f"at step {t} the action policy(obs) gives for the newest obs: "
            f"{wanted_actions[t]}",
            f"action {env.actions[t]!r}",
            "after each step, keep the new observation (obs, reward, ... = "
            "env.step(action)) and give that to the policy",
        )
    _compare_episode(name, case, given, expected, got)


def _episode_cartpole_case(fn, name):
    case = "a real CartPole-v1 episode with seed 42"
    env = _WatchedEnv(gym.make("CartPole-v1"), name, case, max_steps=600)
    reference_env = gym.make("CartPole-v1")
    given = (
        "run_episode(gym.make('CartPole-v1'), policy, seed=42), with the policy "
        "'push right when the pole's angular velocity is positive'"
    )
    try:
        result = _call(name, case, fn, env, _cartpole_policy, 42)
        expected = _reference_episode(reference_env, _cartpole_policy, 42)
    finally:
        env.close()
        reference_env.close()
    got = _as_episode_tuple(name, case, given, result)
    _compare_episode(name, case, given, expected, got)


def _rewards_text(rewards) -> str:
    if len(set(rewards)) == 1:
        return f"{rewards[0]} each"
    return ", ".join(str(r) for r in rewards)


def _as_episode_tuple(name, case, given, result):
    shape_hint = "return a tuple: return episode_return, steps, terminated"
    if not isinstance(result, (tuple, list)) or len(result) != 3:
        _fail(
            name,
            case,
            given,
            "(episode_return, steps, terminated)",
            repr(result),
            shape_hint,
        )
    episode_return, steps, terminated = result
    if not _is_number(episode_return):
        _fail(name, case, given, "a number as episode_return", repr(episode_return))
    if not _is_int(steps):
        _fail(name, case, given, "an int as steps", repr(steps))
    if not isinstance(terminated, (bool, np.bool_)):
        _fail(
            name,
            case,
            given,
            "True or False as terminated",
            repr(terminated),
            "return the `terminated` flag of the last step",
        )
    return float(episode_return), int(steps), bool(terminated)


def _compare_episode(name, case, given, expected, got):
    labels = ("episode_return", "steps", "terminated")
    hints = {
        "episode_return": "add every reward, including the last step's; the return is "
        "the sum of rewards, which is not always the number of steps",
        "steps": "count one per env.step call, and loop until the episode ends, "
        "not for a fixed number of steps (CartPole-v1 allows 500)",
        "terminated": "return the last step's `terminated`, not `terminated or "
        "truncated`: a time limit is not a termination",
    }
    for label, want, have in zip(labels, expected, got, strict=True):
        same = _close(want, have) if label == "episode_return" else want == have
        if not same:
            _fail(
                name,
                case,
                given,
                f"{label}={want!r}",
                f"{label}={have!r}",
                hints[label],
            )


# ---------------------------------------------------------------------------
# Notebook 02: the update rule
# ---------------------------------------------------------------------------


def check_q_update(fn: Callable) -> bool:
    """Check the student's ``q_update``, same signature as :func:`rlcourse.q_update`.

    ``q_update(q, state, action, reward, next_state, terminated, alpha, gamma)``.

    The exercise of notebook 02, with the signature of :func:`rlcourse.q_update`.
    The student's function must change ``q[state, action]`` in place to
    ``Q + alpha * (target - Q)``, where the target is
    ``reward + gamma * max(q[next_state])``, or just ``reward`` when
    ``terminated`` is True, and return the TD error ``target - Q`` (the value
    before the update). No other entry of ``q`` may change.

    The cases cover a zero table, bootstrapping from the *maximum* of the next
    row, a terminal transition, a transition cut by a time limit (passed as
    ``terminated=False``, so it bootstraps), negative values, ``gamma=0``, a
    self-loop (``next_state == state``) and ``alpha=1``.

    Args:
        fn: The student's ``q_update``.

    Returns:
        True if every case passes; False if ``fn`` raises
        ``NotImplementedError``.

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> from rlcourse import q_update
        >>> check_q_update(q_update)
        ✓ q_update passes all 8 checks
        True
        >>> def bootstraps_always(q, state, action, reward, next_state,
        ...                       terminated, alpha, gamma):
        ...     td = reward + gamma * q[next_state].max() - q[state, action]
        ...     q[state, action] += alpha * td
        ...     return td
        >>> check_q_update(bootstraps_always)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        rlcourse.checks.ExerciseError: q_update, case 'terminal transition: ...
        ...
    """
    name = "q_update"
    # (case, table rows, state, action, reward, next_state, terminated, alpha, gamma)
    scripts = [
        (
            "zero table, one reward",
            [[0, 0], [0, 0], [0, 0]],
            0,
            1,
            1.0,
            2,
            False,
            0.5,
            0.9,
        ),
        (
            "bootstrap from the max of the next state's row",
            [[0, 1], [0, 0], [5, 2]],
            0,
            1,
            1.0,
            2,
            False,
            0.5,
            0.9,
        ),
        (
            "terminal transition: no bootstrap",
            [[0, 1], [0, 0], [5, 2]],
            0,
            1,
            1.0,
            2,
            True,
            0.5,
            0.9,
        ),
        (
            "time-limit cut (truncated, so terminated=False): bootstrap",
            [[3, 4], [10, 12], [0, 0]],
            0,
            0,
            1.0,
            1,
            False,
            0.1,
            0.99,
        ),
        (
            "negative values: the max is the least negative",
            [[-2, -1], [-4, -1.5], [0, 0]],
            0,
            0,
            -1.0,
            1,
            False,
            0.2,
            1.0,
        ),
        (
            "gamma = 0: only the reward matters",
            [[1, 1], [9, 9], [0, 0]],
            0,
            1,
            2.0,
            1,
            False,
            0.5,
            0.0,
        ),
        (
            "self-loop: next_state == state",
            [[0, 0], [2, 3], [0, 0]],
            1,
            0,
            -1.0,
            1,
            False,
            0.25,
            0.9,
        ),
        (
            "alpha = 1: jump to the target",
            [[0, 0], [7, 7], [4, -3]],
            1,
            1,
            0.5,
            2,
            False,
            1.0,
            0.5,
        ),
    ]
    cases = [lambda s=script: _q_update_case(fn, name, *s) for script in scripts]
    return _run_check(name, fn, cases)


def _q_update_case(
    fn, name, case, rows, state, action, reward, next_state, terminated, alpha, gamma
):
    start = np.array(rows, dtype=np.float64)
    expected_q = start.copy()
    expected_td = reference_q_update(
        expected_q, state, action, reward, next_state, terminated, alpha, gamma
    )
    q = start.copy()
    given = (
        f"q={start.tolist()}, state={state}, action={action}, reward={reward}, "
        f"next_state={next_state}, terminated={terminated}, alpha={alpha}, "
        f"gamma={gamma}"
    )
    td = _call(
        name, case, fn, q, state, action, reward, next_state, terminated, alpha, gamma
    )
    if isinstance(td, np.ndarray) and td.shape == q.shape:
        _fail(
            name,
            case,
            given,
            f"the TD error {expected_td:g} (a number), with q changed in place",
            "an array of the table's shape",
            "update q[state, action] in place and `return td_error`, not the table",
        )
    if np.array_equal(q, start) and not np.array_equal(expected_q, start):
        _fail(
            name,
            case,
            given,
            f"q[{state}, {action}] changed in place to {expected_q[state, action]:g}",
            f"q unchanged: {q.tolist()}",
            "write into the table you were given (q[state, action] += ...); "
            "a copy does not reach the caller",
        )
    wrong = np.argwhere(~np.isclose(q, expected_q, rtol=1e-9, atol=1e-12))
    if wrong.size:
        s, a = (int(i) for i in wrong[0])
        if (s, a) != (state, action):
            hint = f"only q[{state}, {action}] may change"
        elif terminated:
            hint = (
                "a terminal transition has no future: the target is just the "
                "reward (do not add gamma * max Q(next_state))"
            )
        else:
            hint = (
                "target = reward + gamma * max(q[next_state]) (the largest "
                "value in the next state's row); then "
                "q[state, action] += alpha * (target - q[state, action])"
            )
        _fail(
            name,
            case,
            given,
            f"q[{s}, {a}] == {expected_q[s, a]:g} afterwards",
            f"q[{s}, {a}] == {q[s, a]:g}",
            hint,
        )
    is_scalar = _is_number(td) or (isinstance(td, np.ndarray) and td.size == 1)
    if not is_scalar:
        _fail(
            name,
            case,
            given,
            f"the TD error returned: {expected_td:g}",
            repr(td),
            "end with `return td_error`, where td_error = target - q[state, action] "
            "computed before the update",
        )
    if not _close(float(td), expected_td):
        _fail(
            name,
            case,
            given,
            f"TD error {expected_td:g}",
            f"{float(td):g}",
            "return target - Q(s, a), with Q(s, a) the value BEFORE the update",
        )


# ---------------------------------------------------------------------------
# Notebook 03: exploration
# ---------------------------------------------------------------------------


def check_epsilon_greedy(fn: Callable) -> bool:
    """Check ``epsilon_greedy(q_values, epsilon, rng) -> int``.

    The first exercise of notebook 03, with the signature of
    :func:`rlcourse.epsilon_greedy`. With probability ``epsilon`` the
    student's function returns a uniformly random action (any of them,
    the greedy one included); otherwise an action with the largest Q-value,
    choosing *at random among ties*. All randomness comes from ``rng`` (a
    :class:`numpy.random.Generator`), never from ``np.random`` or
    ``random``, and the result is an int.

    The cases count the actions chosen over thousands of calls (the bounds
    are five standard deviations wide, and the generators are seeded, so the
    check itself is deterministic).

    Args:
        fn: The student's ``epsilon_greedy``.

    Returns:
        True if every case passes; False if ``fn`` raises
        ``NotImplementedError``.

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> from rlcourse import epsilon_greedy
        >>> check_epsilon_greedy(epsilon_greedy)
        ✓ epsilon_greedy passes all 8 checks
        True
    """
    name = "epsilon_greedy"
    scripts = [
        # (case, q_values, epsilon, expected share of each action)
        ("epsilon 0, one best action", [0.1, 0.5, -0.2], 0.0, [0, 1, 0]),
        ("epsilon 0, negative values", [-3.0, -1.0, -2.0], 0.0, [0, 1, 0]),
        (
            "epsilon 0, a tie between actions 0 and 2",
            [1.0, 0.0, 1.0],
            0.0,
            [0.5, 0, 0.5],
        ),
        ("epsilon 0, a zero table (every action ties)", [0.0] * 4, 0.0, [0.25] * 4),
        (
            "epsilon 1: uniform over ALL actions, the greedy one included",
            [0.0, 10.0, 0.0],
            1.0,
            [1 / 3] * 3,
        ),
        (
            "epsilon 0.3: greedy 0.7 of the time, plus its share of the random 0.3",
            [0.0, 0.0, 5.0],
            0.3,
            [0.1, 0.1, 0.8],
        ),
    ]
    cases = [
        lambda s=script, i=i: _epsilon_greedy_frequency_case(fn, name, *s, rng_seed=i)
        for i, script in enumerate(scripts)
    ]
    cases.append(lambda: _epsilon_greedy_rng_case(fn, name))
    cases.append(lambda: _epsilon_greedy_array_case(fn, name))
    return _run_check(name, fn, cases)


def _epsilon_greedy_frequency_case(
    fn, name, case, q_values, epsilon, probs, rng_seed, n=4000
):
    q = np.array(q_values)
    given = (
        f"epsilon_greedy(q_values={q_values}, epsilon={epsilon}, rng) called {n} times"
    )
    rng = np.random.default_rng(rng_seed)
    counts = np.zeros(len(q), dtype=int)
    for _ in range(n):
        action = _call(name, case, fn, q.copy(), epsilon, rng)
        if not _is_int(action) or not 0 <= int(action) < len(q):
            _fail(
                name,
                case,
                given,
                f"an int action in 0..{len(q) - 1}",
                repr(action),
                "return one action number, e.g. int(rng.integers(n_actions))",
            )
        counts[int(action)] += 1
    probs = np.array(probs)
    tolerance = 5 * np.sqrt(probs * (1 - probs) / n) + 1e-9
    share = counts / n
    if np.all(np.abs(share - probs) <= tolerance):
        return
    if epsilon == 0 and probs.max() < 1 and counts.max() == n:
        hint = (
            "break ties at random among the best actions (e.g. "
            "rng.choice(np.flatnonzero(q_values == q_values.max()))): with a "
            "zero-initialised table np.argmax always returns action 0"
        )
    elif epsilon == 1:
        hint = (
            "when exploring, draw from ALL actions with rng.integers(len(q_values)); "
            "explore when rng.random() < epsilon"
        )
    elif epsilon == 0:
        hint = "with epsilon 0, always pick an action with the largest Q-value"
    else:
        hint = "explore when rng.random() < epsilon (not >), otherwise act greedily"
    _fail(
        name,
        case,
        given,
        "each action's share about " + _shares_text(probs),
        "shares " + _shares_text(share) + f" (counts {counts.tolist()})",
        hint,
    )


def _shares_text(shares) -> str:
    return "[" + ", ".join(f"{s:.2f}" for s in shares) + "]"


def _epsilon_greedy_rng_case(fn, name):
    case = "all randomness comes from rng"
    q = np.zeros(3)
    given = "60 calls with epsilon 0.5 on q_values [0, 0, 0], twice with the same seed"

    def actions(rng_seed):
        rng = np.random.default_rng(rng_seed)
        return [int(_call(name, case, fn, q.copy(), 0.5, rng)) for _ in range(60)]

    # Global generators move on between the two runs, so drawing from them
    # (instead of from `rng`) makes the runs differ.
    first, second, other = actions(7), actions(7), actions(8)
    if first != second:
        _fail(
            name,
            case,
            given,
            "the same 60 actions both times",
            f"{first[:12]}... then {second[:12]}...",
            "draw every random number from `rng` (rng.random(), rng.integers(...), "
            "rng.choice(...)), not from np.random or random",
        )
    if first == other:
        _fail(
            name,
            case,
            "two differently seeded rngs",
            "different action sequences",
            f"the same 60 actions: {first[:12]}...",
            "use the rng you are given; do not make a new generator inside",
        )


def _epsilon_greedy_array_case(fn, name):
    case = "q_values is not changed"
    q = np.array([0.0, 2.0, 2.0, 1.0])
    before = q.copy()
    rng = np.random.default_rng(3)
    for _ in range(20):
        _call(name, case, fn, q, 0.5, rng)
    if not np.array_equal(q, before):
        _fail(
            name,
            case,
            f"q_values={before.tolist()}",
            "q_values unchanged after choosing",
            f"q_values={q.tolist()}",
            "choosing an action must not modify the Q-table",
        )


def check_epsilon_schedule(fn: Callable) -> bool:
    """Check the student's epsilon schedule ``epsilon_at(...) -> float``.

    ``epsilon_at(episode, epsilon_start, epsilon_end, epsilon_decay)``.

    The second exercise of notebook 03, with the meaning of
    :func:`rlcourse.exploration.epsilon_at`: epsilon in episode ``k``
    (counting from 0) is ``max(epsilon_end, epsilon_start * epsilon_decay**k)``.
    So episode 0 uses ``epsilon_start``, the floor ``epsilon_end`` is never
    undercut, and ``epsilon_decay=1`` keeps epsilon constant.

    Args:
        fn: The student's ``epsilon_at``.

    Returns:
        True if every case passes; False if ``fn`` raises
        ``NotImplementedError``.

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> def epsilon_at(episode, epsilon_start, epsilon_end, epsilon_decay):
        ...     return max(epsilon_end, epsilon_start * epsilon_decay**episode)
        >>> check_epsilon_schedule(epsilon_at)
        ✓ epsilon_at passes all 8 checks
        True
    """
    name = "epsilon_at"
    scripts = [
        ("episode 0 uses epsilon_start", 0, 1.0, 0.01, 0.995),
        ("episode 1: one decay step", 1, 1.0, 0.01, 0.995),
        ("episode 100", 100, 1.0, 0.01, 0.995),
        (
            "episode 1000 hits the floor 0.01 (0.995**1000 is 0.0067)",
            1000,
            1.0,
            0.01,
            0.995,
        ),
        ("no floor (epsilon_end=0): keeps decaying", 1000, 1.0, 0.0, 0.995),
        ("epsilon_decay=1: constant epsilon", 50, 0.5, 0.1, 1.0),
        ("a start below the floor is lifted to it", 10, 0.05, 0.1, 0.9),
        ("fast decay onto a high floor", 3, 1.0, 0.3, 0.5),
    ]
    cases = [lambda s=script: _schedule_case(fn, name, *s) for script in scripts]
    return _run_check(name, fn, cases)


def _schedule_case(fn, name, case, episode, start, end, decay):
    given = (
        f"epsilon_at(episode={episode}, epsilon_start={start}, epsilon_end={end}, "
        f"epsilon_decay={decay})"
    )
    expected = epsilon_at(episode, start, end, decay)
    got = _call(name, case, fn, episode, start, end, decay)
    if not _is_number(got) and not (isinstance(got, np.ndarray) and got.size == 1):
        _fail(name, case, given, f"a number: {expected:.6g}", repr(got))
    if _close(float(got), expected):
        return
    raw = start * decay**episode
    if _close(float(got), raw):
        hint = "apply the floor: max(epsilon_end, ...)"
    elif _close(float(got), max(end, start * decay ** (episode + 1))) or _close(
        float(got), max(end, start * decay ** (episode - 1))
    ):
        hint = "count episodes from 0: episode 0 uses epsilon_start itself"
    elif _close(float(got), min(end, raw)) or _close(float(got), min(start, raw)):
        hint = "use max(...) for a floor, not min(...)"
    else:
        hint = "epsilon_start * epsilon_decay**episode, but never below epsilon_end"
    _fail(name, case, given, f"{expected:.6g}", f"{float(got):.6g}", hint)


# ---------------------------------------------------------------------------
# Notebook 04: greedy evaluation (the tutorial's Exercise 1)
# ---------------------------------------------------------------------------


def _result_for(
    env_id: str, q: np.ndarray, config: QLearningConfig, disc
) -> TrainingResult:
    """Wrap a hand-made table as a one-seed TrainingResult, to call evaluate()."""
    return TrainingResult(
        returns=np.zeros((1, 0)),
        lengths=np.zeros((1, 0), dtype=np.int64),
        q=q[np.newaxis],
        config=config,
        seeds=(0,),
        env_id=env_id,
        env_kwargs={},
        discretizer=disc,
        steps=0,
        seconds=0.0,
    )


def _evaluation_cases():
    """(case, env_id, q, config, discretizer, n_episodes, seed) for the check."""
    cartpole_config = QLearningConfig(
        episodes=1,
        bins=(1, 1, 1, 2),
        low=(-2.4, -3.0, -0.21, -3.5),
        high=(2.4, 3.0, 0.21, 3.5),
    )
    cartpole_disc = Discretizer(
        cartpole_config.low, cartpole_config.high, cartpole_config.bins
    )
    lean = np.array([[1.0, 0.0], [0.0, 1.0]])  # push the way the pole turns
    # FrozenLake 4x4 (slippery): a known good policy (0 left, 1 down, 2 right, 3 up).
    lake_policy = [0, 3, 3, 3, 0, 0, 0, 0, 3, 1, 0, 0, 0, 2, 1, 0]
    lake = np.zeros((16, 4))
    lake[np.arange(16), lake_policy] = 1.0
    lake[[5, 7, 11, 12, 15]] = 0.0  # holes and goal: never acted in
    # CliffWalking: 'up' everywhere walks into the top wall until the time limit.
    cliff = np.zeros((48, 4))
    cliff[:, 0] = 1.0
    discrete = QLearningConfig(episodes=1)
    return [
        (
            "CartPole-v1, zero table: every action ties, argmax picks action 0",
            "CartPole-v1",
            np.zeros((2, 2)),
            cartpole_config,
            cartpole_disc,
            20,
            10_000,
        ),
        (
            "CartPole-v1, a table that pushes the way the pole turns",
            "CartPole-v1",
            lean,
            cartpole_config,
            cartpole_disc,
            6,
            123,
        ),
        (
            "FrozenLake-v1 (slippery): episodes continue the seeded stream",
            "FrozenLake-v1",
            lake,
            discrete,
            None,
            40,
            7,
        ),
        (
            "CliffWalking-v1: a policy stuck at a wall, cut by the time limit",
            "CliffWalking-v1",
            cliff,
            discrete,
            None,
            2,
            0,
        ),
    ]


def check_evaluate_agent(fn: Callable) -> bool:
    """Check ``evaluate_agent(q_table, env, encode, n_episodes=100, seed=10_000)``.

    The tutorial's Exercise 1 (notebook 04): measure a trained table with no
    exploration. The check calls
    ``fn(q_table, env, encode, n_episodes=..., seed=...)`` where

    * ``q_table`` is a 2-D array ``(n_states, n_actions)``;
    * ``env`` is a Gymnasium environment made with
      :func:`rlcourse.environments.make_env`;
    * ``encode(obs) -> int`` maps an observation to a row of ``q_table`` (a
      :class:`~rlcourse.Discretizer` for CartPole; ``int`` for a discrete
      space).

    The student's function must play ``n_episodes`` greedy episodes
    (``action = int(np.argmax(q_table[encode(obs)]))``, so ties go to the
    lowest action and the policy has no randomness), resetting with
    ``env.reset(seed=seed)`` for the first episode and plain ``env.reset()``
    for every later one, so that the episodes continue one seeded stream;
    each episode ends when ``terminated or truncated``. It returns
    ``(mean, std)`` of the episode returns, as ``np.mean`` and ``np.std``
    compute them. These equal ``rlcourse.evaluate(result, episodes=n_episodes,
    seed=seed)``'s ``.mean`` and ``.std`` for a one-seed result with the same
    table, which is how the expected values are computed here. Printing a
    summary as well is fine.

    Args:
        fn: The student's ``evaluate_agent``.

    Returns:
        True if every case passes; False if ``fn`` raises
        ``NotImplementedError``.

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> def evaluate_agent(q_table, env, encode, n_episodes=100, seed=10_000):
        ...     returns = []
        ...     for episode in range(n_episodes):
        ...         obs, info = env.reset(seed=seed if episode == 0 else None)
        ...         total, done = 0.0, False
        ...         while not done:
        ...             action = int(np.argmax(q_table[encode(obs)]))
        ...             obs, reward, terminated, truncated, info = env.step(action)
        ...             total += reward
        ...             done = terminated or truncated
        ...         returns.append(total)
        ...     return np.mean(returns), np.std(returns)
        >>> check_evaluate_agent(evaluate_agent)
        ✓ evaluate_agent passes all 4 checks
        True
    """
    name = "evaluate_agent"
    cases = [
        lambda s=script: _evaluation_case(fn, name, *s)
        for script in _evaluation_cases()
    ]
    return _run_check(name, fn, cases)


def _evaluation_case(fn, name, case, env_id, q, config, disc, n_episodes, seed):
    evaluation = evaluate(
        _result_for(env_id, q, config, disc), episodes=n_episodes, seed=seed
    )
    expected = (evaluation.mean, evaluation.std)
    encode = disc if disc is not None else int
    env = _WatchedEnv(make_env(env_id), name, case, max_steps=2000 * n_episodes)
    given = (
        f"evaluate_agent(q_table, {env_id} env, encode, n_episodes={n_episodes}, "
        f"seed={seed}) with a q_table of shape {q.shape}"
        + (f": {q.tolist()}" if q.size <= 8 else "")
    )
    try:
        result = _call(
            name, case, fn, q.copy(), env, encode, n_episodes=n_episodes, seed=seed
        )
    finally:
        env.close()
    if not isinstance(result, (tuple, list)) or len(result) != 2:
        _fail(
            name,
            case,
            given,
            f"a tuple (mean, std) = ({expected[0]:g}, {expected[1]:g})",
            repr(result),
            "end with `return np.mean(returns), np.std(returns)`",
        )
    if not all(_is_number(v) for v in result):
        _fail(name, case, given, "two numbers (mean, std)", repr(result))
    seeds = env.reset_seeds
    if len(seeds) != n_episodes:
        _fail(
            name,
            case,
            given,
            f"{n_episodes} episodes (one env.reset each)",
            f"{len(seeds)} resets",
            "play exactly n_episodes episodes",
        )
    if seeds[0] != seed:
        _fail(
            name,
            case,
            given,
            f"the first episode starts with env.reset(seed={seed})",
            f"env.reset(seed={seeds[0]!r})",
            "seed the first reset only: env.reset(seed=seed)",
        )
    if any(s is not None for s in seeds[1:]):
        later = [s for s in seeds[1:] if s is not None][:5]
        _fail(
            name,
            case,
            given,
            "plain env.reset() for episodes 2, 3, ... (continuing the seeded stream)",
            f"later resets with seeds {later}...",
            "reseeding every episode replays the same start (or different ones than "
            "rlcourse.evaluate); seed only the first reset",
        )
    mean, std = (float(v) for v in result)
    if _close(mean, expected[0]) and _close(std, expected[1]):
        return
    hint = (
        "act greedily with int(np.argmax(q_table[encode(obs)])): no exploration and "
        "no random tie-break (ties go to the lowest action); end an episode on "
        "`terminated or truncated`"
    )
    if _close(mean, expected[0]):
        returns = evaluation.returns[0]
        if n_episodes > 1 and _close(std, float(np.std(returns, ddof=1))):
            hint = "use np.std(returns) (ddof=0), as rlcourse.evaluate does"
        else:
            hint = "std is np.std of the episode returns"
    _fail(
        name,
        case,
        given,
        f"(mean, std) = ({expected[0]:.6g}, {expected[1]:.6g}) (rlcourse.evaluate)",
        f"({mean:.6g}, {std:.6g})",
        hint,
    )


# ---------------------------------------------------------------------------
# Notebook 05: discretizing MountainCar (the tutorial's Exercise 2)
# ---------------------------------------------------------------------------

#: The discretization that :func:`check_mountaincar_discretize` expects.
MOUNTAINCAR_BINS = 40
MOUNTAINCAR_LOW = (-1.2, -0.07)
MOUNTAINCAR_HIGH = (0.6, 0.07)


def check_mountaincar_discretize(fn: Callable) -> bool:
    """Check ``discretize_mc(obs) -> int`` for MountainCar-v0.

    The tutorial's Exercise 2 (notebook 05): adapt CartPole's discretization
    to MountainCar's two dimensions. ``obs`` is ``[position, velocity]`` (a
    float32 array from the environment, or any sequence of two floats). The
    student's function cuts position ``[-1.2, 0.6]`` and velocity
    ``[-0.07, 0.07]`` into 40 equal bins each and returns ONE int, the row of
    a ``(40 * 40, 3)`` Q-table: ``position_bin * 40 + velocity_bin``. Bin
    ``i`` of a dimension holds ``low + i * width <= x < low + (i + 1) * width``
    with ``width = (high - low) / 40``; ``low`` is in bin 0, ``high`` in bin
    39, and values outside the range go to the nearest edge bin (never -1 or
    40). This is what ``rlcourse.Discretizer((-1.2, -0.07), (0.6, 0.07),
    bins=40)`` computes, and the expected values come from it.

    The cases: bin centres, points just either side of interior edges (never
    exactly on one, where rounding may go either way), the range's own
    bounds, values outside the range, the dimension order, and real float32
    observations from a seeded MountainCar-v0 episode.

    Args:
        fn: The student's ``discretize_mc``.

    Returns:
        True if every case passes; False if ``fn`` raises
        ``NotImplementedError``.

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> def discretize_mc(obs):
        ...     low, high, n = np.array([-1.2, -0.07]), np.array([0.6, 0.07]), 40
        ...     i = np.floor((np.asarray(obs) - low) / (high - low) * n)
        ...     p, v = np.clip(i, 0, n - 1).astype(int)
        ...     return int(p * n + v)
        >>> check_mountaincar_discretize(discretize_mc)
        ✓ discretize_mc passes all 6 checks
        True
    """
    name = "discretize_mc"
    disc = Discretizer(MOUNTAINCAR_LOW, MOUNTAINCAR_HIGH, MOUNTAINCAR_BINS)
    width = (disc.high - disc.low) / MOUNTAINCAR_BINS
    n = MOUNTAINCAR_BINS
    centres = [
        disc.low + (np.array([i, j]) + 0.5) * width
        for i, j in [(0, 0), (5, 17), (20, 20), (39, 39), (33, 2)]
    ]
    near_edges = []
    for i in (1, 10, 27, 39):
        edge = disc.low + i * width
        near_edges += [edge - 1e-4 * width, edge + 1e-4 * width]
    bounds = [
        disc.low.copy(),
        disc.high.copy(),
        np.array([-1.2, 0.07]),
        np.array([0.6, -0.07]),
    ]
    outside = [
        np.array([-1.5, 0.0]),
        np.array([0.9, 0.0]),
        np.array([0.0, -0.1]),
        np.array([0.0, 0.1]),
        np.array([-2.0, -1.0]),
        np.array([1.0, 1.0]),
    ]
    order = [disc.low + (np.array([3, 30]) + 0.5) * width]
    scripts = [
        ("bin centres", centres, "each dimension's bin = floor((x - low) / width)"),
        (
            "just either side of interior bin edges",
            near_edges,
            "40 equal bins need 41 boundaries, np.linspace(low, high, 41), i.e. 39 "
            "interior edges; np.linspace(low, high, 40) as in the tutorial gives "
            "bins of the wrong width",
        ),
        (
            "the range's own bounds: low is bin 0, high is bin 39",
            bounds,
            "x == high belongs to the last bin (39), not to a bin 40",
        ),
        (
            "outside the range: the nearest edge bin, never -1 or 40",
            outside,
            "clip each bin index to 0..39; np.digitize(...) - 1 gives -1 below "
            "the range, and -1 silently indexes the LAST bin",
        ),
        (
            "the dimension order: position_bin * 40 + velocity_bin",
            order,
            f"position is obs[0], velocity obs[1]; the row is position_bin * {n} + "
            "velocity_bin",
        ),
    ]
    cases = [lambda s=script: _mc_case(fn, name, disc, *s) for script in scripts]
    cases.append(lambda: _mc_real_case(fn, name, disc))
    return _run_check(name, fn, cases)


def _mc_case(fn, name, disc, case, observations, hint):
    for obs in observations:
        obs = np.asarray(obs, dtype=np.float64)
        _mc_compare(fn, name, disc, case, obs, hint)


def _mc_compare(fn, name, disc, case, obs, hint):
    expected = disc(obs)
    p, v = divmod(expected, MOUNTAINCAR_BINS)
    given = f"discretize_mc({np.array2string(obs, precision=8, separator=', ')})"
    got = _call(name, case, fn, obs.copy())
    if isinstance(got, (tuple, list)) or (isinstance(got, np.ndarray) and got.size > 1):
        _fail(
            name,
            case,
            given,
            f"one int, position_bin * 40 + velocity_bin = {expected}",
            repr(got),
            "return the flat row of the (1600, 3) table, not a tuple of bins",
        )
    if isinstance(got, np.ndarray) and got.size == 1:
        got = got.reshape(()).item()
    if not _is_int(got):
        _fail(name, case, given, f"an int: {expected}", repr(got), "return int(...)")
    if int(got) != expected:
        hint = _mc_hint(obs, int(got), hint)
        gp, gv = divmod(int(got), MOUNTAINCAR_BINS)
        _fail(
            name,
            case,
            given,
            f"{expected} (position bin {p}, velocity bin {v})",
            f"{int(got)} (position bin {gp}, velocity bin {gv})"
            if 0 <= int(got) < MOUNTAINCAR_BINS**2
            else f"{int(got)} (outside 0..1599)",
            hint,
        )


def _mc_hint(obs, got: int, default: str) -> str:
    """Recognise the usual mistakes from the wrong answer they give."""
    n = MOUNTAINCAR_BINS
    low, high = np.array(MOUNTAINCAR_LOW), np.array(MOUNTAINCAR_HIGH)
    tutorial = [
        int(np.clip(np.digitize(obs[i], np.linspace(low[i], high[i], n)) - 1, 0, n - 1))
        for i in range(2)
    ]
    if got == tutorial[0] * n + tutorial[1]:
        return (
            "this is the tutorial's np.digitize(x, np.linspace(low, high, 40)) - 1: "
            "40 points make only 39 bins between them (the 40th holds x >= high "
            "alone). 40 equal bins need np.linspace(low, high, 41)[1:-1] as "
            "interior edges, or floor((x - low) / width)"
        )
    p, v = (int(i) for i in np.clip(np.floor((obs - low) / (high - low) * n), 0, n - 1))
    if got == v * n + p:
        return "the row is position_bin * 40 + velocity_bin (position is obs[0])"
    return default


def _mc_real_case(fn, name, disc):
    case = "real float32 observations of a seeded MountainCar-v0 episode"
    env = gym.make("MountainCar-v0")
    try:
        obs, _ = env.reset(seed=5)
        env.action_space.seed(5)
        observations = [obs]
        for _ in range(200):
            obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
            observations.append(obs)
            if terminated or truncated:
                break
    finally:
        env.close()
    hint = "cut [-1.2, 0.6] x [-0.07, 0.07] into 40 x 40 equal bins"
    for obs in observations:
        expected = disc(obs)
        got = _call(name, case, fn, obs.copy())
        if not _is_int(got) or int(got) != expected:
            _mc_compare(fn, name, disc, case, np.asarray(obs), hint)
