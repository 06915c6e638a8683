"""The exercise checks accept correct answers and name the case of wrong ones."""

import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest

import rlcourse.engines as engines_module
from rlcourse import checks
from rlcourse.checks import _framework
from rlcourse.checks.evaluation import CASES as EVALUATION_CASES
from rlcourse.core.environments import make_env
from rlcourse.engines import evaluate_tables

# ---------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------


def not_written(*args, **kwargs):
    raise NotImplementedError("Exercise: write the body of this function")


# Correct answers, as a student writes them (the package's own are refused).


def q_update(q, state, action, reward, next_state, terminated, alpha, gamma):
    target = reward if terminated else reward + gamma * q[next_state].max()
    td_error = target - q[state, action]
    q[state, action] += alpha * td_error
    return td_error


def epsilon_greedy(q_values, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.integers(len(q_values)))
    return int(rng.choice(np.flatnonzero(q_values == np.max(q_values))))


def mc_indices(obs, n=40):
    """MountainCar's (position bin, velocity bin), n equal bins each, clipped."""
    low, high = np.array([-1.2, -0.07]), np.array([0.6, 0.07])
    scaled = np.floor((np.asarray(obs, dtype=float) - low) / (high - low) * n)
    return np.clip(scaled, 0, n - 1).astype(int)


def discretize_mc(obs):
    p, v = mc_indices(obs)
    return int(p * 40 + v)


def assert_rejected(check, fn, *fragments):
    """``check(fn)`` raises ExerciseError whose message holds every fragment."""
    with pytest.raises(checks.ExerciseError) as info:
        check(fn)
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in:\n{message}"
    assert "expected" in message or "raised" in message
    return message


ALL_CHECKS = [
    checks.check_episode_return,
    checks.check_q_update,
    checks.check_epsilon_greedy,
    checks.check_evaluate_agent,
    checks.check_mountaincar_discretize,
    checks.check_q_learning,
    checks.check_sarsa_update,
    checks.check_schedule_by_hand,
    checks.check_mdp_design,
    checks.check_double_q_update,
    checks.check_double_q_action,
]


def test_exercise_error_is_an_assertion_error():
    assert issubclass(checks.ExerciseError, AssertionError)


@pytest.mark.parametrize("check", ALL_CHECKS, ids=lambda c: c.__name__)
def test_not_implemented_is_one_line_and_a_false_verdict(
    check, capsys, no_compile_notice
):
    # numba's one-time compile line (this process's first compile on an empty
    # cache, as in a fresh clone) is not the check's: no_compile_notice.
    verdict = check(not_written)
    assert not verdict
    (line,) = repr(verdict).splitlines()
    assert line.startswith("✗ ") and "not written yet" in line
    assert "NotImplementedError" in line
    out = capsys.readouterr()
    assert out.out + out.err == ""  # shown where displayed, not printed


@pytest.mark.parametrize("check", ALL_CHECKS, ids=lambda c: c.__name__)
def test_a_non_function_is_refused_naming_the_check_to_call(check):
    with pytest.raises(TypeError, match="needs your function") as info:
        check(42)
    message = str(info.value)
    named = re.findall(r"\bcheck_\w+", message)
    assert named and set(named) == {check.__name__}, message
    assert all(hasattr(checks, n) for n in named)


@pytest.mark.parametrize("check", ALL_CHECKS, ids=lambda c: c.__name__)
def test_under_nbgrader_a_stub_raises_so_that_it_scores_zero(check, monkeypatch):
    monkeypatch.setenv("NBGRADER_EXECUTION", "autograde")
    with pytest.raises(checks.ExerciseError, match="is not written yet"):
        check(not_written)


def test_nbgrader_sets_the_variable_the_checks_read():
    nbgrader = pytest.importorskip("nbgrader", reason="nbgrader is not installed")
    source = (
        Path(nbgrader.__file__).parent / "converters" / "autograde.py"
    ).read_text()
    assert "NBGRADER_EXECUTION='autograde'" in source


# ---------------------------------------------------------------------------
# Nothing hangs: time limits and capped environments
# ---------------------------------------------------------------------------


