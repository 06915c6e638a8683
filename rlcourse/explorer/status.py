"""The explorer's status line: what a student reads, and what an instructor may.

Plain strings from an :class:`~rlcourse.experiment.Experiment`, no widgets; the
instructor's words (:func:`details_line`) go in the line's tooltip.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from rlcourse.experiment import Experiment


def student_summary(experiment: Experiment) -> str:
    """The status line a student reads: :meth:`Experiment.summary
    <rlcourse.experiment.Experiment.summary>`, then the :func:`looping_note`
    (if any)."""
    note = looping_note(experiment)
    line = experiment.summary()
    return f"{line}; {note}" if note else line


def looping_note(experiment: Experiment) -> str:
    """Words for seeds whose greedy policy never ends an episode, else "".

    A seed whose every greedy episode was cut by a time limit longer than
    the number of states visited some state again and again: its policy
    loops. Read from the evaluation's lengths and ``terminated``.
    """
    result, evaluation = experiment.result, experiment.evaluation
    if getattr(result, "discretizer", None) is not None:  # not a table of states
        return ""
    ended = np.asarray(evaluation.terminated, dtype=bool).any(axis=1)
    seeds = [result.seeds[i] for i in np.flatnonzero(~ended)]  # never ended
    limit = int(evaluation.lengths.max())
    if not seeds or limit <= np.shape(result.q)[1]:
        return ""
    who = (
        "on every seed"
        if len(seeds) == len(result.seeds)
        else f"on seed{'s' * (len(seeds) > 1)} {_listed(seeds)}"
    )
    return (
        f"{who} the greedy policy never reaches the goal: it loops until the "
        f"{limit:,}-step limit"
    )


def details_line(
    experiment: Experiment, source: str, seconds: Mapping[str, float], note: str = ""
) -> str:
    """What instructors and tests read: engines, the referee, the time.

    For example ``trained on the fast engine; evaluated: fast engine; 1 of 1
    episode per seed replayed on gym.make: identical. 0.27 s: train 0.03,
    evaluate 0.03, draw 0.20``, then ``note``.
    """
    timing = {
        "trained": "train {train:.2f}, evaluate {evaluate:.2f}, draw {draw:.2f}",
        "memory": "from memory, shown before in this kernel (no training)",
        "announced": "announced by the instructor, trained beforehand; draw {draw:.2f}",
    }[source]
    line = (
        f"trained on the {experiment.result.engine} engine; evaluated: "
        f"{experiment.evaluation.referee}. "
        + "{total:.2f} s: ".format(**seconds)
        + timing.format(**seconds)
    )
    return f"{line}. {note}" if note else line


def _listed(items: Sequence[object]) -> str:
    """``1``, ``1 and 3``, ``0, 1 and 3``."""
    words = [str(item) for item in items]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
