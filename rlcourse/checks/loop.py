"""The checks of the whole of Q-learning: notebook 02's ``q_learning`` and
notebook 06's ``counted_q_learning``, whose ``n``-th update of a pair uses
``config.alpha / n ** config.omega`` (Sutton & Barto 2nd ed., §2.5).

The cases are tiny scripted worlds (:class:`TableEnv`), whose answers do not
depend on the order of a loop's random draws; a wrong table is named by the
classic bug whose replay gives it.
"""

from __future__ import annotations

import dataclasses
import functools
import re
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

from rlcourse.checks._framework import (
    Case,
    Verdict,
    _diagnose,
    _is_int,
    _replaced,
    _run_check,
    _run_table,
)
from rlcourse.core.config import QLearningConfig
from rlcourse.core.exploration import epsilon_greedy, epsilon_schedule
from rlcourse.core.planning import value_iteration
from rlcourse.core.training import train_one_episode
from rlcourse.core.update import q_update, step_size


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
        hint += "truncated`"
        self._case.within(self._total_steps, self._max_total_steps, "steps", hint)
        episode, action = self.actions[-1], int(action)
        episode.append(action)
        next_state, reward, terminated = self._move(self._state, action)
        limit = self.spec.max_episode_steps
        truncated = not terminated and limit is not None and len(episode) >= limit
        if terminated or truncated:
            self._ended = "terminated" if terminated else "truncated"
            self.endings.append(self._ended)
        self.transitions.append((self._state, action, reward, next_state, terminated))
        self._state = next_state
        return next_state, float(reward), terminated, truncated, {}


def context_env(name: str, case: str, n_states: int, n_actions: int) -> TableEnv:
    """One-step episodes from state ``k % n_states``; action ``a`` pays ``10s + a``."""
    states = np.repeat(np.arange(n_states)[:, None], n_actions, axis=1)
    rewards = 10.0 * states + np.arange(n_actions)
    ends, starts = np.ones_like(states), range(n_states)
    return TableEnv(name, case, states, rewards, ends, 10, starts=starts)


NAME = "q_learning"

#: The seed of the generator handed to the student's loop in every case.
STUDENT_SEED = 12345

#: The hint for a table that is not q* where every pair was tried.
_BOOTSTRAP = (
    "bootstrap from the max of the next state's row, reward + gamma * "
    "max(q[next_state]), unless terminated"
)


def _right(q, s, a, r, s2, terminated, truncated, alpha, gamma) -> float:
    """The update of one step, as the exercise asks for it."""
    return q_update(q, s, a, r, s2, terminated, alpha, gamma)


#: The classic bugs, as buggy versions of :func:`_right`, with their hints.
MISTAKES = [
    (_replaced(_right, terminated=lambda x: x["terminated"] or x["truncated"]),
     "bootstrapping cut on truncation: the update got `terminated or truncated`. "
     "A time limit is not an end: pass `terminated` alone, so the last step of a "
     "truncated episode still bootstraps"),
    (_replaced(_right, s=lambda x: x["s2"]),
     "updating with the next state in place of the current one: the update must "
     "change q[state, action] for the state the action was taken in; move on with "
     "`state = next_state` only after the update"),
    (_replaced(_right, gamma=1.0),
     "gamma ignored: the target is reward + config.gamma * max(q[next_state])"),
    (_replaced(_right, terminated=False),
     "a terminated step bootstrapped: pass `terminated` to the update, whose "
     "target is then the reward alone"),
]  # fmt: skip


def check_q_learning(fn: Callable[..., Any]) -> Verdict:
    """Check ``q_learning(env, config, rng) -> q``: ``config.episodes`` episodes
    of epsilon-greedy Q-learning (epsilon ``epsilon_schedule(config)[k]`` in
    episode ``k``, ties broken with ``rng``) from a zero float64 table.

    Example:
        >>> wrong = lambda env, config, rng: np.zeros((3, 1))
        >>> check_q_learning(wrong)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: q_learning, case 'a chain that terminates ...
        ...
          hint: loop `for episode in range(config.episodes)` and reset ...
    """
    cases = [functools.partial(_exact_case, fn, *row) for row in ONE_ACTION]
    more = (_every_pair_case, _corridor_case, _ties_case, _epsilon_case)
    cases += [functools.partial(c, fn) for c in more]
    answers = [reference_q_learning, train_one_episode]
    return _run_check(NAME, fn, cases, answers=answers)


