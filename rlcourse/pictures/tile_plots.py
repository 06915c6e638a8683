"""Pictures of tile coding over a 2-D observation: the tilings, one update's
reach, and the learnt value (notebook 07), their numbers from pure functions
(:func:`shared_fraction`, :func:`value_grid`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Rectangle
from numpy.typing import ArrayLike

from rlcourse.core.discretization import Discretizer
from rlcourse.core.tiles import TileCoder
from rlcourse.pictures.descriptions import describe
from rlcourse.pictures.figure_style import new_axes
from rlcourse.pictures.maps import check_table


def _check_2d(coder: TileCoder | Discretizer, kinds: tuple = (TileCoder,)) -> None:
    if not isinstance(coder, kinds):
        names = " or a ".join(kind.__name__ for kind in kinds)
        raise TypeError(f"`coder` must be a {names}, got {type(coder).__name__}")
    if coder.low.size != 2:
        raise ValueError(
            f"these pictures are of a 2-D box, got a coder of {coder.low.size} "
            f"dimensions"
        )


def _box_grid(
    coder: TileCoder | Discretizer, resolution: int, kinds: tuple = (TileCoder,)
):
    """A ``resolution`` x ``resolution`` grid over the 2-D box, and its points."""
    _check_2d(coder, kinds)
    xs = np.linspace(coder.low[0], coder.high[0], resolution)
    ys = np.linspace(coder.low[1], coder.high[1], resolution)
    return xs, ys, np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)


def _outline(box: TileCoder | Discretizer, **style: Any) -> Rectangle:
    """An unfilled rectangle around the 2-D ``box``, from its low to its high."""
    return Rectangle(
        (box.low[0], box.low[1]), *(box.high - box.low), fill=False, **style
    )


def shared_fraction(coder: TileCoder, obs: ArrayLike, points: ArrayLike) -> np.ndarray:
    """The fraction of ``obs``'s tiles that each of the ``(N, d)`` ``points`` shares.

    One semi-gradient update at ``obs`` moves the value of a point sharing
    ``k`` of its tiles by ``k / tilings`` of the move at ``obs`` (S&B 9.5.4).

    Example:
        >>> coder = TileCoder([0.0], [1.0], bins=4, tilings=4)
        >>> shared_fraction(coder, [0.5], np.array([[0.5], [0.6], [0.9]])).tolist()
        [1.0, 0.75, 0.0]
    """
    active = coder.indices(np.asarray(obs, dtype=np.float64))
    features = coder.indices(np.asarray(points, dtype=np.float64))
    return (features == active).mean(axis=-1)


def value_grid(
    weights: np.ndarray, coder: TileCoder | Discretizer, resolution: int = 60
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(xs, ys, values)``: ``max_a Q(s, a)`` on a regular grid over the 2-D box
    of a :class:`~rlcourse.core.tiles.TileCoder` and its ``weights``, or of a
    grid of bins (one tiling) and its Q-table; the values are indexed ``[y, x]``.

    Example:
        >>> coder = TileCoder([0.0, 0.0], [1.0, 1.0], bins=2, tilings=2)
        >>> xs, ys, v = value_grid(np.ones((coder.n_features, 3)), coder, 5)
        >>> v.shape, float(v.max())  # two tilings of weight 1
        ((5, 5), 2.0)
    """
    xs, ys, grid = _box_grid(coder, resolution, (TileCoder, Discretizer))
    if isinstance(coder, TileCoder):
        values = coder.value(weights, grid).max(axis=-1)
    else:  # each point's row of the table
        whose = f"for this grid of bins {coder.bins}"
        table = check_table(weights, coder.n_states, whose, name="weights")
        values = table[coder(grid)].max(axis=-1)
    return xs, ys, values.reshape(resolution, resolution)


