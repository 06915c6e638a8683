"""Checks for the notebooks' exercises: run a student's function on known cases.

Each exercise cell of a notebook is followed by a cell that checks it, by
passing the function itself (not a call of it)::

    from rlcourse import checks

    checks.check_q_update(q_update)

Each ``check_*`` function runs the student's function on several cases whose
answers are known, and then either

* returns a true :class:`Verdict`, shown as one line such as
  ``✓ q_update passes all 8 checks`` (as printed text: a notebook cell that
  ends with the check shows that line and no ``True``);
* raises :class:`ExerciseError` (an ``AssertionError``) whose message names
  the case, the exact input, what was expected and what came back, with a
  hint about the usual cause;
* or, when the function still raises ``NotImplementedError`` (the stub in a
  student copy of a notebook), returns a false :class:`Verdict`, one
  friendly line and no traceback. Under nbgrader (which sets
  ``NBGRADER_EXECUTION``) it raises :class:`ExerciseError` instead, so that
  the graded cell scores zero.

Every case runs under a time limit (10 s, see
:data:`rlcourse.checks._framework.CASE_TIME_LIMIT_S`): a function that never
returns is stopped with an :class:`ExerciseError` that names the case, and
the kernel goes on.

The expected answers come from the package itself (:func:`rlcourse.q_update`,
:func:`rlcourse.epsilon_greedy`, :func:`rlcourse.evaluate`,
:class:`rlcourse.Discretizer`, ...), so a function that passes a check can be
swapped for the package's own. The package's own answer is refused as the
student's: ``check_q_update(rlcourse.q_update)`` raises, and so does a
``functools.partial``, a ``functools.wraps`` wrapper or a lambda around it.

What a check in the student's kernel can and cannot prevent:

* It can refuse the package's answer handed in (above), and its modules
  refuse new values (``rlcourse.checks.update.reference_q_update = mine``
  raises ``AttributeError``), so an assignment cannot change the answers.
* It can stop a function that never returns, after the time limit; one that
  catches every exception (a bare ``except:``) is retried at once with a
  trace function and is usually stopped too; when it is not, the check says
  after a few seconds that only a kernel restart helps (Ctrl-C, "Interrupt
  the kernel", is caught by a bare ``except:`` as well).
* It cannot stop a student who sets out to cheat: code in the same kernel
  can rebind the notebook's ``checks``, write into a module's
  ``__dict__``, patch the package functions the answers come from, or copy
  the package's source into the exercise cell. Under nbgrader, each graded
  check cell also holds hidden tests (``### BEGIN HIDDEN TESTS``) that the
  release does not show and ``nbgrader autograde`` puts back: they grade
  without any environment variable (a student can pop
  ``NBGRADER_EXECUTION``), but they run in the student's kernel too. Read
  the submissions whose scores surprise you.

One module per exercise (:mod:`~rlcourse.checks.episode`,
:mod:`~rlcourse.checks.update`, :mod:`~rlcourse.checks.loop`, ...); each
check's docstring gives the signature it expects and a runnable example.

What every check shares (the verdict, the error messages, the time limit,
the refusals) is in :mod:`rlcourse.checks._framework`.
"""

import sys

from rlcourse.checks._framework import ExerciseError, Verdict, _read_only
from rlcourse.checks.budget import check_decay_for_budget
from rlcourse.checks.by_hand import (
    check_max_by_hand,
    check_q_star_by_hand,
    check_td_by_hand,
)
from rlcourse.checks.counted import check_counted_q_learning
from rlcourse.checks.discretization import (
    MOUNTAINCAR_BINS,
    MOUNTAINCAR_HIGH,
    MOUNTAINCAR_LOW,
    check_mountaincar_discretize,
)
from rlcourse.checks.double_q import check_double_q_action, check_double_q_update
from rlcourse.checks.episode import check_episode_return
from rlcourse.checks.evaluation import check_evaluate_agent
from rlcourse.checks.expected_sarsa import check_expected_sarsa_update
from rlcourse.checks.exploration import check_epsilon_greedy
from rlcourse.checks.loop import check_q_learning
from rlcourse.checks.sarsa import check_sarsa_update
from rlcourse.checks.sweep import check_fair_sweep
from rlcourse.checks.tiles import check_semi_gradient_update, check_tile_indices
from rlcourse.checks.update import check_q_update
from rlcourse.checks.value_iteration import check_value_iteration

__all__ = [
    "MOUNTAINCAR_BINS",
    "MOUNTAINCAR_HIGH",
    "MOUNTAINCAR_LOW",
    "ExerciseError",
    "Verdict",
    "check_counted_q_learning",
    "check_decay_for_budget",
    "check_double_q_action",
    "check_double_q_update",
    "check_episode_return",
    "check_epsilon_greedy",
    "check_evaluate_agent",
    "check_expected_sarsa_update",
    "check_fair_sweep",
    "check_max_by_hand",
    "check_mountaincar_discretize",
    "check_q_learning",
    "check_q_star_by_hand",
    "check_q_update",
    "check_sarsa_update",
    "check_semi_gradient_update",
    "check_td_by_hand",
    "check_tile_indices",
    "check_value_iteration",
]

# Every module of the checks, this one included, refuses new values from now on.
_read_only(
    *(m for n, m in sys.modules.items() if n.split(".")[:2] == ["rlcourse", "checks"])
)
