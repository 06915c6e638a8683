"""The fast engine: the readable loops of :mod:`rlcourse.core`, compiled with numba.

Many seeds at once, a few hundred times faster, identical to the last bit for
the same seed: each kernel mirrors its reference step for step, random draws
included, and repeats the others' loops on purpose (nothing dispatched per step).
It may import :mod:`rlcourse.core` and numba (``_jit``), nothing above;
:mod:`rlcourse.engines` chooses between the engines.

Example:
    >>> import dataclasses
    >>> from rlcourse import Discretizer, config_for, epsilon_schedule, fast
    >>> cfg = dataclasses.replace(config_for("CartPole-v1"), episodes=50)
    >>> disc = Discretizer(cfg.low, cfg.high, cfg.bins)
    >>> run = fast.train_seeds("CartPole-v1", {}, cfg, [0, 1], disc,
    ...                        epsilon_schedule(cfg))
    >>> run.returns.shape, run.q.shape, run.episodes_done
    ((2, 50), (2, 864, 2), 50)
    >>> fast.evaluate_greedy("CartPole-v1", {}, run.q, disc, 3, seed=10).returns.shape
    (2, 3)
"""

from __future__ import annotations

from rlcourse.fast._jit import IMPORT_ERROR
from rlcourse.fast.engine import PHYSICS
from rlcourse.fast.maximization_bias import maximization_bias_runs
from rlcourse.fast.parallel import FastEvaluation, FastRun, evaluate_greedy, train_seeds

__all__ = [
    "PHYSICS",
    "FastEvaluation",
    "FastRun",
    "available",
    "evaluate_greedy",
    "import_error",
    "maximization_bias_runs",
    "train_seeds",
]


def available() -> bool:
    """Whether numba imported, so that the fast engine really is fast.

    Example:
        >>> isinstance(available(), bool)
        True
    """
    return IMPORT_ERROR is None


def import_error() -> str | None:
    """Why numba did not import (``"ModuleNotFoundError: ..."``), or None.

    Example:
        >>> import_error() is None or isinstance(import_error(), str)
        True
    """
    if IMPORT_ERROR is None:
        return None
    return f"{type(IMPORT_ERROR).__name__}: {IMPORT_ERROR}"