def reference_q_learning(
    env: Any,
    config: QLearningConfig,
    rng: np.random.Generator,
    update: Callable[..., Any] = _right,
) -> np.ndarray:
    """Q-learning as the exercise asks for it; ``update`` may replay a bug.

    Example:
        >>> _, next_states, rewards, ends, limit, config = ONE_ACTION[0]
        >>> env = TableEnv(NAME, "0 -> 1 -> 2 -> end", next_states, rewards, ends)
        >>> q = reference_q_learning(env, config, np.random.default_rng(0))
        >>> q.ravel().tolist()  # 3 episodes, alpha = gamma = 0.5
        [1.46875, 2.5, 2.625]
    """
    q = np.zeros((env.observation_space.n, env.action_space.n))
    for epsilon in epsilon_schedule(config):
        state, _ = env.reset()
        while True:
            action = epsilon_greedy(q[state], epsilon, rng)
            next_state, reward, terminated, truncated, _ = env.step(action)
            step = (state, action, reward, next_state, terminated, truncated)
            update(q, *step, config.alpha, config.gamma)
            state = next_state
            if terminated or truncated:
                break
    return q


# One action, so nothing to choose: (case, next states, rewards, terminal,
# time limit, config).
ONE_ACTION: list[tuple[Any, ...]] = [
    ("a chain that terminates (one action)", [[1], [2], [0]], [[1.0], [2.0], [3.0]],
     [[0], [0], [1]], 50, QLearningConfig(episodes=3, alpha=0.5, gamma=0.5,
                                          epsilon_start=0.5, epsilon_decay=0.5)),
    ("a loop cut by a time limit of 4 steps (one action)", [[1], [2], [0]],
     [[1.0], [-1.0], [2.0]], [[0], [0], [0]], 4, QLearningConfig(episodes=3,
     alpha=0.5, gamma=0.9, epsilon_start=0.3, epsilon_decay=0.9)),
]  # fmt: skip


def _exact_case(fn: Callable[..., Any], name: str, *world: Any) -> None:
    """A one-action world: the table is known exactly, whatever the random draws."""
    next_states, rewards, ends, limit, config = world
    make = functools.partial(TableEnv, NAME, name, next_states, rewards, ends, limit)
    case, q = _run(fn, name, make(), config)
    expected = reference_q_learning(make(), config, np.random.default_rng(0))
    if np.allclose(q, expected, rtol=1e-9, atol=1e-12):
        return
    hint = "with one action there is nothing to choose: after every step, q_update(q, "
    hint += "state, action, reward, next_state, terminated, config.alpha, "
    hint += "config.gamma), then state = next_state"
    rng = np.random.default_rng
    same = lambda bug: np.allclose(reference_q_learning(make(), config, rng(0), bug), q)  # noqa: E731
    case.fail(_table(expected), _table(q), _diagnose(MISTAKES, same, hint))


def _every_pair_case(fn: Callable[..., Any]) -> None:
    """Epsilon 1 and alpha 1 on one-step episodes: q becomes the reward table."""
    name = "every action of every state tried (epsilon 1, alpha 1)"
    # 80 visits of each state: some action is left untried with p < 1e-9.
    config = QLearningConfig(episodes=240, alpha=1.0, gamma=0.9, epsilon_decay=1.0)
    case, q = _run(fn, name, context_env(NAME, name, 3, 4), config)
    case.given += "; action a in state s pays 10 * s + a and ends"
    expected = 10.0 * np.arange(3)[:, None] + np.arange(4)
    case.require(
        np.allclose(q, expected, rtol=1e-9, atol=1e-12),
        _table(expected),
        _table(q),
        "update the entry of the action actually taken, q[state, action], and with "
        "epsilon 1 take a uniformly random action every step",
    )


