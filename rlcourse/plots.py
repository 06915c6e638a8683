"""Plots for the course: learning curves, state histograms, value and policy maps.

Every function draws on the Matplotlib ``Axes`` it is given (or on a new one
when ``ax`` is None) and returns that ``Axes``, so that plots can be combined
in one figure. None of them calls ``plt.show()`` or changes ``rcParams``.
The numbers behind a learning curve, its rolling means and its thinning to
the pixels it covers, are pure functions in :mod:`rlcourse.curves`
(``plots.smooth`` is the same function). The explorer's figure,
redrawn at every slider change, has its own module,
:mod:`rlcourse.experiment_figure`.

Example (``matplotlib.use("Agg")`` draws without a display, as in tests):
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import numpy as np
    >>> returns = np.arange(12.0).reshape(2, 6)  # 2 seeds x 6 episodes
    >>> ax = plot_learning_curves(returns, window=3, threshold=5)
    >>> ax.get_xlabel()
    'episode'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from rlcourse.curves import MAX_POINTS, curve_layers, smooth, thin

# The environments' facts live with the environments; these names stay
# importable from here, where the notebooks have always found them.
from rlcourse.environments import (  # noqa: F401
    ACTION_DELTAS,
    ACTION_NAMES,
    OBSERVATION_NAMES,
)


def _axes(ax):
    """Return ``ax``, or the Axes of a new figure when it is None."""
    if ax is None:
        _, ax = plt.subplots()
    return ax


def _threshold_line(ax, threshold) -> None:
    """A dashed "solved" line, drawn once even when several curves share ax."""
    label = f"threshold {threshold:g}" if threshold is not None else None
    if threshold is not None and label not in [x.get_label() for x in ax.lines]:
        ax.axhline(
            threshold,
            color="green",
            linestyle="--",
            linewidth=1,
            label=label,
        )


def plot_learning_curves(
    returns,
    ax=None,
    *,
    window: int = 100,
    label: str | None = None,
    color=None,
    threshold: float | None = None,
    band: str = "minmax",
    max_points: int = MAX_POINTS,
):
    """Training returns over episodes, summarised over seeds.

    Three layers: the per-episode mean over seeds (faint), its rolling mean
    (a line), and a band spanning the seeds' own rolling means (their min to
    max, or the mean +/- one standard deviation). A run longer than
    ``max_points`` episodes is thinned to the pixels it covers first (see
    :func:`thin`): 200,000 episodes draw as fast as 1,000 and look the same.

    Args:
        returns: An ``(n_seeds, episodes)`` array (1-D means one seed), or a
            :class:`~rlcourse.training.TrainingResult`; for a result the
            threshold defaults to the environment's ``reward_threshold``.
        ax: The Axes to draw on; None makes a new figure.
        window: Episodes in the rolling mean.
        label: Legend label of the mean line.
        color: Colour of all three layers.
        threshold: Draws a dashed "solved" line at this return.
        band: ``"minmax"`` or ``"std"``.
        max_points: The most vertices of each layer, an int >= 2.

    Returns:
        The Axes.

    Example:
        >>> ax = plot_learning_curves([[0, 1, 2, 3], [2, 3, 4, 5]], window=2)
        >>> ax.lines[1].get_ydata().tolist()  # rolling mean of the seed mean
        [1.0, 1.5, 2.5, 3.5]
    """
    if hasattr(returns, "returns") and hasattr(returns, "env_id"):
        if threshold is None:
            from rlcourse.environments import reward_threshold

            threshold = reward_threshold(returns.env_id)
        returns = returns.returns
    layers = curve_layers(returns, window, band=band, max_points=max_points)
    ax = _axes(ax)
    (faint,) = ax.plot(*layers.faint, color=color, alpha=0.2, linewidth=0.8)
    color = faint.get_color()
    if label is None:
        n_seeds = layers.n_seeds
        label = f"mean of {n_seeds} seed{'s' * (n_seeds > 1)}"
    ax.plot(*layers.mean, color=color, linewidth=2, label=label)
    if layers.band is not None:
        ax.fill_between(*layers.band, color=color, alpha=0.2, linewidth=0)
    _threshold_line(ax, threshold)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"return (rolling mean of {window})")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_return_histogram(
    returns, ax=None, *, bins: int = 30, label: str | None = None, color=None
):
    """A histogram of episode returns, with the mean marked by a line.

    Example:
        >>> ax = plot_return_histogram([10.0, 12.0, 20.0], bins=5)
        >>> ax.lines[0].get_xdata()[0]  # the mean
        14.0
    """
    returns = np.asarray(returns, dtype=np.float64).reshape(-1)
    ax = _axes(ax)
    _, _, patches = ax.hist(returns, bins=bins, color=color, alpha=0.6, label=label)
    mean = float(returns.mean())
    ax.axvline(
        mean,
        color=patches[0].get_facecolor() if color is None else color,
        linestyle="--",
        linewidth=2,
        label=f"mean {mean:.1f}",
    )
    ax.set_xlabel("return")
    ax.set_ylabel("episodes")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_epsilon_schedules(schedules: Mapping[str, object], ax=None):
    """Epsilon against episode for several schedules.

    Args:
        schedules: Label -> a :class:`~rlcourse.config.QLearningConfig`
            (its schedule is computed) or an array of epsilons.
        ax: The Axes to draw on; None makes a new figure.

    Example:
        >>> from rlcourse.config import QLearningConfig
        >>> ax = plot_epsilon_schedules({
        ...     "decay": QLearningConfig(episodes=50, epsilon_decay=0.9),
        ...     "fixed 0.5": [0.5] * 50,
        ... })
        >>> [line.get_label() for line in ax.lines]
        ['decay', 'fixed 0.5']
    """
    from rlcourse.config import QLearningConfig
    from rlcourse.exploration import epsilon_schedule

    ax = _axes(ax)
    for name, schedule in schedules.items():
        if isinstance(schedule, QLearningConfig):
            schedule = epsilon_schedule(schedule)
        schedule = np.asarray(schedule, dtype=np.float64)
        ax.plot(np.arange(len(schedule)), schedule, label=name)
    ax.set_xlabel("episode")
    ax.set_ylabel("epsilon")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_state_histograms(
    observations,
    discretizer=None,
    axes=None,
    *,
    names: Sequence[str] | None = None,
    limits: Sequence[tuple[float, float] | None] | None = None,
    bins: int = 50,
    color=None,
    label: str | None = None,
) -> np.ndarray:
    """One histogram per observation dimension, with the bin edges drawn over it.

    Args:
        observations: Visited observations, shape ``(N, d)``.
        discretizer: If given, its bounds (black) and interior bin edges
            (grey) are drawn on each histogram.
        axes: ``d`` Axes to draw on; None makes a new figure with a row.
        names: A title for each dimension.
        limits: Per dimension, a ``(low, high)`` pair drawn as red dashed
            lines (for example where the episode terminates), or None.
        bins: Histogram bins (only for drawing; not the discretizer's).
        color: Colour of the histograms.
        label: Legend label of the histograms; call again on the same
            ``axes`` to overlay another set of observations (densities are
            drawn, so sets of different sizes compare).

    Returns:
        The array of Axes.

    Example:
        >>> from rlcourse.discretization import Discretizer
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
    for i, ax in enumerate(axes):
        ax.hist(
            observations[:, i],
            bins=bins,
            density=True,
            color=color,
            alpha=0.55,
            label=label,
        )
        if discretizer is not None:
            for bound in (discretizer.low[i], discretizer.high[i]):
                ax.axvline(bound, color="black", linewidth=1.2)
            for edge in discretizer.edges[i]:
                ax.axvline(edge, color="grey", linewidth=0.8, alpha=0.8)
        if limits is not None and limits[i] is not None:
            for limit in limits[i]:
                ax.axvline(limit, color="red", linestyle="--", linewidth=1.2)
        ax.set_title(names[i] if names is not None else f"dimension {i}")
        ax.set_yticks([])
    return axes


def _grid(values: np.ndarray, discretizer, dims: tuple[int, int]) -> np.ndarray:
    """Reshape per-state values to the grid; average away dims not plotted."""
    grid = values.reshape(discretizer.shape)
    others = tuple(i for i in range(grid.ndim) if i not in dims)
    if others:
        grid = grid.mean(axis=others)
    if dims[0] > dims[1]:
        grid = grid.T
    return grid


def _extent(discretizer, dims):
    i, j = dims
    return (
        discretizer.low[i],
        discretizer.high[i],
        discretizer.low[j],
        discretizer.high[j],
    )


def _check_table(q, discretizer) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[0] != discretizer.n_states:
        raise ValueError(
            f"`q` must have shape ({discretizer.n_states}, n_actions) for this "
            f"discretizer, got {q.shape}"
        )
    return q


def plot_value_map(q, discretizer, ax=None, *, dims=(0, 1), names=None):
    """A heatmap of the state value ``max_a Q(s, a)`` over two dimensions.

    The x axis is ``dims[0]`` and the y axis ``dims[1]``, each spanning the
    discretizer's bounds. Cells never updated (all Q-values still exactly 0)
    are left blank. With more than two dimensions the others are averaged.

    Example:
        >>> from rlcourse.discretization import Discretizer
        >>> disc = Discretizer([0, 0], [1, 1], bins=(3, 2))
        >>> q = np.arange(12.0).reshape(6, 2)
        >>> ax = plot_value_map(q, disc, names=("x", "y"))
        >>> ax.images[0].get_array().shape  # rows are y, columns are x
        (2, 3)
    """
    q = _check_table(q, discretizer)
    dims = tuple(dims)
    value = q.max(axis=1)
    if len(discretizer.shape) == 2:
        value = np.where((q == 0).all(axis=1), np.nan, value)
    grid = _grid(value, discretizer, dims)
    ax = _axes(ax)
    image = ax.imshow(
        np.ma.masked_invalid(grid.T),
        origin="lower",
        aspect="auto",
        extent=_extent(discretizer, dims),
        cmap="viridis",
        interpolation="nearest",
    )
    ax.figure.colorbar(image, ax=ax, label="max over actions of Q")
    names = names or (f"dimension {dims[0]}", f"dimension {dims[1]}")
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    return ax


def plot_policy_map(
    q, discretizer, ax=None, *, action_names=None, names=None, dims=(0, 1)
):
    """The greedy action of every cell of a 2-D grid, one colour per action.

    Cells whose Q-values are all exactly 0 were never updated: they are
    shown in light grey as "unvisited" rather than as a fake action 0.

    Example:
        >>> from rlcourse.discretization import Discretizer
        >>> disc = Discretizer([0, 0], [1, 1], bins=2)
        >>> q = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0], [3.0, 1.0]])
        >>> ax = plot_policy_map(q, disc, action_names=("left", "right"))
        >>> [t.get_text() for t in ax.get_legend().get_texts()]
        ['left', 'right', 'unvisited']
    """
    q = _check_table(q, discretizer)
    dims = tuple(dims)
    if len(discretizer.shape) != 2:
        raise ValueError(
            f"plot_policy_map needs a 2-D discretizer, got shape {discretizer.shape}"
        )
    n_actions = q.shape[1]
    action_names = action_names or [f"action {a}" for a in range(n_actions)]
    greedy = q.argmax(axis=1).astype(np.float64)
    greedy[(q == 0).all(axis=1)] = n_actions  # the "unvisited" category
    grid = _grid(greedy, discretizer, dims)
    colours = [plt.get_cmap("tab10")(a) for a in range(n_actions)] + ["#dddddd"]
    ax = _axes(ax)
    ax.imshow(
        grid.T,
        origin="lower",
        aspect="auto",
        extent=_extent(discretizer, dims),
        cmap=ListedColormap(colours),
        vmin=-0.5,
        vmax=n_actions + 0.5,
        interpolation="nearest",
    )
    labels = list(action_names) + ["unvisited"]
    handles = [
        Patch(color=c, label=lab) for c, lab in zip(colours, labels, strict=True)
    ]
    ax.legend(handles=handles, loc="upper left", fontsize="small", framealpha=0.8)
    names = names or (f"dimension {dims[0]}", f"dimension {dims[1]}")
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    return ax


def plot_trajectory(observations, ax=None, **kwargs):
    """Draw a 2-D path of observations, marking its start and its end.

    Extra keyword arguments go to ``ax.plot`` (colour, label, ...).

    Example:
        >>> ax = plot_trajectory([[0.0, 0.0], [0.5, 0.1], [0.4, 0.3]])
        >>> ax.lines[0].get_xdata().tolist()
        [0.0, 0.5, 0.4]
    """
    path = np.asarray(observations, dtype=np.float64)
    if path.ndim != 2 or path.shape[1] != 2:
        raise ValueError(f"`observations` must have shape (T, 2), got {path.shape}")
    ax = _axes(ax)
    kwargs.setdefault("color", "white")
    kwargs.setdefault("linewidth", 1.5)
    (line,) = ax.plot(path[:, 0], path[:, 1], **kwargs)
    colour = line.get_color()
    ax.plot(*path[0], marker="o", color=colour, markeredgecolor="black")
    ax.plot(*path[-1], marker="*", markersize=12, color=colour, markeredgecolor="black")
    return ax


def plot_grid_values(
    q,
    grid_shape: tuple[int, int],
    ax=None,
    *,
    arrows: bool = True,
    env_id: str | None = None,
    action_deltas: Sequence[tuple[int, int]] | None = None,
):
    """Values of a grid world as a heatmap, with the greedy action as arrows.

    Args:
        q: The Q-table, ``(rows * cols, n_actions)``; state ``s`` is the cell
            ``divmod(s, cols)``.
        grid_shape: ``(rows, cols)``, e.g. ``(4, 4)`` for FrozenLake's 4x4 map
            or ``(4, 12)`` for CliffWalking.
        ax: The Axes to draw on; None makes a new figure.
        arrows: Draw the greedy action of every cell that has been updated.
        env_id: ``"FrozenLake-v1"`` or ``"CliffWalking-v1"``: gives each
            action's move (the two number their actions differently).
        action_deltas: Instead of ``env_id``, each action's ``(d_row, d_col)``.

    Example:
        >>> q = np.zeros((4, 4))
        >>> q[0, 2] = 1.0  # in the top-left cell, "right" is best
        >>> ax = plot_grid_values(q, (2, 2), env_id="FrozenLake-v1")
        >>> ax.collections[-1].U.tolist()  # one arrow, pointing right (+1 column)
        [1.0]
    """
    q = np.asarray(q, dtype=np.float64)
    rows, cols = grid_shape
    if q.ndim != 2 or q.shape[0] != rows * cols:
        raise ValueError(
            f"`q` must have shape ({rows * cols}, n_actions) for a {rows}x{cols} "
            f"grid, got {q.shape}"
        )
    ax = _axes(ax)
    image = ax.imshow(q.max(axis=1).reshape(rows, cols), cmap="viridis")
    ax.figure.colorbar(image, ax=ax, label="max over actions of Q")
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    if arrows:
        if action_deltas is None:
            if env_id not in ACTION_DELTAS:
                raise ValueError(
                    f"Arrows need each action's move: pass `env_id` (one of "
                    f"{sorted(ACTION_DELTAS)}) or `action_deltas`, got "
                    f"env_id={env_id!r}"
                )
            action_deltas = ACTION_DELTAS[env_id]
        if len(action_deltas) != q.shape[1]:
            raise ValueError(
                f"`action_deltas` must have one move per action ({q.shape[1]}), "
                f"got {len(action_deltas)}"
            )
        visited = np.flatnonzero((q != 0).any(axis=1))
        rows_, cols_ = np.divmod(visited, cols)
        moves = np.asarray(action_deltas, dtype=np.float64)[q[visited].argmax(axis=1)]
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
        )
    return ax


