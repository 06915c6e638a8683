"""Many seeds at once: the Python side of the fast engine.

Each seed has its own two Generators and Q-table, and the compiled loops release
the GIL, so seeds run side by side on threads, in chunks of about 0.2 s that a
Ctrl-C stops between.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, NamedTuple, cast

import numpy as np

from rlcourse.core.config import ALGORITHMS, QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import check_supported, make_env, time_limit
from rlcourse.core.exploration import agent_rng
from rlcourse.core.progress import say_if_compiling
from rlcourse.core.tiles import TileCoder, initial_weight
from rlcourse.core.validation import check_int
from rlcourse.fast import tiles, toytext
from rlcourse.fast.agent import pack_edges
from rlcourse.fast.engine import PHYSICS, evaluate_episodes, train_episodes


class FastRun(NamedTuple):
    """Everything :func:`train_seeds` learned, one row per seed."""

    returns: np.ndarray  # (n_seeds, episodes_done)
    lengths: np.ndarray  # (n_seeds, episodes_done)
    q: np.ndarray  # the final tables
    steps: int  # all transitions
    episodes_done: int  # fewer than asked after a Ctrl-C
    snapshots: dict[int, np.ndarray] | None = None  # episodes -> tables

    @classmethod
    def first(cls, done: int, returns, lengths, q, snapshots=None) -> FastRun:
        """The run of every seed's first ``done`` episodes (all of them, unless cut)."""
        lengths = lengths[:, :done]
        return cls(returns[:, :done], lengths, q, int(lengths.sum()), done, snapshots)


class FastEvaluation(NamedTuple):
    """Greedy play, ``(n_tables, episodes)`` each."""

    returns: np.ndarray
    lengths: np.ndarray
    terminated: np.ndarray


_Kernels = tuple[Callable[..., None], Callable[..., None]]


class _Problem(NamedTuple):
    """One environment's kernels (``kernels``), bound as ``train`` and ``evaluate``."""

    n_states: int
    n_actions: int
    train: Callable[..., None]
    evaluate: Callable[..., None]
    kernels: _Kernels


def _problem(env_id: str, env_kwargs: dict[str, Any] | None, discretizer) -> _Problem:
    """Bind the environment's fixed arguments to the matching kernels.

    ``train(q, env_rng, agent_rng, epsilons, first, stop, alpha, gamma, omega,
    truncation_is_terminal, algorithm, counts, returns, lengths)`` and
    ``evaluate(q, env_rng, returns, lengths, terminated)`` then run one table.
    """
    check_supported(env_id, env_kwargs)
    if env_id not in PHYSICS:  # toy text: run from its transition tables
        if discretizer is not None:
            raise ValueError(
                f"{env_id} has a discrete observation space; use no discretizer "
                f"(bins=None), got {discretizer!r}"
            )
        with make_env(env_id, env_kwargs) as env:
            model = toytext.tables(env.unwrapped)
            limit = int(cast(int, time_limit(env)))  # make_env always sets one
        n_states, n_actions = model.n_outcomes.shape
        kernels: _Kernels = (toytext.train_episodes, toytext.evaluate_episodes)
        train = functools.partial(toytext.train_episodes, model, limit)
        evaluate = functools.partial(toytext.evaluate_episodes, model, limit)
        return _Problem(n_states, n_actions, train, evaluate, kernels)
    spec = PHYSICS[env_id]
    given = (env_kwargs or {}).get("max_episode_steps")  # None: the spec's
    limit = spec.time_limit if given is None else int(given)
    if discretizer is None or len(discretizer.bins) != spec.n_obs:
        raise ValueError(
            f"{env_id} observes {spec.n_obs} numbers and needs a discretizer "
            f"with {spec.n_obs} dimensions, got {discretizer!r}"
        )
    if isinstance(discretizer, TileCoder) and discretizer.tilings > 1:
        return _tile_problem(spec, limit, discretizer)
    if isinstance(discretizer, TileCoder):  # one tiling is the grid of bins
        discretizer = discretizer.grids[0]
    fixed = (spec.code, limit, pack_edges(discretizer.edges, discretizer.bins))
    train = functools.partial(train_episodes, *fixed)
    evaluate = functools.partial(evaluate_episodes, *fixed)
    kernels = (train_episodes, evaluate_episodes)
    return _Problem(discretizer.n_states, spec.n_actions, train, evaluate, kernels)