def _corridor_case(fn: Callable[..., Any]) -> None:
    """A corridor explored at random with alpha 1: the table reaches q*."""
    name = "a corridor explored at random (epsilon 1, alpha 1): q*"
    env = TableEnv(
        NAME,
        name,
        [[0, 1], [0, 2], [1, 3], [2, 4], [4, 4]],
        [[0, 0], [0, 0], [0, 0], [0, 1], [0, 0]],
        [[0, 0], [0, 0], [0, 0], [0, 1], [1, 1]],
        max_episode_steps=20,
    )
    # The reference loop reached q* within 20 episodes on 3000 of 3000 seeds
    # (within 10 on 2949): 100 leave a wide margin.
    config = QLearningConfig(episodes=100, alpha=1.0, gamma=0.5, epsilon_decay=1.0)
    case, q = _run(fn, name, env, config)
    case.given += "; cells 0-4, actions left/right, right from cell 3 pays 1 and ends"
    q_star = value_iteration(env, 0.5)
    case.require(
        np.allclose(q[:4], q_star[:4], rtol=1e-9, atol=1e-12),
        f"q* in the cells 0-3 (by value iteration): {_table(q_star[:4])}",
        _table(q[:4]),
        _BOOTSTRAP,
    )


#: Why a greedy loop that breaks ties by a fixed rule never learns the tied world.
TIE_HINT = (
    "every value ties at zero here, and np.argmax picks the first of tied "
    "actions every time (any fixed rule picks the same one): action 0, a dead "
    "end, so the loop never reaches the goal and learns nothing, as notebook 03 "
    "shows on FrozenLake. Break ties at random with the rng: "
    "rlcourse.epsilon_greedy(q[state], epsilon, rng) does"
)


def _ties_case(fn: Callable[..., Any]) -> None:
    """All values tie at zero, and ties broken by a fixed rule lead nowhere."""
    name = "values tied at zero, action 0 a dead end (epsilon 0, alpha 1)"
    env = TableEnv(
        NAME,
        name,
        [[0, 1, 0], [1, 2, 1], [2, 2, 2]],
        [[0, 0, 0], [0, 0, 0], [0, 1, 0]],
        [[0, 0, 0], [0, 0, 0], [0, 1, 0]],
        max_episode_steps=30,
    )
    # Random ties reach the goal in 30 steps with p > 0.999 (3 moves of p 1/3);
    # 3 such episodes teach the path: 20 leave a margin of many orders.
    config = QLearningConfig(
        episodes=20, alpha=1.0, gamma=0.5, epsilon_start=0.0, epsilon_end=0.0,
        epsilon_decay=1.0,
    )  # fmt: skip
    case, q = _run(fn, name, env, config)
    case.given += "; cells 0-2, action 1 moves on (from cell 2 it pays 1 and ends), "
    case.given += "actions 0 and 2 stay put"
    q_star = value_iteration(env, 0.5)
    hint = TIE_HINT if "terminated" not in env.endings else _BOOTSTRAP
    case.require(
        np.allclose(q[:, 1], q_star[:, 1], rtol=1e-9, atol=1e-12),
        f"q* of moving on, in the cells 0-2: {_table(q_star[:, 1])}",
        _table(q[:, 1]) + " (the goal reached in "
        f"{env.endings.count('terminated')} of {config.episodes} episodes)",
        hint,
    )


#: How a wrong share of random actions per episode can arise, with its hint.
_EPSILON_HINTS = {
    "fixed": "a fixed epsilon: epsilon must decay from episode to episode; in episode "
    "k use epsilon_schedule(config)[k] (from rlcourse.core.exploration)",
    "per step": "epsilon decayed per step instead of per episode: it must stay the "
    "same for a whole episode, epsilon_schedule(config)[k] in episode k",
    "shifted": "epsilon decayed once too often: episode 0 must use "
    "config.epsilon_start, episode k epsilon_schedule(config)[k]",
    "right": "in episode k use epsilon = epsilon_schedule(config)[k]",
}


