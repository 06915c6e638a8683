"""check_counted_q_learning: any action order passes; each counting bug is named."""

import numpy as np
import pytest

import rlcourse
from rlcourse.checks import ExerciseError
from rlcourse.checks.loop import COUNTING_HINTS as BUG_HINTS
from rlcourse.checks.loop import check_counted_q_learning


def student(bug=None, greedy_ties_first=False):
    """A student's loop, written as in notebook 06, with one counting bug."""

    def counted_q_learning(env, config, rng):
        epsilons = rlcourse.epsilon_schedule(config)
        q = np.zeros((env.observation_space.n, env.action_space.n))
        counts, total = np.zeros_like(q), 0
        for episode in range(config.episodes):
            state, _ = env.reset()
            while True:
                if greedy_ties_first and rng.random() >= epsilons[episode]:
                    action = int(np.argmax(q[state]))
                elif greedy_ties_first:
                    action = int(rng.choice(q.shape[1]))
                else:
                    action = rlcourse.epsilon_greedy(q[state], epsilons[episode], rng)
                s2, r, terminated, truncated, _ = env.step(action)
                if bug != "after":
                    counts[state, action] += 1
                total += 1
                n = counts[state, action]
                if bug == "global":
                    n = total
                elif bug == "per state":
                    n = counts[state].sum()
                with np.errstate(divide="ignore"):
                    step = {
                        "constant": config.alpha,
                        "omega ignored": config.alpha / n,
                        "alpha ignored": 1 / n**config.omega,
                    }.get(bug, config.alpha / np.float64(n) ** config.omega)
                rlcourse.q_update(
                    q, state, action, r, s2, terminated, step, config.gamma
                )
                if bug == "after":
                    counts[state, action] += 1
                state = s2
                if terminated or truncated:
                    break
        return q

    return counted_q_learning


@pytest.mark.parametrize("ties_first", [False, True])
def test_correct_loops_pass_whatever_their_random_order(ties_first):
    verdict = check_counted_q_learning(student(greedy_ties_first=ties_first))
    assert verdict and repr(verdict) == "✓ counted_q_learning passes all 2 checks"


@pytest.mark.parametrize("bug", list(BUG_HINTS))
def test_each_bug_is_named(bug):
    with pytest.raises(ExerciseError, match="hint: " + BUG_HINTS[bug][:25]):
        check_counted_q_learning(student(bug))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # inf steps give nan
def test_counting_after_the_step_is_named():
    with pytest.raises(ExerciseError, match="count the update BEFORE the step"):
        check_counted_q_learning(student("after"))


def test_counting_after_the_step_is_named_when_the_loop_crashes_on_it():
    # In plain floats, alpha / 0 ** omega is a ZeroDivisionError, not an inf.
    def python_floats(env, config, rng):
        q = np.zeros((env.observation_space.n, env.action_space.n))
        counts = {}
        for _ in range(config.episodes):
            state, _ = env.reset()
            action = int(rng.integers(env.action_space.n))
            next_state, reward, terminated, _, _ = env.step(action)
            n = counts.get((state, action), 0)
            step = config.alpha / float(n) ** config.omega
            counts[state, action] = n + 1
            q[state, action] += step * (reward - q[state, action])
        return q

    with pytest.raises(ExerciseError, match="ZeroDivisionError") as caught:
        check_counted_q_learning(python_floats)
    assert "hint: count the update BEFORE the step" in str(caught.value)


def test_another_crash_gets_no_counting_hint():
    def crashes(env, config, rng):
        env.reset()
        env.step(0)
        return undefined_table  # noqa: F821

    with pytest.raises(ExerciseError, match="NameError") as caught:
        check_counted_q_learning(crashes)
    assert "BEFORE the step" not in str(caught.value)


def test_the_package_loop_is_refused():
    from rlcourse.core.training import train_one_episode

    with pytest.raises(ExerciseError, match="rlcourse's own"):
        check_counted_q_learning(train_one_episode)
