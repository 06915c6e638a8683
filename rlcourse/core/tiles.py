"""Tile coding: many offset grids, so that what is learnt in one place spreads.

In a grid of bins (:class:`~rlcourse.core.discretization.Discretizer`) what is
learnt in one cell stays there. Tile coding (Sutton & Barto, 2nd ed., section
9.5.4) lays several grids, the *tilings*, over the same box, each shifted by a
fraction of a tile: an observation activates one tile per tiling, nearby
observations share most of them, and a value is the sum of the active tiles'
weights. Each tiling is a :class:`~rlcourse.core.discretization.Discretizer`
with one tile more per dimension than ``bins``, so the shifted grid still
covers the box; with ``tilings=1`` the tile coder *is* the grid of ``bins``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium.spaces import Space

from rlcourse.core.discretization import Discretizer
from rlcourse.core.validation import (
    MAX_TILINGS,
    check_bins,
    check_coder_size,
    check_int,
)


def asymmetric_offsets(tilings: int, n_dims: int) -> np.ndarray:
    """Each tiling's shift, as a fraction of a tile width, per dimension.

    The book's *asymmetric* offsets (S&B section 9.5.4, after Miller and Glanz
    1996): tiling ``t`` is shifted by ``(t * (2 i + 1)) mod tilings / tilings``
    tile widths in dimension ``i``, which spreads the tilings evenly.

    Example:
        >>> asymmetric_offsets(4, 2).tolist()
        [[0.0, 0.0], [0.25, 0.75], [0.5, 0.5], [0.75, 0.25]]
    """
    tilings = check_int("tilings", tilings, minimum=1, maximum=MAX_TILINGS)
    n_dims = check_int("n_dims", n_dims, minimum=1)
    displacement = 2 * np.arange(n_dims) + 1
    steps = np.outer(np.arange(tilings), displacement) % tilings
    return steps / tilings


class TileCoder:
    """Offset grids over a box: each observation activates one tile per tiling.

    Args:
        low, high: The box's bounds per dimension (``high > low``).
        bins: Tiles per dimension across the box, one int or one per dimension.
        tilings: How many offset grids, 1 to
            :data:`~rlcourse.core.validation.MAX_TILINGS`.

    Attributes:
        tile_width: ``(high - low) / bins`` per dimension.
        offsets: ``(tilings, n_dims)``; tiling ``t`` starts at ``low - offsets[t]``.
        grids: One :class:`Discretizer` per tiling.
        tiles_per_tiling, n_features: Tiles in one tiling, and in all of them.

    Example:
        >>> coder = TileCoder(low=[-1.2, -0.07], high=[0.6, 0.07], bins=8, tilings=4)
        >>> coder.n_features  # 4 tilings of 9 x 9 tiles
        324
        >>> coder.indices([-0.5, 0.0]).tolist()  # one feature in each tiling
        [31, 112, 193, 274]
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        bins: int | Sequence[int],
        tilings: int = 1,
    ) -> None:
        self.tilings = check_int("tilings", tilings, minimum=1, maximum=MAX_TILINGS)
        check_coder_size(check_bins(bins, n_dims=np.size(low)), self.tilings)
        box = Discretizer(low, high, bins)  # checks the box
        self.low, self.high, self.bins = box.low, box.high, box.bins
        self.tile_width = (box.high - box.low) / np.asarray(box.bins)
        self.offsets = asymmetric_offsets(self.tilings, box.low.size) * self.tile_width
        if self.tilings == 1:
            self.grids: tuple[Discretizer, ...] = (box,)
        else:
            tiles = np.asarray(box.bins) + 1
            self.grids = tuple(
                Discretizer(start, start + tiles * self.tile_width, tuple(tiles))
                for start in box.low - self.offsets
            )
        self.tiles_per_tiling = self.grids[0].n_states
        self.n_features = self.tilings * self.tiles_per_tiling

    @classmethod
    def from_space(
        cls,
        box: Space,
        bins: int | Sequence[int],
        tilings: int,
        low: Sequence[float | None] | None = None,
        high: Sequence[float | None] | None = None,
    ) -> TileCoder:
        """Tilings over a Gymnasium ``Box``, bounded as ``Discretizer.from_space`` is.

        Example:
            >>> import gymnasium as gym
            >>> space = gym.make("MountainCar-v0").observation_space
            >>> TileCoder.from_space(space, bins=12, tilings=16).n_features
            2704
        """
        grid = Discretizer.from_space(box, bins, low, high)
        return cls(grid.low, grid.high, grid.bins, tilings)

    def index(self, obs: Sequence[float] | np.ndarray) -> list[int]:
        """The active features of ONE observation, :meth:`indices` as a list of
        Python ints without making an array: the lean path for a loop.

        Example:
            >>> coder = TileCoder([0.0], [1.0], bins=2, tilings=2)
            >>> coder.index(np.array([0.9], dtype=np.float32))
            [1, 5]
        """
        return [
            t * self.tiles_per_tiling + grid.index(obs)
            for t, grid in enumerate(self.grids)
        ]

    def indices(self, obs: Sequence[float] | np.ndarray) -> np.ndarray:
        """The active feature of each tiling, int64 ``(tilings,)`` (or ``(N, tilings)``
        for a batch ``obs``): tiling ``t``'s start at ``t * tiles_per_tiling``.

        Example:
            >>> coder = TileCoder([0.0], [1.0], bins=2, tilings=2)
            >>> coder.indices(np.array([[0.1], [0.9]])).tolist()
            [[0, 3], [1, 5]]
        """
        columns = [
            t * self.tiles_per_tiling + np.asarray(grid(obs), dtype=np.int64)
            for t, grid in enumerate(self.grids)
        ]
        return np.stack(columns, axis=-1)

    def value(
        self, weights: np.ndarray, obs: Sequence[float] | np.ndarray
    ) -> np.ndarray:
        """The action values of ``obs``: the sum of its active tiles' weights
        ``(n_features, n_actions)``.

        Example:
            >>> coder = TileCoder([0.0], [1.0], bins=2, tilings=2)
            >>> w = np.arange(12.0).reshape(6, 2)
            >>> coder.value(w, [0.1]).tolist()  # rows 0 and 3
            [6.0, 8.0]
        """
        weights = np.asarray(weights)
        if weights.ndim != 2 or weights.shape[0] != self.n_features:
            raise ValueError(
                f"`weights` must have shape ({self.n_features}, n_actions), "
                f"got {weights.shape}"
            )
        return weights[self.indices(obs)].sum(axis=-2)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, TileCoder):
            return NotImplemented
        return self.tilings == other.tilings and self.grids[0] == other.grids[0]

    __hash__ = None  # type: ignore[assignment]  # mutable numpy attributes

    def __repr__(self) -> str:
        return (
            f"TileCoder(low={self.low.tolist()}, high={self.high.tolist()}, "
            f"bins={self.bins}, tilings={self.tilings})"
        )


