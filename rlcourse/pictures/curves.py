"""The numbers behind a learning curve: rolling means (:func:`smooth`), thinned
for the screen (:func:`thin`: 200,000 episodes are more points than a figure has
pixels), both in :func:`curve_layers`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from rlcourse.core.validation import check_int

#: The most vertices a learning curve's layer gets (twice a wide figure's columns).
MAX_POINTS = 1000


def smooth(values: ArrayLike, window: int) -> np.ndarray:
    """Trailing rolling mean, with the same length as ``values`` (2-D: per row).

    Entry ``t`` is the mean of ``values[max(0, t - window + 1) : t + 1]``.

    Example:
        >>> smooth([[0, 2], [4, 4]], window=5).tolist()
        [[0.0, 1.0], [4.0, 4.0]]
    """
    window = check_int("window", window, minimum=1)
    values = np.asarray(values, dtype=np.float64)
    if values.ndim not in (1, 2):
        raise ValueError(f"`values` must be 1-D or 2-D, got shape {values.shape}")
    # With S the running sum (S[0] = 0), entry t is (S[t+1] - S[start]) / count.
    cumsum = np.cumsum(values, axis=-1)
    out = np.empty_like(cumsum)
    first = min(window, values.shape[-1])  # entries with a partial window
    out[..., :first] = cumsum[..., :first] / np.arange(1, first + 1)
    out[..., first:] = (cumsum[..., first:] - cumsum[..., :-first]) / window
    return out


class CurveLayers(NamedTuple):
    """The layers of :func:`~rlcourse.pictures.plots.plot_learning_curves`:
    ``(x, y)`` of the per-episode mean over seeds (``faint``) and of its
    rolling mean; ``(x, lower, upper)`` of the band over seeds (None for one)."""

    faint: tuple[np.ndarray, np.ndarray]
    mean: tuple[np.ndarray, np.ndarray]
    band: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    n_seeds: int


def curve_layers(
    returns: ArrayLike, window: int, *, max_points: int = MAX_POINTS
) -> CurveLayers:
    """The layers of a learning-curve plot, thinned to ``max_points`` after the
    rolling means (it changes what is drawn, never what is averaged); the band
    is the range of the seeds' rolling means.

    Example:
        >>> layers = curve_layers([[0.0, 2.0], [2.0, 4.0]], window=1)
        >>> layers.mean[1].tolist(), layers.band[1].tolist()
        ([1.0, 3.0], [0.0, 2.0])
    """
    returns = np.atleast_2d(np.asarray(returns, dtype=np.float64))
    if returns.ndim != 2 or returns.shape[1] == 0:
        raise ValueError(
            f"`returns` must have shape (n_seeds, episodes), got {returns.shape}"
        )
    n_seeds, episodes = returns.shape
    x = np.arange(1, episodes + 1, dtype=np.float64)
    mean = returns.mean(axis=0)
    rolling_mean = smooth(mean, window)
    faint_keep = thin(mean, max_points)
    mean_keep = thin(rolling_mean, max_points)
    spread = None
    if n_seeds > 1:  # the range of the seeds' rolling means
        rolling = smooth(returns, window)
        spread = _envelope(x, rolling.min(axis=0), rolling.max(axis=0), max_points)
    return CurveLayers(
        faint=(x[faint_keep], mean[faint_keep]),
        mean=(x[mean_keep], rolling_mean[mean_keep]),
        band=spread,
        n_seeds=n_seeds,
    )


def thin(values: ArrayLike, max_points: int = MAX_POINTS) -> np.ndarray:
    """Indices of the entries of ``values`` that a line of them needs on screen.

    What shows of a pixel column's many points is its lowest and highest, so
    ``max_points // 2`` buckets each keep their lowest and highest entry's
    index (increasing). Up to ``max_points`` entries are all kept.

    Example:
        >>> thin([0, 5, 1, 2, 9, 3], max_points=4).tolist()  # 2 buckets of 3
        [0, 1, 3, 4]
    """
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    size = _bucket_size(values.size, max_points)
    if size == 1:
        return np.arange(values.size)
    blocks = _blocks(values, size)
    start = np.arange(len(blocks))[:, None] * size
    keep = np.column_stack([blocks.argmin(axis=1), blocks.argmax(axis=1)])
    return np.unique(start + np.sort(keep, axis=1))


def _bucket_size(n: int, max_points: int) -> int:
    """Entries per bucket so that ``n`` entries make ``<= max_points // 2`` buckets."""
    max_points = check_int("max_points", max_points, minimum=2)
    if n <= max_points:
        return 1
    return -(-n // (max_points // 2))  # ceil(n / buckets)


def _blocks(values: np.ndarray, size: int) -> np.ndarray:
    """``values`` as rows of ``size``, the last row padded with its last entry."""
    rows = -(-values.size // size)
    padded = np.pad(values, (0, rows * size - values.size), mode="edge")
    return padded.reshape(rows, size)


def _envelope(
    x: np.ndarray, lower: np.ndarray, upper: np.ndarray, max_points: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A band's ``(x, lower, upper)``, each bucket one flat step of its extremes."""
    size = _bucket_size(len(x), max_points)
    if size == 1:
        return x, lower, upper
    first, last = _blocks(x, size)[:, 0], _blocks(x, size)[:, -1]
    low = _blocks(lower, size).min(axis=1)
    high = _blocks(upper, size).max(axis=1)
    return (
        np.column_stack([first, last]).reshape(-1),
        np.repeat(low, 2),
        np.repeat(high, 2),
    )
