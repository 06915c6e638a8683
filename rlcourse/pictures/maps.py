"""Maps of a learned table: values, greedy actions, and paths over the state space.

Values are coloured on viridis, cells never updated in grey or blank;
greedy actions are written as letters, so the map reads without colour.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import ListedColormap
from matplotlib.image import AxesImage
from matplotlib.patches import Patch
from numpy.typing import ArrayLike

from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import ACTION_DELTAS
from rlcourse.pictures.descriptions import describe
from rlcourse.pictures.figure_style import colour, legible, new_axes, text_points

#: The colour of cells never updated (all Q-values still exactly 0).
UNVISITED = "#dddddd"
#: A policy map of more cells than this shows hatch patterns, not letters.
MAX_LETTERS = 400
#: The hatch pattern of each action on a policy map too fine for letters.
HATCHES = ("//", "..", "\\\\", "xx", "--", "++")


def _grid_image(
    ax: Axes | None,
    values: np.ndarray,
    discretizer: Discretizer,
    names: Sequence[str] | None,
    **style: Any,
) -> tuple[Axes, np.ndarray, AxesImage, str]:
    """Draw per-state ``values`` over dimensions 0 and 1 (others averaged): the
    Axes, the grid, its image and the alt text's "a 3 by 2 grid of x (x) and y (y)"."""
    grid = values.reshape(discretizer.shape)
    if grid.ndim > 2:
        grid = grid.mean(axis=tuple(range(2, grid.ndim)))
    low, high = discretizer.low, discretizer.high
    ax = new_axes(ax)
    image = ax.imshow(
        grid.T,
        origin="lower",
        aspect="auto",
        extent=(float(low[0]), float(high[0]), float(low[1]), float(high[1])),
        interpolation="nearest",
        **style,
    )
    names = names or ("dimension 0", "dimension 1")
    ax.set(xlabel=names[0], ylabel=names[1])
    columns, rows = grid.shape
    where = f"a {columns} by {rows} grid of {names[0]} (x) and {names[1]} (y)"
    return ax, grid, image, where