def loops_forever(*args, **kwargs):
    while True:
        pass


def swallows_everything(*args, **kwargs):
    while True:
        try:
            while True:
                pass
        except Exception:  # a student's broad except cannot catch the time-out
            pass


@pytest.mark.parametrize("fn", [loops_forever, swallows_everything])
@pytest.mark.parametrize("check", ALL_CHECKS, ids=lambda c: c.__name__)
def test_a_function_that_never_returns_is_stopped(check, fn, monkeypatch):
    monkeypatch.setitem(vars(_framework), "CASE_TIME_LIMIT_S", 0.2)
    start = time.perf_counter()
    with pytest.raises(checks.ExerciseError) as info:
        check(fn)
    assert time.perf_counter() - start < 5
    assert "your function did not return within 0.2 s on case 1" in str(info.value)
    # The process goes on: no timer is left armed, the old handler is back.
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert signal.getsignal(signal.SIGALRM) in (signal.SIG_DFL, signal.SIG_IGN, None)


def test_the_time_out_names_the_case_that_hung(monkeypatch):
    monkeypatch.setitem(vars(_framework), "CASE_TIME_LIMIT_S", 0.2)

    def hangs_on_long_episodes(env, policy, seed):
        if env.spec is not None:  # the real CartPole case
            while True:
                pass
        return run_episode(env, policy, seed)

    with pytest.raises(checks.ExerciseError) as info:
        checks.check_episode_return(hangs_on_long_episodes)
    assert "on case 7 ('a real CartPole-v1 episode with seed 42')" in str(info.value)


def test_a_loop_that_restarts_episodes_forever_is_stopped_by_the_env():
    def restarts_forever(env, policy, seed):
        while True:
            obs, _ = env.reset(seed=seed)
            terminated = truncated = False
            while not (terminated or truncated):
                obs, _, terminated, truncated, _ = env.step(policy(obs))

    message = assert_rejected(checks.check_episode_return, restarts_forever)
    assert "at most 100 env.reset calls" in message


def test_an_evaluation_that_never_stops_resetting_is_stopped_by_the_env():
    def resets_forever(q_table, env, encode, n_episodes=100, seed=10_000):
        while True:
            env.reset()

    message = assert_rejected(checks.check_evaluate_agent, resets_forever)
    assert "env.reset calls in this case" in message


def test_another_timer_is_given_its_time_back(monkeypatch):
    fired = []
    previous = signal.signal(signal.SIGALRM, lambda *_: fired.append(True))
    try:
        signal.setitimer(signal.ITIMER_REAL, 30)
        assert checks.check_q_update(q_update)
        remaining = signal.getitimer(signal.ITIMER_REAL)[0]
        assert 20 < remaining <= 30
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert not fired


# ---------------------------------------------------------------------------
# check_episode_return
# ---------------------------------------------------------------------------


def run_episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    episode_return, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        episode_return += reward
        steps += 1
        if terminated or truncated:
            return episode_return, steps, terminated


def test_episode_return_accepts_a_correct_loop():
    verdict = checks.check_episode_return(run_episode)
    assert verdict and repr(verdict) == "✓ run_episode passes all 7 checks"


def test_episode_return_rejects_counting_steps():
    def counts_steps(env, policy, seed):
        ret, steps, term = run_episode(env, policy, seed)
        return float(steps), steps, term

    assert_rejected(
        checks.check_episode_return, counts_steps, "rewards that are not all 1"
    )


def test_evaluate_agent_check_never_shows_a_progress_bar_of_its_own(monkeypatch):
    # The check's own evaluate_tables call could take over 2 s under load
    # (numba compiling), and a bar would then appear in the check's output.
    asked = []
    real = engines_module.progress_bar

    def spy(progress, *args, **kwargs):
        asked.append(progress)
        return real(progress, *args, **kwargs)

    monkeypatch.setattr(engines_module, "progress_bar", spy)
    checks.check_evaluate_agent(not_written)
    assert asked and all(p is False for p in asked)


