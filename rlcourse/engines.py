"""Training and evaluation on either engine: the readable loops or their compiled twin.

:func:`train` and :func:`evaluate` (``rlcourse.train``, ``rlcourse.evaluate``)
check their arguments once, ask :func:`choose_engine` which engine runs, and
hand the checked values to it: ``"gymnasium"``, the readable loops of
:mod:`rlcourse.core` on the real environment, or ``"fast"``, the same loops
compiled with numba (:mod:`rlcourse.fast`). The same seed gives *identical*
results on both (:class:`CrossCheckError` if a replay on ``gym.make`` differs).
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Callable, Sequence
from typing import Any, cast

import numpy as np

from rlcourse.core import dyna
from rlcourse.core.config import QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import (
    Reasons,
    Resolved,
    check_supported,
    config_or_preset,
    encoder,
    resolve,
    unsupported_reason,
)
from rlcourse.core.evaluation import (
    EVAL_SEED,
    Evaluation,
    Progress,
    check_tables,
    play_on_gymnasium,
)
from rlcourse.core.exploration import epsilon_schedule
from rlcourse.core.progress import progress_bar
from rlcourse.core.tiles import TileCoder
from rlcourse.core.training import (
    TrainingResult,
    check_training_memory,
    train_reference,
    training_result,
    warn_interrupted,
)
from rlcourse.core.validation import (
    MAX_TABLE_BYTES,
    check_int,
    check_seeds,
    table_shape,
)

#: The engines a caller may ask for.
ENGINES = ("auto", "gymnasium", "fast")


class CrossCheckError(RuntimeError):
    """The fast engine's episodes differ from the real environment's replay."""


def choose_engine(
    engine: str,
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    *,
    unsupported: Reasons = unsupported_reason,
) -> str:
    """Resolve ``engine`` to ``"gymnasium"`` or ``"fast"``.

    ``"auto"`` falls back to the reference engine where the fast one does not
    apply (warning if only numba is missing); ``"fast"`` raises, saying why.
    ``unsupported`` says why a kernel cannot run a world (default: Q-learning's).
    """
    if engine not in ENGINES:
        raise ValueError(f"`engine` must be one of {ENGINES}, got {engine!r}")
    if engine == "gymnasium":
        return engine
    from rlcourse import fast  # numba loads only when an engine is chosen

    if engine == "fast":
        check_supported(env_id, env_kwargs, unsupported)
    elif unsupported(env_id, env_kwargs) is not None:
        return "gymnasium"
    if fast.available():
        return "fast"
    missing = fast.import_error() or "disabled"
    if engine == "fast":
        raise RuntimeError(
            f"engine='fast' needs numba, which is not available ({missing}). "
            f"Install it with `pip install numba`, or use engine='gymnasium'."
        )
    warnings.warn(
        f"numba is not available ({missing}); running {env_id} on the slower "
        f"reference engine",
        stacklevel=3,
    )
    return "gymnasium"


def train(
    env_id: str,
    config: QLearningConfig | None = None,
    seeds: int | Sequence[int] = (0,),
    *,
    env_kwargs: dict | None = None,
    engine: str = "auto",
    progress: bool | None = None,
    max_table_bytes: int | None = MAX_TABLE_BYTES,
) -> TrainingResult:
    """Train one Q-learning agent per seed on a Gymnasium environment.

    Seed ``s`` seeds the environment (``reset`` and ``action_space``) and
    :func:`~rlcourse.core.exploration.agent_rng`; a seed's result depends on
    nothing else, not the other seeds nor the engine. Interrupting the kernel
    stops training with a warning and returns the episodes finished so far.
    With ``config.planning_steps > 0`` it trains Dyna-Q (or Dyna-Q+, S&B section
    8.3), seed ``s`` also seeding :func:`~rlcourse.core.dyna.planning_rng`: the
    fast engine (:mod:`rlcourse.fast.dyna`) runs the mazes and deterministic
    toy-text worlds, and a stochastic world is refused
    (:func:`~rlcourse.core.dyna.nondeterminism`).

    Args:
        env_id: A Gymnasium id with Discrete actions and Discrete or Box observations.
        config: The hyperparameters; None uses :func:`config_for(env_id)`.
        seeds: One seed, or a sequence of distinct seeds (ints in [0, 2**63 - 1]).
        env_kwargs: Extra keyword arguments for ``gymnasium.make``.
        engine: ``"auto"``, ``"gymnasium"`` (reference) or ``"fast"``.
        progress: None shows a progress bar after 2 s, True at once, False never.
        max_table_bytes: Refuse, before allocating, a run whose arrays would
            take more (:func:`~rlcourse.core.training.training_bytes`); None: no limit.

    Example:
        >>> from rlcourse.core.config import QLearningConfig
        >>> cfg = QLearningConfig(episodes=20, alpha=0.5, gamma=1.0,
        ...                       epsilon_start=0.1, epsilon_decay=1.0)
        >>> result = train("CliffWalking-v1", cfg, seeds=(0, 1))
        >>> result.returns.shape, result.q.shape
        ((2, 20), (2, 48, 4))
    """
    env_id, config = config_or_preset(env_id, config)
    dyna_q = config.planning_steps > 0  # Dyna-Q: Q-learning that also plans
    return _train(
        env_id, config, seeds, dyna_q, env_kwargs, engine, progress, max_table_bytes
    )


def _train(
    env_id: str,
    config: QLearningConfig,
    seeds: int | Sequence[int],
    dyna_q: bool,
    env_kwargs: dict | None = None,
    engine: str = "auto",
    progress: bool | None = None,
    max_table_bytes: int | None = MAX_TABLE_BYTES,
) -> TrainingResult:
    """:func:`train` by Q-learning's loop, or by Dyna-Q's if ``dyna_q`` (even at 0)."""
    seeds = check_seeds(seeds)
    if dyna_q:  # Dyna-Q's kernel says what the fast engine cannot run
        from rlcourse.fast import dyna as kernel  # numba loads only when used

        setup = resolve(env_id, env_kwargs)
        chosen = choose_engine(engine, setup.env_id, setup.env_kwargs,
                               unsupported=kernel.unsupported_reason)  # fmt: skip
    else:
        setup = resolve(env_id, env_kwargs, engine)
        chosen = choose_engine(engine, setup.env_id, setup.env_kwargs)
    setup = setup.fit(config)  # the config against the spaces: the last check
    check_training_memory(setup, config, seeds, chosen, max_table_bytes)
    coder = None if dyna_q else setup.coder(config)
    if chosen == "gymnasium" and not dyna_q:
        return train_reference(setup, config, seeds, coder, progress)
    if dyna_q and config.planning_steps > 0:
        dyna.check_deterministic(setup)
    start = time.perf_counter()
    bar = progress_bar(progress, len(seeds) * config.episodes, f"Training {env_id}")
    on_chunk = None if bar is None else bar.update
    try:
        if chosen == "gymnasium":  # Dyna-Q's readable loop
            returns, lengths, q, done = dyna.train_reference(setup, config, seeds, bar)
            returns, lengths = returns[:, :done], lengths[:, :done]
        else:
            from rlcourse import fast

            epsilons = epsilon_schedule(config)
            if dyna_q:
                run = kernel.train_seeds(setup.env_id, setup.env_kwargs, config,
                                         seeds, epsilons, on_chunk)  # fmt: skip
            else:
                run = fast.train_seeds(setup.env_id, setup.env_kwargs, config,
                                       seeds, coder, epsilons, on_chunk)  # fmt: skip
            returns, lengths, q = run.returns, run.lengths, run.q
            done = run.episodes_done
    finally:
        if bar is not None:
            bar.close()
    if chosen == "fast" and done < config.episodes:
        warn_interrupted(done, config.episodes, cut_short=False)
    return training_result(setup, config, seeds, coder, returns, lengths, q,
                           int(lengths.sum()), start, chosen)  # fmt: skip


def _referee(fast_run, real_run, episodes: int, env_id: str) -> None:
    """Raise :class:`CrossCheckError` unless the replays are identical (NaN == NaN)."""
    names = ("return", "length", "terminated")
    for name, fast_values, real_values in zip(names, fast_run, real_run, strict=True):
        fast_part = fast_values[:, :episodes]
        differ = fast_part != real_values
        if fast_part.dtype.kind == "f":
            differ &= ~(np.isnan(fast_part) & np.isnan(real_values))
        if differ.any():
            i, e = np.argwhere(differ)[0]
            raise CrossCheckError(
                f"The fast engine disagrees with the real {env_id}: table {i}, "
                f"episode {e} has {name} {fast_part[i, e].item()!r} on the fast "
                f"engine but {real_values[i, e].item()!r} on gym.make. Evaluate "
                f"with engine='gymnasium', and please report this as a bug."
            )


def evaluate_tables(
    q: np.ndarray,
    env_id: str | Resolved,
    discretizer: Discretizer | TileCoder | None = None,
    *,
    env_kwargs: dict | None = None,
    seeds: Sequence[int] | None = None,
    progress: bool | None = None,
    episodes: int = 100,
    seed: int = EVAL_SEED,
    engine: str = "auto",
    referee_episodes: int = 1,
) -> Evaluation:
    """Play each Q-table's greedy policy for ``episodes`` episodes.

    Episode 0 of every table resets with ``seed`` and the later ones continue
    that stream: every table meets the same starts. Ties go to the first action.

    Args:
        q: The Q-tables, ``(n_tables, n_states, n_actions)``, or one 2-D table.
        env_id, env_kwargs, engine, progress: As in :func:`train`; ``env_id``
            may also be an environment already checked (``resolve(env_id)``).
        discretizer: The Discretizer; None for a Discrete space; the TileCoder
            of tile-coded weights ``(n_tables, n_features, n_actions)``.
        seeds: A label per table (the training seeds); default 0, 1, ...
        referee_episodes: With the fast engine, how many of each table's first
            episodes to replay on the real environment.

    Raises:
        CrossCheckError: If the fast engine's episodes differ from the replay.
        KeyboardInterrupt: On Ctrl-C, after the running chunk (about 0.2 s);
            nothing is returned, as a mean over fewer episodes would mislead.

    Example:
        >>> import numpy as np
        >>> q = np.zeros((48, 4))
        >>> q[36, 0] = q[24:35, 1] = q[35, 2] = 1.0  # up, along, down: -13
        >>> result = evaluate_tables(q, "CliffWalking-v1", episodes=5)
        >>> result.mean, result.engine, result.referee_episodes
        (-13.0, 'fast', 1)
    """
    from rlcourse import fast  # numba loads only when used

    setup = env_id
    if not isinstance(setup, Resolved):  # as train does: Taxi-v3 is Taxi-v4
        setup = resolve(setup, env_kwargs, engine)
    env_id = setup.env_id
    episodes = check_int("episodes", episodes, minimum=1)
    seed = check_int("seed", seed, minimum=0)
    referee_episodes = min(
        episodes, check_int("referee_episodes", referee_episodes, minimum=1)
    )
    engine = choose_engine(engine, env_id, setup.env_kwargs)
    q = check_tables(q)
    seeds = tuple(range(q.shape[0])) if seeds is None else tuple(seeds)
    if len(seeds) != q.shape[0]:
        raise ValueError(
            f"`seeds` must have one label per table ({q.shape[0]}), got {seeds!r}"
        )
    if isinstance(discretizer, TileCoder) and discretizer.tilings == 1:
        discretizer = discretizer.grids[0]  # one tiling is the grid of bins
    bins = None if discretizer is None else discretizer.bins
    with setup.make() as env:
        if isinstance(discretizer, TileCoder):
            encode: Callable[[object], int] | TileCoder = discretizer
            tilings = discretizer.tilings
        else:
            encode, tilings = encoder(env, discretizer)[0], 1
        expected = table_shape(env.observation_space, env.action_space, bins, tilings)
        if q.shape[1:] != expected:
            raise ValueError(
                f"`q` must have shape (n_tables, {expected[0]}, {expected[1]}) "
                f"for {env_id} with these bins, got {q.shape}"
            )
        bar = progress_bar(progress, q.shape[0] * episodes, f"Evaluating {env_id}")
        try:
            if engine == "gymnasium":
                run = play_on_gymnasium(env, encode, q, episodes, seed, bar)
                referee_episodes = episodes
            else:
                run = fast.evaluate_greedy(
                    env_id, setup.env_kwargs, q, discretizer, episodes, seed,
                    on_chunk=None if bar is None else bar.update,
                )  # fmt: skip
                replay = play_on_gymnasium(env, encode, q, referee_episodes, seed)
                _referee(run, replay, referee_episodes, env_id)
        finally:
            if bar is not None:
                bar.close()
    return Evaluation(*run, seeds, env_id, setup.threshold, engine, referee_episodes)


def evaluate(
    result: TrainingResult,
    episodes: int = 100,
    seed: int = EVAL_SEED,
    *,
    engine: str = "auto",
    referee_episodes: int = 1,
    progress: bool | None = None,
) -> Evaluation:
    """Play each seed's greedy policy for ``episodes`` episodes:
    :func:`evaluate_tables` (which explains the arguments) for ``result``'s tables.

    Example:
        >>> from rlcourse.core.config import QLearningConfig
        >>> cfg = QLearningConfig(episodes=300, alpha=0.5, gamma=1.0,
        ...                       epsilon_start=0.1, epsilon_decay=1.0)
        >>> evaluate(train("CliffWalking-v1", cfg), episodes=1).mean  # along the cliff
        -13.0
    """
    if not isinstance(result, TrainingResult):
        raise TypeError(f"`result` must be a TrainingResult, got {result!r:.80}")
    env = result.resolved or resolve(result.env_id, result.env_kwargs, engine)
    return evaluate_tables(
        result.q, env, result.discretizer, seeds=result.seeds, progress=progress,
        episodes=episodes, seed=seed, engine=engine, referee_episodes=referee_episodes,
    )  # fmt: skip


def learning_progress(
    env_id: str,
    config: QLearningConfig,
    seeds: Sequence[int],
    checkpoints: Sequence[int],
    *,
    episodes: int = 100,
    seed: int = EVAL_SEED,
) -> Progress:
    """Train once on the fast engine and judge the greedy policy at checkpoints.

    One run of ``max(checkpoints)`` episodes (ints >= 1) gives the tables of
    every shorter run, as episode ``k``'s epsilon does not depend on later
    ones; ``episodes`` and ``seed`` are :func:`evaluate_tables`'s.

    Example:
        >>> from rlcourse.core.config import QLearningConfig
        >>> cfg = QLearningConfig(alpha=0.5, gamma=1.0, epsilon_start=0.1,
        ...                       epsilon_decay=1.0)
        >>> p = learning_progress("CliffWalking-v1", cfg, (0, 1), (10, 300),
        ...                       episodes=1)
        >>> p.seed_means[-1].tolist(), p.first_at(-13)
        ([-13.0, -13.0], 300)
    """
    from rlcourse import fast  # numba loads only when used

    seeds = check_seeds(seeds)
    stops = sorted({check_int("checkpoints", n, minimum=1) for n in checkpoints})
    if not stops:
        raise ValueError("`checkpoints` must hold at least one number of episodes")
    config = dataclasses.replace(config, episodes=stops[-1])
    env = resolve(env_id).fit(config)
    coder = env.coder(config)
    run = fast.train_seeds(
        env.env_id, {}, config, seeds, coder, epsilon_schedule(config), snapshots=stops
    )
    if run.episodes_done < stops[-1]:
        raise KeyboardInterrupt
    snapshots = cast(dict[int, np.ndarray], run.snapshots)  # asked for: not None
    evaluations = tuple(
        evaluate_tables(
            snapshots[n], env, coder, seeds=seeds, episodes=episodes, seed=seed
        )
        for n in stops
    )
    means = np.array([e.seed_means for e in evaluations])
    return Progress(tuple(stops), means, seeds, evaluations, run.q, coder)
