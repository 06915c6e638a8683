"""Hyperparameters, as one frozen dataclass, and two named configurations.

The tuned preset of each environment is in :data:`rlcourse.environments.FACTS`.

Every hyperparameter of a run lives in a :class:`QLearningConfig`, which
checks itself when it is made. Because it is frozen, variants are made with
:func:`dataclasses.replace`, which checks them again::

    >>> import dataclasses
    >>> base = QLearningConfig(alpha=0.1)
    >>> faster = dataclasses.replace(base, alpha=0.2)
    >>> faster.alpha, base.alpha
    (0.2, 0.1)
    >>> dataclasses.replace(base, gamma=1.5)
    Traceback (most recent call last):
    ...
    ValueError: `gamma` must be in [0, 1], got 1.5
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np

from rlcourse.validation import MAX_EPISODES, MAX_TILINGS, Interval, check_bins

#: The allowed range of every numeric field of :class:`QLearningConfig`, as
#: data: ``QLearningConfig.__post_init__`` checks each field against it, the
#: explorer's sliders read their bounds from it, and the test suite generates
#: bad inputs from it. ``bins``, ``low`` and ``high`` are sequences, and
#: ``truncation_is_terminal`` a bool: they are checked by hand below.
CONSTRAINTS: dict[str, Interval] = {
    c.name: c
    for c in (
        Interval("episodes", int, 1, MAX_EPISODES, doc="number of training episodes"),
        Interval("alpha", float, 0, 1, closed="right", doc="learning rate"),
        Interval("gamma", float, 0, 1, doc="discount factor"),
        Interval("epsilon_start", float, 0, 1, doc="epsilon in episode 0"),
        Interval("epsilon_end", float, 0, 1, doc="the floor epsilon never undercuts"),
        Interval(
            "epsilon_decay",
            float,
            0,
            1,
            closed="right",
            doc="factor applied to epsilon after each episode",
        ),
        Interval(
            "omega",
            float,
            0.5,
            1,
            closed="right",
            doc="step size alpha / n**omega for a pair's n-th update (None: alpha)",
        ),
        Interval(
            "q_init", float, None, None, doc="the value every Q-table entry starts at"
        ),
        Interval(
            "tilings",
            int,
            1,
            MAX_TILINGS,
            doc="offset grids of `bins` tiles (1: the plain grid of bins)",
        ),
    )
}

#: The TD targets :attr:`QLearningConfig.algorithm` can name (S&B 6.4-6.6).
ALGORITHMS = ("q_learning", "sarsa", "expected_sarsa")

#: Fields whose default None switches them off (they are checked only when set).
OPTIONAL = frozenset({"omega"})


@dataclasses.dataclass(frozen=True)
class QLearningConfig:
    """The hyperparameters of one tabular Q-learning run.

    Epsilon in episode ``k`` (counting from 0) is
    ``max(epsilon_end, epsilon_start * epsilon_decay**k)``, so
    ``epsilon_decay=1`` keeps epsilon constant at ``epsilon_start``.

    Attributes:
        episodes: Number of training episodes, an int in [1, 50_000_000]
            (:data:`~rlcourse.validation.MAX_EPISODES`).
        alpha: Learning rate, in (0, 1].
        gamma: Discount factor, in [0, 1].
        epsilon_start: Exploration probability in episode 0, in [0, 1].
        epsilon_end: The floor epsilon never decays below, in [0, 1].
        epsilon_decay: Factor applied to epsilon after each episode, in (0, 1].
        omega: None for a constant step size ``alpha``. A number in (0.5, 1]
            makes the ``n``-th update of each pair ``(s, a)`` take the step
            ``alpha / n**omega``: steps that shrink slowly enough to reach
            every value (their sum diverges) and fast enough to stop the
            jitter (the sum of their squares converges), the Robbins-Monro
            conditions. With ``alpha=1, omega=1`` each Q-value is the plain
            average of its targets.
        bins: Bins per observation dimension (one int for all, or one each);
            None for a discrete observation space.
        low: Lower bound of each dimension's bins, or None to use the
            observation space's own (finite) bounds.
        high: Upper bound of each dimension's bins, or None likewise.
        q_init: The value every entry of the Q-table starts at, a finite
            float. 0 is the usual start; above the returns an episode can
            earn it is *optimistic* (untried actions look best, so a greedy
            agent tries them), below them *pessimistic* (Sutton & Barto,
            section 2.6).
        truncation_is_terminal: False (right when the time limit is not part
            of the task): a transition cut short by the time limit still
            bootstraps from the state it reached. True treats a truncation
            like a termination, with no bootstrap: the seed tutorial's
            ``reward + gamma * max(...) * (not done)`` with ``done =
            terminated or truncated``. It is wrong when the limit is not part
            of the task (Pardo et al. 2018, "Time Limits in Reinforcement
            Learning"), and exists so that its cost can be measured.
        tilings: 1 (the default) for a plain grid of ``bins``: tabular
            Q-learning, exactly as without this field. More makes it *tile
            coding* (:class:`~rlcourse.tiles.TileCoder`, Sutton & Barto
            section 9.5.4): ``tilings`` offset grids of ``bins`` tiles per
            dimension, Q(s, a) the sum of one weight per tiling, learnt by
            semi-gradient Q-learning (S&B section 10.1), each active weight moved by
            ``alpha / tilings`` times the TD error
            (:func:`~rlcourse.tiles.semi_gradient_q_update`). So ``alpha``
            keeps its tabular meaning: the step Q(s, a) itself takes. Every
            weight starts at ``q_init / tilings``, so Q starts at ``q_init``.
            An int in [1, 1024]; needs ``bins`` (a Box observation space) and
            ``omega=None``.
        algorithm: The TD target: ``"q_learning"`` (``max Q(s', .)``),
            ``"sarsa"`` (``Q(s', a')`` for the ``a'`` taken next, S&B
            section 6.4) or ``"expected_sarsa"`` (the epsilon-greedy
            average of ``Q(s', .)``, section 6.6). For a table only
            (``tilings=1``).

    Example:
        >>> QLearningConfig(episodes=500, alpha=0.5, gamma=1.0).epsilon_decay
        0.995
        >>> QLearningConfig(alpha=2)
        Traceback (most recent call last):
        ...
        ValueError: `alpha` must be in (0, 1], got 2
    """

    episodes: int = 1000
    alpha: float = 0.1
    gamma: float = 0.99
    epsilon_start: float = 1.0
    epsilon_end: float = 0.01
    epsilon_decay: float = 0.995
    omega: float | None = None
    bins: int | tuple[int, ...] | None = None
    low: tuple[float | None, ...] | None = None
    high: tuple[float | None, ...] | None = None
    q_init: float = 0.0
    truncation_is_terminal: bool = False
    tilings: int = 1
    algorithm: str = "q_learning"

    def __post_init__(self) -> None:
        # Numbers are checked against CONSTRAINTS and stored as Python numbers,
        # so numpy scalars (from np.arange sweeps, say) act as their equivalents.
        for name, constraint in CONSTRAINTS.items():
            value = getattr(self, name)
            if value is None and name in OPTIONAL:
                continue
            object.__setattr__(self, name, constraint.check(value))
        if not isinstance(self.truncation_is_terminal, (bool, np.bool_)):
            raise TypeError(
                f"`truncation_is_terminal` must be True or False, got "
                f"{self.truncation_is_terminal!r}"
            )
        object.__setattr__(
            self, "truncation_is_terminal", bool(self.truncation_is_terminal)
        )
        if self.algorithm not in ALGORITHMS:
            raise ValueError(
                f"`algorithm` must be one of {ALGORITHMS}, got {self.algorithm!r}"
            )
        if self.tilings > 1 and self.algorithm != "q_learning":
            raise ValueError(
                f"`algorithm`={self.algorithm!r} is for a table; with "
                f"`tilings`={self.tilings} use 'q_learning'"
            )
        if self.tilings > 1 and self.omega is not None:
            raise ValueError(
                f"`omega`={self.omega} (a step per visit of a pair) is for a "
                f"table; with `tilings`={self.tilings} use omega=None"
            )
        if self.bins is not None:
            bins = check_bins(self.bins)
            # Keep a single int as an int: it means "this many in every dimension".
            single = isinstance(self.bins, numbers.Integral)
            object.__setattr__(self, "bins", bins[0] if single else bins)
        for name in ("low", "high"):
            value = getattr(self, name)
            if value is None:
                continue
            if self.bins is None:
                raise ValueError(
                    f"`{name}` was given ({value!r}) but `bins` is None; bounds "
                    f"only make sense with bins"
                )
            object.__setattr__(self, name, _as_bounds(name, value))
        if self.low is not None and self.high is not None:
            if len(self.low) != len(self.high):
                raise ValueError(
                    f"`low` and `high` must have the same length, got "
                    f"{len(self.low)} and {len(self.high)}"
                )
            for i, (lo, hi) in enumerate(zip(self.low, self.high, strict=True)):
                if lo is not None and hi is not None and not hi > lo:
                    raise ValueError(
                        f"`high[{i}]` must be greater than `low[{i}]`, got "
                        f"low={lo!r}, high={hi!r}"
                    )
        if isinstance(self.bins, tuple):
            for name in ("low", "high"):
                value = getattr(self, name)
                if value is not None and len(value) != len(self.bins):
                    raise ValueError(
                        f"`{name}` must have one entry per dimension of `bins` "
                        f"({len(self.bins)}), got {len(value)}: {value!r}"
                    )


def _as_bounds(name: str, value) -> tuple[float | None, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence):
        try:
            value = list(value)
        except TypeError:
            raise TypeError(
                f"`{name}` must be a sequence of numbers (or None entries), got "
                f"{value!r}"
            ) from None
    bounds: list[float | None] = []
    for i, v in enumerate(value):
        if v is None:
            bounds.append(None)
            continue
        try:
            bound = float(v)
        except (TypeError, ValueError):
            raise TypeError(
                f"`{name}[{i}]` must be a number or None, got {v!r}"
            ) from None
        if bound != bound or abs(bound) == float("inf"):
            raise ValueError(f"`{name}[{i}]` must be finite, got {v!r}")
        bounds.append(bound)
    return tuple(bounds)


#: The seed tutorial's Example 2 settings, kept to measure against: 20 bins in
#: every dimension over bounds twice CartPole's termination limits, and an
#: epsilon floor of 0.01. It does not solve CartPole-v1 (see notebook 04).
TUTORIAL_CARTPOLE = QLearningConfig(
    episodes=5000, alpha=0.1, gamma=0.99,
    epsilon_start=1.0, epsilon_end=0.01, epsilon_decay=0.995,
    bins=20, low=(-4.8, -4.0, -0.42, -4.0), high=(4.8, 4.0, 0.42, 4.0),
)  # fmt: skip

#: Tile coding for MountainCar-v0 (notebook 07): 16 tilings of 16 x 16 tiles
#: (Sutton & Barto, section 9.5.4, asymmetric offsets), alpha 0.2 (each
#: active weight moves 0.2 / 16 of the TD error), gamma 1, epsilon 0 and zero
#: weights (optimistic, as every reward is -1), 5,000 episodes: 1/40 of the
#: bins preset's 200,000. Tuned on training seeds 0-7 (alpha 0.5 put 6 of 8 at
#: -110 or better after 2,000 episodes, 16 x 16 tiles at alpha 0.2 all 8);
#: judged on the fresh seeds 1000-1063, never used for tuning: 64 of 64 at
#: -110 or better over 100 greedy episodes on the real environment (worst
#: -106.0, mean -103.0), asserted by tests/test_presets.py.
TILES_MOUNTAINCAR = QLearningConfig(
    episodes=5000, alpha=0.2, gamma=1.0,
    epsilon_start=0.0, epsilon_end=0.0, epsilon_decay=1.0, bins=(16, 16), tilings=16,
)  # fmt: skip

_MOVED = ("config_for", "config_or_preset", "resolve_env_id")


def __getattr__(name: str) -> Any:
    """The presets live in :data:`rlcourse.environments.FACTS`, which imports
    this module; ``rlcourse.config.config_for`` still works, read from there."""
    if name in _MOVED:
        from rlcourse import environments  # a cycle: environments imports us

        return getattr(environments, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