def test_episode_return_names_a_loop_that_never_resets_instead_of_crashing():
    message = assert_rejected(
        checks.check_episode_return,
        lambda env, policy, seed: (0.0, 0, False),
        "env.reset(seed=0) first",
        "no env.reset call",
    )
    assert "call env.reset(seed=seed)" in message


def test_episode_return_rejects_done_as_terminated():
    def returns_done(env, policy, seed):
        obs, _ = env.reset(seed=seed)
        total, steps = 0.0, 0
        while True:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += reward
            steps += 1
            done = terminated or truncated
            if done:
                return total, steps, done

    message = assert_rejected(
        checks.check_episode_return, returns_done, "time limit", "terminated=False"
    )
    assert "a time limit is not a termination" in message


def test_episode_return_rejects_stopping_only_on_terminated():
    def ignores_truncated(env, policy, seed):
        obs, _ = env.reset(seed=seed)
        total, steps, terminated = 0.0, 0, False
        while not terminated:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += reward
            steps += 1
        return total, steps, terminated

    assert_rejected(
        checks.check_episode_return, ignores_truncated, "time limit", "called again"
    )


def test_episode_return_rejects_a_fixed_200_step_loop():
    def tutorial_loop(env, policy, seed):
        obs, _ = env.reset(seed=seed)
        total, terminated = 0.0, False
        for step in range(200):
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += reward
            if terminated or truncated:
                return total, step + 1, terminated
        return total, 200, terminated

    assert_rejected(checks.check_episode_return, tutorial_loop, "600 steps")


def test_episode_return_rejects_a_missing_seed():
    def no_seed(env, policy, seed):
        return run_episode(env, policy, None)

    assert_rejected(checks.check_episode_return, no_seed, "env.reset(seed=0)")


def test_episode_return_rejects_a_stale_observation():
    def stale(env, policy, seed):
        first, _ = env.reset(seed=seed)
        total, steps = 0.0, 0
        while True:
            _, reward, terminated, truncated, _ = env.step(policy(first))
            total += reward
            steps += 1
            if terminated or truncated:
                return total, steps, terminated

    assert_rejected(checks.check_episode_return, stale, "newest obs")


def test_episode_return_rejects_returning_only_the_return():
    def only_return(env, policy, seed):
        return run_episode(env, policy, seed)[0]

    assert_rejected(
        checks.check_episode_return,
        only_return,
        "three steps",
        "(episode_return, steps, terminated)",
    )


def test_episode_return_reports_a_crash_with_its_case():
    def crashes(env, policy, seed):
        obs, _ = env.reset(seed=seed)
        obs, reward, terminated, truncated = env.step(policy(obs))  # old gym API

    message = assert_rejected(checks.check_episode_return, crashes, "ValueError")
    assert "three steps" in message


# ---------------------------------------------------------------------------
# check_q_update
# ---------------------------------------------------------------------------


def test_q_update_accepts_a_correct_update():
    verdict = checks.check_q_update(q_update)
    assert verdict and repr(verdict) == "✓ q_update passes all 8 checks"


def test_q_update_accepts_the_multiply_by_not_terminated_form():
    def blackjack_style(q, state, action, reward, next_state, terminated, alpha, gamma):
        future = (not terminated) * np.max(q[next_state])
        td = reward + gamma * future - q[state, action]
        q[state, action] = q[state, action] + alpha * td
        return td

    assert checks.check_q_update(blackjack_style)


def bootstraps_on_terminal(
    q, state, action, reward, next_state, terminated, alpha, gamma
):
    td = reward + gamma * q[next_state].max() - q[state, action]
    q[state, action] += alpha * td
    return td


def test_q_update_rejects_bootstrapping_on_terminal():
    message = assert_rejected(
        checks.check_q_update, bootstraps_on_terminal, "terminal transition"
    )
    assert "no future" in message


def test_q_update_rejects_never_bootstrapping():
    # Treats every transition as the end, like `terminated or truncated` would on
    # a time-limit cut.
    def never_bootstraps(
        q, state, action, reward, next_state, terminated, alpha, gamma
    ):
        td = reward - q[state, action]
        q[state, action] += alpha * td
        return td

    assert_rejected(checks.check_q_update, never_bootstraps, "bootstrap from the max")


