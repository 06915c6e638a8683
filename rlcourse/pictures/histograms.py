"""Histograms for the course: of episode returns, and of visited states per dimension.

Re-exported by :mod:`rlcourse.pictures.plots`; overlaid sets differ by hatching too.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.typing import ColorType
from numpy.typing import ArrayLike

from rlcourse.core.discretization import Discretizer
from rlcourse.pictures.descriptions import describe
from rlcourse.pictures.figure_style import (
    LINESTYLES,
    colour,
    finish,
    legible,
    line_width,
    new_axes,
    numbers,
)

#: The hatching of the 1st, 2nd, ... set of values overlaid on one Axes.
HATCHES = ("", "//", "..", "xx")


def plot_return_histogram(
    returns: ArrayLike,
    ax: Axes | None = None,
    *,
    bins: int = 30,
    label: str | None = None,
    color: ColorType | None = None,
) -> Axes:
    """A histogram of episode returns, with the mean marked by a dashed line.

    Example:
        >>> ax = plot_return_histogram([10.0, 12.0, 20.0], bins=5, label="random")
        >>> [t.get_text() for t in ax.get_legend().get_texts()]
        ['random', 'mean 14.0']
    """
    returns = np.asarray(returns, dtype=np.float64).reshape(-1)
    ax = new_axes(ax)
    n_before = len(ax.lines)  # one mean line per histogram drawn here
    color = _overlay(ax, returns, n_before, color, bins=bins, alpha=0.6, label=label)
    mean = float(returns.mean())
    ax.axvline(
        mean,
        color=color,
        linestyle=LINESTYLES[1 + n_before % (len(LINESTYLES) - 1)],
        linewidth=line_width(2),
        label=f"mean {mean:.1f}",
    )
    name = f" ({label})" if label else ""
    text = (
        f"histogram of {returns.size} episode returns{name}: mean {mean:.1f}, "
        f"from {returns.min():.3g} to {returns.max():.3g}"
    )
    return finish(ax, "return", "episodes", text)


def plot_state_histograms(
    observations: ArrayLike,
    discretizer: Discretizer | None = None,
    axes: Sequence[Axes] | np.ndarray | None = None,
    *,
    names: Sequence[str] | None = None,
    limits: Sequence[tuple[float, float] | None] | None = None,
    bins: int = 50,
    color: ColorType | None = None,
    label: str | None = None,
) -> np.ndarray:
    """One histogram per observation dimension, with the bin edges drawn over it;
    returns the array of Axes.

    Args:
        observations: Visited observations, shape ``(N, d)``.
        discretizer: If given, its bounds (black) and interior bin edges
            (grey, dotted) are drawn on each histogram.
        axes: ``d`` Axes to draw on; None makes a new figure with a row.
        names: A title for each dimension.
        limits: Per dimension, a ``(low, high)`` pair drawn dashed, or None.
        bins: Histogram bins (only for drawing; not the discretizer's).
        color, label: The histograms' colour and legend label; call again on
            the same ``axes`` to overlay another set (densities are drawn).

    Example:
        >>> obs = np.random.default_rng(0).normal(size=(200, 2))
        >>> disc = Discretizer([-2, -2], [2, 2], bins=(4, 2))
        >>> axes = plot_state_histograms(obs, disc, limits=[(-1, 1), None])
        >>> len(axes), len(axes[0].lines)  # 2 bounds + 3 edges + 2 limits
        (2, 7)
    """
    observations = np.asarray(observations, dtype=np.float64)
    if observations.ndim != 2:
        raise ValueError(
            f"`observations` must have shape (N, d), got {observations.shape}"
        )
    d = observations.shape[1]
    if axes is None:
        fig, axes = plt.subplots(1, d, figsize=(3.2 * d, 2.8), squeeze=False)
        fig.set_layout_engine("constrained")
    axes = np.asarray(axes, dtype=object).reshape(-1)
    if len(axes) != d:
        raise ValueError(f"`axes` must hold {d} Axes, got {len(axes)}")
    for i, (ax, column) in enumerate(zip(axes, observations.T, strict=True)):
        n_before = len(ax.containers)  # the sets drawn here before
        hist = dict(bins=bins, density=True, alpha=0.55, label=label)
        _overlay(ax, column, n_before, color, **hist)
        name = names[i] if names is not None else f"dimension {i}"
        text = (
            f"histogram of {len(column):,} visited {name} values"
            f"{f' ({label})' if label else ''}: from {column.min():.3g} to "
            f"{column.max():.3g}, mean {column.mean():.3g}"
        )
        if discretizer is not None:
            low, high = discretizer.low[i], discretizer.high[i]
            for bound in (low, high):
                ax.axvline(bound, color="black", linewidth=line_width(1.2))
            for edge in discretizer.edges[i]:
                ax.axvline(edge, color="grey", linestyle=":", linewidth=line_width(0.8))
            text += f"; {discretizer.bins[i]} bins between {low:.3g} and {high:.3g}"
        pair = limits[i] if limits is not None else None
        if pair is not None:
            for limit in pair:
                ax.axvline(
                    limit, color=colour(5), linestyle="--", linewidth=line_width(1.2)
                )
            text += f"; dashed limits at {numbers(pair)}"
        ax.set_title(name)
        ax.set_yticks([])
        describe(ax, text)
        legible(ax)
    return axes


def _overlay(
    ax: Axes, values: np.ndarray, n_before: int, color: ColorType | None, **hist: Any
) -> ColorType:
    """Draw the set after ``n_before`` others: its own colour and hatching."""
    color = colour(n_before) if color is None else color
    ax.hist(values, color=color, hatch=HATCHES[n_before % len(HATCHES)], **hist)
    return color
