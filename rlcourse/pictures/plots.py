"""Plots for the course: learning curves, epsilon schedules, sweeps and TD errors.

Every function draws on the ``Axes`` it is given (a new one if ``ax`` is None)
and returns it, never calling ``plt.show()``. Categories differ by line style
or marker as well as colour, and each figure records its alt text. The maps
and histograms are importable from here too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.ticker import MaxNLocator
from matplotlib.typing import ColorType
from numpy.typing import ArrayLike

from rlcourse.core.config import QLearningConfig

# Re-exported: the notebooks import these from here.
from rlcourse.core.environments import (  # noqa: F401
    ACTION_NAMES,
    OBSERVATION_NAMES,
    reward_threshold,
)
from rlcourse.core.exploration import epsilon_schedule
from rlcourse.pictures.curves import curve_layers, smooth, thin
from rlcourse.pictures.figure_style import (  # noqa: F401
    LINESTYLES,
    MARKERS,
    colour,
    finish,
    line_width,
    new_axes,
    presentation,
)
from rlcourse.pictures.histograms import (  # noqa: F401
    plot_return_histogram,
    plot_state_histograms,
)
from rlcourse.pictures.maps import (  # noqa: F401
    plot_grid_values,
    plot_policy_map,
    plot_trajectory,
    plot_value_map,
)

if TYPE_CHECKING:  # training imports nothing from here; only for the hints
    from rlcourse.core.training import TrainingResult

_MEAN = "rlcourse-mean"  # the gid of the mean lines, to pick the next style
_BAND = "rlcourse-band"  # the gid of the bands: the first is named in the legend

#: What the band of :func:`plot_learning_curves` shows, in the legend.
BAND_LABEL = "band: range over seeds"

#: The most episode ticks on a learning curve's x axis (ten "200000" touch).
MAX_EPISODE_TICKS = 6


def threshold_line(ax: Axes, threshold: float | None) -> None:
    """A dashed, labelled "solved" line, drawn once on an Axes of several curves."""
    label = f"threshold {threshold:g}" if threshold is not None else None
    if threshold is not None and label not in [x.get_label() for x in ax.lines]:
        ax.axhline(threshold, color="black", ls="--", lw=line_width(1), label=label)


def plot_learning_curves(
    returns: ArrayLike | TrainingResult,
    ax: Axes | None = None,
    *,
    window: int = 100,
    label: str | None = None,
    color: ColorType | None = None,
    threshold: float | None = None,
) -> Axes:
    """Training returns over episodes, summarised over seeds.

    Draws the per-episode seed mean (faint), its rolling mean, and a band over
    the seeds' rolling means; long runs are thinned to 1,000 vertices
    (:func:`thin`). Each further call on one Axes takes the next colour and
    line style.

    Args:
        returns: ``(n_seeds, episodes)`` returns, or a
            :class:`~rlcourse.core.training.TrainingResult` (whose environment's
            ``reward_threshold`` is then the default ``threshold``).
        label, color: The mean line's legend label, and all layers' colour.
        window, threshold: Episodes in the rolling mean; the return of a dashed
            "solved" line.

    Example:
        >>> ax = plot_learning_curves([[0, 1, 2, 3], [2, 3, 4, 5]], window=2)
        >>> ax.lines[1].get_ydata().tolist()  # rolling mean of the seed mean
        [1.0, 1.5, 2.5, 3.5]
    """
    if hasattr(returns, "returns") and hasattr(returns, "env_id"):  # a result
        if threshold is None:
            threshold = reward_threshold(returns.env_id)
        returns = returns.returns
    values = np.atleast_2d(np.asarray(returns, dtype=np.float64))
    layers = curve_layers(values, window)
    ax = new_axes(ax)
    n_before = sum(line.get_gid() == _MEAN for line in ax.lines)
    color = colour(n_before) if color is None else color
    style = LINESTYLES[n_before % len(LINESTYLES)]
    ax.plot(*layers.faint, color=color, alpha=0.2, linewidth=line_width(0.8))
    n_seeds = layers.n_seeds
    seeds = f"{n_seeds} seed{'s' * (n_seeds > 1)}"
    if label is None:
        label = f"mean of {seeds}"
    ax.plot(
        *layers.mean,
        color=color,
        linestyle=style,
        linewidth=line_width(2),
        label=label,
        gid=_MEAN,
    )
    if layers.band is not None:
        named = any(c.get_gid() == _BAND for c in ax.collections)
        ax.fill_between(
            *layers.band,
            color=color,
            alpha=0.2,
            linewidth=0,
            label=None if named else BAND_LABEL,
            gid=_BAND,
        )
    threshold_line(ax, threshold)
    ax.xaxis.set_major_locator(
        MaxNLocator(nbins=MAX_EPISODE_TICKS - 1, steps=[1, 2, 5, 10], integer=True)
    )
    rolling = smooth(values, window)
    mean = layers.mean[1]
    text = (
        f"learning curves{'' if label.startswith('mean of') else ' ' + repr(label)} "
        f"of {seeds} over {rolling.shape[1]:,} episodes (rolling mean of {window}): "
        f"mean {mean[0]:.3g} at the first episode, {mean[-1]:.3g} at the last"
    )
    if n_seeds > 1:
        last = rolling[:, -1]
        text += (
            f" (seeds {last.min():.3g} to {last.max():.3g}; shaded: "
            f"{BAND_LABEL.removeprefix('band: ')})"
        )
    if threshold is not None:
        text += f"; threshold {threshold:g}"
    return finish(ax, "episode", f"return (rolling mean of {window})", text)


def plot_epsilon_schedules(
    schedules: Mapping[str, QLearningConfig | Sequence[float]], ax: Axes | None = None
) -> Axes:
    """Epsilon against episode for several schedules, each in its own line style.

    Args:
        schedules: Label -> a :class:`~rlcourse.core.config.QLearningConfig`,
            or the epsilons.

    Example:
        >>> ax = plot_epsilon_schedules({
        ...     "decay": QLearningConfig(episodes=50, epsilon_decay=0.9),
        ...     "fixed 0.5": [0.5] * 50,
        ... })
        >>> [(line.get_label(), line.get_linestyle()) for line in ax.lines]
        [('decay', '-'), ('fixed 0.5', '--')]
    """
    ax = new_axes(ax)
    parts = []
    for i, (name, given) in enumerate(schedules.items()):
        schedule = np.asarray(
            epsilon_schedule(given) if isinstance(given, QLearningConfig) else given,
            dtype=np.float64,
        )
        ax.plot(
            np.arange(len(schedule)),
            schedule,
            label=name,
            color=colour(i),
            linestyle=LINESTYLES[i % len(LINESTYLES)],
            linewidth=line_width(1.5),
        )
        parts.append(
            f"{name} from {schedule[0]:.3g} to {schedule[-1]:.3g} "
            f"over {len(schedule):,} episodes"
        )
    ax.set_ylim(-0.02, 1.02)
    return finish(ax, "episode", "epsilon", "epsilon schedules: " + "; ".join(parts))


def plot_sweep(
    labels: Sequence[str],
    seed_means: ArrayLike,
    ax: Axes | None = None,
    *,
    threshold: float | None = None,
) -> Axes:
    """Compare configurations: each seed as a dot, each mean as a bar marker.

    Args:
        labels, seed_means: One label per configuration; ``(n_configs, n_seeds)``,
            the greedy mean of each seed.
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
    ax = new_axes(ax)
    n_configs, n_seeds = seed_means.shape
    jitter = np.linspace(-0.15, 0.15, n_seeds) if n_seeds > 1 else np.zeros(1)
    for i, row in enumerate(seed_means):
        ax.plot(
            i + jitter,
            row,
            "o",
            color=colour(0),
            markeredgecolor="black",
            alpha=0.8,
            label="one seed (circle)" if i == 0 else None,
        )
        ax.plot(
            [i - 0.3, i + 0.3],
            [row.mean()] * 2,
            color="black",
            linewidth=line_width(2.5),
            label="mean over seeds (bar)" if i == 0 else None,
        )
    threshold_line(ax, threshold)
    ax.set_xticks(range(n_configs), labels)
    means = ", ".join(
        f"{n} {m:.3g}" for n, m in zip(labels, seed_means.mean(axis=1), strict=True)
    )
    text = f"greedy return of {n_seeds} seeds for {n_configs} settings; means: {means}"
    if threshold is not None:
        solved = (seed_means >= threshold).sum(axis=1)
        text += f"; seeds at or above the threshold {threshold:g}: " + ", ".join(
            f"{s}/{n_seeds}" for s in solved
        )
    return finish(ax, "", "greedy return", text)


