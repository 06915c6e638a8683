"""Compile the fast engine's kernels once, before pytest-xdist's workers start.

numba compiles a kernel on its first call and caches it
(``rlcourse/fast/__pycache__``, or ``NUMBA_CACHE_DIR``). On a fresh clone every
worker and every notebook's kernel would otherwise meet an empty cache at the
same moment and compile the same kernels side by side. The root conftest runs
``python -m tests.warm_fast_engine PART`` for each part at once, one process a
part, and waits; on a warm cache each process only loads (about a second).

Each part calls the public functions with two episodes, so that every kernel
is compiled for the argument types the course passes.
"""

from __future__ import annotations

import dataclasses
import sys

import rlcourse
from rlcourse import engines, fast
from rlcourse.core import double_q, dyna, mazes


def _tiny(env_id: str, **changes) -> rlcourse.QLearningConfig:
    return dataclasses.replace(rlcourse.config_for(env_id), episodes=2, **changes)


def _train(env_id: str, config) -> None:
    run = engines.train(env_id, config, seeds=(0,), engine="fast", progress=False)
    engines.evaluate(run, episodes=1)


def _table_worlds() -> None:
    """The physics kernels (CartPole, MountainCar) and the toy-text ones."""
    _train("CartPole-v1", _tiny("CartPole-v1"))
    _train("FrozenLake-v1", _tiny("FrozenLake-v1"))


def _the_rest() -> None:
    """Tile coding, Dyna-Q and the maximization-bias world."""
    _train("MountainCar-v0", _tiny("MountainCar-v0", tilings=8))
    mazes.register()
    planning = dataclasses.replace(dyna.DYNA_MAZE_CONFIG, planning_steps=1, episodes=2)
    engines.train_dyna("rlcourse/DynaMaze-v0", planning, engine="fast", progress=False)
    book = dataclasses.replace(double_q.BOOK_CONFIG, episodes=2)
    fast.maximization_bias_runs("double_q", book, seeds=range(2))


#: The parts, compiled in processes side by side (about 10 s each on an
#: empty cache, on the 2-core machine).
PARTS = {"tables": _table_worlds, "rest": _the_rest}

if __name__ == "__main__":
    PARTS[sys.argv[1]]()