def test_q_update_rejects_the_next_action_instead_of_the_max():
    def sarsa_like(q, state, action, reward, next_state, terminated, alpha, gamma):
        future = 0.0 if terminated else q[next_state, action]
        td = reward + gamma * future - q[state, action]
        q[state, action] += alpha * td
        return td

    assert_rejected(checks.check_q_update, sarsa_like, "max of the next state")


def test_q_update_names_adding_alpha_times_the_target():
    # Q + alpha * target: the old value never subtracted (issue 32's slip).
    def adds_the_target(q, state, action, reward, next_state, terminated, alpha, gamma):
        target = reward if terminated else reward + gamma * q[next_state].max()
        td = target - q[state, action]
        q[state, action] += alpha * target
        return td

    message = assert_rejected(
        checks.check_q_update, adds_the_target, "bootstrap from the max"
    )
    assert "that adds alpha * target" in message


def test_q_update_rejects_a_copy():
    def not_in_place(q, state, action, reward, next_state, terminated, alpha, gamma):
        q = q.copy()
        return q_update(q, state, action, reward, next_state, terminated, alpha, gamma)

    assert_rejected(checks.check_q_update, not_in_place, "in place", "zero table")


def test_q_update_rejects_returning_the_table():
    def returns_table(q, state, action, reward, next_state, terminated, alpha, gamma):
        q_update(q, state, action, reward, next_state, terminated, alpha, gamma)
        return q

    assert_rejected(checks.check_q_update, returns_table, "TD error")


def test_q_update_rejects_returning_nothing():
    def returns_none(q, state, action, reward, next_state, terminated, alpha, gamma):
        q_update(q, state, action, reward, next_state, terminated, alpha, gamma)

    assert_rejected(checks.check_q_update, returns_none, "return td_error")


def test_q_update_rejects_the_td_error_after_the_update():
    def late_td(q, state, action, reward, next_state, terminated, alpha, gamma):
        q_update(q, state, action, reward, next_state, terminated, alpha, gamma)
        target = reward + (0 if terminated else gamma * q[next_state].max())
        return target - q[state, action]

    assert_rejected(checks.check_q_update, late_td, "BEFORE the update")


def test_q_update_rejects_abs_max():
    def abs_max(q, state, action, reward, next_state, terminated, alpha, gamma):
        future = 0.0 if terminated else np.abs(q[next_state]).max()
        td = reward + gamma * future - q[state, action]
        q[state, action] += alpha * td
        return td

    assert_rejected(checks.check_q_update, abs_max, "negative values")


# ---------------------------------------------------------------------------
# check_epsilon_greedy
# ---------------------------------------------------------------------------


def test_epsilon_greedy_accepts_a_correct_choice():
    verdict = checks.check_epsilon_greedy(epsilon_greedy)
    assert verdict and repr(verdict) == "✓ epsilon_greedy passes all 8 checks"


def test_epsilon_greedy_accepts_another_correct_draw_order():
    def with_choice(q_values, epsilon, rng):
        best = np.flatnonzero(q_values == np.max(q_values))
        greedy = rng.choice(best)
        if rng.uniform() < epsilon:
            return int(rng.integers(len(q_values)))
        return int(greedy)

    assert checks.check_epsilon_greedy(with_choice)


def test_epsilon_greedy_rejects_argmax_ties():
    def argmax_ties(q_values, epsilon, rng):
        if rng.random() < epsilon:
            return int(rng.integers(len(q_values)))
        return int(np.argmax(q_values))

    message = assert_rejected(checks.check_epsilon_greedy, argmax_ties, "a tie")
    assert "np.argmax always returns action 0" in message


def test_epsilon_greedy_rejects_exploring_only_non_greedy_actions():
    def others_only(q_values, epsilon, rng):
        best = int(np.argmax(q_values))
        if rng.random() < epsilon:
            others = [a for a in range(len(q_values)) if a != best]
            return int(rng.choice(others))
        ties = np.flatnonzero(q_values == q_values.max())
        return int(rng.choice(ties))

    assert_rejected(checks.check_epsilon_greedy, others_only, "epsilon 1")


