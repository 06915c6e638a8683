"""Figure 6.3's sweep: each run's mean return, per algorithm and alpha."""

import dataclasses
import warnings

import numpy as np
import pytest

from rlcourse import td_control
from rlcourse.core import training
from rlcourse.engines import train
from rlcourse.pictures import plots
from rlcourse.pictures.descriptions import figure_description
from tests.configs import CLIFF


def test_a_sweep_row_is_each_runs_mean_return_of_train():
    sweep = td_control.alpha_sweep([0.2, 0.9], episodes=15, runs=3, first_seed=4)
    assert set(sweep) == {"q_learning", "sarsa", "expected_sarsa"}
    cfg = dataclasses.replace(CLIFF, episodes=15, alpha=0.9, algorithm="sarsa")
    direct = train("CliffWalking-v1", cfg, (4, 5, 6), env_kwargs=td_control.NO_LIMIT)
    np.testing.assert_array_equal(sweep["sarsa"][1], direct.returns.mean(axis=1))
    assert sweep["sarsa"].shape == (2, 3)
    assert not np.array_equal(sweep["sarsa"], sweep["expected_sarsa"])


def test_a_sweep_refuses_episodes_cut_by_the_time_limit(monkeypatch):
    # An early episode on the cliff takes more than 5 steps; the book has no limit.
    monkeypatch.setattr(td_control, "NO_LIMIT", {"max_episode_steps": 5})
    with pytest.raises(RuntimeError, match="reached the 5-step time limit"):
        td_control.alpha_sweep([0.5], episodes=3, runs=2, algorithms=("sarsa",))


def interrupting_train(monkeypatch, on_call, during=True):
    """Make the sweep's ``train`` meet a Ctrl-C on its ``on_call``-th call.

    ``during``: inside the training loop (the reference engine's, after 5
    episodes; train catches it and returns what it finished), else before the
    call (between two trainings). Returns the list of calls made.
    """
    real_train, real_episode = td_control.train, training.train_one_episode
    calls = []

    def episode_then_ctrl_c(*args, **kwargs):
        episode_then_ctrl_c.n += 1
        if episode_then_ctrl_c.n > 5:
            raise KeyboardInterrupt
        return real_episode(*args, **kwargs)

    episode_then_ctrl_c.n = 0

    def train(env_id, config, seeds, **kwargs):
        calls.append((config.algorithm, config.alpha))
        if len(calls) != on_call:
            return real_train(env_id, config, seeds, **kwargs)
        if not during:
            raise KeyboardInterrupt
        monkeypatch.setattr(training, "train_one_episode", episode_then_ctrl_c)
        return real_train(env_id, config, seeds, engine="gymnasium", **kwargs)

    monkeypatch.setattr(td_control, "train", train)
    return calls


def test_one_ctrl_c_in_a_training_stops_the_whole_sweep(monkeypatch):
    calls = interrupting_train(monkeypatch, on_call=3)
    with pytest.warns(UserWarning) as caught:
        sweep = td_control.alpha_sweep([0.2, 0.9], episodes=15, runs=3, first_seed=4)
    assert calls == [("q_learning", 0.2), ("q_learning", 0.9), ("sarsa", 0.2)]
    assert [str(w.message) for w in caught] == [
        "Sweep interrupted: returning the 2 of 6 rows (algorithm, alpha) that "
        "finished; the one being trained is dropped"
    ]  # and not train's own "Training interrupted" for the dropped row
    assert sweep.interrupted and list(sweep) == list(td_control.ALGORITHMS)
    assert sweep["sarsa"].shape == sweep["expected_sarsa"].shape == (0, 3)
    # The finished rows are those of an uninterrupted sweep.
    whole = td_control.alpha_sweep(
        [0.2, 0.9], 15, 3, first_seed=4, algorithms=("q_learning",)
    )
    assert not whole.interrupted
    np.testing.assert_array_equal(sweep["q_learning"], whole["q_learning"])


def test_a_ctrl_c_between_two_trainings_returns_the_finished_rows(monkeypatch):
    calls = interrupting_train(monkeypatch, on_call=2, during=False)
    with pytest.warns(UserWarning, match="returning the 1 of 4 rows"):
        sweep = td_control.alpha_sweep(
            [0.5, 1.0], episodes=5, runs=2, algorithms=("sarsa", "expected_sarsa")
        )
    assert len(calls) == 2 and sweep.interrupted
    assert sweep["sarsa"].shape == (1, 2) and sweep["expected_sarsa"].shape == (0, 2)


def test_a_whole_sweep_is_not_marked_interrupted():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sweep = td_control.alpha_sweep([0.5], episodes=3, runs=2, algorithms=["sarsa"])
    assert isinstance(sweep, dict) and not sweep.interrupted
    assert sweep["sarsa"].shape == (1, 2)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (
            {"runs": 0},
            ValueError,
            r"`runs` must be an int in \[1, 2\*\*63 - 1\], got 0",
        ),
        ({"runs": 2.5}, TypeError, r"`runs` must be an int .*got 2.5 \(float\)"),
        (
            {"first_seed": -1},
            ValueError,
            r"`first_seed` must be an int in \[0, .*got -1",
        ),
        (
            {"first_seed": 2**63 - 1},
            ValueError,
            r"`first_seed` .*\[0, 9_223_372_036_854_775_806\]",
        ),
        (
            {"algorithms": "sarsa"},
            TypeError,
            r"`algorithms` .*got the string 'sarsa': write \('sarsa',\)",
        ),
        (
            {"algorithms": ()},
            ValueError,
            r"`algorithms` must be a sequence of distinct",
        ),
        ({"algorithms": ("sarsa", "sarsa")}, ValueError, "`algorithms` must be"),
        (
            {"algorithms": ("sarsa", "dyna")},
            ValueError,
            r"`algorithms` must be .*'dyna'",
        ),
        ({"algorithms": (1,)}, TypeError, "`algorithms` must be"),
        (
            {"alphas": []},
            ValueError,
            r"`alphas` must be a non-empty sequence of step sizes .*, got \[\]",
        ),
        ({"alphas": 0.5}, TypeError, r"`alphas` must be a non-empty sequence of"),
        ({"alphas": [0.5, 2.0]}, ValueError, r"`alpha` must be in \(0, 1\], got 2.0"),
        ({"episodes": 0}, ValueError, "`episodes`"),
    ],
)
def test_bad_arguments_are_named_before_any_training(
    monkeypatch, kwargs, error, message
):
    monkeypatch.setattr(td_control, "train", lambda *a, **k: pytest.fail("trained"))
    given = {"alphas": [0.5], "episodes": 5, "runs": 2} | kwargs
    with pytest.raises(error, match=message):
        td_control.alpha_sweep(**given)


def test_mean_and_se():
    mean, se = td_control.mean_and_se([[1.0, 2.0, 3.0, 6.0]])
    assert mean.tolist() == [3.0]
    assert se[0] == np.std([1, 2, 3, 6], ddof=1) / 2


def test_plot_alpha_sweep_draws_each_curve_with_its_error_bars():
    ax = plots.plot_alpha_sweep(
        [0.1, 0.5, 1.0],
        {"Sarsa": ([-60, -30, -80], [1, 1, 2]), "Q": ([-50] * 3, [0] * 3)},
    )
    assert len(ax.containers) == 2  # one errorbar container per curve
    assert ax.containers[0].lines[0].get_ydata().tolist() == [-60, -30, -80]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["Sarsa", "Q"]
    assert "Sarsa from -60 to -80" in figure_description(ax.figure)
