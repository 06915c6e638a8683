"""Tile coding: many offset grids, so that what is learnt in one place spreads.

A grid of bins (:class:`~rlcourse.discretization.Discretizer`) gives each
observation one cell, and what the agent learns there stays there: a cell
next door learns nothing from it. Tile coding (Sutton & Barto, 2nd edition,
section 9.5.4) lays several such grids, the *tilings*, over the same box,
each shifted by a fraction of a tile. An observation falls into one tile of
every tiling, so it activates ``tilings`` features at once, and two nearby
observations share most of them. The value of a state is the sum of the
weights of its active tiles, one per tiling.

How the tilings are shifted matters. Shifting every dimension by the same
amount (the "uniform" offset) makes the tilings line up along the diagonal.
The book recommends *asymmetric* offsets instead: tiling ``t`` is displaced
by ``t * (1, 3, 5, ...)`` in units of ``tile width / tilings`` (one odd
number per dimension), wrapped to less than one tile width, which spreads
the tilings evenly in every direction (section 9.5.4, after Miller and
Glanz 1996; the book suggests a power of two at least four times the
number of dimensions for ``tilings``).

Each tiling here is itself a :class:`~rlcourse.discretization.Discretizer`:
one tile more per dimension than ``bins``, so that the shifted grid still
covers the whole box, and values outside the box fall into the edge tiles,
as in a grid of bins. With ``tilings=1`` there is no shift and no extra
tile: the tile coder *is* the grid of ``bins``.

(Over 300 lines: about two thirds are docstrings with runnable examples, as
tile coding is notebook 07's new idea.)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium.spaces import Space

from rlcourse.discretization import Discretizer
from rlcourse.validation import check_int

__all__ = [
    "TileCoder",
    "asymmetric_offsets",
    "initial_weight",
    "semi_gradient_q_update",
    "tile_values",
]


def asymmetric_offsets(tilings: int, n_dims: int) -> np.ndarray:
    """Each tiling's shift, as a fraction of a tile width, per dimension.

    Tiling ``t`` is shifted by ``(t * (2 i + 1)) mod tilings / tilings``
    tile widths in dimension ``i``: the displacement vector (1, 3, 5, ...)
    of Sutton & Barto, section 9.5.4.

    Args:
        tilings: The number of tilings (>= 1).
        n_dims: The number of dimensions (>= 1).

    Returns:
        A float64 array of shape ``(tilings, n_dims)`` with values in [0, 1).

    Example:
        >>> asymmetric_offsets(4, 2).tolist()
        [[0.0, 0.0], [0.25, 0.75], [0.5, 0.5], [0.75, 0.25]]
    """
    tilings = check_int("tilings", tilings, minimum=1)
    n_dims = check_int("n_dims", n_dims, minimum=1)
    displacement = 2 * np.arange(n_dims) + 1
    steps = np.outer(np.arange(tilings), displacement) % tilings
    return steps / tilings


class TileCoder:
    """Offset grids over a box: each observation activates one tile per tiling.

    Args:
        low: Lower bound of each dimension.
        high: Upper bound of each dimension; must exceed ``low``.
        bins: Tiles per dimension across the box, one int or one per dimension.
        tilings: How many offset grids (>= 1). With 1, this is exactly the
            grid ``Discretizer(low, high, bins)``.

    Attributes:
        tilings: The number of tilings.
        tile_width: The width of one tile in each dimension, ``(high - low) / bins``.
        offsets: Each tiling's shift in each dimension, in the observation's
            units, shape ``(tilings, n_dims)``; tiling ``t`` starts at
            ``low - offsets[t]``.
        grids: One :class:`Discretizer` per tiling.
        tiles_per_tiling: The number of tiles in one tiling.
        n_features: The number of weights per action, ``tilings * tiles_per_tiling``.

    Example:
        >>> coder = TileCoder(low=[-1.2, -0.07], high=[0.6, 0.07], bins=8, tilings=4)
        >>> coder.n_features  # 4 tilings of 9 x 9 tiles
        324
        >>> coder.indices([-0.5, 0.0]).tolist()  # one feature in each tiling
        [31, 112, 193, 274]
        >>> TileCoder([0.0], [1.0], bins=4).indices([0.3]).tolist()  # one grid
        [1]
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        bins: int | Sequence[int],
        tilings: int = 1,
    ) -> None:
        box = Discretizer(low, high, bins)  # checks the box and the bins
        self.tilings = check_int("tilings", tilings, minimum=1)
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
        """Tilings over a Gymnasium ``Box``, with bounds as for a grid of bins.

        The box is the one :meth:`Discretizer.from_space
        <rlcourse.discretization.Discretizer.from_space>` would cut into
        ``bins``: the space's own bounds, replaced by ``low`` and ``high``
        where given (infinite bounds must be replaced).

        Example:
            >>> import gymnasium as gym
            >>> space = gym.make("MountainCar-v0").observation_space
            >>> TileCoder.from_space(space, bins=12, tilings=16).n_features
            2704
        """
        grid = Discretizer.from_space(box, bins, low, high)
        return cls(grid.low, grid.high, grid.bins, tilings)

    def index(self, obs: Sequence[float] | np.ndarray) -> list[int]:
        """The active features of ONE observation: the lean path for a loop.

        The same numbers as ``self.indices(obs)``, as a list of Python ints,
        computed with each tiling's :meth:`Discretizer.index
        <rlcourse.discretization.Discretizer.index>` (no array is made).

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
        """The active feature of each tiling: distinct, one per tiling.

        Tiling ``t``'s features are numbered ``t * tiles_per_tiling`` to
        ``(t + 1) * tiles_per_tiling - 1``, so no two tilings share one.

        Args:
            obs: One observation ``(d,)``, or a batch ``(N, d)``.

        Returns:
            An int64 array of shape ``(tilings,)``, or ``(N, tilings)``.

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
        """The action values of ``obs``: the sum of its active tiles' weights.

        Args:
            weights: An array of shape ``(n_features, n_actions)``.
            obs: One observation.

        Returns:
            One value per action, ``weights[indices(obs)].sum(axis=0)``.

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
    """The weight every feature starts at, so that each Q(s, a) starts at ``q_init``.

    A value is the sum of ``tilings`` weights, so each starts at
    ``q_init / tilings`` (Q then starts at ``q_init`` up to rounding; exactly,
    for ``q_init = 0`` and for one tiling).

    Example:
        >>> initial_weight(-8.0, 16), initial_weight(3.0, 1)
        (-0.5, 3.0)
    """
    return q_init / tilings


def tile_values(weights: np.ndarray, features: Sequence[int]) -> np.ndarray:
    """Q(s, .) of a state: the sum of its active features' weights, per action.

    The sum runs over the features in order, one tiling after the other
    (the fast engine adds them in the same order, so both round alike).

    Args:
        weights: The weights, shape ``(n_features, n_actions)``.
        features: The state's active features, one per tiling
            (:meth:`TileCoder.index`).

    Returns:
        A new float64 array of shape ``(n_actions,)``.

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
    features: Sequence[int],
    action: int,
    reward: float,
    next_features: Sequence[int],
    terminated: bool,
    alpha: float,
    gamma: float,
) -> float:
    """One semi-gradient Q-learning update of the weights, in place.

    With linear values ``Q(s, a) = w_a . x(s)`` and binary features
    ``x(s)`` (one active tile per tiling), the gradient of ``Q(s, a)`` with
    respect to ``w_a`` is ``x(s)``. The semi-gradient update (Sutton & Barto,
    2nd edition, section 10.1, equations 10.1-10.2, with Q-learning's max target) is::

        delta = r + gamma * (not terminated) * max_a' Q(s', a') - Q(s, a)
        w_a[f] += (alpha / tilings) * delta   for each active feature f of s

    Dividing by the number of tilings makes ``alpha`` mean what it means in a
    table: a step of ``alpha`` moves Q(s, a) by ``alpha * delta`` (S&B
    section 9.5.4). With one tiling this is exactly
    :func:`rlcourse.update.q_update`: each state activates one feature, its
    row of the table.

    Args:
        weights: ``(n_features, n_actions)``, updated in place.
        features: The active features of ``s``.
        action: The action ``a`` taken.
        reward: The reward ``r``.
        next_features: The active features of ``s'``.
        terminated: True if ``s'`` is terminal (no bootstrap).
        alpha: The step size, divided among the tilings.
        gamma: The discount factor.

    Returns:
        The TD error ``delta`` before the update.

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