def plot_tilings(
    coder: TileCoder,
    ax: Axes | None = None,
    tilings: Sequence[int] | None = None,
    names: Sequence[str] = ("x", "y"),
) -> Axes:
    """Draw each tiling's tile edges over the box, one colour per tiling.

    ``tilings`` picks which (default: all); ``names`` are the axis labels.

    Example:
        >>> coder = TileCoder([-1.2, -0.07], [0.6, 0.07], bins=4, tilings=4)
        >>> len(plot_tilings(coder).patches)  # each tiling's outline, and the box
        5
    """
    _check_2d(coder)
    ax = new_axes(ax, figsize=(5, 4))
    chosen = range(coder.tilings) if tilings is None else tilings
    colours = plt.cm.viridis(np.linspace(0, 0.9, coder.tilings))
    styles = ("-", "--", ":", "-.")  # tilings told apart without colour too
    for t in chosen:
        grid = coder.grids[t]
        colour, style = colours[t], styles[t % len(styles)]
        for x in grid.edges[0]:
            ax.axvline(x, color=colour, lw=0.8, alpha=0.8, ls=style)
        for y in grid.edges[1]:
            ax.axhline(y, color=colour, lw=0.8, alpha=0.8, ls=style)
        ax.add_patch(
            _outline(grid, edgecolor=colour, lw=1.2, ls=style, label=f"tiling {t}")
        )
    ax.add_patch(_outline(coder, lw=2, ls="--"))
    span = coder.high - coder.low
    ax.set_xlim(coder.low[0] - 0.15 * span[0], coder.high[0] + 0.1 * span[0])
    ax.set_ylim(coder.low[1] - 0.15 * span[1], coder.high[1] + 0.1 * span[1])
    ax.set(xlabel=names[0], ylabel=names[1])
    shown = len(chosen)
    return describe(
        ax,
        f"{shown} of {coder.tilings} tilings of {coder.bins[0]} x {coder.bins[1]} "
        f"tiles over {names[0]} and {names[1]}, each shifted by its own offset; "
        "the dashed box is the observation space",
    )


def plot_update_spread(
    coder: TileCoder,
    obs: ArrayLike,
    ax: Axes | None = None,
    resolution: int = 200,
    names: Sequence[str] = ("x", "y"),
) -> Axes:
    """A heat map of :func:`shared_fraction`: where one update at ``obs`` reaches."""
    xs, ys, grid = _box_grid(coder, resolution)
    ax = new_axes(ax, figsize=(5, 4))
    share = shared_fraction(coder, obs, grid).reshape(resolution, resolution)
    mesh = ax.pcolormesh(xs, ys, share, cmap="Blues", vmin=0, vmax=1, shading="auto")
    ax.plot(*np.asarray(obs, dtype=float), "x", color="crimson", ms=8)
    plt.colorbar(mesh, ax=ax, label="share of the update")
    ax.set(xlabel=names[0], ylabel=names[1])
    point = ", ".join(f"{v:.3g}" for v in np.asarray(obs, dtype=float))
    return describe(
        ax,
        f"where one update at ({point}) reaches with {coder.tilings} tiling(s) of "
        f"{coder.bins[0]} x {coder.bins[1]} tiles: it moves the value of "
        f"{(share > 0).mean():.0%} of the plotted box, fully where every tile "
        "is shared",
    )


def plot_value_map(
    weights: np.ndarray,
    coder: TileCoder,
    ax: Axes | None = None,
    resolution: int = 60,
    names: Sequence[str] = ("x", "y"),
) -> Axes:
    """Heat map of the cost-to-go ``-max_a Q(s, a)`` (Sutton & Barto, Figure 10.1)."""
    ax = new_axes(ax, figsize=(5, 4))
    xs, ys, values = value_grid(weights, coder, resolution)
    mesh = ax.pcolormesh(xs, ys, -values, cmap="magma_r", shading="auto")
    plt.colorbar(mesh, ax=ax, label="-max_a Q(s, a)")
    ax.set(xlabel=names[0], ylabel=names[1])
    return describe(
        ax,
        f"cost-to-go map over {names[0]} and {names[1]}: from "
        f"{0.0 - values.max():.1f} to {0.0 - values.min():.1f} steps",
    )