def plot_td_errors(
    td_errors: ArrayLike, ax: Axes | None = None, *, window: int = 100
) -> Axes:
    """The size of the TD error over updates: each one faintly, and its rolling mean.

    Example:
        >>> ax = plot_td_errors([1.0, -1.0, 0.5, -0.5], window=2)
        >>> ax.lines[1].get_ydata().tolist()
        [1.0, 1.0, 0.75, 0.5]
    """
    size = np.abs(np.asarray(td_errors, dtype=np.float64).reshape(-1))
    rolling = smooth(size, window)
    ax = new_axes(ax)
    x = np.arange(1, size.size + 1)
    for values, width, alpha, label in (
        (size, 0.6, 0.25, None),
        (rolling, 2, 1.0, f"rolling mean of {window}"),
    ):
        keep = thin(values)
        ax.plot(
            x[keep],
            values[keep],
            color=colour(1),
            alpha=alpha,
            linewidth=line_width(width),
            label=label,
        )
    text = (
        f"size of the TD error over {size.size:,} updates: rolling mean of {window} "
        f"from {rolling[0]:.3g} to {rolling[-1]:.3g}, largest {size.max():.3g}"
    )
    return finish(ax, "update", "|TD error|", text)


def plot_alpha_sweep(
    alphas: Sequence[float],
    curves: Mapping[str, tuple[ArrayLike, ArrayLike]],
    ax: Axes | None = None,
) -> Axes:
    """Performance against the step size, as in Sutton & Barto's Figure 6.3.

    Args:
        alphas, curves: The step sizes (the x axis); ``{label: (means, standard
            errors)}`` per alpha, the bars 2 standard errors.

    Example:
        >>> ax = plot_alpha_sweep([0.5, 1.0], {"Sarsa": ([-30, -40], [1, 2])})
        >>> ax.get_xlabel()
        'step size alpha'
    """
    ax = new_axes(ax)
    parts = []
    for i, (label, (means, ses)) in enumerate(curves.items()):
        means, ses = np.asarray(means, float), np.asarray(ses, float)
        ax.errorbar(alphas, means, yerr=2 * ses, label=label, color=colour(i),
                    linestyle=LINESTYLES[i % len(LINESTYLES)],
                    marker=MARKERS[i % len(MARKERS)], linewidth=line_width(2),
                    capsize=3)  # fmt: skip
        parts.append(f"{label} from {means[0]:.3g} to {means[-1]:.3g}")
    text = (
        f"mean return per episode against alpha from {alphas[0]:g} to "
        f"{alphas[-1]:g} (bars: 2 standard errors): " + "; ".join(parts)
    )
    return finish(ax, "step size alpha", "mean return per episode", text)
