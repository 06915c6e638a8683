"""Checks for user input, with messages that name the argument, value and range.

Every public function validates eagerly: a typo such as ``alpha=10`` should
fail at once with a sentence a student can act on, not deep inside training.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Sequence


def check_int(name: str, value, minimum: int) -> int:
    """Return ``value`` as an int, or raise if it is not an int >= ``minimum``.

    Example:
        >>> check_int("episodes", 10, minimum=1)
        10
        >>> check_int("episodes", 0, minimum=1)
        Traceback (most recent call last):
        ...
        ValueError: `episodes` must be an int >= 1, got 0
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(
            f"`{name}` must be an int >= {minimum}, got {value!r} "
            f"({type(value).__name__})"
        )
    if value < minimum:
        raise ValueError(f"`{name}` must be an int >= {minimum}, got {value!r}")
    return int(value)


def check_range(
    name: str,
    value,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float, or raise if it lies outside the interval.

    Args:
        name: The argument's name, quoted in the message.
        value: The value to check.
        low: The interval's lower end.
        high: The interval's upper end.
        low_open: Whether ``low`` itself is excluded.
        high_open: Whether ``high`` itself is excluded.

    Example:
        >>> check_range("alpha", 0.1, 0, 1, low_open=True)
        0.1
        >>> check_range("alpha", 0, 0, 1, low_open=True)
        Traceback (most recent call last):
        ...
        ValueError: `alpha` must be in (0, 1], got 0
    """
    interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(
            f"`{name}` must be a number in {interval}, got {value!r} "
            f"({type(value).__name__})"
        )
    below = value <= low if low_open else value < low
    above = value >= high if high_open else value > high
    if below or above or value != value:  # value != value catches NaN
        raise ValueError(f"`{name}` must be in {interval}, got {value!r}")
    return float(value)


def check_bins(bins, n_dims: int | None = None) -> tuple[int, ...]:
    """Return ``bins`` as a tuple of ints >= 1, one per dimension.

    Args:
        bins: One int for every dimension, or a sequence with one per dimension.
        n_dims: The number of dimensions, or None to accept any length.

    Example:
        >>> check_bins(3, n_dims=2)
        (3, 3)
        >>> check_bins((3, 0))
        Traceback (most recent call last):
        ...
        ValueError: `bins` must hold ints >= 1, got (3, 0)
    """
    if isinstance(bins, numbers.Integral) and not isinstance(bins, bool):
        if bins < 1:
            raise ValueError(f"`bins` must hold ints >= 1, got {bins!r}")
        if n_dims is None:
            return (int(bins),)
        return (int(bins),) * n_dims
    if not isinstance(bins, Sequence) or isinstance(bins, str):
        try:
            bins = tuple(bins)
        except TypeError:
            raise TypeError(
                f"`bins` must be an int or a sequence of ints, got {bins!r}"
            ) from None
    bins = tuple(bins)
    if not bins or not all(
        isinstance(b, numbers.Integral) and not isinstance(b, bool) for b in bins
    ):
        raise TypeError(f"`bins` must be an int or a sequence of ints, got {bins!r}")
    if any(b < 1 for b in bins):
        raise ValueError(f"`bins` must hold ints >= 1, got {bins!r}")
    if n_dims is not None and len(bins) != n_dims:
        raise ValueError(
            f"`bins` must have one entry per dimension ({n_dims}), got "
            f"{len(bins)}: {bins!r}"
        )
    return tuple(int(b) for b in bins)


@dataclasses.dataclass(frozen=True)
class Interval:
    """The allowed values of one numeric field, as data.

    One table of these (:data:`rlcourse.config.CONSTRAINTS`) drives the
    configuration's own checks, the explorer's slider bounds and the test
    suite's generated bad inputs, so that a range is written in one place.

    Attributes:
        name: The field's name, quoted in error messages.
        kind: ``int`` or ``float``: the Python type the value is stored as
            (numpy integers and floats are accepted and converted).
        low: The lower end, or None for no lower end.
        high: The upper end, or None for no upper end.
        closed: Which ends belong to the interval: ``"both"``, ``"left"``,
            ``"right"`` or ``"neither"``.
        doc: What the field means, in a few words.

    Example:
        >>> import numpy as np
        >>> alpha = Interval("alpha", float, 0, 1, closed="right", doc="step size")
        >>> str(alpha), alpha.check(np.float64(0.5)), 0 in alpha
        ('(0, 1]', 0.5, False)
        >>> alpha.check(1.5)
        Traceback (most recent call last):
        ...
        ValueError: `alpha` must be in (0, 1], got 1.5
    """

    name: str
    kind: type
    low: float | None
    high: float | None
    closed: str = "both"
    doc: str = ""

    def __post_init__(self) -> None:
        if self.kind not in (int, float):
            raise TypeError(f"`kind` must be int or float, got {self.kind!r}")
        if self.closed not in ("both", "left", "right", "neither"):
            raise ValueError(
                f"`closed` must be 'both', 'left', 'right' or 'neither', got "
                f"{self.closed!r}"
            )

    @property
    def low_open(self) -> bool:
        """Whether ``low`` itself is excluded."""
        return self.closed in ("right", "neither")

    @property
    def high_open(self) -> bool:
        """Whether ``high`` itself is excluded."""
        return self.closed in ("left", "neither")

    def check(self, value) -> int | float:
        """Return ``value`` as ``kind``, or raise naming the field and the range."""
        if self.kind is int and self.high is None and not self.low_open:
            return check_int(self.name, value, minimum=int(self.low))
        low = -math.inf if self.low is None else self.low
        high = math.inf if self.high is None else self.high
        if self.kind is int and (
            isinstance(value, bool) or not isinstance(value, numbers.Integral)
        ):
            raise TypeError(
                f"`{self.name}` must be an int in {self}, got {value!r} "
                f"({type(value).__name__})"
            )
        number = check_range(
            self.name,
            value,
            low,
            high,
            low_open=self.low_open or self.low is None,
            high_open=self.high_open or self.high is None,
        )
        return int(value) if self.kind is int else number

    def __contains__(self, value) -> bool:
        try:
            self.check(value)
        except (TypeError, ValueError):
            return False
        return True

    def __str__(self) -> str:
        if self.kind is int and self.high is None and not self.low_open:
            return f"int >= {self.low:g}"
        low = "-inf" if self.low is None else f"{self.low:g}"
        high = "inf" if self.high is None else f"{self.high:g}"
        left = "(" if self.low_open or self.low is None else "["
        right = ")" if self.high_open or self.high is None else "]"
        return f"{left}{low}, {high}{right}"


#: The largest Q-table :func:`rlcourse.train` allocates (and :func:`rlcourse.load`
#: reads) unless told otherwise: 2 GiB, over all seeds. Pass
#: ``train(..., max_table_bytes=None)`` to lift it.
MAX_TABLE_BYTES = 2 * 1024**3


def table_bytes(observation_space, action_space, bins, n_seeds: int) -> int | None:
    """The bytes of ``n_seeds`` float64 Q-tables for these spaces, or None.

    A ``Discrete`` observation space has one row per state; a ``Box`` one row
    per cell of the grid ``bins`` makes. None means the spaces are not
    tabular (the caller's later checks say why). Nothing is allocated.

    Example:
        >>> from gymnasium import spaces
        >>> box = spaces.Box(-1, 1, shape=(4,))
        >>> table_bytes(box, spaces.Discrete(2), 100, n_seeds=8) / 2**30
        11.920928955078125
    """
    from gymnasium import spaces

    if not isinstance(action_space, spaces.Discrete):
        return None
    if isinstance(observation_space, spaces.Discrete):
        n_states = int(observation_space.n)
    elif isinstance(observation_space, spaces.Box) and bins is not None:
        n_states = math.prod(
            check_bins(bins, n_dims=math.prod(observation_space.shape))
        )
    else:
        return None
    return n_seeds * n_states * int(action_space.n) * 8


def check_table_size(
    observation_space,
    action_space,
    bins,
    seeds: Sequence[int],
    max_bytes: int | None = MAX_TABLE_BYTES,
) -> None:
    """Refuse Q-tables larger than ``max_bytes`` before they are allocated.

    Raises:
        ValueError: Naming ``bins``, the seeds, the size and the limit.

    Example:
        >>> from gymnasium import spaces
        >>> box = spaces.Box(-1, 1, shape=(4,))
        >>> check_table_size(box, spaces.Discrete(2), 100, seeds=range(8))
        Traceback (most recent call last):
        ...
        ValueError: The Q-tables would take 11.9 GiB (8 seeds x 100000000 states x 2 actions x 8 bytes) with bins=100 and 8 seeds (0, 1, 2, 3, 4, 5, 6, 7), more than max_table_bytes=2147483648 (2.0 GiB). Use fewer bins or seeds, or pass train(..., max_table_bytes=None) to try anyway.
    """  # noqa: E501
    if max_bytes is None:
        return
    check_int("max_table_bytes", max_bytes, minimum=1)
    seeds = tuple(seeds)
    size = table_bytes(observation_space, action_space, bins, len(seeds))
    if size is None or size <= max_bytes:
        return
    n_states = size // (8 * len(seeds) * int(action_space.n))
    shown = seeds if len(seeds) <= 8 else (*seeds[:8], "...")
    raise ValueError(
        f"The Q-tables would take {size / 2**30:.1f} GiB ({len(seeds)} seeds x "
        f"{n_states} states x {int(action_space.n)} actions x 8 bytes) with "
        f"bins={bins!r} and {len(seeds)} seed{'s' * (len(seeds) > 1)} "
        f"{str(shown).replace(chr(39), '')}, more than max_table_bytes={max_bytes} "
        f"({max_bytes / 2**30:.1f} GiB). Use fewer bins or seeds, or pass "
        f"train(..., max_table_bytes=None) to try anyway."
    )


def check_reproducible_env(env_id: str, env_kwargs: dict) -> None:
    """Refuse environments that draw a new random world at every ``make``.

    ``FrozenLake-v1`` with ``map_name=None`` and no ``desc`` generates a new
    random map for each environment, so the same seed would train on one map
    and be evaluated on another.

    Example:
        >>> check_reproducible_env("FrozenLake-v1", {"map_name": None})
        Traceback (most recent call last):
        ...
        ValueError: FrozenLake-v1 with `env_kwargs`={'map_name': None} and no `desc` draws a new random map for every environment, so training and evaluation would each play different maps. Give map_name='4x4' or '8x8', or a fixed map as desc=[...] (gymnasium.envs.toy_text.frozen_lake.generate_random_map(size, seed=...) makes one).
    """  # noqa: E501
    import gymnasium as gym

    try:
        spec = gym.spec(env_id)
    except gym.error.Error:
        return  # unknown ids are reported by gymnasium.make
    entry = spec.entry_point if isinstance(spec.entry_point, str) else ""
    if "frozen_lake" not in entry:
        return
    kwargs = {**spec.kwargs, **env_kwargs}
    if kwargs.get("map_name") is None and kwargs.get("desc") is None:
        raise ValueError(
            f"{env_id} with `env_kwargs`={env_kwargs!r} and no `desc` draws a new "
            f"random map for every environment, so training and evaluation would "
            f"each play different maps. Give map_name='4x4' or '8x8', or a fixed "
            f"map as desc=[...] (gymnasium.envs.toy_text.frozen_lake."
            f"generate_random_map(size, seed=...) makes one)."
        )
