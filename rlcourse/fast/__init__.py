"""The fast engine: the same Q-learning, compiled with numba, many seeds at once.

:mod:`rlcourse.training` runs the readable reference loop on ``gym.make``
environments. For CartPole and MountainCar this subpackage runs *the same
loop* as compiled code, a few hundred times faster, and gives **identical**
results: the same Q-tables, returns and episode lengths for the same seed,
to the last bit. It can, because every piece is reproduced exactly:

* :mod:`rlcourse.fast.cartpole` and :mod:`rlcourse.fast.mountaincar` are
  Gymnasium's physics, operation for operation, with the float32
  observations Gymnasium returns;
* :mod:`rlcourse.fast.toytext` runs FrozenLake, CliffWalking and Taxi from
  their own transition tables, sampling outcomes as Gymnasium does;
* :mod:`rlcourse.fast.agent` holds the state index, epsilon-greedy choice and
  update, drawing from the same Generators in the same order;
* :mod:`rlcourse.fast.engine` holds the episode loops;
* :mod:`rlcourse.fast.parallel` runs many seeds at once on threads;
* :mod:`rlcourse.fast.support` says which engine ``engine="auto"`` picks
  (which environments are supported is in :data:`rlcourse.environments.FACTS`).

``train`` and ``evaluate`` use it by default (``engine="auto"``) wherever it
applies; the functions here are what they call.

Example:
    >>> import dataclasses
    >>> from rlcourse import Discretizer, config_for, epsilon_schedule, fast
    >>> fast.supports("MountainCar-v0", {}), fast.supports("Acrobot-v1", {})
    (True, False)
    >>> cfg = dataclasses.replace(config_for("CartPole-v1"), episodes=50)
    >>> disc = Discretizer(cfg.low, cfg.high, cfg.bins)
    >>> run = fast.train_seeds("CartPole-v1", {}, cfg, [0, 1], disc,
    ...                        epsilon_schedule(cfg))
    >>> run.returns.shape, run.q.shape, run.episodes_done
    ((2, 50), (2, 864, 2), 50)
    >>> greedy = fast.evaluate_greedy("CartPole-v1", {}, run.q, disc, 3, seed=10_000)
    >>> greedy.returns.shape
    (2, 3)
"""

from __future__ import annotations

from rlcourse.fast._jit import IMPORT_ERROR
from rlcourse.fast.parallel import FastEvaluation, FastRun, evaluate_greedy, train_seeds
from rlcourse.fast.support import PHYSICS, choose_engine, supports

__all__ = [
    "PHYSICS",
    "FastEvaluation",
    "FastRun",
    "available",
    "choose_engine",
    "evaluate_greedy",
    "import_error",
    "supports",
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
