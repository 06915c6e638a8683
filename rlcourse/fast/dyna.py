"""Dyna-Q and Dyna-Q+ compiled: the loop of :mod:`rlcourse.core.dyna`, seeds at once.

:func:`train_episodes` is :func:`rlcourse.core.dyna.train_dyna_episode` for numba.
The model is arrays: ``visited`` lists the states in the order first seen and
``tried[s]`` the actions in the order first tried, as the reference's dicts do.

Example:
    >>> from rlcourse.core.dyna import DYNA_MAZE_CONFIG
    >>> from rlcourse.core.exploration import epsilon_schedule
    >>> run = train_seeds("rlcourse/DynaMaze-v0", {}, DYNA_MAZE_CONFIG, [0, 1],
    ...                   epsilon_schedule(DYNA_MAZE_CONFIG))
    >>> run.q.shape, run.episodes_done
    ((2, 54, 4), 50)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, cast

import numpy as np

from rlcourse.core.config import QLearningConfig
from rlcourse.core.dyna import planning_rng
from rlcourse.core.environments import FACTS, check_supported, make_env, time_limit
from rlcourse.core.environments import unsupported_reason as toy_text_reason
from rlcourse.core.exploration import agent_rng
from rlcourse.core.mazes import MAZES, MazeEnv
from rlcourse.core.progress import say_if_compiling
from rlcourse.core.validation import INT64_MAX
from rlcourse.fast import toytext
from rlcourse.fast._jit import integer_below, jit
from rlcourse.fast.agent import epsilon_greedy, q_update
from rlcourse.fast.parallel import FastRun, _check_epsilons, _in_chunks


class World(NamedTuple):
    """A maze's two maps (or toy text's ``P`` twice), index 1 from ``change_at`` on."""

    probs: np.ndarray  # (2, n_states, n_actions, K), as next_states, rewards, terminals
    next_states: np.ndarray
    rewards: np.ndarray
    terminals: np.ndarray
    n_outcomes: np.ndarray  # (2, n_states, n_actions)
    initial: np.ndarray  # (n_states,): where episodes start
    change_at: int  # 2**63 - 1: never
    time_limit: int


class ModelArrays(NamedTuple):
    """One seed's model, as :func:`train_episodes` keeps it (see :func:`new_model`)."""

    reward: np.ndarray  # (n_states, n_actions), the last reward of each pair
    next_state: np.ndarray  # ... its next state (untried: the state itself)
    terminated: np.ndarray  # ... and whether it terminated
    last_tried: np.ndarray  # the real step of its last try (0: never)
    visited: np.ndarray  # (n_states,): the states seen, in order
    tried: np.ndarray  # (n_states, n_actions): each state's actions, in order
    n_tried: np.ndarray  # (n_states,): how many of them
    counts: np.ndarray  # (2,): real steps so far, states seen


def new_model(n_states: int, n_actions: int) -> ModelArrays:
    """An empty model: no pair tried, every next state the state itself."""
    shape = (n_states, n_actions)
    return ModelArrays(
        reward=np.zeros(shape),
        next_state=np.repeat(np.arange(n_states)[:, None], n_actions, axis=1),
        terminated=np.zeros(shape, dtype=np.bool_),
        last_tried=np.zeros(shape, dtype=np.int64),
        visited=np.zeros(n_states, dtype=np.int64),
        tried=np.zeros(shape, dtype=np.int64),
        n_tried=np.zeros(n_states, dtype=np.int64),
        counts=np.zeros(2, dtype=np.int64),
    )


def unsupported_reason(env_id: str, env_kwargs: dict[str, Any] | None) -> str | None:
    """Why this engine cannot run Dyna on ``env_id``, or None if it can.

    Example:
        >>> unsupported_reason("CliffWalking-v1", {}) is None
        True
        >>> print(unsupported_reason("CartPole-v1", {}))  # doctest: +ELLIPSIS
        'CartPole-v1' is neither a maze of rlcourse.core.mazes nor a toy-text world ...
    """
    if env_id in MAZES:
        return None
    facts = FACTS.get(env_id)
    if facts is None or facts.fast != "toytext":
        toy_text = sorted(k for k, f in FACTS.items() if f.fast == "toytext")
        return (
            f"{env_id!r} is neither a maze of rlcourse.core.mazes nor a toy-text world "
            f"({toy_text})"
        )
    return toy_text_reason(env_id, env_kwargs)  # its keywords, its time limit


def world(env_id: str, env_kwargs: dict[str, Any] | None) -> World:
    """Read ``gym.make(env_id, **env_kwargs)`` into a :class:`World`."""
    with make_env(env_id, env_kwargs) as env:
        limit = cast(int, time_limit(env))  # make_env always sets one
        inner = env.unwrapped
        if isinstance(inner, MazeEnv):
            before = toytext.tables(MazeEnv(inner.before))  # each map's P, as toy text
            after = toytext.tables(MazeEnv(inner.after))
            change_at = INT64_MAX if inner.change_at is None else inner.change_at
        else:
            before = after = toytext.tables(inner)
            change_at = INT64_MAX
    # Each table before and after, by name (a maze has one outcome per pair).
    stacked = {
        name: np.stack([getattr(before, name), getattr(after, name)])
        for name in ("probs", "next_states", "rewards", "terminals", "n_outcomes")
    }
    return World(
        **stacked,
        initial=before.initial,
        change_at=int(change_at),
        time_limit=int(limit),
    )


