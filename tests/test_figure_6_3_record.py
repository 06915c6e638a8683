"""The book-scale Figure 6.3 run recorded in benchmarks/results, and its tables.

``benchmarks/figure_6_3.py`` takes about 20 minutes, too long for the suite;
its output is kept in ``benchmarks/results/figure_6_3_book.json``. These
tests check that environment-notes.md shows exactly those numbers, and that
the orderings the notes (and notebook 02) state hold in them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RECORD = json.loads((ROOT / "benchmarks/results/figure_6_3_book.json").read_text())
NAMES = ("sarsa", "expected_sarsa", "q_learning")


def means(part: str) -> dict[str, np.ndarray]:
    return {name: np.array(RECORD[part][name]["mean"]) for name in NAMES}


def test_the_record_is_the_books_scale():
    assert RECORD["interim"]["runs"] == 50_000 and RECORD["interim"]["episodes"] == 100
    assert RECORD["long_run"]["runs"] == 10
    assert RECORD["long_run"]["episodes"] == 100_000


def test_environment_notes_show_the_recorded_tables():
    notes = (ROOT / "environment-notes.md").read_text()
    for part in ("interim", "long_run"):
        for k, alpha in enumerate(RECORD["alphas"]):
            cells = [
                f"{RECORD[part][n]['mean'][k]:.2f} ± {RECORD[part][n]['se'][k]:.2f}"
                for n in NAMES
            ]
            assert f"| {alpha:g} | " + " | ".join(cells) + " |" in notes


def test_the_orderings_the_notes_state_hold_in_the_record():
    interim, long_run = means("interim"), means("long_run")
    alphas = np.array(RECORD["alphas"])
    for part in (interim, long_run):
        assert (part["expected_sarsa"] > part["sarsa"]).all()
    assert (interim["q_learning"] < interim["sarsa"]).all()
    assert interim["expected_sarsa"].argmax() == len(alphas) - 1
    assert interim["sarsa"][-1] < interim["sarsa"].max() - 3
    # Q-learning worst in the long run where Sarsa settles, not beyond.
    worse = long_run["q_learning"] < long_run["sarsa"]
    assert worse[alphas <= 0.7].all() and not worse[alphas >= 0.8].any()
