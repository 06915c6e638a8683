"""The checks of playing episodes: notebook 01's ``run_episode``, and notebook
04's greedy evaluation, ``evaluate_agent``, and fair comparison, ``fair_sweep``.

``run_episode`` plays scripted environments, then a real CartPole-v1 episode;
``evaluate_agent`` real environments, its answers from
``engines.evaluate_tables``; ``fair_sweep`` gets a recording ``train`` and
``evaluate``, and each unfairness is named.
"""

from __future__ import annotations

import dataclasses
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
    _real,
    _run_check,
    _run_table,
)
from rlcourse.core.config import QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import make_env
from rlcourse.core.evaluation import EVAL_SEED, greedy_episode, run_policy
from rlcourse.engines import evaluate, evaluate_tables


class _WatchedEnv(gym.Wrapper):
    """Records the resets' seeds and the actions; refuses a step out of an episode."""

    def __init__(self, env: gym.Env, case: Case, max_steps: int, max_resets=10_000):
        super().__init__(env)
        self._case, self._max_steps, self._max_resets = case, max_steps, max_resets
        self.reset_seeds: list[int | None] = []
        self.actions: list[Any] = []  # of the episode now running
        self._over, self._steps = True, 0

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> Any:
        hint = "the loop keeps starting new episodes"
        resets = len(self.reset_seeds) + 1
        self._case.within(resets, self._max_resets, "env.reset calls", hint)
        self.reset_seeds.append(seed)
        self._over, self.actions = False, []
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> Any:
        self._case.require(
            bool(self.reset_seeds),
            "env.reset(seed=seed) before the first env.step(...)",
            "env.step was called before any env.reset",
        )
        self._case.require(
            not self._over,
            "env.reset() before stepping again: an episode stops as soon as "
            "terminated OR truncated is True",
            f"env.step was called again after step {len(self.actions)}, on an "
            "episode that had already ended",
            "end the loop with `if terminated or truncated: break`; a time limit "
            "(truncated) ends the episode too",
        )
        self._steps += 1
        self._case.within(self._steps, self._max_steps, "steps", "the loop never stops")
        self.actions.append(action)
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._over = bool(terminated or truncated)
        return obs, reward, terminated, truncated, info


NAME, CHECK = "run_episode", "check_episode_return"

