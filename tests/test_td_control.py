"""Figure 6.3's sweep: each run's mean return, per algorithm and alpha."""

import dataclasses

import numpy as np
import pytest

from rlcourse import plots, td_control
from rlcourse.descriptions import figure_description
from rlcourse.training import train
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