def plot_sweep(
    labels: Sequence[str], seed_means, ax=None, *, threshold: float | None = None
):
    """Compare configurations: each seed as a dot, each mean as a bar marker.

    Args:
        labels: One label per configuration.
        seed_means: ``(n_configs, n_seeds)``: the greedy mean of each seed.
        ax: The Axes to draw on; None makes a new figure.
        threshold: Draws a dashed "solved" line at this return.

    Example:
        >>> ax = plot_sweep(["a", "b"], [[1.0, 3.0], [5.0, 5.0]], threshold=4)
        >>> [t.get_text() for t in ax.get_xticklabels()]
        ['a', 'b']
    """
    seed_means = np.asarray(seed_means, dtype=np.float64)
    if seed_means.ndim != 2 or seed_means.shape[0] != len(labels):
        raise ValueError(
            f"`seed_means` must have shape ({len(labels)}, n_seeds), got "
            f"{seed_means.shape}"
        )
    ax = _axes(ax)
    n_configs, n_seeds = seed_means.shape
    jitter = np.linspace(-0.15, 0.15, n_seeds) if n_seeds > 1 else np.zeros(1)
    for i, row in enumerate(seed_means):
        ax.plot(
            i + jitter,
            row,
            "o",
            color="tab:blue",
            alpha=0.6,
            label="one seed" if i == 0 else None,
        )
        ax.plot(
            [i - 0.3, i + 0.3],
            [row.mean()] * 2,
            color="black",
            linewidth=2.5,
            label="mean over seeds" if i == 0 else None,
        )
    _threshold_line(ax, threshold)
    ax.set_xticks(range(n_configs), labels)
    ax.set_ylabel("greedy return")
    ax.legend(loc="best", fontsize="small")
    return ax


def plot_td_errors(
    td_errors, ax=None, *, window: int = 100, max_points: int = MAX_POINTS
):
    """The size of the TD error over updates: each one faintly, and its rolling mean.

    Both lines are thinned to ``max_points`` vertices (see :func:`thin`).

    Example:
        >>> ax = plot_td_errors([1.0, -1.0, 0.5, -0.5], window=2)
        >>> ax.lines[1].get_ydata().tolist()
        [1.0, 1.0, 0.75, 0.5]
    """
    size = np.abs(np.asarray(td_errors, dtype=np.float64).reshape(-1))
    rolling = smooth(size, window)
    ax = _axes(ax)
    x = np.arange(1, size.size + 1)
    keep = thin(size, max_points)
    ax.plot(x[keep], size[keep], color="tab:orange", alpha=0.25, linewidth=0.6)
    keep = thin(rolling, max_points)
    ax.plot(
        x[keep],
        rolling[keep],
        color="tab:orange",
        linewidth=2,
        label=f"rolling mean of {window}",
    )
    ax.set_xlabel("update")
    ax.set_ylabel("|TD error|")
    ax.legend(loc="best", fontsize="small")
    return ax