# (case, rewards, terminated, truncated, seed)
EPISODE_CASES = [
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
    cases = [functools.partial(_script_case, fn, *row) for row in EPISODE_CASES]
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
    given += "'push right when the pole's angular velocity is positive'"
    case = Case(NAME, name, given)
    watched = _WatchedEnv(gym.make("CartPole-v1"), case, max_steps=600)
    with watched as env, gym.make("CartPole-v1") as reference_env:
        result = case.call(fn, env, _cartpole_policy, 42)
        expected = run_policy(reference_env, _cartpole_policy, 42)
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


#: One bin for each of CartPole's first three dimensions, two for the last.
_CARTPOLE = Discretizer((-2.4, -3.0, -0.21, -3.5), (2.4, 3.0, 0.21, 3.5), (1, 1, 1, 2))
# FrozenLake 4x4 (slippery): a known good policy (0 left, 1 down, 2 right, 3 up),
# nothing in the holes and the goal.
_LAKE = np.eye(4)[[0, 3, 3, 3, 0, 0, 0, 0, 3, 1, 0, 0, 0, 2, 1, 0]]
_LAKE[[5, 7, 11, 12, 15]] = 0.0
# CliffWalking: 'up' everywhere walks into the top wall until the time limit.
_CLIFF = np.eye(4)[np.zeros(48, dtype=int)]

# (case, env_id, q, discretizer, n_episodes, seed)
CASES = [
    ("CartPole-v1, zero table: every action ties, argmax picks action 0",
     "CartPole-v1", np.zeros((2, 2)), _CARTPOLE, 20, 10_000),
    ("CartPole-v1, a table that pushes the way the pole turns",
     "CartPole-v1", np.eye(2), _CARTPOLE, 6, 123),
    ("FrozenLake-v1 (slippery): episodes continue the seeded stream",
     "FrozenLake-v1", _LAKE, None, 40, 7),
    ("CliffWalking-v1: a policy stuck at a wall, cut by the time limit",
     "CliffWalking-v1", _CLIFF, None, 2, 0),
]  # fmt: skip


def check_evaluate_agent(fn: Callable[..., Any]) -> Verdict:
    """Check ``evaluate_agent(q_table, env, encode, n_episodes=100, seed=10_000)``,
    ``(mean, std)`` of greedy episodes, only the first reset seeded.

    Example:
        >>> wrong = lambda q_table, env, encode, n_episodes, seed: (0, 0)
        >>> check_evaluate_agent(wrong)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: evaluate_agent, case 'CartPole-v1, zero ...
        ...
          hint: play exactly n_episodes episodes
    """
    answers = [evaluate, evaluate_tables, greedy_episode]
    return _run_table("evaluate_agent", fn, _evaluate_case, CASES, answers=answers)


def _evaluate_case(fn: Callable[..., Any], name: str, *row: Any) -> None:
    env_id, q, disc, n, seed = row
    # On gym.make itself: no numba compile inside the case's time limit.
    evaluation = evaluate_tables(
        q, env_id, disc, episodes=n, seed=seed, progress=False, engine="gymnasium"
    )
    returns = evaluation.returns[0]
    mean, std = float(np.mean(returns)), float(np.std(returns))
    given = f"evaluate_agent(q_table, {env_id} env, encode, n_episodes={n}, seed="
    given += f"{seed}) with a q_table of shape {q.shape}"
    case = Case("evaluate_agent", name, given + (f": {q.tolist()}" * (q.size <= 8)))
    with _WatchedEnv(make_env(env_id), case, max_steps=2000 * n) as env:
        result = case.call(fn, q.copy(), env, disc or int, n_episodes=n, seed=seed)
    case.require(
        isinstance(result, (tuple, list)) and len(result) == 2,
        f"a tuple (mean, std) = ({mean:g}, {std:g})",
        repr(result),
        "end with `return np.mean(returns), np.std(returns)`",
    )
    got = [case.number(v, "two numbers (mean, std)") for v in result]
    seeds = env.reset_seeds
    case.require(
        len(seeds) == n,
        f"{n} episodes (one env.reset each)",
        f"{len(seeds)} resets",
        "play exactly n_episodes episodes",
    )
    case.require(
        seeds[0] == seed,
        f"the first episode starts with env.reset(seed={seed})",
        f"env.reset(seed={seeds[0]!r})",
        "seed the first reset only: env.reset(seed=seed)",
    )
    later = [s for s in seeds[1:] if s is not None][:5]
    case.require(
        not later,
        "plain env.reset() for episodes 2, 3, ... (continuing the seeded stream)",
        f"later resets with seeds {later}...",
        "reseeding every episode replays the same start (or different ones "
        "than rlcourse.evaluate); seed only the first reset",
    )
    if _close(got[0], mean) and _close(got[1], std):
        return
    hint = "act greedily with int(np.argmax(q_table[encode(obs)])): no exploration and "
    hint += "no random tie-break (ties go to the lowest action); end an episode on "
    hint += "`terminated or truncated`"
    if _close(got[0], mean):
        hint = "std is np.std of the episode returns"
        if n > 1 and _close(got[1], float(np.std(returns, ddof=1))):
            hint = "use np.std(returns) (ddof=0), as rlcourse.evaluate does"
    case.fail(
        f"(mean, std) = ({mean:.6g}, {std:.6g}) (rlcourse.evaluate)",
        f"({got[0]:.6g}, {got[1]:.6g})",
        hint,
    )


@dataclasses.dataclass(eq=False)
class _Run:
    """What the recording ``train`` returns: no tables, only its inputs."""

    env_id: str
    config: QLearningConfig
    seeds: tuple
    returns: np.ndarray  # training returns, so that judging on them shows


@dataclasses.dataclass(eq=False)
class _Score:
    run: _Run
    episodes: int
    seed: int
    mean: float


def check_fair_sweep(fn: Callable) -> Verdict:
    """Check the student's ``fair_sweep(configs, seeds, train, evaluate)``.

    Example:
        >>> def fair_sweep(configs, seeds, train, evaluate):
        ...     return {name: evaluate(train("CartPole-v1", config, seeds=seeds))
        ...             for name, config in configs.items()}
        >>> check_fair_sweep(fair_sweep)
        ✓ fair_sweep passes all 2 checks
    """
    base = QLearningConfig(episodes=500, alpha=0.1, gamma=0.99, bins=(1, 1, 6, 12))
    cases = [
        (
            "two grids, seeds (0, 1, 2)",
            {"a": base, "b": dataclasses.replace(base, bins=(3, 3, 8, 12))},
            (0, 1, 2),
        ),
        (
            "three configurations, seeds (5, 9)",
            {"x": base, "y": dataclasses.replace(base, alpha=0.2), "z": base},
            (5, 9),
        ),
    ]
    return _run_table("fair_sweep", fn, _sweep_case, cases)


def _sweep_case(fn, name: str, configs: dict, seeds: tuple) -> None:
    runs: list[_Run] = []
    scores: list[_Score] = []

    def train(env_id, config, seeds=(0,), **kwargs):
        seeds = tuple(int(s) for s in seeds)
        run = _Run(env_id, config, seeds, np.full((len(seeds), config.episodes), -1.0))
        runs.append(run)
        return run

    def evaluate(result, episodes=100, seed=EVAL_SEED, **kwargs):
        if not isinstance(result, _Run):
            fail("evaluate(the result of train)", f"evaluate({result!r:.60})", "")
        scores.append(_Score(result, episodes, seed, 1000.0 + runs.index(result)))
        return scores[-1]

    case = Case("fair_sweep", name, f"configs {list(configs)}, seeds={seeds}")
    fail = case.fail
    got = case.call(fn, dict(configs), seeds, train, evaluate)
    if len(runs) != len(configs) or [r.config for r in runs] != list(configs.values()):
        fail(
            f"{len(configs)} trainings, one per configuration, each config as given",
            f"{len(runs)} trainings: {[r.config for r in runs]}",
            "train each configuration once, as it is, in the order given: changing "
            "its episodes (or anything else) gives it another budget than the others",
        )
    if any(r.seeds != tuple(seeds) for r in runs):
        fail(
            f"every training with seeds={seeds}",
            f"seeds {[r.seeds for r in runs]}",
            "every configuration must train on the same seeds, train(env_id, "
            "config, seeds=seeds): otherwise luck differs, not the configurations",
        )
    if len({r.env_id for r in runs}) > 1:
        fail("one environment", f"{sorted({r.env_id for r in runs})}", "")
    judged = [s.run for s in scores]
    if sorted(map(id, judged)) != sorted(map(id, runs)):
        fail(
            "each trained result judged once, by evaluate(result)",
            f"{len(scores)} evaluations of {len(runs)} results",
            "judge with evaluate(result), on fresh greedy episodes: the training "
            "returns include exploration, and are the training seeds' own",
        )
    if any(s.seed in seeds for s in scores) or len({s.episodes for s in scores}) > 1:
        fail(
            "the same evaluation episodes for all, from a seed nobody trained on",
            f"evaluate seeds {[s.seed for s in scores]}, episodes "
            f"{[s.episodes for s in scores]}",
            "judge every result alike, on seeds it was not trained on (the "
            "default evaluate(result) does both)",
        )
    expected = {
        name: scores[judged.index(run)] for name, run in zip(configs, runs, strict=True)
    }
    if not isinstance(got, dict) or list(got) != list(configs):
        fail(f"a dict with the keys {list(configs)}", repr(got)[:200], "")
    for name, score in expected.items():
        if got[name] is not score and _real(got[name]) != score.mean:
            fail(
                f"{name!r}: the evaluation of {name!r}'s result (or its .mean)",
                repr(got[name])[:200],
                "keep each configuration's own result under its name",
            )
