"""The explorer's figure, redrawn in place at each slider change, its axis limits
round numbers kept while the data fit them (limits recomputed from each result
would jump, -2,500 then -3,000), so that two settings compare by eye.

Example (it draws in memory, with no display):
    >>> from rlcourse.core.config import QLearningConfig
    >>> from rlcourse.experiment import run_experiment
    >>> cfg = QLearningConfig(episodes=30, alpha=0.5, epsilon_decay=1.0)
    >>> experiment = run_experiment("CliffWalking-v1", cfg, (0, 1), eval_episodes=1)
    >>> picture = ExperimentFigure()
    >>> [ax.get_xlabel() for ax in picture.draw(experiment, window=10).axes]
    ['episode', 'seed']
    >>> picture.png()[:4]
    b'\\x89PNG'
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import Collection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.spines import Spine
from matplotlib.ticker import MaxNLocator
from PIL import Image

from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import OBSERVATION_NAMES
from rlcourse.core.evaluation import Evaluation
from rlcourse.core.tiles import TileCoder
from rlcourse.experiment import Experiment
from rlcourse.pictures.curves import CurveLayers, curve_layers
from rlcourse.pictures.figure_style import (
    colour,
    current_scale,
    legible,
    numbers,
    text_points,
)
from rlcourse.pictures.plots import plot_learning_curves, threshold_line
from rlcourse.pictures.tile_plots import value_grid

#: The explorer figure's size in inches and its dpi: 900 x 324 pixels.
FIGSIZE, DPI = (10.0, 3.6), 90

#: Points per dimension of a tile coder's value map.
MAP_POINTS = 48

#: A threshold more than this many times the largest |return| (or 1) is only named.
OFF_SCALE = 10.0

#: A seed's greedy dot at or above the threshold (or with none), and below it.
SOLVED: dict[str, Any] = {"marker": "o", "color": colour(0)}
UNSOLVED: dict[str, Any] = {"marker": "X", "color": colour(2)}

#: The cost-to-go map's colours, as in notebook 07 (dark is costly).
COST_COLOURS = "magma_r"

#: The y limits of returns that all lie in [0, 1] (a success rate).
PROBABILITY_LIMITS = (-0.05, 1.05)

#: Limits already shown are kept while the data fill at least this share.
MIN_FILL = 1 / 6


class ExperimentFigure:
    """The explorer's figure: learning curves beside each seed's greedy mean.

    Left, the training returns (:func:`plot_learning_curves`); right, each
    seed's greedy mean, a circle where it reaches the threshold and a cross
    where not; far right, with a 2-D tile coder, the cost-to-go map; one legend
    above. The first :meth:`draw` builds the axes; later draws of a similar
    experiment (same seeds, environment and projector scale) move the data.

    Args:
        figsize, dpi: Width and height in inches; pixels per inch (of :meth:`png` too).
        grid_maps: Also draw the cost-to-go map of a plain 2-D grid of bins
            (a tile explorer at ``tilings=1``), not only of a 2-D tile coder.

    Attributes:
        figure, description: The Matplotlib figure; the latest drawing's alt text.
        curves, greedy, values: The three panels' Axes (``values``, the
            cost-to-go map, is None when not drawn).
    """

    def __init__(
        self,
        *,
        figsize: tuple[float, float] = FIGSIZE,
        dpi: float = DPI,
        grid_maps: bool = False,
    ) -> None:
        self.figure = Figure(figsize=figsize, dpi=dpi)
        self._canvas = FigureCanvasAgg(self.figure)  # in memory, with no display
        self.grid_maps = grid_maps
        self.description = ""
        self._key: tuple | None = None  # what the axes were built for
        self._layout: tuple[int, ...] | None = None  # tick label widths laid out
        self._background: Any = None  # see png()
        self._background_view: tuple[float, ...] | None = None
        self._fresh = True  # built, not drawn yet: no limits to keep
        self.curves: Axes  # the panels, made by the first draw
        self.greedy: Axes
        self.values: Axes | None = None  # a value map, if drawn

    def draw(self, experiment: Experiment, *, window: int = 100) -> Figure:
        """Show ``experiment`` (a rolling mean of ``window``); return the figure."""
        result, evaluation = experiment.result, experiment.evaluation
        coder = _map_coder(result, self.grid_maps)
        on_scale = _on_the_scale(
            evaluation.threshold, result.returns, evaluation.seed_means
        )
        key = (
            result.env_id,
            result.seeds,
            evaluation.returns.shape[1],
            window,
            current_scale(),
            None if coder is None else (*coder.low, *coder.high),
            on_scale,
        )
        layers = curve_layers(result.returns, window)
        threshold = evaluation.threshold if on_scale else None
        if key != self._key:
            self._build(experiment, window, threshold)
            self._key = key
        else:
            self._update_curves(layers)
        rate = is_a_rate(result.returns, evaluation.returns)
        shown = None if self._fresh else self.curves.get_ylim()
        band = () if layers.band is None else layers.band[1:]
        low, high = _span(threshold, layers.faint[1], layers.mean[1], *band)
        self.curves.set_ylim(
            PROBABILITY_LIMITS if rate else steady_limits(low, high, shown)
        )
        self._update_greedy(evaluation, threshold, rate)
        self._fresh = False
        self.description = _describe(experiment, layers, window, on_scale)
        if self.values is not None and coder is not None:
            self.description += self._update_map(self.values, result, coder)
        return self.figure

    def drawn_as(self, window: int) -> tuple:
        """What, besides the experiment, a drawing with ``window`` depends on:
        two new figures with equal keys draw an experiment pixel for pixel
        alike (but see :meth:`draws_as_default`)."""
        width, height = self.figure.get_size_inches()
        return (window, float(width), float(height), self.figure.dpi, current_scale())

    def draws_as_default(self, experiment: Experiment) -> bool:
        """Would a figure without ``grid_maps`` draw ``experiment`` as this one
        does (not if this one adds the map of a plain 2-D grid)?"""
        result = experiment.result
        return _map_coder(result, self.grid_maps) is _map_coder(result, False)

    def png(self, layouts: dict | None = None) -> bytes:
        """The figure as PNG bytes, at its dpi, as the explorer shows it.

        Quick to redraw, and no pixel different: the layout is computed again
        only when the tick labels change width, and all but the data is kept as
        a background image until the limits change ("blitting").

        Args:
            layouts: For many new figures drawn one after another (the site's
                grids of settings), a dict they share. A figure laying itself
                out for the first time takes the places of the axes and the
                background of an earlier one that showed the same limits,
                ticks and texts (:meth:`_shows`), or adds its own: the same
                pixels, without computing them again. ``None`` shares nothing.
        """
        fig = self.figure
        widths = self._tick_label_widths()
        shared = layouts if self._layout is None else None  # a first layout only
        shows = None if shared is None else self._shows()
        if shared is not None and shows in shared:
            self._take_layout(*shared[shows])
            self._layout = widths
        elif widths != self._layout:
            fig.set_layout_engine("constrained")
            self._draw_background()
            fig.set_layout_engine("none")  # keeps the axes where they are now
            self._layout = widths
            if shared is not None:
                shared[shows] = self._kept_layout()
        elif self._view() != self._background_view:
            self._draw_background()
        else:
            self._canvas.restore_region(self._background)
        for ax, artists in self._data_artists():
            for artist in artists:
                ax.draw_artist(artist)
        canvas = self._canvas
        image = Image.frombuffer(
            "RGBA", canvas.get_width_height(), canvas.buffer_rgba()
        )
        buffer = io.BytesIO()
        # Level 1: a few percent larger than the default level 6, and quicker.
        image.convert("RGB").save(buffer, format="png", compress_level=1)
        return buffer.getvalue()

    def _shows(self) -> tuple:
        """All that the layout and the background of a new figure depend on:
        the drawing's key, the size, and per Axes its place, limits, ticks and
        tick labels, then the figure's texts (legend, titles, axis labels)."""
        fig = self.figure
        shown: list[Any] = [self._key, tuple(fig.get_size_inches()), fig.dpi]
        for ax in fig.axes:
            shown.append((ax.get_position().bounds, ax.get_xlim(), ax.get_ylim()))
            for axis in (ax.xaxis, ax.yaxis):
                for locs, formatter in (
                    (axis.get_majorticklocs(), axis.get_major_formatter()),
                    (axis.get_minorticklocs(), axis.get_minor_formatter()),
                ):
                    labels = formatter.format_ticks(list(locs))
                    shown.append((tuple(locs), tuple(labels), formatter.get_offset()))
        texts = list(fig.texts)
        for legend in fig.legends:
            texts += [legend.get_title(), *legend.get_texts()]
        for ax in fig.axes:
            texts += [ax.title, ax.xaxis.label, ax.yaxis.label, *ax.texts]
            texts += [ax.xaxis.get_offset_text(), ax.yaxis.get_offset_text()]
        for text in texts:
            shown.append((text.get_text(), text.get_visible(), text.get_fontsize()))
        return tuple(shown)

    def _kept_layout(self) -> tuple:
        """The places of the axes, with the background drawn there (see :meth:`png`)."""
        axes = self.figure.axes
        places = tuple((a.get_position(original=True), a.get_position()) for a in axes)
        return places, self._background, self._background_view

    def _take_layout(self, places: tuple, background: Any, view: tuple) -> None:
        """Put the axes where :meth:`_kept_layout` found them, over its background."""
        self.figure.set_layout_engine("none")
        for ax, (original, active) in zip(self.figure.axes, places, strict=True):
            ax.set_position(original, which="original")
            ax.set_position(active, which="active")
        self._background, self._background_view = background, view
        self._canvas.restore_region(background)

    def _data_artists(self) -> Iterator[tuple[Axes, list[Artist]]]:
        """Per Axes, what a redraw changes, in the order Matplotlib draws it."""
        kinds = (Collection, Line2D, Spine)  # spines: drawn over the lines they touch
        for ax in self.figure.axes:
            artists = [a for a in ax.get_children() if isinstance(a, kinds)]
            yield ax, sorted(artists, key=lambda artist: artist.get_zorder())

    def _draw_background(self) -> None:
        """Render the figure without its data, and keep that image."""
        artists = [a for _, group in self._data_artists() for a in group]
        for artist in artists:
            artist.set_animated(True)  # a draw of the canvas leaves these out
        try:
            self._canvas.draw()
        finally:
            for artist in artists:
                artist.set_animated(False)
        self._background = self._canvas.copy_from_bbox(self.figure.bbox)
        self._background_view = self._view()

    def _view(self) -> tuple[float, ...]:
        """Where each Axes sits and what it shows, to 10 digits: the background."""
        return tuple(
            float(f"{x:.10g}")
            for ax in self.figure.axes
            for x in (*ax.get_position().bounds, *ax.get_xlim(), *ax.get_ylim())
        )

    def _tick_label_widths(self) -> tuple[int, ...]:
        """The longest tick label of each axis, in characters (digits, equally wide)."""
        widths = []
        axes = [self.curves.xaxis, self.curves.yaxis, self.greedy.yaxis]
        if self.values is not None:
            axes.append(self._colorbar.ax.yaxis)
        for axis in axes:
            low, high = sorted(axis.get_view_interval())
            locs = [x for x in axis.get_majorticklocs() if low <= x <= high]
            labels = axis.get_major_formatter().format_ticks(locs)
            widths.append(max(map(len, labels), default=0))
        return tuple(widths)

    def _build(
        self, experiment: Experiment, window: int, threshold: float | None
    ) -> None:
        result, evaluation = experiment.result, experiment.evaluation
        fig = self.figure
        fig.clear()
        fig.set_layout_engine("constrained")
        self._layout, self._fresh = None, True
        coder = _map_coder(result, self.grid_maps)
        maps = coder is not None
        grid = fig.add_gridspec(
            1, 2 + maps, width_ratios=(1.9, 1.3, 1.25) if maps else (3, 1)
        )
        self.curves = fig.add_subplot(grid[0])
        self.greedy = fig.add_subplot(grid[1])
        self.values = fig.add_subplot(grid[2]) if maps else None
        plot_learning_curves(
            result.returns, self.curves, window=window, threshold=threshold
        )
        legend = self.curves.get_legend()
        if legend is not None:
            legend.remove()  # one legend for the figure, above
        self.curves.set_xmargin(0)  # from the first episode to the last
        round_x_limits(self.curves)
        # y=1.0, where they go anyway: a placed title is not placed at each draw.
        title: dict[str, Any] = {"fontsize": text_points(fig), "y": 1.0}
        self.curves.set_title(f"{result.env_id}: training returns", **title)
        greedy = self.greedy
        size = (9 * current_scale()) ** 2
        self._dots = [
            greedy.scatter([], [], s=size, zorder=3, edgecolors="black", **style)
            for style in (SOLVED, UNSOLVED)
        ]
        handles = list(self.curves.get_legend_handles_labels()[0])
        threshold_line(greedy, threshold)  # in the legend once: the curves' line
        if threshold is None and evaluation.threshold is not None:  # not drawn
            off = f"threshold {evaluation.threshold:g} (off the scale)"
            handles.append(Line2D([], [], linestyle="none", label=off))
        if evaluation.threshold is not None:  # the greedy dots' two shapes
            dot: dict[str, Any] = {
                "linestyle": "none",
                "markeredgecolor": "black",
                "markersize": 9 * current_scale(),
            }
            for style, sign, name in (
                (SOLVED, "≥", "circle"),
                (UNSOLVED, "<", "cross"),
            ):
                label = f"{sign} {evaluation.threshold:g} ({name})"
                handles.append(Line2D([], [], label=label, **dot, **style))
        n = len(result.seeds)
        greedy.set_xticks(range(n), [str(s) for s in result.seeds])
        greedy.set(xlim=(-0.5, n - 0.5), xlabel="seed")
        greedy.yaxis.set_major_locator(round_ticks())
        episodes = evaluation.returns.shape[1]
        greedy.set_title(
            f"greedy mean\n{episodes} episode{'s' * (episodes > 1)} per seed", **title
        )
        _figure_legend(fig, handles)
        if self.values is not None and coder is not None:
            xs, ys, values = value_grid(result.q[0], coder, MAP_POINTS)
            self._mesh = self.values.pcolormesh(xs, ys, 0.0 - values, cmap=COST_COLOURS)
            self._mesh.set_clim(0, 0)  # _update_map puts them on round numbers
            self._colorbar = fig.colorbar(self._mesh, ax=self.values)
            self._colorbar.ax.yaxis.set_major_locator(round_ticks())
            names = OBSERVATION_NAMES.get(result.env_id, ("x", "y"))
            self.values.set(xlabel=names[0], ylabel=names[1])
            self.values.set_title(f"cost to go, seed {result.seeds[0]}", **title)
        for ax in fig.axes:  # the colour bar's too
            legible(ax)

    def _update_curves(self, layers: CurveLayers) -> None:
        ax = self.curves
        faint, mean = ax.lines[:2]
        faint.set_data(*layers.faint)
        mean.set_data(*layers.mean)
        if layers.band is not None:
            band: Any = ax.collections[0]  # fill_between's, with set_data
            band.set_data(*layers.band)
        ax.relim()
        round_x_limits(ax)

    def _update_greedy(
        self, evaluation: Evaluation, threshold: float | None, rate: bool
    ) -> None:
        means = evaluation.seed_means
        at = np.column_stack([np.arange(len(means)), means])
        solved = np.asarray(evaluation.solved, dtype=bool)
        if evaluation.threshold is None:  # no verdict: every dot one shape
            solved = np.ones_like(solved)
        for dots, rows in zip(self._dots, (solved, ~solved), strict=True):
            dots.set_offsets(at[rows].reshape(-1, 2))
        if rate:
            self.greedy.set_ylim(PROBABILITY_LIMITS)
            return
        # Its own y range (-13 would vanish on a -2,500 scale), with the threshold.
        low, high = _span(threshold, means)
        # A tenth of the spread, and at least 5% of the scale: not a sliver.
        pad = max(0.1 * (high - low), 0.05 * max(abs(low), abs(high))) or 1.0
        shown = self.greedy.get_ylim()
        self.greedy.set_ylim(sticky_limits(shown, low - pad, high + pad))

    def _update_map(self, ax: Axes, result, coder: TileCoder | Discretizer) -> str:
        """Show seed 0's cost to go; return the alt text's sentence for it."""
        _, _, values = value_grid(result.q[0], coder, MAP_POINTS)
        cost = 0.0 - values  # a cost of 0, not -0
        self._mesh.set_array(cost)
        low, high = float(cost.min()), float(cost.max())
        shown = self._mesh.get_clim()
        # Costs count steps: the colour bar starts at 0, or lower if a cost is.
        limits = sticky_limits(shown, low, high + (high == low), floor=min(low, 0.0))
        self._mesh.set_clim(limits)
        x, y = ax.get_xlabel(), ax.get_ylabel()
        kind = "weights" if isinstance(coder, TileCoder) else "table"
        return (
            f" Far right: the cost to go -max_a Q(s, a) of seed {result.seeds[0]}'s "
            f"{kind} over {x} and {y}, from {low:.3g} to {high:.3g}, darker where "
            f"it is higher."
        )