def _epsilon_case(fn: Callable[..., Any]) -> None:
    """The share of random actions in each episode follows the schedule."""
    name = "epsilon follows the per-episode schedule"
    n_actions, length = 5, 400
    config = QLearningConfig(
        episodes=6, alpha=1, gamma=0, epsilon_end=0.05, epsilon_decay=0.5
    )
    # One state, action 0 pays 1 and the others 0; episodes of `length` steps.
    stay, pays = [[0] * n_actions], [[1.0] + [0.0] * (n_actions - 1)]
    env = TableEnv(NAME, name, stay, pays, stay, length, 6 * length + 1)
    case, _ = _run(fn, name, env, config)
    # Action 0 (paying 1) is greedy once tried, so any other is random.
    share = (n_actions - 1) / n_actions
    measured = np.array([np.count_nonzero(a) / (len(a) * share) for a in env.actions])
    wanted = epsilon_schedule(config)
    per_step = np.maximum(0.05, 0.5 ** np.arange(config.episodes * length))
    models = {
        "right": wanted,
        "fixed": np.full(config.episodes, config.epsilon_start),
        "per step": per_step.reshape(config.episodes, length).mean(axis=1),
        "shifted": epsilon_schedule(dataclasses.replace(config, episodes=7))[1:],
    }
    # Six standard deviations of a binomial share, plus two steps of slack.
    p = np.clip(wanted * share, 0.0, 1.0)
    tolerance = (6 * np.sqrt(p * (1 - p) / length) + 2 / length) / share
    if np.all(np.abs(measured - wanted) <= tolerance):
        return
    closest = min(models, key=lambda m: (abs(measured - models[m]) / tolerance).sum())
    case.given += f"; {length} steps an episode"
    case.fail(
        f"the share of random actions, episode by episode, near "
        f"{np.round(wanted, 3).tolist()}",
        f"measured {np.round(measured, 3).tolist()}",
        _EPSILON_HINTS[closest],
    )


def _run(
    fn: Callable[..., Any],
    name: str,
    env: TableEnv,
    config: QLearningConfig,
    exercise: str = NAME,
    crash_hint: Callable[[Exception], str | None] | None = None,
) -> tuple[Case, np.ndarray]:
    """Call the student's loop on a fresh generator; check the episodes and table."""
    n, m = int(env.observation_space.n), int(env.action_space.n)
    given = f"{env.spec.id}, {n} state{'s' * (n != 1)} x {m} action{'s' * (m != 1)}"
    c = config
    given += f", QLearningConfig(episodes={c.episodes}, alpha={c.alpha}, gamma="
    given += f"{c.gamma}, epsilon_start={c.epsilon_start}, epsilon_end="
    given += f"{c.epsilon_end}, epsilon_decay={c.epsilon_decay}, omega={c.omega})"
    case = Case(exercise, name, given)
    rng = np.random.default_rng(STUDENT_SEED)
    q = case.call(fn, env, config, rng, crash_hint=crash_hint)
    case.require(
        len(env.actions) == config.episodes,
        f"{config.episodes} episodes, each started by env.reset()",
        f"{len(env.actions)} resets",
        "loop `for episode in range("
        "config.episodes)` and reset the environment at the start of each",
    )
    case.require(
        len(env.endings) == config.episodes,
        "every episode played until `terminated or truncated`",
        f"{config.episodes - len(env.endings)} episode(s) stopped early",
        "step until the episode ends: `if terminated or truncated: break`",
    )
    shape = (n, m)
    case.require(
        isinstance(q, np.ndarray) and q.shape == shape,
        f"the Q-table, an array of shape {shape}",
        f"an array of shape {q.shape}" if isinstance(q, np.ndarray) else repr(q),
        "start from np.zeros((env.observation_space.n, "
        "env.action_space.n)) and `return q` at the end",
    )
    case.require(
        q.dtype == np.float64,
        "a table of float64 numbers, as np.zeros gives",
        f"dtype {q.dtype}",
        "start from np.zeros((env.observation_space.n, env.action_space.n)) "
        "with no dtype: notebook 02 replays your table's updates in float64",
    )
    return case, q


def _table(q: Any) -> str:
    q = np.asarray(q, dtype=float)
    if q.ndim == 2 and q.shape[1] == 1:  # one action: one value per state
        q = q[:, 0]
    return np.array2string(q, precision=4, separator=", ")


