"""rlcourse: the small package behind a course on tabular Q-learning.

The course notebooks call these names; each lives in a module named for its
concept, short enough to read in one sitting:

* :mod:`rlcourse.discretization` -- :class:`Discretizer`
* :mod:`rlcourse.update` -- :func:`q_update` (and SARSA's ``sarsa_update``)
* :mod:`rlcourse.planning` -- ``value_iteration``: the exact q* of a toy-text world
* :mod:`rlcourse.exploration` -- :func:`epsilon_greedy`, the epsilon schedule
* :mod:`rlcourse.config` -- :class:`QLearningConfig`, :func:`config_for`
* :mod:`rlcourse.training` -- :func:`train`, :class:`TrainingResult`
* :mod:`rlcourse.evaluation` -- :func:`evaluate`, :func:`evaluate_tables`,
  :class:`Evaluation`: greedy play, refereed by the real environment
* :mod:`rlcourse.storage` -- :func:`save`, :func:`load`
* :mod:`rlcourse.double_q` -- Double Q-learning (notebook 06)
* :mod:`rlcourse.maximization_bias` -- Sutton & Barto's Example 6.7 as a
  Gymnasium env, registered here as ``rlcourse/MaximizationBias-v0``

The fast engine is the subpackage :mod:`rlcourse.fast`. Plots, animations,
experiments, exercise checks and widgets live in their own modules
(:mod:`rlcourse.plots` with :mod:`rlcourse.curves`, :mod:`rlcourse.animation`,
:mod:`rlcourse.experiment`, :mod:`rlcourse.checks`, and :mod:`rlcourse.widgets`
with :mod:`rlcourse.controls` and :mod:`rlcourse.experiment_figure`) and are
imported only when used.
"""

from rlcourse.config import QLearningConfig
from rlcourse.discretization import Discretizer
from rlcourse.environments import config_for
from rlcourse.evaluation import Evaluation, evaluate, evaluate_tables
from rlcourse.exploration import epsilon_greedy, epsilon_schedule
from rlcourse.maximization_bias import register as _register_envs
from rlcourse.storage import load, save
from rlcourse.training import TrainingResult, train
from rlcourse.update import q_update

__all__ = [
    "Discretizer",
    "Evaluation",
    "QLearningConfig",
    "TrainingResult",
    "config_for",
    "epsilon_greedy",
    "epsilon_schedule",
    "evaluate",
    "evaluate_tables",
    "load",
    "q_update",
    "save",
    "train",
]
__version__ = "0.1.0"

_register_envs()  # gym.make("rlcourse/MaximizationBias-v0") works after import
