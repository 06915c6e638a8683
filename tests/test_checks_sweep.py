"""check_fair_sweep accepts a fair sweep in any style and refuses each unfair one."""

import dataclasses

import numpy as np
import pytest

from rlcourse.checks import ExerciseError
from rlcourse.checks.evaluation import check_fair_sweep

ENV = "CartPole-v1"


def fair_loop(configs, seeds, train, evaluate):
    results = {}
    for name, config in configs.items():
        run = train(ENV, config, seeds=list(seeds))
        results[name] = evaluate(run).mean  # means are fine too
    return results


def fair_with_explicit_fresh_seed(configs, seeds, train, evaluate):
    runs = {name: train(ENV, config, seeds=seeds) for name, config in configs.items()}
    return {name: evaluate(run, episodes=50, seed=777) for name, run in runs.items()}


@pytest.mark.parametrize("fn", [fair_loop, fair_with_explicit_fresh_seed])
def test_fair_sweeps_pass(fn):
    assert repr(check_fair_sweep(fn)) == "✓ fair_sweep passes all 2 checks"


def shifted_seeds(configs, seeds, train, evaluate):
    return {
        name: evaluate(train(ENV, config, seeds=np.add(seeds, 10 * i)))
        for i, (name, config) in enumerate(configs.items())
    }


def bigger_budget_for_the_second(configs, seeds, train, evaluate):
    out = {}
    for i, (name, config) in enumerate(configs.items()):
        config = dataclasses.replace(config, episodes=config.episodes * (1 + i))
        out[name] = evaluate(train(ENV, config, seeds=seeds))
    return out


def training_returns(configs, seeds, train, evaluate):
    return {
        name: train(ENV, config, seeds=seeds).returns.mean()
        for name, config in configs.items()
    }


def judged_on_a_training_seed(configs, seeds, train, evaluate):
    return {
        name: evaluate(train(ENV, config, seeds=seeds), seed=seeds[0])
        for name, config in configs.items()
    }


def fewer_episodes_for_one(configs, seeds, train, evaluate):
    return {
        name: evaluate(
            train(ENV, config, seeds=seeds), episodes=100 - 50 * (name == "a")
        )
        for name, config in configs.items()
    }


def mixed_up(configs, seeds, train, evaluate):
    scores = [evaluate(train(ENV, c, seeds=seeds)) for c in configs.values()]
    return dict(zip(configs, reversed(scores), strict=True))


@pytest.mark.parametrize(
    "fn, says",
    [
        (shifted_seeds, "the same seeds"),
        (bigger_budget_for_the_second, "another budget"),
        (training_returns, "the training returns include exploration"),
        (judged_on_a_training_seed, "on seeds it was not trained on"),
        (fewer_episodes_for_one, "judge every result alike"),
        (mixed_up, "its name"),
    ],
)
def test_unfair_sweeps_are_refused_with_their_hint(fn, says):
    with pytest.raises(ExerciseError, match=says):
        check_fair_sweep(fn)
