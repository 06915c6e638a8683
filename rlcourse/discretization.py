"""Turning a continuous observation into a row of the Q-table.

A Q-table needs a finite set of states, but CartPole and MountainCar observe
real numbers. A :class:`Discretizer` cuts each dimension of the box
``[low, high]`` into equal bins and numbers the resulting grid cells
``0 .. n_states - 1`` in row-major order, so that each observation maps to one
row of a 2-D ``(n_states, n_actions)`` table.

Two details matter:

* Values below ``low`` or above ``high`` belong in the *edge* bins. The common
  idiom ``np.digitize(x, np.linspace(low, high, n)) - 1`` returns ``-1`` below
  the range, and ``-1`` silently indexes the *last* bin. The seed tutorial
  clips the result to ``0 .. n - 1``, which avoids that, but its ``n`` edges
  make only ``n - 1`` bins across the range: its last index holds nothing but
  values at or above ``high`` (notebook 04 checks this).
* A dimension with a single bin carries no information and is ignored.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np
from gymnasium.spaces import Box, Space

from rlcourse.validation import check_bins


class Discretizer:
    """Uniform bins over a box, giving one flat state index per observation.

    Dimension ``i`` is split into ``bins[i]`` equal bins over
    ``[low[i], high[i]]``. A value ``x`` falls into bin number
    ``#{interior edges <= x}``, so a value exactly on an edge belongs to the
    bin above it, ``low`` itself is in bin 0, ``high`` itself is in the last
    bin, and anything outside the box lands in the nearest edge bin.

    Args:
        low: Lower bound of each dimension.
        high: Upper bound of each dimension; must exceed ``low``.
        bins: One int for every dimension, or one int per dimension (>= 1).

    Attributes:
        low: The lower bounds, as a float64 array.
        high: The upper bounds, as a float64 array.
        bins: The number of bins per dimension, as a tuple of ints.
        shape: The grid's shape (the same tuple as ``bins``).
        n_states: The number of grid cells, ``prod(bins)``.
        edges: One float64 array per dimension holding its ``bins[i] - 1``
            interior edges.

    Example:
        >>> disc = Discretizer(low=[-1.0, 0.0], high=[1.0, 10.0], bins=(2, 5))
        >>> disc.n_states, disc.shape
        (10, (2, 5))
        >>> disc([0.5, 3.0])  # row 1 of 2, column 1 of 5 -> 1 * 5 + 1
        6
        >>> disc([-99.0, 99.0])  # outside the box: the edge bins, never a wrap
        4
        >>> disc(np.array([[0.5, 3.0], [-0.5, 9.9]])).tolist()
        [6, 4]
    """

    def __init__(
        self,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        bins: int | Sequence[int],
    ) -> None:
        low = np.asarray(low, dtype=np.float64).reshape(-1)
        high = np.asarray(high, dtype=np.float64).reshape(-1)
        if low.shape != high.shape:
            raise ValueError(
                f"`low` and `high` must have the same length, got {low.size} "
                f"and {high.size}"
            )
        if low.size == 0:
            raise ValueError("`low` and `high` must have at least one dimension")
        bad = ~(np.isfinite(low) & np.isfinite(high))
        if bad.any():
            raise ValueError(
                f"`low` and `high` must be finite, but dimensions "
                f"{np.flatnonzero(bad).tolist()} are not: low={low.tolist()}, "
                f"high={high.tolist()}"
            )
        if np.any(high <= low):
            dims = np.flatnonzero(high <= low).tolist()
            raise ValueError(
                f"`high` must be greater than `low` in every dimension; "
                f"dimensions {dims} have low={low[dims].tolist()}, "
                f"high={high[dims].tolist()}"
            )
        self.low = low
        self.high = high
        self.bins = check_bins(bins, n_dims=low.size)
        self.shape = self.bins
        self.n_states = math.prod(self.bins)
        self.edges = tuple(
            np.linspace(lo, hi, n + 1)[1:-1]
            for lo, hi, n in zip(low, high, self.bins, strict=True)
        )
        # Plain Python copies for the scalar path: bisect on a list of floats is
        # about ten times faster than numpy on a single 4-number observation.
        self._edge_lists = [edges.tolist() for edges in self.edges]
        self._strides = _row_major_strides(self.bins)

    @classmethod
    def from_space(
        cls,
        box: Space,
        bins: int | Sequence[int],
        low: Sequence[float | None] | None = None,
        high: Sequence[float | None] | None = None,
    ) -> Discretizer:
        """Build a discretizer whose bounds come from a Gymnasium ``Box``.

        ``low`` and ``high`` replace the box's bounds; an entry of ``None``
        keeps the box's own bound for that dimension. Infinite bounds that are
        not replaced are refused, naming the dimensions that need one.

        Args:
            box: A ``gymnasium.spaces.Box`` observation space.
            bins: One int for every dimension, or one per dimension.
            low: Optional lower bounds overriding ``box.low``.
            high: Optional upper bounds overriding ``box.high``.

        Returns:
            The discretizer.

        Raises:
            TypeError: If ``box`` is not a ``Box``.
            ValueError: If a bound stays infinite, or the lengths differ.

        Example:
            >>> import gymnasium as gym
            >>> space = gym.make("MountainCar-v0").observation_space
            >>> Discretizer.from_space(space, bins=20).n_states
            400
        """

        if not isinstance(box, Box):
            raise TypeError(
                f"`box` must be a gymnasium.spaces.Box, got {type(box).__name__}: "
                f"{box!r}"
            )
        n_dims = int(np.prod(box.shape))
        lows = _override(box.low.reshape(-1), low, "low", n_dims)
        highs = _override(box.high.reshape(-1), high, "high", n_dims)
        infinite = np.flatnonzero(~(np.isfinite(lows) & np.isfinite(highs)))
        if infinite.size:
            raise ValueError(
                f"The observation space {box} has infinite bounds in dimensions "
                f"{infinite.tolist()}; pass finite `low` and `high` for them "
                f"(for example low=[...], high=[...] with a number at each of "
                f"those positions)"
            )
        return cls(lows, highs, bins)

    def indices(self, obs: Sequence[float] | np.ndarray) -> np.ndarray:
        """Return the bin number in each dimension (a batch gives one row each).

        Example:
            >>> Discretizer([0.0], [1.0], bins=4).indices([0.3]).tolist()
            [1]
        """
        obs = self._check(obs)
        columns = [
            np.searchsorted(edges, obs[..., i], side="right")
            for i, edges in enumerate(self.edges)
        ]
        return np.stack(columns, axis=-1).astype(np.int64)

    def __call__(self, obs: Sequence[float] | np.ndarray) -> int | np.ndarray:
        """Return the flat state index of one observation, or of a batch.

        Args:
            obs: One observation of shape ``(d,)``, or a batch ``(N, d)``.

        Returns:
            An ``int`` for one observation, an int64 array of shape ``(N,)``
            for a batch.

        Raises:
            ValueError: If the shape does not match or a value is NaN.
        """
        obs = self._check(obs)
        if obs.ndim == 2:
            return self.indices(obs) @ np.asarray(self._strides, dtype=np.int64)
        values = obs.tolist()
        state = 0
        for x, edges, stride in zip(
            values, self._edge_lists, self._strides, strict=True
        ):
            state += bisect.bisect_right(edges, x) * stride
        return state

    def index(self, obs: Sequence[float] | np.ndarray) -> int:
        """The flat state index of ONE observation: the lean path for a loop.

        The same number as ``self(obs)``, computed in plain Python (about
        a microsecond for CartPole's four numbers): no array is made, and
        each value is placed by a binary search among its dimension's edges.

        Raises:
            ValueError: If ``obs`` has the wrong length or holds NaN.

        Example:
            >>> disc = Discretizer(low=[-1.0, 0.0], high=[1.0, 10.0], bins=(2, 5))
            >>> disc.index(np.array([0.5, 3.0], dtype=np.float32))
            6
        """
        values = obs.tolist() if isinstance(obs, np.ndarray) else list(obs)
        if len(values) != len(self._strides) or not isinstance(values[0], float):
            state = self(obs)  # unusual input: the checked path explains it
            if not isinstance(state, int):
                raise ValueError(f"`obs` must be one observation, got {obs!r}")
            return state
        state = 0
        for x, edges, stride in zip(
            values, self._edge_lists, self._strides, strict=True
        ):
            if x != x:
                raise ValueError(f"`obs` contains NaN, which has no bin: {obs!r}")
            state += bisect.bisect_right(edges, x) * stride
        return state

    def _check(self, obs) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim not in (1, 2) or obs.shape[-1] != self.low.size:
            raise ValueError(
                f"`obs` must have shape ({self.low.size},) or (N, {self.low.size}), "
                f"got shape {obs.shape}"
            )
        if np.isnan(obs).any():
            raise ValueError(f"`obs` contains NaN, which has no bin: {obs!r}")
        return obs

    def __repr__(self) -> str:
        return (
            f"Discretizer(low={self.low.tolist()}, high={self.high.tolist()}, "
            f"bins={self.bins})"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Discretizer):
            return NotImplemented
        return (
            self.bins == other.bins
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )

    __hash__ = None  # type: ignore[assignment]  # mutable numpy attributes


def _row_major_strides(shape: tuple[int, ...]) -> tuple[int, ...]:
    """Strides of a C-ordered grid, counted in cells: ``(2, 3, 4) -> (12, 4, 1)``."""
    strides = []
    step = 1
    for n in reversed(shape):
        strides.append(step)
        step *= n
    return tuple(reversed(strides))


def _override(bounds: np.ndarray, given, name: str, n_dims: int) -> np.ndarray:
    """Replace entries of ``bounds`` by the non-None entries of ``given``."""
    result = bounds.astype(np.float64)
    if given is None:
        return result
    given = list(np.atleast_1d(np.asarray(given, dtype=object)))
    if len(given) != n_dims:
        raise ValueError(
            f"`{name}` must have one entry per dimension ({n_dims}), got "
            f"{len(given)}: {given}"
        )
    for i, value in enumerate(given):
        if value is not None:
            result[i] = float(value)
    return result
