"""Tests for rlcourse.pictures.plots: what each plot draws, on the Axes it was given."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from rlcourse.core.config import QLearningConfig  # noqa: E402
from rlcourse.core.discretization import Discretizer  # noqa: E402
from rlcourse.engines import train  # noqa: E402
from rlcourse.pictures import maps, plots  # noqa: E402
from rlcourse.pictures.descriptions import figure_description  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_plots_draw_on_the_given_axes_of_a_plain_figure():
    ax = Figure().add_subplot()
    assert plots.plot_learning_curves(np.ones((2, 5)), ax, window=2) is ax
    assert plots.plot_return_histogram([1.0, 2.0], ax) is ax
    assert plots.plot_td_errors([0.1, -0.2], ax) is ax
    assert plots.plot_sweep(["a"], [[1.0, 2.0]], ax) is ax
    assert plots.plot_trajectory([[0, 0], [1, 1]], ax) is ax


def test_plots_without_ax_make_a_new_figure():
    first = plots.plot_learning_curves(np.ones((1, 3)), window=2)
    second = plots.plot_learning_curves(np.ones((1, 3)), window=2)
    assert first is not second and first.figure is not second.figure


def test_learning_curves_layers_and_minmax_band():
    returns = np.array([[0.0, 2.0, 4.0], [2.0, 4.0, 6.0]])
    ax = plots.plot_learning_curves(returns, window=1, threshold=5)
    faint, mean, threshold = ax.lines
    np.testing.assert_allclose(faint.get_ydata(), [1.0, 3.0, 5.0])
    np.testing.assert_allclose(mean.get_ydata(), [1.0, 3.0, 5.0])
    assert threshold.get_label() == "threshold 5"
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    assert band.min() == 0.0 and band.max() == 6.0


def test_learning_curves_alt_text_names_their_numbers():
    returns = np.arange(12.0).reshape(2, 6)  # 2 seeds x 6 episodes
    ax = plots.plot_learning_curves(returns, window=3, threshold=5)
    assert figure_description(ax.figure) == (
        "learning curves of 2 seeds over 6 episodes (rolling mean of 3): mean 3 "
        "at the first episode, 7 at the last (seeds 4 to 10; shaded: range over "
        "seeds); threshold 5."
    )


def test_two_curves_on_one_axes_share_one_threshold_line():
    ax = plots.plot_learning_curves(np.ones((2, 3)), window=1, threshold=475)
    plots.plot_learning_curves(np.zeros((2, 3)), ax, window=1, threshold=475)
    labels = [line.get_label() for line in ax.lines]
    assert labels.count("threshold 475") == 1


def test_learning_curves_say_in_the_legend_what_the_band_is():
    ax = plots.plot_learning_curves(np.ones((3, 5)), window=2, label="slow")
    plots.plot_learning_curves(np.zeros((3, 5)), ax, window=2, label="fast")
    labels = [t.get_text() for t in ax.legend().get_texts()]
    assert labels == ["slow", "band: range over seeds", "fast"]  # named once
    one = plots.plot_learning_curves(np.ones((1, 5)), window=2)  # no band
    assert [t.get_text() for t in one.get_legend().get_texts()] == ["mean of 1 seed"]


@pytest.mark.parametrize("figsize", [(8, 3.5), (6, 3)])
def test_a_long_run_has_few_episode_ticks_whose_labels_do_not_touch(figsize):
    # Issue: 200,000 episodes crowded the x tick labels.
    fig, ax = plt.subplots(figsize=figsize)
    plots.plot_learning_curves(np.zeros((2, 200_000)), ax, window=1000)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    low, high = ax.get_xlim()
    labels = [
        label
        for label in ax.get_xticklabels()
        if label.get_text() and low <= label.get_position()[0] <= high
    ]
    assert 3 <= len(labels) <= plots.MAX_EPISODE_TICKS
    boxes = sorted((t.get_window_extent(renderer) for t in labels), key=lambda b: b.x0)
    gaps = [b.x0 - a.x1 for a, b in zip(boxes, boxes[1:], strict=False)]
    assert min(gaps) > 10, gaps  # pixels of space between neighbours


def test_learning_curves_of_a_result_show_the_v1_threshold_475():
    config = QLearningConfig(
        episodes=3, bins=(1, 1, 2, 2), low=(-1, -1, -0.2, -1), high=(1, 1, 0.2, 1)
    )
    result = train("CartPole-v1", config, seeds=(0, 1), engine="gymnasium")
    ax = plots.plot_learning_curves(result, window=2)
    labels = [line.get_label() for line in ax.lines]
    assert "threshold 475" in labels and "threshold 195" not in labels
    assert ax.lines[1].get_ydata().shape == (3,)


def test_return_histogram_marks_the_mean():
    ax = plots.plot_return_histogram(np.array([1.0, 2.0, 6.0]), bins=3)
    assert ax.lines[0].get_xdata()[0] == pytest.approx(3.0)
    assert sum(p.get_height() for p in ax.patches) == 3


def test_epsilon_schedules_from_configs_and_arrays():
    config = QLearningConfig(
        episodes=4, epsilon_start=1.0, epsilon_end=0.2, epsilon_decay=0.5
    )
    ax = plots.plot_epsilon_schedules({"cfg": config, "flat": np.full(4, 0.5)})
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [1.0, 0.5, 0.25, 0.2])
    np.testing.assert_allclose(ax.lines[1].get_ydata(), [0.5] * 4)


def test_state_histograms_draw_edges_and_limits():
    obs = np.random.default_rng(1).uniform(-1, 1, size=(100, 3))
    disc = Discretizer([-1, -1, -1], [1, 1, 1], bins=(2, 3, 1))
    axes = plots.plot_state_histograms(
        obs, disc, names=["a", "b", "c"], limits=[(-0.5, 0.5), None, None]
    )
    assert [ax.get_title() for ax in axes] == ["a", "b", "c"]
    xs = [sorted(line.get_xdata()[0] for line in ax.lines) for ax in axes]
    assert xs[0] == [-1, -0.5, 0.0, 0.5, 1]  # bounds, 1 interior edge, limits
    assert xs[1] == pytest.approx([-1, -1 / 3, 1 / 3, 1])
    assert xs[2] == [-1, 1]  # one bin: no interior edge


def test_state_histograms_on_given_axes_and_shape_checks():
    fig = Figure()
    given = fig.subplots(1, 2)
    axes = plots.plot_state_histograms(np.zeros((5, 2)), axes=given)
    assert list(axes) == list(given)
    with pytest.raises(ValueError, match="2 Axes"):
        plots.plot_state_histograms(np.zeros((5, 2)), axes=given[:1])
    with pytest.raises(ValueError, match=r"\(N, d\)"):
        plots.plot_state_histograms(np.zeros(5))


def test_value_map_orientation_extent_and_unvisited_cells():
    disc = Discretizer([-1.2, -0.07], [0.6, 0.07], bins=(3, 2))
    q = np.zeros((6, 3))
    q[disc([0.5, 0.05])] = [-1.0, -2.0, -3.0]  # x bin 2, y bin 1
    ax = plots.plot_value_map(q, disc, names=("position", "velocity"))
    image = ax.images[0]
    grid = image.get_array()
    assert grid.shape == (2, 3)
    assert grid[1, 2] == -1.0
    assert grid.mask.sum() == 5  # never-updated cells are blank
    np.testing.assert_allclose(image.get_extent(), [-1.2, 0.6, -0.07, 0.07])
    assert ax.get_xlabel() == "position"


def test_value_map_averages_other_dimensions_and_checks_shape():
    disc = Discretizer([0, 0, 0], [1, 1, 1], bins=(2, 2, 2))
    q = np.arange(16.0).reshape(8, 2)
    ax = plots.plot_value_map(q, disc)
    assert ax.images[0].get_array().shape == (2, 2)
    # State (x, y, z) is row 4x + 2y + z: its value max(q) = 2s + 1, z averaged.
    assert ax.images[0].get_array()[0, 1].tolist() == 10.0
    with pytest.raises(ValueError, match="shape"):
        plots.plot_value_map(np.zeros((3, 2)), disc)


def test_policy_map_colours_greedy_actions_and_unvisited():
    disc = Discretizer([0, 0], [1, 1], bins=(2, 2))
    q = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0, 0, -1]])
    ax = plots.plot_policy_map(q, disc, action_names=["l", "n", "r"])
    grid = ax.images[0].get_array()
    # state = x_bin * 2 + y_bin; the image's rows are y and its columns x
    assert grid[0, 0] == 1 and grid[1, 0] == 3 and grid[0, 1] == 0
    assert grid[1, 1] == 0  # -1 for action 2 leaves 0 and 1 tied: argmax -> 0
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["L: l", "N: n", "R: r", "unvisited (blank)"]


def test_policy_map_needs_two_dimensions():
    disc = Discretizer([0, 0, 0], [1, 1, 1], bins=2)
    with pytest.raises(ValueError, match="2-D"):
        plots.plot_policy_map(np.zeros((8, 2)), disc)


def test_trajectory_marks_start_and_end():
    path = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]])
    ax = plots.plot_trajectory(path, color="red")
    line, start, end = ax.lines
    assert line.get_color() == "red"
    assert (start.get_xdata()[0], end.get_xdata()[0]) == (0.0, 3.0)
    with pytest.raises(ValueError, match=r"\(T, 2\)"):
        plots.plot_trajectory(np.zeros((3, 3)))


@pytest.mark.parametrize(
    ("env_id", "best_action", "direction"),
    [
        ("FrozenLake-v1", 2, (1, 0)),  # FrozenLake: 2 is right (+1 column)
        ("CliffWalking-v1", 2, (0, 1)),  # CliffWalking: 2 is down (+1 row)
        ("CliffWalking-v1", 3, (-1, 0)),  # and 3 is left
    ],
)
def test_grid_arrows_follow_each_envs_action_order(env_id, best_action, direction):
    q = np.zeros((6, 4))
    q[4, best_action] = 1.0  # the cell at row 1, column 1 of a 2x3 grid
    ax = plots.plot_grid_values(q, (2, 3), env_id=env_id)
    arrows = ax.collections[-1]
    assert (arrows.X.tolist(), arrows.Y.tolist()) == ([1.0], [1.0])
    assert (arrows.U[0], arrows.V[0]) == direction  # (d_col, d_row)
    assert ax.images[0].get_array()[1, 1] == 1.0


def test_grid_values_grey_out_the_cells_never_updated():
    # Issue: CliffWalking's cliff and goal, drawn at 0 among negative values,
    # were the brightest cells, as if the best.
    q = np.full((6, 4), -5.0)
    q[[4, 5]] = 0.0  # never updated: the "cliff" and the "goal"
    q[0, 1] = -1.0
    ax = plots.plot_grid_values(q, (2, 3), env_id="CliffWalking-v1")
    image = ax.images[0]
    assert image.get_array().mask.tolist() == [[False] * 3, [False, True, True]]
    assert image.get_clim() == (-5.0, -1.0)  # the colours span the values only
    grey = matplotlib.colors.to_rgba(maps.UNVISITED)
    assert tuple(image.get_cmap().get_bad()) == grey
    assert "grey: never updated" in image.colorbar.ax.get_ylabel()
    assert "2 never updated (grey)" in figure_description(ax.figure)
    assert len(ax.collections[-1].U) == 4  # no arrow on a grey cell
    blank = plots.plot_grid_values(np.zeros((4, 4)), (2, 2), env_id="FrozenLake-v1")
    assert blank.images[0].get_array().mask.all()


def test_grid_values_need_the_action_order_for_arrows():
    q = np.ones((4, 4))
    with pytest.raises(ValueError, match="env_id"):
        plots.plot_grid_values(q, (2, 2))
    with pytest.raises(ValueError, match="one column per action"):
        plots.plot_grid_values(np.ones((4, 3)), (2, 2), env_id="FrozenLake-v1")
    with pytest.raises(ValueError, match="shape"):
        plots.plot_grid_values(q, (3, 3), env_id="FrozenLake-v1")


def test_sweep_dots_and_means():
    ax = plots.plot_sweep(["a", "b"], [[1.0, 3.0, 5.0], [2.0, 2.0, 2.0]], threshold=4)
    dots_a, mean_a, dots_b, mean_b, threshold = ax.lines
    assert list(dots_a.get_ydata()) == [1.0, 3.0, 5.0]
    assert list(mean_a.get_ydata()) == [3.0, 3.0]
    assert list(mean_b.get_ydata()) == [2.0, 2.0]
    assert threshold.get_label() == "threshold 4"
    with pytest.raises(ValueError, match="shape"):
        plots.plot_sweep(["a"], [[1.0], [2.0]])


def test_td_errors_are_plotted_as_sizes():
    ax = plots.plot_td_errors(np.array([-2.0, 2.0, 0.0]), window=3)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [2.0, 2.0, 0.0])
    np.testing.assert_allclose(ax.lines[1].get_ydata(), [2.0, 2.0, 4 / 3])


def test_plots_leave_rcparams_alone():
    before = dict(matplotlib.rcParams)
    plots.plot_learning_curves(np.ones((2, 4)), window=2, threshold=1)
    plots.plot_value_map(np.ones((4, 2)), Discretizer([0, 0], [1, 1], 2))
    assert dict(matplotlib.rcParams) == before


def test_a_long_run_draws_thinned_layers_that_keep_their_extremes():
    returns = np.random.default_rng(1).normal(size=(4, 200_000)).cumsum(axis=1)
    ax = plots.plot_learning_curves(returns, window=500)  # at most 1000 points
    faint, mean = ax.lines[:2]
    assert len(faint.get_xdata()) <= 1000 and len(mean.get_xdata()) <= 1000
    full_mean = plots.smooth(returns.mean(axis=0), 500)
    # Thinning picks points of the full curves, including their extremes.
    x = np.asarray(mean.get_xdata()).astype(int)
    np.testing.assert_array_equal(mean.get_ydata(), full_mean[x - 1])
    assert mean.get_ydata().min() == full_mean.min()
    assert mean.get_ydata().max() == full_mean.max()
    band = ax.collections[0].get_paths()[0].vertices
    assert len(band) <= 2 * 1000 + 10
    rolling = plots.smooth(returns, 500)
    assert band[:, 1].min() == rolling.min() and band[:, 1].max() == rolling.max()
    assert ax.get_xlim()[1] >= 200_000


def test_td_errors_of_a_long_run_are_thinned_to_their_extremes():
    errors = np.random.default_rng(2).normal(size=50_000)
    ax = plots.plot_td_errors(errors, window=100)
    faint, mean = ax.lines
    assert len(faint.get_ydata()) <= 1000 and len(mean.get_ydata()) <= 1000
    assert faint.get_ydata().max() == np.abs(errors).max()
    assert faint.get_ydata().min() == np.abs(errors).min()
