"""Checks for user input, with messages that name the argument, value and range.

A typo such as ``alpha=10`` should fail at once with a sentence a student can
act on, not deep inside training.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Sequence
from typing import Any, cast

import numpy as np
from gymnasium import spaces

#: The largest int numba's compiled loops (and a numpy int64) can hold.
INT64_MAX = 2**63 - 1


def _ints(minimum: int, maximum: int | None) -> str:
    """The ints allowed, as a reader wants them: ``int in [1, 2**63 - 1]``."""
    if maximum is None:
        return f"int >= {minimum}"
    top = "2**63 - 1" if maximum == INT64_MAX else f"{maximum:_}"
    return f"int in [{minimum}, {top}]"


def _interval(low: float, high: float, low_open: bool, high_open: bool) -> str:
    """An interval in the usual notation: ``(0, 1]``."""
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def check_int(name: str, value: Any, minimum: int, maximum: int | None = None) -> int:
    """Return ``value`` as an int, or raise naming ``name`` unless it is an int
    from ``minimum`` to ``maximum`` (None: no top).

    Example:
        >>> check_int("steps", 2**63, minimum=1, maximum=INT64_MAX)
        Traceback (most recent call last):
        ...
        ValueError: `steps` must be an int in [1, 2**63 - 1], got 9223372036854775808
    """
    allowed = _ints(minimum, maximum)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(
            f"`{name}` must be an {allowed}, got {value!r} ({type(value).__name__})"
        )
    number = int(value)
    if number < minimum or (maximum is not None and number > maximum):
        raise ValueError(f"`{name}` must be an {allowed}, got {value!r}")
    return number


def check_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, or raise naming ``name`` unless it lies from
    ``low`` to ``high`` (either end excluded if ``low_open``, ``high_open``).

    Example:
        >>> check_range("alpha", 0, 0, 1, low_open=True)
        Traceback (most recent call last):
        ...
        ValueError: `alpha` must be in (0, 1], got 0
    """
    interval = _interval(low, high, low_open, high_open)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(
            f"`{name}` must be a number in {interval}, got {value!r} "
            f"({type(value).__name__})"
        )
    number = float(value)
    below = number <= low if low_open else number < low
    above = number >= high if high_open else number > high
    if below or above or number != number:  # number != number catches NaN
        raise ValueError(f"`{name}` must be in {interval}, got {value!r}")
    return number


def check_bins(bins: Any, n_dims: int | None = None) -> tuple[int, ...]:
    """Return ``bins`` (one int for all ``n_dims`` dimensions, or one int per
    dimension) as a tuple of ints >= 1; ``n_dims`` None accepts any length.

    Example:
        >>> check_bins(3, n_dims=2)
        (3, 3)
    """
    given = bins
    if isinstance(bins, numbers.Integral):
        bins = (bins,) * (1 if n_dims is None else n_dims)
    try:
        bins = tuple(bins)
    except TypeError:
        bins = ()
    ints = all(
        isinstance(b, numbers.Integral) and not isinstance(b, bool) for b in bins
    )
    if not bins or not ints:
        raise TypeError(f"`bins` must be an int or a sequence of ints, got {given!r}")
    if any(b < 1 for b in bins):
        raise ValueError(f"`bins` must hold ints >= 1, got {given!r}")
    if n_dims is not None and len(bins) != n_dims:
        raise ValueError(
            f"`bins` must have one entry per dimension ({n_dims}), got "
            f"{len(bins)}: {bins!r}"
        )
    return tuple(int(b) for b in bins)


@dataclasses.dataclass(frozen=True)
class Interval:
    """The allowed values of one numeric field, as data: the config's checks,
    the explorer's sliders and the tests' bad inputs read them.

    Attributes:
        name: The field's name, quoted in error messages.
        kind: ``int`` (from an included ``low``) or ``float``, the type stored.
        low, high: The ends, or None for none.
        low_open, high_open: Whether ``low``, ``high`` are excluded.

    Example:
        >>> alpha = Interval("alpha", float, 0, 1, low_open=True)
        >>> str(alpha), alpha.check(np.float64(0.5))
        ('(0, 1]', 0.5)
    """

    name: str
    kind: type
    low: float | None
    high: float | None
    low_open: bool = False
    high_open: bool = False

    def __post_init__(self) -> None:
        if self.kind is int and (self.low is None or self.low_open):
            raise ValueError(f"an int field needs an included `low`, got {self!r}")

    def _ends(self) -> tuple:
        """:func:`check_int`'s ends, or :func:`check_range`'s (None: infinite)."""
        if self.kind is int:
            top = None if self.high is None else int(self.high) - self.high_open
            return int(cast(float, self.low)), top
        low = -math.inf if self.low is None else self.low
        high = math.inf if self.high is None else self.high
        return (
            low,
            high,
            self.low_open or self.low is None,
            self.high_open or self.high is None,
        )

    def check(self, value: Any) -> int | float:
        """Return ``value`` as ``kind``, or raise naming the field and the range."""
        if self.kind is int:
            return check_int(self.name, value, *self._ends())
        low, high, low_open, high_open = self._ends()
        return check_range(self.name, value, low, high,
                           low_open=low_open, high_open=high_open)  # fmt: skip

    def __str__(self) -> str:
        return _ints(*self._ends()) if self.kind is int else _interval(*self._ends())