def _on_the_scale(threshold: float | None, *values: np.ndarray) -> bool:
    """Is ``threshold`` None, or within :data:`OFF_SCALE` times the largest |value|?"""
    if threshold is None:
        return True
    largest = max([1.0, *(float(np.abs(v).max()) for v in values if np.size(v))])
    return abs(threshold) <= OFF_SCALE * largest


def _span(threshold: float | None, *parts: np.ndarray) -> tuple[float, float]:
    """The lowest and highest of ``parts`` and of ``threshold``, if not None."""
    if threshold is not None:
        parts = (*parts, np.array([threshold]))
    return min(float(np.min(p)) for p in parts), max(float(np.max(p)) for p in parts)


def _map_coder(result, grids: bool = False) -> TileCoder | Discretizer | None:
    """The result's 2-D tile coder (or, with ``grids``, 2-D bins), else None."""
    coder = getattr(result, "discretizer", None)
    kinds = (TileCoder, Discretizer) if grids else TileCoder
    return coder if isinstance(coder, kinds) and coder.low.size == 2 else None


def _figure_legend(fig: Figure, handles: list[Artist]) -> None:
    """One legend above the panels: in one row if it fits the width, else in two."""
    options: dict[str, Any] = {
        "loc": "outside upper center",
        "frameon": False,
        "fontsize": text_points(fig),
        "handlelength": 1.5,
        "columnspacing": 1.2,
    }
    legend = fig.legend(handles=handles, ncols=len(handles), **options)
    width = legend.get_window_extent().width  # measured, not drawn
    if width > 0.98 * fig.bbox.width and len(handles) > 1:
        legend.remove()
        fig.legend(handles=handles, ncols=-(-len(handles) // 2), **options)


def _describe(
    experiment: Experiment, layers: CurveLayers, window: int, on_scale: bool
) -> str:
    """The alt text of the figure: what was trained and what each seed scored."""
    result, evaluation = experiment.result, experiment.evaluation
    n, episodes = len(result.seeds), evaluation.returns.shape[1]
    mean = layers.mean[1]
    text = (
        f"{result.env_id}, {n} seed{'s' * (n > 1)} x {result.returns.shape[1]:,} "
        f"episodes. Left: learning curve, rolling mean of {window} of the mean "
        f"over seeds, from {mean[0]:.3g} to {mean[-1]:.3g}. Right: greedy mean "
        f"over {episodes} episode{'s' * (episodes > 1)} per seed, seeds "
        f"{', '.join(map(str, result.seeds))}: {numbers(evaluation.seed_means)}"
    )
    if evaluation.threshold is not None:
        text += (
            f"; {int(evaluation.solved.sum())} of {n} at or above the threshold "
            f"{evaluation.threshold:g} (circles; crosses below)"
        )
        if not on_scale:
            text += ", a threshold off the figure's scale, not drawn"
    return text + "."


def is_a_rate(*returns: np.ndarray) -> bool:
    """Do all ``returns`` lie in [0, 1]? Then their means are success rates
    (FrozenLake pays 1 at the goal, else 0).

    Example:
        >>> is_a_rate(np.array([0.0, 1.0]), np.array([[0.5]])), is_a_rate([-13.0])
        (True, False)
    """
    return all(np.size(r) and 0 <= np.min(r) and np.max(r) <= 1 for r in returns)


def steady_limits(
    low: float, high: float, shown: tuple[float, float] | None = None
) -> tuple[float, float]:
    """Round y limits for data from ``low`` to ``high``: ``shown`` if they fit it.

    ``shown`` is kept while it holds the data and they fill at least
    :data:`MIN_FILL` of it; else it is widened, unless the data would then
    fill less (they get limits of their own). New limits are the nearest
    round numbers outside the data (returns up to -13 stop at 0); a curve
    that touches a limit gets 2% of the height beyond it.

    Example:
        >>> [float(x) for x in steady_limits(-2400, -13)]
        [-2500.0, 0.0]
        >>> [float(x) for x in steady_limits(-2900, -13, shown=(-2500.0, 0.0))]
        [-3000.0, 0.0]
    """
    span = (low - 1, high + 1) if high == low else (low, high)
    if shown is not None:
        s_low, s_high = min(shown), max(shown)
        filled = high - low >= MIN_FILL * (s_high - s_low)
        if s_low <= low and high <= s_high and filled:
            return shown
        wider = min(low, s_low), max(high, s_high)
        if high - low >= MIN_FILL * (wider[1] - wider[0]):
            span = wider
    with mpl.rc_context({"axes.autolimit_mode": "round_numbers"}):
        bottom, top = round_ticks().view_limits(*span)
    margin = 0.02 * (top - bottom)
    return bottom - margin * (bottom == low), top + margin * (top == high)


def sticky_limits(
    shown: tuple[float, float], low: float, high: float, floor: float | None = None
) -> tuple:
    """Round limits for ``low .. high``: ``shown`` while it holds them well.

    ``shown`` is kept while it holds them and they fill at least
    :data:`MIN_FILL` of it. New limits leave a quarter of the range on each
    side for the next, similar, result, and do not go below ``floor``.

    Example:
        >>> [float(x) for x in sticky_limits((0.0, 0.0), 10.0, 150.0, floor=0.0)]
        [0.0, 200.0]
        >>> sticky_limits((0.0, 200.0), 30.0, 160.0)
        (0.0, 200.0)
    """
    if shown[0] <= low and high <= shown[1] <= shown[0] + (high - low) / MIN_FILL:
        return shown
    margin = (high - low) / 4  # room for the next, similar, result
    with mpl.rc_context({"axes.autolimit_mode": "round_numbers"}):
        bottom, top = round_ticks().view_limits(low - margin, high + margin)
    return (bottom if floor is None else max(bottom, floor)), top


def round_ticks() -> MaxNLocator:
    """Ticks on multiples of 1, 2 or 5 (no 2.5s): the round numbers limits go to."""
    return MaxNLocator(steps=[1, 2, 5, 10])


def round_x_limits(ax: Axes) -> None:
    """Autoscale ``ax``'s x axis now, with its limits on round numbers (ticks)."""
    with mpl.rc_context({"axes.autolimit_mode": "round_numbers"}):
        ax.autoscale_view(scaley=False)
        ax.get_xlim()  # settles a pending autoscale in this mode