def check_table(q: ArrayLike, n_states: int, whose: str, name: str = "q") -> np.ndarray:
    """``q`` as a table of ``n_states`` rows, else a ValueError naming ``name``."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[0] != n_states:
        raise ValueError(
            f"`{name}` must have shape ({n_states}, n_actions) {whose}, got {q.shape}"
        )
    return q


def _colorbar(
    ax: Axes, image: ScalarMappable, label: str = "max over actions of Q"
) -> None:
    bar = ax.figure.colorbar(image, ax=ax, label=label)
    legible(bar.ax)
    bar.ax.yaxis.label.set_fontsize(text_points(ax.figure))


def plot_value_map(
    q: ArrayLike,
    discretizer: Discretizer,
    ax: Axes | None = None,
    *,
    names: Sequence[str] | None = None,
) -> Axes:
    """A heatmap of the state value ``max_a Q(s, a)`` over the first two
    dimensions (x, y), the others averaged; cells never updated (all Q 0) are
    left blank.

    Example:
        >>> disc = Discretizer([0, 0], [1, 1], bins=(3, 2))
        >>> q = np.arange(12.0).reshape(6, 2)
        >>> ax = plot_value_map(q, disc, names=("x", "y"))
        >>> ax.images[0].get_array().shape  # rows are y, columns are x
        (2, 3)
    """
    q = check_table(q, discretizer.n_states, "for this discretizer")
    value = q.max(axis=1)
    if len(discretizer.shape) == 2:
        value = np.where((q == 0).all(axis=1), np.nan, value)
    ax, grid, image, where = _grid_image(ax, value, discretizer, names, cmap="viridis")
    _colorbar(ax, image)
    shown = grid[np.isfinite(grid)]
    span = f"from {shown.min():.3g} to {shown.max():.3g}" if shown.size else "empty"
    describe(
        ax,
        f"value map: max over actions of Q on {where}, {span}; "
        f"{int(np.isnan(grid).sum())} cells never updated",
    )
    return legible(ax)


def plot_policy_map(
    q: ArrayLike,
    discretizer: Discretizer,
    ax: Axes | None = None,
    *,
    action_names: Sequence[str] | None = None,
    names: Sequence[str] | None = None,
) -> Axes:
    """The greedy action of every cell of a 2-D grid, written as a letter: the
    first of its last word ("push left" is L); cells never updated are grey.

    Example:
        >>> disc = Discretizer([0, 0], [1, 1], bins=2)
        >>> q = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0], [3.0, 1.0]])
        >>> ax = plot_policy_map(q, disc, action_names=("left", "right"))
        >>> sorted(t.get_text() for t in ax.texts)  # a letter per visited cell
        ['L', 'L', 'R']
    """
    q = check_table(q, discretizer.n_states, "for this discretizer")
    if len(discretizer.shape) != 2:
        raise ValueError(
            f"plot_policy_map needs a 2-D discretizer, got shape {discretizer.shape}"
        )
    n_actions = q.shape[1]
    action_names = list(action_names or [f"action {a}" for a in range(n_actions)])
    letters = _letters(action_names)
    greedy = q.argmax(axis=1).astype(np.float64)
    greedy[(q == 0).all(axis=1)] = n_actions  # the "unvisited" category
    colours = ListedColormap([colour(a) for a in range(n_actions)] + [UNVISITED])
    ax, grid, image, where = _grid_image(
        ax, greedy, discretizer, names, cmap=colours, vmin=-0.5, vmax=n_actions + 0.5
    )
    left, right, bottom, top = image.get_extent()
    columns, rows = grid.shape
    width, height = (right - left) / columns, (top - bottom) / rows
    x = left + (np.arange(columns) + 0.5) * width  # the cells' centres
    y = bottom + (np.arange(rows) + 0.5) * height
    hatched = columns * rows > MAX_LETTERS  # letters no longer fit their cells
    hatches = [HATCHES[a % len(HATCHES)] for a in range(n_actions)]
    if not hatched:
        for (i, j), action in np.ndenumerate(grid):
            if action < n_actions:
                ax.text(x[i], y[j], letters[int(action)], ha="center", va="center")
    else:  # a hatch pattern per action
        levels = np.arange(n_actions + 2) - 0.5
        ax.contourf(x, y, grid.T, levels, colors="none", hatches=[*hatches, ""])
    handles = [
        Patch(
            facecolor=colour(a),
            hatch=hatches[a] if hatched else None,  # the patch shows the hatch
            label=name if hatched else f"{letters[a]}: {name}",
        )
        for a, name in enumerate(action_names)
    ]
    handles.append(Patch(facecolor=UNVISITED, label="unvisited (blank)"))
    ax.legend(handles=handles, loc="upper left", framealpha=0.8)
    counts = [int((grid == a).sum()) for a in range(n_actions + 1)]
    describe(
        ax,
        f"policy map: greedy action on {where}; cells per action: "
        + ", ".join(f"{n}: {c}" for n, c in zip(action_names, counts, strict=False))
        + f"; {counts[-1]} unvisited",
    )
    return legible(ax)


def _letters(action_names: Sequence[str]) -> list[str]:
    """One glyph per action: the first letter of its last word, else its number."""
    letters = [
        name.split()[-1][0].upper() if name.split() else "" for name in action_names
    ]
    if len(set(letters)) < len(letters) or "" in letters:
        return [str(a) for a in range(len(action_names))]
    return letters


def plot_trajectory(
    observations: ArrayLike, ax: Axes | None = None, **kwargs: Any
) -> Axes:
    """Draw a 2-D path of observations (``kwargs`` go to ``ax.plot``), start o, end *.

    Example:
        >>> ax = plot_trajectory([[0.0, 0.0], [0.5, 0.1], [0.4, 0.3]])
        >>> ax.lines[0].get_xdata().tolist()
        [0.0, 0.5, 0.4]
    """
    path = np.asarray(observations, dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != 2:
        raise ValueError(f"`observations` must have shape (T, 2), got {path.shape}")
    ax = new_axes(ax)
    kwargs = {"color": "white", "linewidth": 1.5, **kwargs}
    (line,) = ax.plot(path[:, 0], path[:, 1], **kwargs)
    colour_ = line.get_color()
    ax.plot(*path[0], marker="o", color=colour_, markeredgecolor="black")
    ax.plot(
        *path[-1], marker="*", markersize=12, color=colour_, markeredgecolor="black"
    )
    describe(
        ax,
        f"a path of {len(path)} observations from ({path[0, 0]:.3g}, "
        f"{path[0, 1]:.3g}) (circle) to ({path[-1, 0]:.3g}, {path[-1, 1]:.3g}) (star)",
    )
    return legible(ax)


def plot_grid_values(
    q: ArrayLike,
    grid_shape: tuple[int, int],
    ax: Axes | None = None,
    *,
    env_id: str | None = None,
) -> Axes:
    """Values of a grid world as a heatmap, with the greedy action as arrows.

    Cells never updated (every Q exactly 0) are grey: a terminal cell
    (CliffWalking's goal, FrozenLake's holes), one never entered (the cliff),
    or one not reached yet. Drawn at 0 they would look like the best cells of
    a world of negative values.

    Args:
        q: ``(rows * cols, n_actions)``; state ``s`` is the cell ``divmod(s, cols)``.
        grid_shape: ``(rows, cols)``, e.g. ``(4, 12)`` for CliffWalking.
        env_id: Gives each action's move (FrozenLake and CliffWalking differ).

    Example:
        >>> q = np.zeros((4, 4))
        >>> q[0, 2] = 1.0  # in the top-left cell, "right" is best
        >>> ax = plot_grid_values(q, (2, 2), env_id="FrozenLake-v1")
        >>> ax.collections[-1].U.tolist()  # one arrow, pointing right (+1 column)
        [1.0]
    """
    rows, cols = grid_shape
    q = check_table(q, rows * cols, f"for a {rows}x{cols} grid")
    ax = new_axes(ax)
    values = q.max(axis=1)
    updated = (q != 0).any(axis=1)
    shown = np.ma.masked_where(~updated, values).reshape(rows, cols)
    image = ax.imshow(shown, cmap=mpl.colormaps["viridis"].with_extremes(bad=UNVISITED))
    if not updated.any():  # nothing to colour: a scale around 0
        image.set_clim(-1, 1)
    _colorbar(ax, image, "max over actions of Q\n(grey: never updated)")
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    visited = np.flatnonzero(updated)
    rows_, cols_ = np.divmod(visited, cols)
    moves = _deltas(q, env_id)[q[visited].argmax(axis=1)]
    # angles="xy": arrows follow the data axes, whose rows grow downwards.
    ax.quiver(
        cols_,
        rows_,
        moves[:, 1],
        moves[:, 0],
        angles="xy",
        scale_units="xy",
        scale=1 / 0.6,
        pivot="middle",
        color="white",
        edgecolor="black",
        linewidth=0.5,
    )
    start = float(values[0]) if values.size else float("nan")
    span = (
        f"from {values[updated].min():.3g} to {values[updated].max():.3g}"
        if updated.any()
        else "nowhere updated"
    )
    describe(
        ax,
        f"grid values of a {rows} by {cols} grid world: max over actions of Q "
        f"{span} (top-left cell {start:.3g}); {len(visited)} cells updated, "
        f"{rows * cols - len(visited)} never updated (grey); arrows show the "
        "greedy move",
    )
    return legible(ax)


def _deltas(q: np.ndarray, env_id: str | None) -> np.ndarray:
    """Each action's ``(d_row, d_col)`` in ``env_id``, one per column of ``q``."""
    if env_id not in ACTION_DELTAS:
        raise ValueError(
            f"Arrows need each action's move: pass `env_id` (one of "
            f"{sorted(ACTION_DELTAS)}), got env_id={env_id!r}"
        )
    if len(ACTION_DELTAS[env_id]) != q.shape[1]:
        raise ValueError(
            f"`q` must have one column per action of {env_id} "
            f"({len(ACTION_DELTAS[env_id])}), got {q.shape[1]}"
        )
    return np.asarray(ACTION_DELTAS[env_id], dtype=np.float64)
