"""Tests for rlcourse.pictures.experiment_figure: the explorer's figure, redrawn."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rlcourse.core.discretization import Discretizer  # noqa: E402
from rlcourse.core.evaluation import Evaluation  # noqa: E402
from rlcourse.core.tiles import TileCoder  # noqa: E402
from rlcourse.pictures import tile_plots  # noqa: E402
from rlcourse.pictures.experiment_figure import (  # noqa: E402
    MIN_FILL,
    PROBABILITY_LIMITS,
    ExperimentFigure,
    is_a_rate,
    steady_limits,
    sticky_limits,
)


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def fake_experiment(
    returns, seed_means, env_id="CartPole-v1", threshold=475.0, **result
):
    """What ExperimentFigure reads of an Experiment, without training
    (``result``: more of the result's attributes, a discretizer and q, say)."""
    seeds = tuple(range(len(seed_means)))
    evaluation_returns = np.repeat(np.asarray(seed_means, float)[:, None], 3, axis=1)
    evaluation = Evaluation(
        returns=evaluation_returns,
        lengths=np.ones_like(evaluation_returns, dtype=np.int64),
        terminated=np.zeros_like(evaluation_returns, dtype=bool),
        seeds=seeds,
        env_id=env_id,
        threshold=threshold,
    )
    result = SimpleNamespace(
        returns=np.asarray(returns, float), env_id=env_id, seeds=seeds, **result
    )
    return SimpleNamespace(result=result, evaluation=evaluation)


def legend_texts(picture) -> list[str]:
    """The texts of the figure's one legend."""
    (legend,) = picture.figure.legends
    return [t.get_text() for t in legend.get_texts()]


def test_experiment_figure_draws_curves_and_greedy_dots():
    experiment = fake_experiment(np.ones((3, 50)) * [[10], [20], [30]], [500, 200, 480])
    fig = ExperimentFigure().draw(experiment, window=5)
    curves, greedy = fig.axes
    assert "threshold 475" in [line.get_label() for line in curves.lines]
    np.testing.assert_allclose(curves.lines[1].get_ydata(), np.full(50, 20.0))
    solved, unsolved = greedy.collections[:2]
    np.testing.assert_allclose(solved.get_offsets(), [[0, 500], [2, 480]])
    np.testing.assert_allclose(unsolved.get_offsets(), [[1, 200]])
    assert greedy.get_title() == "greedy mean\n3 episodes per seed"
    low, high = greedy.get_ylim()
    assert low < 200 and high > 500  # every dot and the threshold in view


def test_solved_and_unsolved_seeds_differ_in_marker_shape_not_only_colour():
    picture = ExperimentFigure()
    fig = picture.draw(fake_experiment(np.ones((2, 20)), [500, 100]), window=5)
    solved, unsolved = fig.axes[1].collections[:2]
    shapes = [c.get_paths()[0].vertices.tolist() for c in (solved, unsolved)]
    assert shapes[0] != shapes[1]
    assert legend_texts(picture) == [
        "mean of 2 seeds",
        "band: range over seeds",
        "threshold 475",
        "≥ 475 (circle)",
        "< 475 (cross)",
    ]


@pytest.mark.parametrize(
    "env_id, threshold, curves, seed_means",
    [  # what students saw hidden: seed 3 at 0.5, seed 2 at about -138
        ("FrozenLake-v1", 0.7, np.linspace(0, 0.65, 400), [0.9, 0.9, 0.9, 0.5]),
        ("MountainCar-v0", -110.0, np.linspace(-200, -115, 400),
         [-126, -131, -138, -128]),
    ],
)  # fmt: skip
def test_the_legend_sits_above_the_panels_and_names_the_threshold(
    env_id, threshold, curves, seed_means
):
    picture = ExperimentFigure()
    experiment = fake_experiment(np.tile(curves, (4, 1)), seed_means, env_id, threshold)
    picture.draw(experiment, window=20)
    picture.png()
    assert not any(ax.get_legend() for ax in picture.figure.axes)
    (legend,) = picture.figure.legends
    box = legend.get_window_extent()
    for ax in picture.figure.axes:  # above every panel: it covers no data
        assert box.y0 >= ax.get_window_extent().y1, ax.get_title()
    texts = legend_texts(picture)
    assert f"≥ {threshold:g} (circle)" in texts and f"< {threshold:g} (cross)" in texts
    assert not any("reached" in text for text in texts)  # not "reached the flag"


def test_success_rates_are_shown_on_zero_to_one():
    # FrozenLake pays 1 at the goal: a mean return is a probability.
    returns = np.tile(np.linspace(0, 0.65, 400), (4, 1))
    picture = ExperimentFigure()
    picture.draw(fake_experiment(returns, [0.9, 0.9, 0.9, 0.5], "FrozenLake-v1", 0.7))
    limits = PROBABILITY_LIMITS
    assert picture.greedy.get_ylim() == limits == picture.curves.get_ylim()
    assert limits[0] > -0.1 and limits[1] < 1.1
    picture.draw(fake_experiment(returns, [0.0, 0.05, 0.0, 0.0], "FrozenLake-v1", 0.7))
    assert picture.greedy.get_ylim() == limits  # all failing: still 0 to 1


def cliff_run(low: float) -> np.ndarray:
    """CliffWalking-like training returns: from ``low`` up to -13."""
    curve = np.concatenate([np.linspace(low, -20, 50), np.full(450, -13.0)])
    return np.tile(curve, (4, 1))


def test_training_returns_stop_at_the_round_number_the_data_reach():
    # Issue: a CliffWalking panel ran to +500 where no return is above -13.
    picture = ExperimentFigure()
    picture.draw(fake_experiment(cliff_run(-2400), [-13] * 4, "CliffWalking-v1", None))
    assert picture.curves.get_ylim() == (-2500, 0)


def test_training_return_limits_stay_put_while_the_new_data_fit():
    # Issue: -3,000 at alpha 0.1, -2,500 at alpha 0.5: not comparable by eye.
    picture = ExperimentFigure()
    shown = []
    for low in (-2900, -2400, -1900, -2900):
        cliff = fake_experiment(cliff_run(low), [-13] * 4, "CliffWalking-v1", None)
        picture.draw(cliff, window=10)
        shown.append(picture.curves.get_ylim())
    assert shown == [(-3000, 0)] * 4


def test_training_return_limits_widen_for_wilder_data_and_not_forever():
    picture = ExperimentFigure()
    for low, limits in [(-1900, (-2000, 0)), (-2900, (-3000, 0)), (-150, (-160, 0))]:
        cliff = fake_experiment(cliff_run(low), [-13] * 4, "CliffWalking-v1", None)
        picture.draw(cliff, window=1)
        assert picture.curves.get_ylim() == limits, low  # -150 would be a line


def test_the_alt_text_says_what_each_seed_scored_and_changes_with_the_result():
    picture = ExperimentFigure()
    picture.draw(fake_experiment(np.ones((4, 20)), [500, 500, 500, 410]), window=5)
    first = picture.description
    assert "CartPole-v1, 4 seeds x 20 episodes" in first
    assert "500, 500, 500, 410" in first
    assert "3 of 4 at or above the threshold 475" in first
    picture.draw(fake_experiment(np.ones((4, 20)), [500, 20, 30, 40]), window=5)
    assert picture.description != first
    assert "1 of 4 at or above the threshold 475" in picture.description


def test_experiment_figure_redraws_in_place_and_looks_like_a_fresh_drawing():
    first = fake_experiment(np.linspace(0, 100, 300).reshape(3, 100), [50, 60, 70])
    second = fake_experiment(np.linspace(0, 400, 600).reshape(3, 200), [400, 500, 20])
    picture = ExperimentFigure()
    picture.draw(first, window=10)
    picture.png()
    axes, lines = list(picture.figure.axes), list(picture.figure.axes[0].lines)
    picture.draw(second, window=10)
    redrawn = picture.png()
    assert picture.figure.axes == axes
    assert list(picture.figure.axes[0].lines) == lines
    assert picture.curves.get_xlim()[1] >= 200  # rescaled to the new run
    fresh = ExperimentFigure()
    fresh.draw(second, window=10)
    assert redrawn == fresh.png()  # pixel for pixel what a fresh drawing shows


def test_experiment_figure_keeps_wider_tick_labels_inside_the_figure():
    picture = ExperimentFigure()
    picture.draw(fake_experiment(np.zeros((2, 30)), [1, 2], "CliffWalking-v1", None))
    picture.png()
    wide = fake_experiment(
        np.full((2, 30), -123456.0), [-123456, -2], "CliffWalking-v1", None
    )
    picture.draw(wide)
    png = picture.png()
    renderer = picture.figure.canvas.get_renderer()
    for ax in picture.figure.axes:
        box = ax.get_tightbbox(renderer)
        assert box.x0 >= 0 and box.x1 <= picture.figure.bbox.width
    assert png.startswith(b"\x89PNG")


def test_experiment_figure_png_is_the_figure_at_its_dpi():
    import io

    from PIL import Image

    picture = ExperimentFigure(figsize=(5.0, 2.0), dpi=50)
    picture.draw(fake_experiment(np.ones((1, 5)), [1.0]), window=2)
    assert Image.open(io.BytesIO(picture.png())).size == (250, 100)


def test_a_redraw_within_the_same_limits_reuses_the_background_pixel_for_pixel():
    rng = np.random.default_rng(3)
    rows = []
    for _ in range(2):  # two runs with the same extremes, so the same axes limits
        row = rng.uniform(10, 90, size=60)
        row[rng.choice(60, size=2, replace=False)] = (0.0, 100.0)
        rows.append(np.tile(row, (3, 1)))
    first = fake_experiment(rows[0], [50, 60, 70])
    second = fake_experiment(rows[1], [70, 50, 60])
    picture = ExperimentFigure()
    picture.draw(first, window=1)
    shown_first = picture.png()
    background = picture._background
    picture.draw(second, window=1)
    redrawn = picture.png()
    assert picture._background is background  # the axes were not drawn again
    assert redrawn != shown_first
    fresh = ExperimentFigure()
    fresh.draw(second, window=1)
    assert redrawn == fresh.png()


def test_new_figures_that_show_the_same_share_a_layout_pixel_for_pixel():
    # The site's grids: many new figures, one after another, with a shared dict.
    rng = np.random.default_rng(4)
    experiments = []
    for top in (100.0, 100.0, 100.0, 7000.0):  # the last: other limits and ticks
        row = rng.uniform(0.1 * top, 0.9 * top, size=60)
        row[:2] = (0.0, top)
        experiments.append(fake_experiment(np.tile(row, (3, 1)), [50, 60, 70]))
    layouts: dict = {}
    for number, experiment in enumerate(experiments):
        shared = ExperimentFigure()
        shared.draw(experiment, window=1)
        png = shared.png(layouts)
        alone = ExperimentFigure()
        alone.draw(experiment, window=1)
        assert png == alone.png(), number  # as a figure that shares nothing
        shared.draw(experiments[0], window=1)  # and it redraws as usual
        fresh = ExperimentFigure()
        fresh.draw(experiments[0], window=1)
        assert shared.png() == fresh.png(), number
    assert len(layouts) == 2  # the first three shared one; the last has its own


def test_a_similar_result_keeps_the_axes_and_their_background():
    # Round-number limits, and greedy limits kept while they show every dot
    # well: a slider's small step need not draw the axes again.
    curves = np.linspace(-200, -120, 300).reshape(3, 100)
    picture = ExperimentFigure()
    picture.draw(fake_experiment(curves, [-178, -150, -136], threshold=-110.0))
    picture.png()
    background, limits = picture._background, picture.greedy.get_ylim()
    picture.draw(fake_experiment(curves + 3, [-153, -134, -145], threshold=-110.0))
    picture.png()
    assert picture._background is background
    assert picture.greedy.get_ylim() == limits and picture.curves.get_xlim() == (0, 100)
    picture.draw(fake_experiment(curves, [-400, -150, -136], threshold=-110.0))
    low, _ = picture.greedy.get_ylim()
    assert low < -400  # a dot out of view moves the limits


@pytest.mark.parametrize("threshold", [-1e308, 1e308, -1e300, 5e6])
def test_a_huge_threshold_is_named_but_not_drawn_and_the_figure_draws(threshold):
    experiment = fake_experiment(
        np.linspace(0, 400, 600).reshape(3, 200), [500, 100, 300], threshold=threshold
    )
    picture = ExperimentFigure()
    fig = picture.draw(experiment, window=5)
    assert picture.png().startswith(b"\x89PNG")
    for ax in fig.axes:  # the data's scale, not the threshold's
        assert max(map(abs, ax.get_ylim())) < 1e4
    assert f"threshold {threshold:g} (off the scale)" in legend_texts(picture)
    assert "off the figure's scale, not drawn" in picture.description
    assert not any(
        line.get_label().startswith("threshold") for line in fig.axes[0].lines
    )


def test_a_threshold_on_the_scale_of_the_returns_is_drawn():
    picture = ExperimentFigure()
    picture.draw(fake_experiment(np.ones((2, 20)), [500, 100], threshold=475.0))
    assert [line.get_label() for line in picture.greedy.lines] == ["threshold 475"]
    assert "off the" not in picture.description


MOUNTAINCAR_BOX = ([-1.2, -0.07], [0.6, 0.07])


def mountaincar_experiment(coder, q):
    return fake_experiment(
        np.full((1, 20), -200.0), [-200.0], "MountainCar-v0", -110.0,
        discretizer=coder, q=q[np.newaxis],
    )  # fmt: skip


def test_the_cost_map_is_dark_where_costly_like_notebook_07s_and_starts_at_0():
    coder = TileCoder(*MOUNTAINCAR_BOX, bins=4, tilings=2)
    weights = -np.random.default_rng(0).uniform(0, 50, (coder.n_features, 3))
    weights[: coder.n_features // 4] = 0.0  # untried tiles: a cost of 0
    picture = ExperimentFigure()
    picture.draw(mountaincar_experiment(coder, weights))
    mesh = picture.values.collections[0]
    ax = plt.figure().add_subplot()
    tile_plots.plot_value_map(weights, coder, ax=ax)
    assert mesh.get_cmap().name == ax.collections[0].get_cmap().name == "magma_r"
    assert mesh.get_clim()[0] == 0  # costs of -1 per step are never negative
    assert "darker where it is higher" in picture.description


def test_a_figure_with_grid_maps_maps_a_plain_grid_too():
    grid = Discretizer(*MOUNTAINCAR_BOX, bins=(8, 8))
    q = -np.arange(64 * 3, dtype=float).reshape(64, 3)
    experiment = mountaincar_experiment(grid, q)
    plain, mapped = ExperimentFigure(), ExperimentFigure(grid_maps=True)
    plain.draw(experiment)
    mapped.draw(experiment)
    assert plain.values is None and mapped.values is not None
    cost = mapped.values.collections[0].get_array()
    np.testing.assert_allclose(cost, -tile_plots.value_grid(q, grid, 48)[2])
    assert "seed 0's table" in mapped.description
    # The announced pictures are drawn without grid_maps: not this one's.
    assert plain.draws_as_default(experiment) and not mapped.draws_as_default(
        experiment
    )
    coder = TileCoder(*MOUNTAINCAR_BOX, bins=4, tilings=2)
    tiles = mountaincar_experiment(coder, np.zeros((coder.n_features, 3)))
    assert mapped.draws_as_default(tiles)


def test_steady_limits_keep_widen_or_start_again():
    limits = steady_limits
    assert limits(9, 500) == (0, 510)  # a curve at a round limit gets a margin
    assert limits(-200, -110) == pytest.approx((-201.8, -108.2))
    assert limits(-13, -13) == (-14, -12)
    assert limits(-150, -20, shown=(-200, 0)) == (-200, 0)  # fits: kept
    assert limits(-240, -20, shown=(-200, 0)) == (-250, 0)  # widened
    # The data would fill a sliver of the old limits: limits of their own.
    assert limits(-150, -20, shown=(-100_000, 0)) == pytest.approx((-160, -17.2))


def test_sticky_limits_leave_room_and_keep_a_floor():
    assert sticky_limits((0, 0), 100, 140) == (90, 150)  # a quarter each side
    assert sticky_limits((0, 0), 1, 140, floor=0.0) == (0, 200)  # costs: from 0
    assert sticky_limits((0, 0), -3, 140, floor=-3.0) == (-3, 200)
    assert sticky_limits((80, 160), 100, 150) == (80, 160)  # fits: kept
    assert (150 - 100) < MIN_FILL * 1000  # a sliver of (0, 1000): anew
    assert sticky_limits((0, 1000), 100, 150) == (80, 170)


def test_only_returns_in_zero_to_one_are_rates():
    assert is_a_rate(np.array([0.0, 1.0]), np.zeros((2, 3)))
    assert not is_a_rate(np.array([0.0, 1.5]))  # a reward schedule's 1.5
    assert not is_a_rate(np.array([0.5]), np.array([-1.0]))
    assert not is_a_rate(np.array([]))  # nothing: no claim