def initial_weight(q_init: float, tilings: int) -> float:
    """The weight every feature starts at, so that each Q(s, a), the sum of
    ``tilings`` weights, starts at ``q_init`` (up to rounding).

    Example:
        >>> initial_weight(-8.0, 16), initial_weight(3.0, 1)
        (-0.5, 3.0)
    """
    return q_init / tilings


def tile_values(weights: np.ndarray, features: Sequence[int]) -> np.ndarray:
    """Q(s, .) of a state: the sum of its active ``features``' weights, per action,
    summed one tiling after the other as the fast engine does.

    Example:
        >>> w = np.arange(12.0).reshape(6, 2)
        >>> tile_values(w, [0, 3]).tolist()  # rows 0 and 3: [0 + 6, 1 + 7]
        [6.0, 8.0]
    """
    values = weights[features[0]].copy()
    for feature in features[1:]:
        values += weights[feature]
    return values


def semi_gradient_q_update(
    weights: np.ndarray,
    features: Sequence[int], action: int, reward: float,
    next_features: Sequence[int], terminated: bool,
    alpha: float, gamma: float,
) -> float:  # fmt: skip
    """One semi-gradient Q-learning update of the weights; return the TD error.

    With ``Q(s, a) = w_a . x(s)`` and binary features ``x(s)``, the gradient
    is ``x(s)``; the semi-gradient update (Sutton & Barto, 2nd ed., section
    10.1, equations 10.1-10.2, with Q-learning's max target) is::

        delta = r + gamma * (not terminated) * max_a' Q(s', a') - Q(s, a)
        w_a[f] += (alpha / tilings) * delta   for each active feature f of s

    Dividing by the tilings makes ``alpha`` move Q(s, a) by ``alpha * delta``,
    as in a table (S&B section 9.5.4); with one tiling this is
    :func:`rlcourse.core.update.q_update`. ``weights`` is updated in place.

    Example:
        >>> w = np.zeros((6, 2))
        >>> semi_gradient_q_update(w, [0, 3], 1, -1.0, [1, 5], False, 0.5, 1.0)
        -1.0
        >>> w[[0, 3], 1].tolist()  # each moved by (0.5 / 2) * -1
        [-0.25, -0.25]
        >>> float(tile_values(w, [0, 3])[1])  # Q(s, a) moved by 0.5 * -1
        -0.5
    """
    if terminated:
        target = reward
    else:
        target = reward + gamma * tile_values(weights, next_features).max()
    td_error = target - tile_values(weights, features)[action]
    step = alpha / len(features)
    for feature in features:
        weights[feature, action] += step * td_error
    return float(td_error)
