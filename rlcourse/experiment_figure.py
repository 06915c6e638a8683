"""The explorer's figure: learning curves beside each seed's greedy mean.

An explorer redraws it at every slider change, so it is built once and then
updated in place: :class:`ExperimentFigure` moves the data of its existing
artists, and renders only what changed. :func:`draw_experiment` draws one
experiment once, the same way.

Example (``matplotlib.use("Agg")`` draws without a display, as in tests):
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from rlcourse.config import QLearningConfig
    >>> from rlcourse.experiment import run_experiment
    >>> cfg = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0,
    ...                       epsilon_start=0.1, epsilon_decay=1.0)
    >>> experiment = run_experiment("CliffWalking-v1", cfg, seeds=(0, 1),
    ...                             eval_episodes=1)
    >>> [ax.get_xlabel() for ax in draw_experiment(experiment, window=10).axes]
    ['episode', 'seed']
"""

from __future__ import annotations

import numpy as np

from rlcourse.curves import CurveLayers, curve_layers
from rlcourse.plots import plot_learning_curves


class ExperimentFigure:
    """The explorer's figure: learning curves beside each seed's greedy mean.

    Left, the training returns over seeds, as :func:`plot_learning_curves`
    draws them. Right, each seed's greedy mean return (green where it
    reaches the threshold), on its own scale with the threshold in view.

    The first :meth:`draw` builds the axes, their artists and the layout.
    Later draws of a similar experiment (same seeds, same environment) only
    move the data of the existing lines, band and dots and rescale the axes,
    as the explorer does at every slider change: building the axes and
    their ticks again, and laying them out, cost more than the drawing.
    :meth:`png` then renders only what changed (see there).

    Args:
        figure: The Matplotlib figure to draw on (cleared at the first
            draw); None makes one of ``figsize`` and ``dpi``.
        figsize: Width and height in inches of a new figure.
        dpi: Pixels per inch of a new figure; :meth:`png` uses the figure's.

    Example:
        >>> from rlcourse.config import QLearningConfig
        >>> from rlcourse.experiment import run_experiment
        >>> cfg = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0,
        ...                       epsilon_start=0.1, epsilon_decay=1.0)
        >>> experiment = run_experiment("CliffWalking-v1", cfg, seeds=(0, 1),
        ...                             eval_episodes=1)
        >>> picture = ExperimentFigure()
        >>> len(picture.draw(experiment, window=10).axes)
        2
        >>> picture.png()[:4]
        b'\\x89PNG'
    """

    def __init__(
        self,
        figure=None,
        *,
        figsize: tuple[float, float] = (10.0, 3.6),
        dpi: float = 90,
    ) -> None:
        if figure is None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            figure = Figure(figsize=figsize, dpi=dpi)
            FigureCanvasAgg(figure)  # draws in memory, with no display
        self.figure = figure
        self._key = None  # what the axes were built for
        self._layout = None  # the tick label widths the layout was made for
        self._background = self._background_view = None  # see png()

    def draw(self, experiment, *, window: int = 100):
        """Show ``experiment`` (an :class:`~rlcourse.experiment.Experiment`).

        Returns:
            The Matplotlib figure.
        """
        result, evaluation = experiment.result, experiment.evaluation
        key = (result.env_id, result.seeds, evaluation.returns.shape[1], window)
        if key != self._key:
            self._build(experiment, window)
            self._key = key
        else:
            self._update_curves(curve_layers(result.returns, window))
        self._update_greedy(evaluation)
        return self.figure

    def png(self) -> bytes:
        """The figure as PNG bytes, as the explorer shows it.

        Two savings make a redraw quick, and neither changes a pixel:

        * The layout (where the axes sit, leaving room for the tick labels)
          is computed by Matplotlib's constrained layout at the first
          render, and again only when the tick labels change width.
        * Everything but the data (axes, ticks, labels, titles) is rendered
          once and kept as a background image, reused until the axes' limits
          change. A redraw copies it back and draws the lines, band, dots
          and legends over it: Matplotlib's "blitting".
        """
        import io

        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from PIL import Image

        fig = self.figure
        if not isinstance(fig.canvas, FigureCanvasAgg):  # e.g. a plain Figure()
            buffer = io.BytesIO()
            fig.savefig(buffer, format="png", dpi=fig.dpi)
            return buffer.getvalue()
        widths = self._tick_label_widths()
        if widths != self._layout:
            fig.set_layout_engine("constrained")
            self._draw_background()
            fig.set_layout_engine("none")  # keeps the axes where they are now
            self._layout = widths
        elif self._view() != self._background_view:
            self._draw_background()
        else:
            fig.canvas.restore_region(self._background)
        for ax, artists in self._data_artists():
            for artist in artists:
                ax.draw_artist(artist)
        image = Image.frombuffer(
            "RGBA", fig.canvas.get_width_height(), fig.canvas.buffer_rgba()
        ).convert("RGB")
        buffer = io.BytesIO()
        # Level 1: a few percent larger than the default level 6, and quicker.
        image.save(buffer, format="png", compress_level=1)
        return buffer.getvalue()

    def _data_artists(self):
        """Per Axes, what a redraw changes, in the order Matplotlib draws it.

        The spines are included: a full draw puts them over the lines that
        touch them (the threshold line does), and so must a redraw.
        """
        from matplotlib.collections import Collection
        from matplotlib.legend import Legend
        from matplotlib.lines import Line2D
        from matplotlib.spines import Spine

        kinds = (Collection, Legend, Line2D, Spine)
        for ax in self.figure.axes:
            artists = [a for a in ax.get_children() if isinstance(a, kinds)]
            yield ax, sorted(artists, key=lambda artist: artist.get_zorder())

    def _draw_background(self) -> None:
        """Render the figure without its data, and keep that image."""
        artists = [a for _, group in self._data_artists() for a in group]
        for artist in artists:
            artist.set_animated(True)  # a draw of the canvas leaves these out
        try:
            self.figure.canvas.draw()
        finally:
            for artist in artists:
                artist.set_animated(False)
        self._background = self.figure.canvas.copy_from_bbox(self.figure.bbox)
        self._background_view = self._view()

    def _view(self) -> tuple:
        """Where each Axes sits and what it shows: the background depends on it.

        Rounded to 10 digits: limits that differ in the 16th do not move a pixel.
        """
        return tuple(
            float(f"{x:.10g}")
            for ax in self.figure.axes
            for x in (*ax.get_position().bounds, *ax.get_xlim(), *ax.get_ylim())
        )

    def _tick_label_widths(self) -> tuple[int, ...]:
        """The longest tick label of each axis, in characters (digits are
        equally wide in Matplotlib's default font)."""
        widths = []
        for axis in (self.curves.xaxis, self.curves.yaxis, self.greedy.yaxis):
            low, high = sorted(axis.get_view_interval())
            locs = [x for x in axis.get_majorticklocs() if low <= x <= high]
            labels = axis.get_major_formatter().format_ticks(locs)
            widths.append(max(map(len, labels), default=0))
        return tuple(widths)

    def _build(self, experiment, window: int) -> None:
        result, evaluation = experiment.result, experiment.evaluation
        fig = self.figure
        fig.clear()
        fig.set_layout_engine("constrained")
        self._layout = None
        grid = fig.add_gridspec(1, 2, width_ratios=(3, 1))
        self.curves = fig.add_subplot(grid[0])
        self.greedy = fig.add_subplot(grid[1])
        plot_learning_curves(
            result.returns, self.curves, window=window, threshold=evaluation.threshold
        )
        # y=1.0, where Matplotlib would put them anyway: a title given its place
        # is not placed again at every draw (which measures every tick label).
        title = {"fontsize": "medium", "y": 1.0}
        self.curves.set_title(f"{result.env_id}: training returns", **title)
        greedy = self.greedy
        self._dots = greedy.scatter([], [], s=60, zorder=3)
        if evaluation.threshold is not None:
            greedy.axhline(
                evaluation.threshold,
                color="green",
                linestyle="--",
                linewidth=1,
                label=f"threshold {evaluation.threshold:g}",
            )
            greedy.legend(loc="best", fontsize="small")
        n = len(result.seeds)
        greedy.set_xticks(range(n), [str(s) for s in result.seeds])
        greedy.set_xlim(-0.5, n - 0.5)
        greedy.set_xlabel("seed")
        episodes = evaluation.returns.shape[1]
        greedy.set_title(
            f"greedy mean\n{episodes} episode{'s' * (episodes > 1)} per seed", **title
        )

    def _update_curves(self, layers: CurveLayers) -> None:
        ax = self.curves
        faint, mean = ax.lines[:2]
        faint.set_data(*layers.faint)
        mean.set_data(*layers.mean)
        ax.relim()
        if layers.band is not None:
            x, lower, upper = layers.band
            ax.collections[0].set_data(x, lower, upper)
            ax.update_datalim(np.column_stack([x, lower]))
            ax.update_datalim(np.column_stack([x, upper]))
        ax.autoscale_view()

    def _update_greedy(self, evaluation) -> None:
        means = evaluation.seed_means
        self._dots.set_offsets(np.column_stack([np.arange(len(means)), means]))
        self._dots.set_facecolor(np.where(evaluation.solved, "tab:green", "tab:blue"))
        # Its own y range (a grid world's -13 would vanish on a -2,500 scale),
        # always with the threshold in view.
        values = [means.min(), means.max()]
        if evaluation.threshold is not None:
            values.append(evaluation.threshold)
        low, high = min(values), max(values)
        pad = 0.1 * (high - low) or 1.0
        self.greedy.set_ylim(low - pad, high + pad)


def draw_experiment(experiment, fig=None, *, window: int = 100):
    """Draw an experiment once, as the explorer shows it; return the figure.

    A one-off :class:`ExperimentFigure`: for redrawing many experiments,
    keep an :class:`ExperimentFigure` and call its ``draw``.

    Args:
        experiment: An :class:`~rlcourse.experiment.Experiment`.
        fig: The Matplotlib figure to draw on (cleared first); None makes
            a new one.
        window: Episodes in the learning curves' rolling mean.

    Returns:
        The figure.
    """
    return ExperimentFigure(fig).draw(experiment, window=window)
