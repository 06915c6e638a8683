"""Checks for the notebooks' exercises: run a student's function on known cases.

An exercise cell is followed by ``checks.check_q_update(q_update)`` (the
function itself, not a call of it). Each check runs it on cases whose answers
come from the package: a true :class:`Verdict` (``✓ q_update passes all 8
checks``), an :class:`ExerciseError` naming the case, the input, the expected
and the got, with a hint (also for the package's own answer), or, while it
raises ``NotImplementedError``, a false Verdict. Each case has 10 s; the
modules refuse new values; a determined student can still cheat.

One module per family of exercises, their machinery in :mod:`._framework`. They
may import the core, the fast engine and :mod:`rlcourse.engines`; never the
pictures, the explorer or the teaching tools (``lint-imports``).
"""

import sys

from rlcourse.checks._framework import ExerciseError, Verdict, _read_only
from rlcourse.checks.by_hand import (
    check_max_by_hand,
    check_q_star_by_hand,
    check_schedule_by_hand,
    check_td_by_hand,
)
from rlcourse.checks.double_q import check_double_q_action, check_double_q_update
from rlcourse.checks.evaluation import (
    check_episode_return,
    check_evaluate_agent,
    check_fair_sweep,
)
from rlcourse.checks.exploration import check_epsilon_greedy
from rlcourse.checks.loop import check_counted_q_learning, check_q_learning
from rlcourse.checks.planning_loop import check_dyna_q_step
from rlcourse.checks.tiles import (
    check_mountaincar_discretize,
    check_semi_gradient_update,
    check_tile_indices,
)
from rlcourse.checks.update import (
    check_expected_sarsa_update,
    check_q_update,
    check_sarsa_update,
)
from rlcourse.checks.value_iteration import check_mdp_design, check_value_iteration

__all__ = [
    "ExerciseError",
    "Verdict",
    "check_counted_q_learning",
    "check_double_q_action",
    "check_dyna_q_step",
    "check_double_q_update",
    "check_episode_return",
    "check_epsilon_greedy",
    "check_evaluate_agent",
    "check_expected_sarsa_update",
    "check_fair_sweep",
    "check_max_by_hand",
    "check_mdp_design",
    "check_mountaincar_discretize",
    "check_q_learning",
    "check_q_star_by_hand",
    "check_q_update",
    "check_sarsa_update",
    "check_schedule_by_hand",
    "check_semi_gradient_update",
    "check_td_by_hand",
    "check_tile_indices",
    "check_value_iteration",
]

# Every module of the checks refuses new values from now on.
_read_only(*(m for n, m in sys.modules.items() if n.startswith(__name__)))
