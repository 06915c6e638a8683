"""Turning a continuous observation into a row of the Q-table.

CartPole and MountainCar observe real numbers. A :class:`Discretizer` cuts
each dimension of the box ``[low, high]`` into equal bins and numbers the grid
cells ``0 .. n_states - 1`` in row-major order: one row of the Q-table each.

Values outside the box belong in the *edge* bins. The idiom
``np.digitize(x, np.linspace(low, high, n)) - 1`` gives ``-1`` below the range,
which silently indexes the *last* bin (notebook 04 shows it).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np
from gymnasium.spaces import Box, Space

from rlcourse.core.validation import check_bins, check_coder_size


class Discretizer:
    """Uniform bins over a box, giving one flat state index per observation.

    A value ``x`` falls into bin ``#{interior edges <= x}``: on an edge, the bin
    above; ``high``, the last bin; outside the box, the nearest edge bin.

    Args:
        low, high: The box's bounds per dimension (finite, ``high > low``).
        bins: One int for every dimension, or one int per dimension (>= 1), no
            more than float64 edges can cut the range into, nor memory allows.

    Attributes:
        low, high: The bounds, as float64 arrays.
        bins, shape: The bins per dimension (the grid's shape), a tuple of ints.
        n_states: The number of grid cells, ``prod(bins)``.
        edges: Per dimension, a float64 array of its ``bins[i] - 1`` interior edges.

    Example:
        >>> disc = Discretizer(low=[-1.0, 0.0], high=[1.0, 10.0], bins=(2, 5))
        >>> disc([0.5, 3.0])  # row 1 of 2, column 1 of 5 -> 1 * 5 + 1
        6
        >>> disc([-99.0, 99.0])  # outside the box: the edge bins, never a wrap
        4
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
        self.low, self.high = low, high
        self.bins = check_bins(bins, n_dims=low.size)
        check_coder_size(self.bins)  # before the edges take the memory
        self.shape = self.bins
        self.n_states = math.prod(self.bins)
        self.edges = tuple(
            _interior_edges(lo, hi, n, i)
            for i, (lo, hi, n) in enumerate(zip(low, high, self.bins, strict=True))
        )
        # Plain lists for the scalar path: bisect beats numpy on one observation.
        self._edge_lists = [edges.tolist() for edges in self.edges]
        self._strides = row_major_strides(self.bins)

    @classmethod
    def from_space(
        cls,
        box: Space,
        bins: int | Sequence[int],
        low: Sequence[float | None] | None = None,
        high: Sequence[float | None] | None = None,
    ) -> Discretizer:
        """Build a discretizer whose bounds come from a Gymnasium ``Box``,
        replaced by ``low`` and ``high`` where not None (and finite).

        Example:
            >>> Discretizer.from_space(Box(-1.0, 1.0, shape=(2,)), bins=20).n_states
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
        """The flat state index of one observation ``(d,)`` (an int), or of a
        batch ``(N, d)`` (an int64 ``(N,)`` array)."""
        obs = self._check(obs)
        if obs.ndim == 2:
            return self.indices(obs) @ np.asarray(self._strides, dtype=np.int64)
        return self.index(obs)

    def index(self, obs: Sequence[float] | np.ndarray) -> int:
        """The flat state index of ONE observation: ``self(obs)`` in plain Python,
        the lean path for a loop.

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
        try:
            for x, edges, stride in zip(
                values, self._edge_lists, self._strides, strict=True
            ):
                if x != x:
                    raise ValueError(f"`obs` contains NaN, which has no bin: {obs!r}")
                state += bisect.bisect_right(edges, x) * stride
        except TypeError:  # a value that is no number: the check names it
            self._check(obs)
            raise
        return state

    def _check(self, obs) -> np.ndarray:
        obs = np.asarray(obs)
        if obs.dtype.kind not in "biuf":  # np.asarray(["0.5"], float) is 0.5
            raise TypeError(
                f"`obs` must hold real numbers, got {obs!r} (dtype {obs.dtype})"
            )
        obs = obs.astype(np.float64, copy=False)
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


def _interior_edges(low: float, high: float, bins: int, dim: int) -> np.ndarray:
    """The ``bins - 1`` edges of equal bins, refused unless strictly increasing."""
    with np.errstate(over="ignore", invalid="ignore"):  # NaN is refused below
        cuts = np.linspace(low, high, bins + 1)
    if not (cuts[1:] > cuts[:-1]).all():
        raise ValueError(
            f"`bins`={bins} in dimension {dim} does not cut low={low!r}, "
            f"high={high!r} into strictly increasing float64 edges (they would "
            f"repeat, or overflow): use fewer bins, or a range of finite width "
            f"wide enough for them"
        )
    return cuts[1:-1]


def row_major_strides(shape: tuple[int, ...]) -> tuple[int, ...]:
    """Strides of a C-ordered grid, counted in cells: ``(2, 3, 4) -> (12, 4, 1)``."""
    return tuple(math.prod(shape[i + 1 :]) for i in range(len(shape)))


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