def _tile_problem(spec, limit: int, coder: TileCoder) -> _Problem:
    """The tile-coded kernels of :mod:`rlcourse.fast.tiles`, bound to ``coder``."""
    fixed = (spec.code, limit, tiles.pack_tilings(coder))
    learn = functools.partial(tiles.train_tile_episodes, *fixed)

    def train(q, env_rng, agent_rng, epsilons, first, stop, alpha, gamma, *rest):
        _, cut, _, _, returns, lengths = rest  # the config: omega=None, Q-learning
        learn(q, env_rng, agent_rng, epsilons, first, stop, alpha, gamma, cut,
              returns, lengths)  # fmt: skip

    evaluate = functools.partial(tiles.evaluate_tile_episodes, *fixed)
    kernels = (tiles.train_tile_episodes, tiles.evaluate_tile_episodes)
    return _Problem(coder.n_features, spec.n_actions, train, evaluate, kernels)


def _check_epsilons(epsilons: np.ndarray, episodes: int) -> np.ndarray:
    """``epsilons`` as contiguous float64, refused unless one per episode."""
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64)
    if epsilons.shape != (episodes,):
        raise ValueError(
            f"`epsilons` must have one entry per episode ({episodes}), got shape "
            f"{epsilons.shape}"
        )
    return epsilons


def _n_threads(n_threads: int | None, n_jobs: int) -> int:
    """The threads to run ``n_jobs`` on: ``n_threads``, or one per usable CPU."""
    if n_threads is None and hasattr(os, "sched_getaffinity"):
        n_threads = len(os.sched_getaffinity(0))
    elif n_threads is None:
        n_threads = os.cpu_count() or 1
    return max(1, min(check_int("n_threads", n_threads, minimum=1), n_jobs))


#: Pool tasks per thread, each running a share of the jobs in turn (few submits).
TASKS_PER_THREAD = 4


def _run_in_turn(jobs: Sequence[Callable[[], None]]) -> None:
    for job in jobs:
        job()