def test_epsilon_greedy_rejects_a_flipped_comparison():
    def flipped(q_values, epsilon, rng):
        if rng.random() > epsilon:
            return int(rng.integers(len(q_values)))
        ties = np.flatnonzero(q_values == q_values.max())
        return int(rng.choice(ties))

    assert_rejected(checks.check_epsilon_greedy, flipped, "epsilon 0, one best")


def test_epsilon_greedy_rejects_global_randomness():
    global_rng = np.random.default_rng(0)

    def ignores_rng(q_values, epsilon, rng):
        return epsilon_greedy(q_values, epsilon, global_rng)

    assert_rejected(
        checks.check_epsilon_greedy, ignores_rng, "randomness comes from rng"
    )


def test_epsilon_greedy_rejects_a_new_generator_inside():
    def own_generator(q_values, epsilon, rng):
        return epsilon_greedy(q_values, epsilon, np.random.default_rng(0))

    assert_rejected(checks.check_epsilon_greedy, own_generator)


def test_epsilon_greedy_rejects_an_array_result():
    def array_result(q_values, epsilon, rng):
        return np.array([epsilon_greedy(q_values, epsilon, rng)])

    assert_rejected(checks.check_epsilon_greedy, array_result, "an int action")


def test_epsilon_greedy_rejects_modifying_q_values():
    def sorts_in_place(q_values, epsilon, rng):
        action = epsilon_greedy(q_values, epsilon, rng)
        q_values.sort()
        return action

    assert_rejected(checks.check_epsilon_greedy, sorts_in_place, "not changed")


# ---------------------------------------------------------------------------
# check_evaluate_agent
# ---------------------------------------------------------------------------


def evaluate_agent(q_table, env, encode, n_episodes=100, seed=10_000):
    returns = []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed if episode == 0 else None)
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(
                int(np.argmax(q_table[encode(obs)]))
            )
            total += reward
            done = terminated or truncated
        returns.append(total)
    return np.mean(returns), np.std(returns)


def test_evaluate_agent_accepts_a_correct_evaluation():
    verdict = checks.check_evaluate_agent(evaluate_agent)
    assert verdict and repr(verdict) == "✓ evaluate_agent passes all 4 checks"


def test_evaluate_agent_expected_values_are_rlcourse_evaluate():
    # The check's expected figures come from rlcourse.evaluate on the same table.
    (case, env_id, q, disc, n, seed) = EVALUATION_CASES[1]
    evaluation = evaluate_tables(q, env_id, disc, episodes=n, seed=seed)
    env = make_env(env_id)
    assert evaluate_agent(q, env, disc, n_episodes=n, seed=seed) == (
        evaluation.mean,
        evaluation.std,
    )


def test_evaluate_agent_rejects_reseeding_every_episode():
    def reseeds(q_table, env, encode, n_episodes=100, seed=10_000):
        returns = []
        for _ in range(n_episodes):
            obs, _ = env.reset(seed=seed)
            total, done = 0.0, False
            while not done:
                action = int(np.argmax(q_table[encode(obs)]))
                obs, reward, terminated, truncated, _ = env.step(action)
                total += reward
                done = terminated or truncated
            returns.append(total)
        return np.mean(returns), np.std(returns)

    assert_rejected(
        checks.check_evaluate_agent, reseeds, "zero table", "plain env.reset()"
    )


def test_evaluate_agent_rejects_no_seed():
    def no_seed(q_table, env, encode, n_episodes=100, seed=10_000):
        return evaluate_agent(q_table, env, encode, n_episodes, seed=None)

    assert_rejected(checks.check_evaluate_agent, no_seed, "env.reset(seed=10000)")


