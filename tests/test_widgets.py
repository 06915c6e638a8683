"""Tests for rlcourse.widgets, driving the explorer's callbacks with no browser.

Setting a slider's ``value`` runs its callback just as a drag would; the tests
then look at the run counter and at the data drawn in the figure (an Output
widget is only filled by a front end).
"""

from __future__ import annotations

import dataclasses

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from rlcourse import widgets  # noqa: E402
from rlcourse.config import QLearningConfig  # noqa: E402

CLIFF = QLearningConfig(
    episodes=40, alpha=0.5, gamma=1.0, epsilon_start=0.1, epsilon_decay=1.0
)
CARTPOLE = QLearningConfig(
    episodes=20,
    alpha=0.1,
    gamma=0.99,
    epsilon_end=0.0,
    bins=(1, 1, 4, 6),
    low=(-2.4, -3.0, -0.21, -3.5),
    high=(2.4, 3.0, 0.21, 3.5),
)


def curve(explorer) -> np.ndarray:
    """The rolling-mean line of the learning curves, as drawn."""
    return np.asarray(explorer.figure.axes[0].lines[1].get_ydata()).copy()


@pytest.fixture
def cliff():
    return widgets.explorer(
        "CliffWalking-v1",
        CLIFF,
        seeds=(0, 1),
        controls=("alpha", "gamma"),
        eval_episodes=1,
        engine="gymnasium",
        window=10,
    )


def test_run_experiment_trains_and_evaluates_every_seed():
    experiment = widgets.run_experiment(
        "CliffWalking-v1", CLIFF, seeds=(3, 4), engine="gymnasium", eval_episodes=2
    )
    assert experiment.result.seeds == (3, 4)
    assert experiment.result.returns.shape == (2, 40)
    assert experiment.evaluation.returns.shape == (2, 2)
    assert experiment.summary().startswith("trained 2 seeds x 40 episodes in ")


def test_draw_experiment_draws_curves_and_greedy_bars_on_a_figure():
    experiment = widgets.run_experiment(
        "CartPole-v1", CARTPOLE, seeds=(0, 1, 2), engine="gymnasium", eval_episodes=2
    )
    fig = widgets.draw_experiment(experiment, Figure(), window=5)
    curves, greedy = fig.axes[:2]
    assert "threshold 475" in [line.get_label() for line in curves.lines]
    dots = greedy.collections[0].get_offsets()
    np.testing.assert_allclose(dots[:, 1], experiment.evaluation.seed_means)
    assert greedy.get_title() == "greedy mean\n2 real episodes"
    low, high = greedy.get_ylim()
    assert low < experiment.evaluation.seed_means.min() and high > 475
    widgets.draw_experiment(experiment, fig)  # drawing again replaces, not adds
    assert len(fig.axes) == 2


def test_explorer_trains_once_when_built(cliff):
    assert cliff.runs == 1
    assert cliff.last_error is None
    assert cliff.result.seeds == (0, 1)
    assert cliff.evaluation.returns.shape == (2, 1)
    assert set(cliff.sliders) == {"alpha", "gamma"}
    assert cliff.config == CLIFF
    assert "trained 2 seeds x 40 episodes" in cliff.status.value


def test_moving_a_slider_retrains_and_redraws(cliff):
    before = curve(cliff)
    cliff.sliders["alpha"].value = 0.1
    assert cliff.runs == 2
    assert cliff.result.config.alpha == 0.1
    assert not np.array_equal(curve(cliff), before)
    cliff.sliders["gamma"].value = 0.9
    assert cliff.runs == 3
    assert cliff.config == dataclasses.replace(CLIFF, alpha=0.1, gamma=0.9)


def test_sliders_are_named_and_do_not_update_while_dragging(cliff):
    for name, slider in cliff.sliders.items():
        assert slider.description == name
        assert slider.continuous_update is False
        assert f"rlcourse-{name}" in slider._dom_classes