#: An index below ``choices``, drawn only if there is a choice, as the core's
#: ``_draw`` draws it (numpy makes no draw for one choice either).
_draw = integer_below


@jit
def _learn(model_reward, model_next, model_terminal, last_tried, visited, tried,
           n_tried, counts, plus, s, a, reward, next_s, terminated):  # fmt: skip
    """Step (e), :meth:`rlcourse.core.dyna.Model.learn`, on the arrays of a model."""
    counts[0] += 1
    if n_tried[s] == 0:  # a state seen for the first time
        visited[counts[1]] = s
        counts[1] += 1
        if plus:  # Dyna-Q+: every action in the model, leading back here
            for b in range(tried.shape[1]):
                tried[s, b] = b
            n_tried[s] = tried.shape[1]
    if not plus and last_tried[s, a] == 0:
        tried[s, n_tried[s]] = a
        n_tried[s] += 1
    model_reward[s, a] = reward
    model_next[s, a] = next_s
    model_terminal[s, a] = terminated
    last_tried[s, a] = counts[0]


@jit
def train_episodes(
    world: World,
    q: np.ndarray,
    model: ModelArrays,
    env_rng: np.random.Generator,
    agent_rng: np.random.Generator,
    plan_rng: np.random.Generator,
    epsilons: np.ndarray,
    first: int,
    stop: int,
    alpha: float,
    gamma: float,
    n: int,
    kappa: float,
    returns: np.ndarray,
    lengths: np.ndarray,
) -> None:
    """Train one seed for episodes ``first .. stop - 1``, everything in place."""
    probs, next_states, rewards, terminals, n_outcomes, initial = world[:6]
    change_at, time_limit = world.change_at, world.time_limit
    model_reward, model_next, model_terminal, last_tried = model[:4]
    visited, tried, n_tried, counts = model[4:]
    plus = kappa > 0.0
    for k in range(first, stop):
        s = toytext.reset(initial, env_rng)
        total = 0.0
        length = 0
        while True:
            action = epsilon_greedy(q, s, epsilons[k], agent_rng)
            phase = 1 if counts[0] >= change_at else 0  # the world of now
            j = toytext.categorical(
                probs[phase, s, action], n_outcomes[phase, s, action], env_rng
            )
            next_s = next_states[phase, s, action, j]
            reward = rewards[phase, s, action, j]
            terminated = terminals[phase, s, action, j]
            q_update(q, s, action, reward, next_s, terminated, alpha, gamma)  # (d)
            _learn(model_reward, model_next, model_terminal, last_tried, visited,  # (e)
                   tried, n_tried, counts, plus, s, action, reward, next_s,
                   terminated)  # fmt: skip
            for _ in range(n):  # (f)
                ps = visited[_draw(plan_rng, counts[1])]
                pa = tried[ps, _draw(plan_rng, n_tried[ps])]
                r = model_reward[ps, pa]
                if plus:
                    r = r + kappa * np.sqrt(np.float64(counts[0] - last_tried[ps, pa]))
                q_update(q, ps, pa, r, model_next[ps, pa], model_terminal[ps, pa],
                         alpha, gamma)  # fmt: skip
            total += reward
            length += 1
            s = next_s
            if terminated or length >= time_limit:
                break
        returns[k] = total
        lengths[k] = length


def train_seeds(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    config: QLearningConfig,
    seeds: Sequence[int],
    epsilons: np.ndarray,
    on_chunk: Callable[[int], Any] | None = None,
    *,
    n_threads: int | None = None,
    chunk_seconds: float = 0.2,
) -> FastRun:
    """Train Dyna-Q per seed as :func:`rlcourse.engines.train`'s reference
    engine would, on threads in chunks (see :func:`rlcourse.fast.train_seeds`)."""
    check_supported(env_id, env_kwargs, unsupported_reason)
    arrays = world(env_id, env_kwargs)
    say_if_compiling(train_episodes, f"Dyna-Q on {env_id}")
    seeds = [int(s) for s in seeds]
    episodes, n = int(config.episodes), len(seeds)
    epsilons = _check_epsilons(epsilons, episodes)
    n_states, n_actions = arrays.n_outcomes.shape[1:]
    q = np.full((n, n_states, n_actions), float(config.q_init))
    models = [new_model(n_states, n_actions) for _ in seeds]
    returns = np.zeros((n, episodes))
    lengths = np.zeros((n, episodes), dtype=np.int64)
    rngs = [(np.random.default_rng(s), agent_rng(s), planning_rng(s)) for s in seeds]
    alpha, gamma = float(config.alpha), float(config.gamma)
    plan, kappa = int(config.planning_steps), float(config.kappa or 0.0)

    def job(i: int, first: int, stop: int) -> None:
        train_episodes(arrays, q[i], models[i], *rngs[i], epsilons, first, stop,
                       alpha, gamma, plan, kappa, returns[i], lengths[i])  # fmt: skip

    done, _ = _in_chunks(job, n, 0, episodes, n_threads, chunk_seconds, on_chunk)
    return FastRun.first(done, returns, lengths, q)