COUNTED = "counted_q_learning"

#: The counting bugs of ``counted_q_learning``, with their hints.
COUNTING_HINTS = {
    "constant": "the step stayed alpha: use config.alpha / n ** config.omega, where n "
    "counts the updates of this (state, action) pair, this one included",
    "global": "one count for the whole run: keep a count per pair, counts = "
    "np.zeros_like(q), and raise counts[state, action] by 1",
    "per state": "one count per state: the actions of a state each need their own "
    "count, counts[state, action]",
    "omega ignored": "omega ignored: the step is alpha / n ** omega, not alpha / n",
    "alpha ignored": "alpha ignored: the step is alpha / n ** omega, not 1 / n**omega",
}

AFTER_HINT = "count the update BEFORE the step: the n-th update uses n >= 1"


def _counted_replay(
    transitions, shape, config: QLearningConfig, bug=None
) -> np.ndarray:
    """The table that these transitions give, counted right or with one bug."""
    q, counts, total = np.zeros(shape), np.zeros(shape), 0
    alpha, omega = config.alpha, config.omega
    for s, a, r, s2, terminated in transitions:
        counts[s, a] += 1
        total += 1
        n = {"global": total, "per state": counts[s].sum()}.get(bug, counts[s, a])
        step = {
            "constant": alpha,
            "omega ignored": alpha / n,
            "alpha ignored": 1.0 / n**omega,
        }.get(bug, step_size(alpha, n, omega))
        q_update(q, s, a, r, s2, terminated, step, config.gamma)
    return q


def _counted_after(crash: Exception) -> str | None:
    """:data:`AFTER_HINT` for a crash like a step alpha / 0 ** omega's (inf, NaN)."""
    zero = isinstance(crash, ZeroDivisionError)
    return AFTER_HINT if zero or re.search(r"\b(inf|nan)\b", str(crash), re.I) else None


def check_counted_q_learning(fn: Callable) -> Verdict:
    """Check ``counted_q_learning(env, config, rng) -> q``, per-pair step sizes.

    Example:
        >>> check_counted_q_learning(train_one_episode)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: counted_q_learning: this is rlcourse's own ...
    """
    random: dict[str, Any] = dict(epsilon_start=1.0, epsilon_end=1.0, epsilon_decay=1.0)
    corridor = ([[0, 1], [0, 2], [1, 3], [2, 3]], [[0, 0], [-1, 0], [0, 2], [3, 3]])
    worlds = [
        (
            "one-step episodes, rewards 10 * state + action (alpha 0.5, omega 0.6)",
            lambda case: context_env(COUNTED, case, 2, 3),
            QLearningConfig(episodes=60, alpha=0.5, gamma=0.9, omega=0.6, **random),
        ),
        (
            "a corridor with a time limit of 6 steps (alpha 0.8, omega 0.8)",
            lambda case: TableEnv(
                COUNTED, case, *corridor, [[0, 0], [0, 0], [0, 0], [1, 1]], 6
            ),
            QLearningConfig(episodes=40, alpha=0.8, gamma=0.9, omega=0.8, **random),
        ),
    ]
    return _run_table(COUNTED, fn, _counted_case, worlds, answers=[train_one_episode])


def _counted_case(fn, name: str, make: Callable, config: QLearningConfig) -> None:
    env = make(name)
    case, got = _run(fn, name, env, config, COUNTED, crash_hint=_counted_after)
    shape = got.shape
    expected = _counted_replay(env.transitions, shape, config)
    if np.allclose(got, expected, rtol=1e-9, atol=1e-12):
        return
    hint = "raise counts[state, action] by 1, then step config.alpha / n ** omega"
    if not np.isfinite(got).all():
        hint = AFTER_HINT
    for bug, bug_hint in COUNTING_HINTS.items():
        replayed = _counted_replay(env.transitions, shape, config, bug)
        if np.allclose(got, replayed) and not np.allclose(replayed, expected):
            hint = bug_hint
            break
    case.fail(
        f"from your {len(env.transitions)} transitions: {expected.round(4).tolist()}",
        got.round(4).tolist(),
        hint,
    )