#: The largest Q-tables :func:`rlcourse.train` allocates (and :func:`rlcourse.load`
#: reads), over all seeds, unless ``max_table_bytes=None``.
MAX_TABLE_BYTES = 2 * 1024**3

#: The most episodes a config may ask for: one seed's per-episode arrays
#: (3 x 8 bytes an episode, 1.2 GB) stay within :data:`MAX_TABLE_BYTES`.
MAX_EPISODES = 50_000_000

#: The most tilings a config may ask for.
MAX_TILINGS = 1024


def table_shape(
    observation_space: spaces.Space,
    action_space: spaces.Space,
    bins: int | Sequence[int] | None = None,
    tilings: int = 1,
) -> tuple[int, int]:
    """The ``(n_states, n_actions)`` of a Q-table for these spaces, or an error.

    A row per state of a ``Discrete`` space (no ``bins``), per cell of a
    ``Box``'s grid, or with ``tilings > 1`` per feature of a
    :class:`~rlcourse.core.tiles.TileCoder`; actions ``Discrete`` from 0.

    Example:
        >>> table_shape(spaces.Box(-1, 1, shape=(2,)), spaces.Discrete(3), (4, 5))
        (20, 3)
    """
    n_actions = check_action_space(action_space)  # tilings come checked (the config's)
    if isinstance(observation_space, spaces.Discrete):
        if tilings > 1:
            raise ValueError(
                f"`tilings`={tilings} was given, but the observation space "
                f"{observation_space!r} is already discrete; tile coding needs a "
                f"Box: use tilings=1"
            )
        if bins is not None:
            raise ValueError(
                f"`bins`={bins!r} was given, but the observation space "
                f"{observation_space!r} is already discrete; use bins=None"
            )
        return int(observation_space.n), n_actions
    if not isinstance(observation_space, spaces.Box):
        raise TypeError(
            f"Tabular Q-learning needs a Discrete or Box observation space, got "
            f"{observation_space!r}"
        )
    if bins is None:
        raise ValueError(
            f"The observation space {observation_space!r} is continuous, so it "
            f"needs `bins` (and finite `low`/`high` where the space has none)"
        )
    n_dims = math.prod(observation_space.shape)
    bins = check_bins(bins, n_dims=n_dims)
    if tilings == 1:
        return math.prod(bins), n_actions
    return tilings * math.prod(b + 1 for b in bins), n_actions


def check_action_space(action_space: spaces.Space) -> int:
    """The number of actions, refusing anything but a ``Discrete`` space from 0."""
    if not isinstance(action_space, spaces.Discrete):
        raise TypeError(
            f"Tabular Q-learning needs a Discrete action space, got {action_space!r}"
        )
    if int(action_space.start) != 0:
        raise TypeError(
            f"The action space {action_space!r} starts at {action_space.start}; "
            f"only spaces starting at 0 are supported"
        )
    return int(action_space.n)


