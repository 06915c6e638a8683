"""How every course figure looks: colours, line styles, text size, projector mode.

Three rules: colour is never the only cue (a colour-blind-safe
:data:`PALETTE` plus a line style, marker or label per category); text is at
least :data:`MIN_TEXT_PX` pixels high (``points * dpi / 72`` pixels); and
``presentation(scale)`` scales text and lines for a projector.
"""

from __future__ import annotations

from typing import Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from rlcourse.core.validation import check_range
from rlcourse.pictures.descriptions import describe

#: Category colours, colour-blind safe: Matplotlib's ``petroff10`` (Petroff 2021).
PALETTE: tuple[str, ...] = tuple(
    matplotlib.colors.to_hex(c) for c in matplotlib.color_sequences["petroff10"]
)

#: Line styles, in order of use, for curves that share one Axes.
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)))
#: Marker shapes, in order of use, for categories of points.
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
#: The smallest text in a course figure, in pixels at 100% zoom.
MIN_TEXT_PX = 14.0

_scale = [1.0]  # the projector mode's factor


def colour(i: int) -> str:
    """The ``i``-th colour of :data:`PALETTE` (it wraps around)."""
    return PALETTE[i % len(PALETTE)]


def current_scale() -> float:
    """The projector mode's factor: 1 unless :func:`presentation` set another."""
    return _scale[0]


def text_points(fig: Figure | SubFigure) -> float:
    """The font size in points of ``MIN_TEXT_PX`` at ``fig``'s dpi (and projector)."""
    return MIN_TEXT_PX * 72 / fig.dpi * current_scale()


def line_width(width: float) -> float:
    """A line width in points, scaled by the projector mode."""
    return width * current_scale()


class presentation:  # noqa: N801 - used like a function: presentation(1.6)
    """Projector mode: larger text and lines in every figure drawn from now on.

    ``presentation(1)`` is the default look; ``with presentation(1.6): ...``
    restores the scale when the block ends. Plain Matplotlib figures follow.

    Args:
        scale: How much larger, a number in [0.5, 4].

    Example (14 px at 100 dpi are 10.08 points):
        >>> from matplotlib.figure import Figure
        >>> with presentation(scale=2):
        ...     round(text_points(Figure(dpi=100)), 2)
        20.16
    """

    _RC: tuple[str, ...] = ("font.size", "lines.linewidth", "lines.markersize")
    _RC += ("axes.linewidth", "xtick.major.width", "ytick.major.width")
    _RC += ("xtick.major.size", "ytick.major.size")

    def __init__(self, scale: float = 1.6) -> None:
        self.scale, self._before = check_range("scale", scale, 0.5, 4), _scale[0]
        rc: dict[str, Any] = plt.rcParams  # type: ignore[assignment]
        factor = self.scale / self._before
        self._rc_before = {key: rc[key] for key in self._RC}
        for key in self._RC:
            rc[key] *= factor
        _scale[0] = self.scale

    def __enter__(self) -> presentation:
        return self

    def __exit__(self, *_exc: object) -> None:
        _scale[0] = self._before
        rc: dict[str, Any] = plt.rcParams  # type: ignore[assignment]
        rc.update(self._rc_before)

    def __repr__(self) -> str:
        return f"presentation(scale={self.scale:g})"


def new_axes(ax: Axes | None, figsize: tuple[float, float] | None = None) -> Axes:
    """Return ``ax``, or the Axes of a new figure (of ``figsize``) when it is None."""
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def legible(ax: Axes) -> Axes:
    """Make every text of ``ax`` (a colorbar's too) at least :func:`text_points`."""
    size = text_points(ax.figure)
    ax.tick_params(labelsize=size)
    texts = [ax.xaxis.label, ax.yaxis.label, ax.title, *ax.texts]
    legend = ax.get_legend()
    if legend is not None:
        texts += [*legend.get_texts(), legend.get_title()]
    for text in texts:
        text.set_fontsize(max(size, text.get_fontsize()))
    return ax


def finish(ax: Axes, xlabel: str, ylabel: str, description: str) -> Axes:
    """Label the axes, add the legend, record the alt text, size the text."""
    ax.set(xlabel=xlabel, ylabel=ylabel)
    ax.legend(loc="best")
    describe(ax, description)
    return legible(ax)


def numbers(values: object) -> str:
    """Up to 8 numbers, to 3 significant digits, for alt text: ``500, 500, 410``."""
    texts = [f"{v:.3g}" for v in np.asarray(values, dtype=np.float64).reshape(-1)]
    more = f" and {len(texts) - 8} more" if len(texts) > 8 else ""
    return ", ".join(texts[:8]) + more