def test_evaluate_agent_rejects_random_tie_breaking():
    rng = np.random.default_rng(0)

    def random_ties(q_table, env, encode, n_episodes=100, seed=10_000):
        returns = []
        for episode in range(n_episodes):
            obs, _ = env.reset(seed=seed if episode == 0 else None)
            total, done = 0.0, False
            while not done:
                action = epsilon_greedy(q_table[encode(obs)], 0.0, rng)
                obs, reward, terminated, truncated, _ = env.step(action)
                total += reward
                done = terminated or truncated
            returns.append(total)
        return np.mean(returns), np.std(returns)

    assert_rejected(checks.check_evaluate_agent, random_ties, "zero table", "ties go")


def test_evaluate_agent_rejects_sample_std():
    def sample_std(q_table, env, encode, n_episodes=100, seed=10_000):
        returns = []
        for episode in range(n_episodes):
            obs, _ = env.reset(seed=seed if episode == 0 else None)
            total, done = 0.0, False
            while not done:
                action = int(np.argmax(q_table[encode(obs)]))
                obs, reward, terminated, truncated, _ = env.step(action)
                total += reward
                done = terminated or truncated
            returns.append(total)
        return np.mean(returns), np.std(returns, ddof=1)

    assert_rejected(checks.check_evaluate_agent, sample_std, "ddof=0")


def test_evaluate_agent_rejects_ignoring_truncation():
    def until_terminated(q_table, env, encode, n_episodes=100, seed=10_000):
        returns = []
        for episode in range(n_episodes):
            obs, _ = env.reset(seed=seed if episode == 0 else None)
            total, terminated = 0.0, False
            while not terminated:
                action = int(np.argmax(q_table[encode(obs)]))
                obs, reward, terminated, truncated, _ = env.step(action)
                total += reward
            returns.append(total)
        return np.mean(returns), np.std(returns)

    assert_rejected(checks.check_evaluate_agent, until_terminated, "already ended")


def test_evaluate_agent_rejects_returning_only_the_mean():
    def mean_only(q_table, env, encode, n_episodes=100, seed=10_000):
        return evaluate_agent(q_table, env, encode, n_episodes, seed)[0]

    assert_rejected(checks.check_evaluate_agent, mean_only, "(mean, std)")


# ---------------------------------------------------------------------------
# check_mountaincar_discretize
# ---------------------------------------------------------------------------


def test_mountaincar_accepts_a_correct_discretization():
    verdict = checks.check_mountaincar_discretize(discretize_mc)
    assert verdict and repr(verdict) == "✓ discretize_mc passes all 6 checks"


def test_mountaincar_accepts_arithmetic_with_clipping():
    def arithmetic(obs):
        p = min(max(int((obs[0] + 1.2) / 1.8 * 40), 0), 39)
        v = min(max(int((obs[1] + 0.07) / 0.14 * 40), 0), 39)
        return p * 40 + v

    # int() truncates towards 0, which floors every value inside the range, and
    # the clip handles what lies outside it.
    assert checks.check_mountaincar_discretize(arithmetic)


def test_mountaincar_rejects_the_tutorials_linspace_40_edges():
    edges = [np.linspace(-1.2, 0.6, 40), np.linspace(-0.07, 0.07, 40)]

    def tutorial(obs):
        p, v = (
            int(np.clip(np.digitize(obs[i], edges[i]) - 1, 0, 39)) for i in range(2)
        )
        return p * 40 + v

    assert_rejected(checks.check_mountaincar_discretize, tutorial, "np.linspace")


def test_mountaincar_rejects_no_clipping():
    def no_clip(obs):
        p = int(np.floor((obs[0] + 1.2) / 1.8 * 40))
        v = int(np.floor((obs[1] + 0.07) / 0.14 * 40))
        return p * 40 + v

    assert_rejected(
        checks.check_mountaincar_discretize, no_clip, "the range's own bounds"
    )


def test_mountaincar_rejects_a_wrap_below_the_range():
    def wraps(obs):
        p, v = mc_indices(obs)
        if obs[0] < -1.2:
            p = -1  # the digitize - 1 bug without a clip
        return int(p * 40 + v)

    message = assert_rejected(checks.check_mountaincar_discretize, wraps, "outside")
    assert "-1 silently indexes the LAST bin" in message


