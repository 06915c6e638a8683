"""Grading that can't be fooled by one line: the second hostile pass (issue 14).

* The package's own answers are refused, however they are handed in.
* The checks' modules refuse new values, so their answers stay the package's.
* A right answer's TD error may be any real scalar (a size-1 array too).
* A bare ``except:`` in the student's code does not defeat the time limit.
* A check's verdict is shown as one line of text, never a bare ``True``.
"""

import functools
import select
import signal
import subprocess
import sys
import textwrap
import time
import types

import numpy as np
import pytest

import rlcourse
from rlcourse import checks
from rlcourse.checks import _framework
from rlcourse.checks.loop import reference_q_learning
from rlcourse.checks.update import check_q_update
from rlcourse.core.discretization import Discretizer
from rlcourse.core.double_q import double_q_update
from rlcourse.core.evaluation import greedy_episode, run_policy
from rlcourse.core.training import train_one_episode
from rlcourse.core.update import sarsa_update

MC = Discretizer((-1.2, -0.07), (0.6, 0.07), bins=40)

# (check, the package's own answer to its exercise)
PACKAGE_ANSWERS = [
    (checks.check_q_update, rlcourse.q_update),
    (checks.check_sarsa_update, sarsa_update),
    (checks.check_epsilon_greedy, rlcourse.epsilon_greedy),
    (checks.check_double_q_update, double_q_update),
    (checks.check_q_learning, reference_q_learning),
    (checks.check_episode_return, run_policy),
    (checks.check_mountaincar_discretize, MC),
]
IDS = [check.__name__ for check, _ in PACKAGE_ANSWERS]


def refused(check, fn):
    with pytest.raises(checks.ExerciseError) as info:
        check(fn)
    message = str(info.value)
    assert "rlcourse's own" in message and "write it yourself" in message, message
    return message


# ---------------------------------------------------------------------------
# The package's own answers
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(("check", "answer"), PACKAGE_ANSWERS, ids=IDS)
def test_the_package_answer_itself_is_refused(check, answer):
    refused(check, answer)


@pytest.mark.parametrize(("check", "answer"), PACKAGE_ANSWERS, ids=IDS)
def test_a_lambda_around_it_is_refused(check, answer):
    refused(check, lambda *args, **kwargs: answer(*args, **kwargs))


@pytest.mark.parametrize(("check", "answer"), PACKAGE_ANSWERS, ids=IDS)
def test_a_partial_or_a_wraps_wrapper_is_refused(check, answer):
    refused(check, functools.partial(answer))

    @functools.wraps(answer)
    def wrapper(*args, **kwargs):
        return answer(*args, **kwargs)

    refused(check, wrapper)


def test_a_def_that_calls_it_through_the_module_is_refused():
    namespace = {"rlcourse": rlcourse}
    exec(
        "def q_update(q, s, a, r, s2, terminated, alpha, gamma):\n"
        "    return rlcourse.q_update(q, s, a, r, s2, terminated, alpha, gamma)\n",
        namespace,
    )
    message = refused(checks.check_q_update, namespace["q_update"])
    assert "rlcourse.core.update.q_update" in message


def test_a_copy_of_its_code_is_refused():
    copy = types.FunctionType(rlcourse.q_update.__code__, {"np": np}, "q_update")
    refused(checks.check_q_update, copy)


def test_the_fast_engines_update_is_refused_too():
    pytest.importorskip("numba")
    from rlcourse.fast import agent

    refused(checks.check_q_update, agent.q_update)


def test_a_discretizers_bound_method_or_a_function_using_one_is_refused():
    refused(checks.check_mountaincar_discretize, MC.__call__)

    def uses_one(obs):
        return MC(obs)

    refused(checks.check_mountaincar_discretize, uses_one)


def test_the_package_loops_are_refused_for_the_loop_exercises():
    def loop_of_train_one_episode(env, config, rng):
        q = np.zeros((env.observation_space.n, env.action_space.n))
        for epsilon in rlcourse.epsilon_schedule(config):
            train_one_episode(env, int, q, epsilon, config.alpha, config.gamma, rng)
        return q

    refused(checks.check_q_learning, loop_of_train_one_episode)

    def via_greedy_episode(env, policy, seed):
        return greedy_episode(env, policy, None, seed)

    refused(checks.check_episode_return, via_greedy_episode)