def format_bytes(n_bytes: int) -> str:
    """A size in the binary unit that reads best.

    Example:
        >>> format_bytes(3 * 2**29), format_bytes(100)
        ('1.5 GiB', '100.0 bytes')
    """
    units = ("bytes", "KiB", "MiB", "GiB", "TiB")
    power = min(4, (int(n_bytes).bit_length() - 1) // 10) if n_bytes >= 1 else 0
    return f"{n_bytes / 1024**power:.1f} {units[power]}"


#: The memory of one interior edge of a Discretizer (or a tiling): 8 bytes in
#: its float64 array, 32 in the list ``index`` searches, 8 for ``np.linspace``.
EDGE_BYTES = 48


def coder_edges(bins: Sequence[int], tilings: int = 1) -> int:
    """The interior edges a Discretizer (``tilings=1``) or a TileCoder holds.

    A grid of ``bins`` has ``bins[i] - 1`` per dimension; a tile coder keeps
    that grid and ``tilings`` grids of ``bins[i] + 1`` tiles (``bins[i]`` edges).

    Example:
        >>> coder_edges((10, 20)), coder_edges((10, 20), tilings=4)
        (28, 148)
    """
    edges = sum(b - 1 for b in bins)
    return edges + tilings * sum(bins) if tilings > 1 else edges


def coder_bytes(
    observation_space: spaces.Space, bins: int | Sequence[int] | None, tilings: int = 1
) -> int:
    """The memory of the Discretizer or TileCoder of ``bins`` (0: Discrete space)."""
    if not isinstance(observation_space, spaces.Box):
        return 0
    bins = check_bins(bins, n_dims=math.prod(observation_space.shape))
    return EDGE_BYTES * coder_edges(bins, tilings)


def check_coder_size(bins: Sequence[int], tilings: int = 1) -> None:
    """Refuse a Discretizer or TileCoder over :data:`MAX_TABLE_BYTES`, before it is
    built: its edges (:data:`EDGE_BYTES` each) and a tile coder's features."""
    edges = coder_edges(bins, tilings)
    size = EDGE_BYTES * edges
    with_tilings = f" with `tilings`={tilings}" if tilings > 1 else ""
    if size > MAX_TABLE_BYTES:
        raise ValueError(
            f"`bins`={tuple(bins)!r}{with_tilings} would take {format_bytes(size)} "
            f"of edges ({edges} edges x {EDGE_BYTES} bytes), more than "
            f"{format_bytes(MAX_TABLE_BYTES)} (MAX_TABLE_BYTES); use fewer bins"
        )
    features = tilings * math.prod(b + 1 for b in bins)
    if tilings > 1 and 8 * features > MAX_TABLE_BYTES:
        raise ValueError(
            f"`bins`={tuple(bins)!r}{with_tilings} make {features} features: even "
            f"one action's weights would take {format_bytes(8 * features)}, more "
            f"than {format_bytes(MAX_TABLE_BYTES)} (MAX_TABLE_BYTES); use fewer "
            f"bins or tilings"
        )


def check_seeds(seeds: Any) -> tuple[int, ...]:
    """Return ``seeds`` (one int, or several) as a tuple of distinct ints in
    [0, 2**63 - 1], what a saved file's int64 array holds.

    Example:
        >>> check_seeds(3), check_seeds(range(2))
        ((3,), (0, 1))
    """
    if isinstance(seeds, numbers.Integral) and not isinstance(seeds, bool):
        seeds = (seeds,)
    try:
        seeds = tuple(seeds)
    except TypeError:
        raise TypeError(
            f"`seeds` must be an int or a sequence of ints >= 0, got {seeds!r}"
        ) from None
    if not seeds:
        raise ValueError("`seeds` must hold at least one seed, got ()")
    seeds = tuple(check_int("seeds", s, minimum=0, maximum=INT64_MAX) for s in seeds)
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"`seeds` must be distinct, got {seeds!r}")
    return seeds


def check_env_step(
    action_space: spaces.Space, state: int | None, action: Any
) -> tuple[int, int]:
    """``(state, action)`` of an environment's ``step``, refused before ``reset``
    or after the episode ended (``state`` None), or outside ``action_space``."""
    if state is None:
        raise RuntimeError("call reset() before step(), and after an episode ends")
    if not action_space.contains(action):
        top = check_action_space(action_space) - 1
        raise ValueError(f"`action` must be an int in 0..{top}, got {action!r}")
    return state, int(action)


def check_env_kwargs(env_kwargs: Any) -> dict[str, Any]:
    """Return a copy of ``env_kwargs`` as a dict (None gives ``{}``), numpy
    numbers as Python numbers (``TimeLimit`` refuses ``np.int64``).

    Example:
        >>> check_env_kwargs({"max_episode_steps": np.int64(50)})
        {'max_episode_steps': 50}
    """
    if env_kwargs is None:
        return {}
    if not isinstance(env_kwargs, dict):
        raise TypeError(
            f"`env_kwargs` must be a dict or None, got {type(env_kwargs).__name__}: "
            f"{env_kwargs!r}"
        )
    return {
        key: value.item() if isinstance(value, np.generic) else value
        for key, value in env_kwargs.items()
    }