def test_mountaincar_rejects_a_tuple():
    def as_tuple(obs):
        return tuple(int(i) for i in mc_indices(obs))

    assert_rejected(checks.check_mountaincar_discretize, as_tuple, "not a tuple")


def test_mountaincar_rejects_velocity_major_order():
    def swapped(obs):
        p, v = mc_indices(obs)
        return int(v * 40 + p)

    assert_rejected(checks.check_mountaincar_discretize, swapped, "position bin")


def test_mountaincar_rejects_20_bins():
    def coarse(obs):
        p, v = mc_indices(obs, n=20)
        return int(p * 20 + v)

    assert_rejected(checks.check_mountaincar_discretize, coarse, "bin centres")


def test_in_a_real_kernel_the_time_out_is_an_error_and_the_kernel_lives_on():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    from tests.test_student import _current_env_kernel

    cells = [
        "from rlcourse import checks\n"
        "from rlcourse.checks import _framework\n"
        "vars(_framework)['CASE_TIME_LIMIT_S'] = 0.5",
        "def q_update(*args):\n    while True:\n        pass",
        "checks.check_q_update(q_update)",
        "print('the kernel lives on')",
        # A bare except in the student's loop: stopped all the same.
        "def q_update(*args):\n    while True:\n        try:\n"
        "            sum(range(1000))\n        except:\n            pass",
        "checks.check_q_update(q_update)",
        "print('the kernel lives on')",
    ]
    notebook = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell(source) for source in cells]
    )
    client = nbclient.NotebookClient(
        notebook, km=_current_env_kernel(), timeout=60, allow_errors=True
    )
    client.execute()
    assert notebook.cells[0].outputs == []
    for stopped in (notebook.cells[2], notebook.cells[5]):
        (error,) = stopped.outputs
        assert error["output_type"] == "error" and error["ename"] == "ExerciseError"
        assert "did not return within 0.5 s on case 1" in error["evalue"]
    assert "a bare `except:`" in notebook.cells[5].outputs[0]["evalue"]
    for lives_on in (notebook.cells[3], notebook.cells[6]):
        assert lives_on.outputs[0]["text"] == "the kernel lives on\n"


def test_in_a_real_kernel_a_check_cell_shows_its_line_and_no_value():
    # nbgrader warns about a test cell whose value is True ("treating as full
    # credit; future releases may treat as error"): the verdict is text.
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    from tests.test_student import _current_env_kernel

    cells = [
        "from rlcourse import checks",
        "def q_update(q, state, action, reward, next_state, terminated, alpha, "
        "gamma):\n"
        "    target = reward + gamma * (not terminated) * q[next_state].max()\n"
        "    td = target - q[state, action]\n"
        "    q[state, action] += alpha * td\n"
        "    return td",
        "checks.check_q_update(q_update)",
        "def stub(*args):\n    raise NotImplementedError",
        "checks.check_q_update(stub)",
    ]
    notebook = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell(source) for source in cells]
    )
    nbclient.NotebookClient(notebook, km=_current_env_kernel(), timeout=60).execute()
    for cell, line in [
        (notebook.cells[2], "✓ q_update passes all 8 checks\n"),
        (notebook.cells[4], "✗ q_update is not written yet"),
    ]:
        (output,) = cell.outputs
        assert output["output_type"] == "stream" and output["name"] == "stdout"
        assert output["text"].startswith(line)


def test_a_swallowed_time_out_is_followed_by_another(monkeypatch):
    # Library code may catch the first time-out (numba compiling a kernel on
    # its first call does); the alarm repeats, so the check still stops.
    monkeypatch.setitem(vars(_framework), "CASE_TIME_LIMIT_S", 0.2)
    swallowed = []

    def swallows_the_first_then_hangs(*args, **kwargs):
        try:
            while True:
                pass
        except BaseException as error:  # what a library's cleanup might do
            swallowed.append(type(error).__name__)
        while True:
            pass

    start = time.perf_counter()
    with pytest.raises(checks.ExerciseError, match="did not return within 0.2 s"):
        checks.check_q_update(swallows_the_first_then_hangs)
    assert swallowed == ["_TimedOut"]
    assert time.perf_counter() - start < 5
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