def test_another_package_function_is_fine_inside_the_students_own():
    # The notebooks' own solutions do this: the loop of notebook 02 calls
    # rlcourse.q_update, notebook 06's double_q_action rlcourse.epsilon_greedy.
    def double_q_action(q1, q2, state, epsilon, rng):
        return rlcourse.epsilon_greedy(q1[state] + q2[state], epsilon, rng)

    assert checks.check_double_q_action(double_q_action)

    # Notebook 02's own solution, as tests/test_checks_loop.py keeps it.
    from tests.test_checks_loop import notebook_solution as q_learning

    assert checks.check_q_learning(q_learning)


# ---------------------------------------------------------------------------
# The answers cannot be swapped
# ---------------------------------------------------------------------------


def always_one(q, state, action, reward, next_state, terminated, alpha, gamma):
    q[state, action] = 1.0
    return 1.0


def test_replacing_the_reference_is_refused_and_the_wrong_answer_still_fails():
    import rlcourse.checks.update as module

    with pytest.raises(AttributeError, match="cannot be replaced"):
        module.reference_q_update = always_one
    assert module.reference_q_update is rlcourse.q_update
    with pytest.raises(checks.ExerciseError):
        check_q_update(always_one)


@pytest.mark.parametrize(
    ("module", "name"),
    [
        ("rlcourse.checks", "check_q_update"),
        ("rlcourse.checks._framework", "_close"),
        ("rlcourse.checks._framework", "_run_check"),
        ("rlcourse.checks.update", "sarsa_update"),
        ("rlcourse.checks.loop", "reference_q_learning"),
        ("rlcourse.checks.loop", "q_update"),
        ("rlcourse.checks.tiles", "Discretizer"),
    ],
)
def test_no_name_of_the_checks_can_be_given_a_new_value(module, name):
    module = sys.modules[module]
    before = getattr(module, name)
    with pytest.raises(AttributeError, match="cannot be replaced"):
        setattr(module, name, lambda *args: True)
    with pytest.raises(AttributeError, match="cannot be replaced"):
        delattr(module, name)
    assert getattr(module, name) is before


# ---------------------------------------------------------------------------
# Any real scalar is a TD error
# ---------------------------------------------------------------------------


def as_(kind, value):
    return {
        "size-1 array": lambda v: np.array([v]),
        "0-d array": lambda v: np.array(v),
        "(1, 1) array": lambda v: np.array([[v]]),
        "numpy float64": np.float64,
        "python float": float,
    }[kind](value)


KINDS = ["size-1 array", "0-d array", "(1, 1) array", "numpy float64", "python float"]


@pytest.mark.parametrize("kind", KINDS)
def test_q_update_accepts_any_real_scalar_td_error(kind):
    def q_update(q, state, action, reward, next_state, terminated, alpha, gamma):
        target = reward + gamma * (not terminated) * q[next_state].max()
        td = target - q[state, action]
        q[state, action] += alpha * td
        return as_(kind, td)

    assert checks.check_q_update(q_update)


@pytest.mark.parametrize("kind", KINDS)
def test_sarsa_update_accepts_any_real_scalar_td_error(kind):
    def sarsa(q, state, action, reward, next_state, next_action, terminated, a, g):
        td = (
            reward
            + g * (not terminated) * q[next_state, next_action]
            - q[state, action]
        )
        q[state, action] += a * td
        return as_(kind, td)

    assert checks.check_sarsa_update(sarsa)


@pytest.mark.parametrize("kind", KINDS)
def test_double_q_update_accepts_any_real_scalar_td_error(kind):
    def double_q(q1, q2, state, action, reward, next_state, terminated, a, g, rng):
        update, other = (q1, q2) if rng.random() < 0.5 else (q2, q1)
        best = np.argmax(update[next_state])
        target = reward + g * (not terminated) * other[next_state, best]
        td = target - update[state, action]
        update[state, action] += a * td
        return as_(kind, td)

    assert checks.check_double_q_update(double_q)


@pytest.mark.parametrize(
    "bad", [np.array([1.0, 2.0]), "3.7", 1 + 0j, True, None, np.array(["x"])]
)
def test_what_is_not_one_real_number_is_named_as_such(bad):
    def returns_bad(q, state, action, reward, next_state, terminated, alpha, gamma):
        rlcourse_free_update(
            q, state, action, reward, next_state, terminated, alpha, gamma
        )
        return bad

    with pytest.raises(checks.ExerciseError, match=r"\(one number\)"):
        checks.check_q_update(returns_bad)