def _run_all(
    pool: ThreadPoolExecutor, threads: int, jobs: Sequence[Callable[[], None]]
) -> bool:
    """Run ``jobs`` on the pool's ``threads``, to the end even after a Ctrl-C (a
    half-run chunk would leave tables ahead of returns); return whether one came."""
    size = -(-len(jobs) // (TASKS_PER_THREAD * threads))  # ceiling division
    tasks = [jobs[i : i + size] for i in range(0, len(jobs), size)]
    futures = [pool.submit(_run_in_turn, task) for task in tasks]
    interrupted = False
    for future in futures:
        while True:
            try:
                future.result()
                break
            except KeyboardInterrupt:
                interrupted = True
    return interrupted


def _in_chunks(
    job: Callable[[int, int, int], None],
    n: int,
    start: int,
    total: int,
    n_threads: int | None,
    chunk_seconds: float,
    on_chunk: Callable[[int], Any] | None,
) -> tuple[int, bool]:
    """Run ``job(i, first, stop)`` for ``i < n`` over chunks of ``start .. total - 1``.

    The first chunk is 8 items (it may compile), each next one sized to take
    ``chunk_seconds`` (at most four times the last); ``on_chunk`` gets each
    chunk's items times ``n``. Returns ``(done, whether a Ctrl-C stopped it)``.
    """
    threads = _n_threads(n_threads, n)
    done, chunk = start, 8
    with ThreadPoolExecutor(max_workers=threads) as pool:
        try:
            while done < total:
                stop = min(total, done + chunk)
                started = time.perf_counter()
                jobs = [functools.partial(job, i, done, stop) for i in range(n)]
                interrupted = _run_all(pool, threads, jobs)
                finished, done = stop - done, stop
                if interrupted:
                    return done, True
                if on_chunk is not None:
                    on_chunk(finished * n)
                elapsed = max(time.perf_counter() - started, 1e-6)
                chunk = int(min(4 * chunk, max(1, chunk * chunk_seconds / elapsed)))
        except KeyboardInterrupt:  # between chunks, or in on_chunk
            return done, True
    return done, False


def train_seeds(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    config: QLearningConfig,
    seeds: Sequence[int],
    discretizer: Discretizer | TileCoder | None,
    epsilons: np.ndarray,
    on_chunk: Callable[[int], Any] | None = None,
    *,
    n_threads: int | None = None,
    chunk_seconds: float = 0.2,
    snapshots: Sequence[int] = (),
) -> FastRun:
    """Train one Q-table per seed, exactly as the Gymnasium engine would.

    Seed ``s`` seeds ``reset(seed=s)`` and ``agent_rng(s)``. ``discretizer``
    is a Discretizer, a TileCoder (the tables are then weights) or None (toy
    text); ``epsilons`` one rate per episode; ``on_chunk`` is called with each
    chunk's episodes summed over seeds; ``n_threads`` (None: one per CPU) and
    ``chunk_seconds`` change no result; ``snapshots`` are numbers of episodes
    after which to copy the tables. After a Ctrl-C, the episodes finished.
    """
    problem = _problem(env_id, env_kwargs, discretizer)
    say_if_compiling(problem.kernels[0], f"training on {env_id}")
    seeds = [int(s) for s in seeds]
    episodes = int(config.episodes)
    epsilons = _check_epsilons(epsilons, episodes)
    alpha, gamma = float(config.alpha), float(config.gamma)
    # omega = 0 is a constant step (alpha / n**0 = alpha).
    omega = 0.0 if config.omega is None else float(config.omega)
    cut = bool(config.truncation_is_terminal)
    algorithm = ALGORITHMS.index(config.algorithm)
    n = len(seeds)
    tilings = discretizer.tilings if isinstance(discretizer, TileCoder) else 1
    initial = initial_weight(float(config.q_init), tilings)  # as the reference's
    q = np.full((n, problem.n_states, problem.n_actions), initial)
    counts = np.zeros(q.shape)  # updates of each pair, used when omega > 0
    returns = np.zeros((n, episodes))
    lengths = np.zeros((n, episodes), dtype=np.int64)
    env_rngs = [np.random.default_rng(s) for s in seeds]  # = reset(seed=s)
    agent_rngs = [agent_rng(s) for s in seeds]  # as the reference engine makes them

    def job(i: int, first: int, stop: int) -> None:
        problem.train(q[i], env_rngs[i], agent_rngs[i], epsilons, first, stop,
                      alpha, gamma, omega, cut, algorithm, counts[i], returns[i],
                      lengths[i])  # fmt: skip

    stops = sorted({check_int("snapshots", k, 1, episodes) for k in snapshots})
    kept: dict[int, np.ndarray] = {}
    done = 0
    for stop in (*stops, episodes):  # one run, paused at each snapshot
        done, interrupted = _in_chunks(
            job, n, done, stop, n_threads, chunk_seconds, on_chunk
        )
        if interrupted:
            break
        if stop in stops:
            kept[stop] = q.copy()
    return FastRun.first(done, returns, lengths, q, kept if stops else None)


def evaluate_greedy(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    q: np.ndarray,
    discretizer: Discretizer | TileCoder | None,
    episodes: int,
    seed: int,
    *,
    on_chunk: Callable[[int], Any] | None = None,
    n_threads: int | None = None,
    chunk_seconds: float = 0.2,
) -> FastEvaluation:
    """Greedy play of each Q-table ``q`` (or one 2-D table), as
    ``rlcourse.core.evaluation`` does it: each table's first episode resets
    with ``seed``; the other arguments are :func:`train_seeds`'. A Ctrl-C raises
    KeyboardInterrupt after the running chunk (a partial mean would mislead).
    """
    problem = _problem(env_id, env_kwargs, discretizer)
    say_if_compiling(problem.kernels[1], f"evaluating on {env_id}")
    q = np.asarray(q, dtype=np.float64)
    q = np.ascontiguousarray(q[np.newaxis] if q.ndim == 2 else q)  # one 2-D table
    # The kernels index q unchecked: a table of the wrong shape is refused here.
    if q.shape[1:] != (problem.n_states, problem.n_actions):
        raise ValueError(
            f"`q` must have shape (n_tables, {problem.n_states}, "
            f"{problem.n_actions}) for {env_id}, got {q.shape}"
        )
    n, episodes = q.shape[0], int(episodes)
    returns = np.zeros((n, episodes))
    lengths = np.zeros((n, episodes), dtype=np.int64)
    terminated = np.zeros((n, episodes), dtype=np.bool_)
    env_rngs = [np.random.default_rng(int(seed)) for _ in range(n)]  # = reset(seed)

    def job(i: int, first: int, stop: int) -> None:
        part = slice(first, stop)  # a chunk of each table's episodes
        problem.evaluate(
            q[i], env_rngs[i], returns[i, part], lengths[i, part], terminated[i, part]
        )

    _, interrupted = _in_chunks(job, n, 0, episodes, n_threads, chunk_seconds, on_chunk)
    if interrupted:
        raise KeyboardInterrupt
    return FastEvaluation(returns, lengths, terminated)