def test_reset_restores_defaults_and_retrains_once(cliff):
    first = curve(cliff)
    cliff.sliders["alpha"].value = 0.2
    cliff.sliders["gamma"].value = 0.8
    runs = cliff.runs
    cliff.reset_button.click()
    assert cliff.runs == runs + 1
    assert cliff.sliders["alpha"].value == CLIFF.alpha
    assert cliff.sliders["gamma"].value == CLIFF.gamma
    assert cliff.config == CLIFF
    np.testing.assert_array_equal(curve(cliff), first)  # seeded: same as at first


def test_an_error_in_a_callback_is_shown_and_kept(cliff, monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise RuntimeError("the environment exploded")

    monkeypatch.setattr(widgets, "run_experiment", broken)
    capsys.readouterr()
    cliff.sliders["alpha"].value = 0.3
    assert isinstance(cliff.last_error, RuntimeError)
    assert cliff.runs == 1  # the failed run is not counted
    assert "the environment exploded" in cliff.status.value
    # The traceback goes to the output area (to stdout when there is no kernel).
    printed = capsys.readouterr().out
    assert (
        "Traceback" in printed and "RuntimeError: the environment exploded" in printed
    )
    monkeypatch.undo()
    cliff.sliders["alpha"].value = 0.4
    assert cliff.last_error is None and cliff.runs == 2


def test_bins_get_one_slider_per_dimension():
    explorer = widgets.explorer(
        "CartPole-v1", CARTPOLE, seeds=(0,), eval_episodes=1, engine="gymnasium"
    )
    assert [n for n in explorer.sliders if n.startswith("bins")] == [
        "bins[0]",
        "bins[1]",
        "bins[2]",
        "bins[3]",
    ]
    assert explorer.sliders["bins[2]"].value == 4
    assert "rlcourse-bins-2" in explorer.sliders["bins[2]"]._dom_classes
    explorer.sliders["bins[3]"].value = 3
    assert explorer.runs == 2
    assert explorer.result.discretizer.bins == (1, 1, 4, 3)


def test_bins_dropdown_of_named_choices():
    explorer = widgets.explorer(
        "CartPole-v1",
        CARTPOLE,
        seeds=(0,),
        eval_episodes=1,
        engine="gymnasium",
        bin_choices={"coarse": (1, 1, 2, 2)},
    )
    dropdown = explorer.sliders["bins"]
    assert [label for label, _ in dropdown.options] == [
        "default (1, 1, 4, 6)",
        "coarse",
    ]
    dropdown.value = (1, 1, 2, 2)
    assert explorer.result.discretizer.bins == (1, 1, 2, 2)
    explorer.reset()
    assert explorer.config.bins == (1, 1, 4, 6)


def test_discrete_spaces_have_no_bins_and_unknown_controls_fail():
    explorer = widgets.explorer(
        "CliffWalking-v1",
        CLIFF,
        seeds=(0,),
        controls=("alpha", "bins", "epsilon_decay", "epsilon_end", "episodes"),
        eval_episodes=1,
        engine="gymnasium",
    )
    assert set(explorer.sliders) == {
        "alpha",
        "epsilon_decay",
        "epsilon_end",
        "episodes",
    }
    explorer.sliders["episodes"].value = 20
    assert explorer.result.returns.shape == (1, 20)
    with pytest.raises(ValueError, match="Unknown controls"):
        widgets.explorer("CliffWalking-v1", CLIFF, controls=("beta",))


def test_logic_modules_do_not_need_ipywidgets():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['ipywidgets'] = None\n"
        "import rlcourse, rlcourse.plots, rlcourse.animation\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_evaluation_is_on_the_real_env_whatever_the_training_engine():
    from rlcourse import fast

    experiment = widgets.run_experiment(
        "CartPole-v1", CARTPOLE, seeds=(0, 1), engine="auto", eval_episodes=3
    )
    assert experiment.result.engine == ("fast" if fast.available() else "gymnasium")
    reference = widgets.run_experiment(
        "CartPole-v1", CARTPOLE, seeds=(0, 1), engine="gymnasium", eval_episodes=3
    )
    np.testing.assert_array_equal(
        experiment.evaluation.returns, reference.evaluation.returns
    )
