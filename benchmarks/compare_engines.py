"""Train the CartPole-v1 preset on both engines over many seeds and compare.

The test suite proves the two engines equal on short runs; this script does
it for the preset's whole 2,000 episodes over 32 seeds (742 s of
reference-engine training on one core, measured 2026-12-18), then evaluates
every table on the real environment. It reports whether the Q-tables and
training returns are bit-identical and how many seeds each engine solved.

Run: ``python benchmarks/compare_engines.py [--seeds 32]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from rlcourse import config_for, evaluate, train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=32, help="how many seeds")
    args = parser.parse_args()
    seeds = tuple(range(args.seeds))
    config = config_for("CartPole-v1")
    figures = {"seeds": len(seeds)}
    results = {}
    for engine in ("gymnasium", "fast"):
        start = time.perf_counter()
        results[engine] = train("CartPole-v1", config, seeds, engine=engine)
        figures[f"{engine}_train_seconds"] = round(time.perf_counter() - start, 2)
        evaluation = evaluate(results[engine], episodes=100, engine="gymnasium")
        figures[f"{engine}_solved"] = int(evaluation.solved.sum())
        figures[f"{engine}_greedy_mean"] = evaluation.mean
    reference, fast = results["gymnasium"], results["fast"]
    figures["q_tables_identical"] = bool(np.array_equal(reference.q, fast.q))
    figures["returns_identical"] = bool(np.array_equal(reference.returns, fast.returns))
    for key, value in figures.items():
        print(f"{key:26s} {value}")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