def rlcourse_free_update(
    q, state, action, reward, next_state, terminated, alpha, gamma
):
    target = reward if terminated else reward + gamma * q[next_state].max()
    q[state, action] += alpha * (target - q[state, action])


# ---------------------------------------------------------------------------
# A bare except does not defeat the time limit
# ---------------------------------------------------------------------------


def bare_except_loop(*args, **kwargs):
    while True:
        try:
            sum(range(100))
        except:  # noqa: E722 -- the student's mistake under test
            pass


def bare_except_around_a_tight_loop(*args, **kwargs):
    while True:
        try:
            while True:
                pass
        except:  # noqa: E722
            pass


def catches_base_exception_and_continues(*args, **kwargs):
    n = 0
    while True:
        try:
            n += 1
        except BaseException:
            continue


def sleeps_in_a_bare_except(*args, **kwargs):
    while True:
        try:
            time.sleep(0.01)
        except:  # noqa: E722
            pass


def two_levels_of_bare_except(*args, **kwargs):
    while True:
        try:
            while True:
                try:
                    pass
                except:  # noqa: E722
                    pass
        except:  # noqa: E722
            pass


def a_helper_with_a_bare_except(*args, **kwargs):
    def step():
        try:
            return sum(range(100))
        except:  # noqa: E722
            return 0

    while True:
        try:
            step()
        except:  # noqa: E722
            pass


SWALLOWERS = [
    bare_except_loop,
    bare_except_around_a_tight_loop,
    catches_base_exception_and_continues,
    sleeps_in_a_bare_except,
    two_levels_of_bare_except,
    a_helper_with_a_bare_except,
]


@pytest.mark.parametrize("fn", SWALLOWERS, ids=lambda f: f.__name__)
def test_a_loop_that_swallows_the_time_out_is_stopped_all_the_same(fn, monkeypatch):
    monkeypatch.setitem(vars(_framework), "CASE_TIME_LIMIT_S", 0.2)
    previous_trace = sys.gettrace()
    start = time.perf_counter()
    with pytest.raises(checks.ExerciseError) as info:
        checks.check_q_update(fn)
    assert time.perf_counter() - start < 5
    message = str(info.value)
    assert "did not return within 0.2 s on case 1" in message
    if fn is sleeps_in_a_bare_except:  # the first time-out is caught, for sure
        assert "caught the check's time-out 1 time(s) first" in message
        assert "a bare `except:`" in message
    # Nothing is left behind: no timer, the old handler and trace function.
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert signal.getsignal(signal.SIGALRM) in (signal.SIG_DFL, signal.SIG_IGN, None)
    assert sys.gettrace() is previous_trace


def test_code_that_cannot_be_stopped_is_told_to_restart_the_kernel(tmp_path):
    # Every retry is caught: the handler of the inner try is the body of
    # another try, and the retries only ever land inside the inner loop.
    # This cannot be guaranteed for every shape of code, so the check says so.
    script = tmp_path / "unstoppable.py"
    script.write_text(
        textwrap.dedent(
            """
            import sys
            from rlcourse import checks
            from rlcourse.checks import _framework

            vars(_framework)["CASE_TIME_LIMIT_S"] = 0.1
            vars(_framework)["GIVE_UP_AFTER"] = 3
            # Stand in for code no retry can stop: the retries are disabled.
            vars(_framework)["_is_checks_frame"] = lambda frame: True

            def q_update(*args):
                while True:
                    try:
                        while True:
                            pass
                    except:
                        pass

            checks.check_q_update(q_update)
            """
        )
    )
    process = subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        ready, _, _ = select.select([process.stdout], [], [], 60)
        line = process.stdout.readline() if ready else "(nothing within 60 s)"
    finally:
        process.kill()
        process.wait()
    assert line.startswith("✗ q_update: your function has caught the check's time-out")
    assert "Restart the kernel" in line and "bare `except:`" in line


# ---------------------------------------------------------------------------
# The verdict
# ---------------------------------------------------------------------------


def test_the_verdict_is_one_line_of_text_not_a_value(capsys):
    verdict = checks.check_double_q_action(
        lambda q1, q2, s, e, rng: rlcourse.epsilon_greedy(q1[s] + q2[s], e, rng)
    )
    assert verdict and verdict is not True
    assert isinstance(verdict, checks.Verdict)
    assert capsys.readouterr().out == ""
    verdict._ipython_display_()  # what a notebook does with a cell's last value
    assert capsys.readouterr().out == "✓ double_q_action passes all 5 checks\n"
