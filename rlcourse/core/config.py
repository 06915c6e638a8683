"""Hyperparameters, as one frozen dataclass, and two named configurations.

A :class:`QLearningConfig` checks itself when made; variants are made with
:func:`dataclasses.replace`, which checks them again (the tuned presets are in
:data:`rlcourse.core.environments.FACTS`).
"""

from __future__ import annotations

import dataclasses
import numbers

import numpy as np

from rlcourse.core.validation import MAX_EPISODES, MAX_TILINGS, Interval, check_bins

#: The most planning updates per real step (Sutton & Barto's Figure 8.2 uses 50).
MAX_PLANNING_STEPS = 1000

#: The allowed range of every numeric field of :class:`QLearningConfig`, read by
#: its checks, the explorer's sliders and the tests (the rest is checked by hand).
CONSTRAINTS: dict[str, Interval] = {
    c.name: c
    for c in (
        Interval("episodes", int, 1, MAX_EPISODES),
        Interval("alpha", float, 0, 1, low_open=True),
        Interval("gamma", float, 0, 1),
        Interval("epsilon_start", float, 0, 1),
        Interval("epsilon_end", float, 0, 1),
        Interval("epsilon_decay", float, 0, 1, low_open=True),
        Interval("omega", float, 0.5, 1, low_open=True),
        Interval("q_init", float, None, None),
        Interval("tilings", int, 1, MAX_TILINGS),
        Interval("planning_steps", int, 0, MAX_PLANNING_STEPS),
        Interval("kappa", float, 0, 1),
    )
}

#: The TD targets :attr:`QLearningConfig.algorithm` can name (S&B 6.4-6.6).
ALGORITHMS = ("q_learning", "sarsa", "expected_sarsa")

#: Fields whose default None switches them off (they are checked only when set).
OPTIONAL = frozenset({"omega", "kappa"})


@dataclasses.dataclass(frozen=True)
class QLearningConfig:
    """The hyperparameters of one tabular Q-learning run (ranges: :data:`CONSTRAINTS`).

    Attributes:
        episodes, alpha, gamma: Training episodes, learning rate, discount.
        epsilon_start, epsilon_end, epsilon_decay: The epsilon schedule: in
            episode ``k``, ``max(epsilon_end, epsilon_start * epsilon_decay**k)``.
        omega: None for a constant step ``alpha``; in (0.5, 1], the ``n``-th
            update of a pair steps ``alpha / n**omega``, meeting the
            Robbins-Monro conditions (:func:`~rlcourse.core.update.step_size`).
        bins: Bins per observation dimension (one int for all, or one each);
            None for a discrete observation space.
        low, high: The bins' bounds per dimension, or None (an entry of None:
            the space's own finite bound).
        q_init: Every Q-table entry's start. Above the returns an episode can
            earn it is *optimistic* (a greedy agent tries untried actions),
            below them *pessimistic* (Sutton & Barto, section 2.6).
        truncation_is_terminal: True treats a time-limit truncation like a
            termination, with no bootstrap: the seed tutorial's error (Pardo et
            al. 2018, "Time Limits in Reinforcement Learning"), kept to measure.
        tilings: 1 for a plain grid of ``bins``; more for *tile coding*
            (:class:`~rlcourse.core.tiles.TileCoder`, S&B section 9.5.4) learnt by
            semi-gradient Q-learning (section 10.1), where ``alpha`` keeps its
            tabular meaning. Needs ``bins`` and ``omega=None``.
        algorithm: The TD target: ``"q_learning"``, ``"sarsa"`` (S&B section
            6.4) or ``"expected_sarsa"`` (section 6.6); tables only.
        planning_steps: Dyna-Q's ``n`` (S&B section 8.2): after each real step,
            this many Q-learning updates on pairs replayed from a model of the
            world (:mod:`rlcourse.core.dyna`); 0 is plain Q-learning. Needs
            Q-learning on a table with a constant step (:func:`planning_conflict`).
        kappa: None or 0 for Dyna-Q; above 0, Dyna-Q+ (section 8.3): planning
            adds ``kappa * sqrt(tau)`` to the modelled reward of a pair last
            tried ``tau`` real steps ago.

    Example:
        >>> dataclasses.replace(QLearningConfig(alpha=0.1), gamma=1.5)
        Traceback (most recent call last):
        ...
        ValueError: `gamma` must be in [0, 1], got 1.5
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
    planning_steps: int = 0
    kappa: float | None = None

    def __post_init__(self) -> None:
        # Stored as Python numbers, so numpy scalars from sweeps act alike.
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
        conflict = planning_conflict(self) if self.planning_steps else None
        if conflict is not None:
            raise ValueError(
                f"`planning_steps`={self.planning_steps} (Dyna-Q) {conflict}"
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
            bounds = _as_bounds(name, value)
            if isinstance(self.bins, tuple) and len(bounds) != len(self.bins):
                raise ValueError(
                    f"`{name}` must have one entry per dimension of `bins` "
                    f"({len(self.bins)}), got {len(bounds)}: {bounds!r}"
                )
            object.__setattr__(self, name, bounds)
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


def planning_conflict(config: QLearningConfig) -> str | None:
    """Why ``config`` cannot learn with Dyna-Q's model, or None if it can: Dyna-Q
    replays Q-learning updates on a table, with a constant step, from a model
    that keeps what each step really did.

    Example:
        >>> print(planning_conflict(QLearningConfig(algorithm="sarsa")))
        plans with Q-learning updates: use algorithm='q_learning', not 'sarsa'
    """
    if config.algorithm != "q_learning":
        return (
            f"plans with Q-learning updates: use algorithm='q_learning', not "
            f"{config.algorithm!r}"
        )
    if config.bins is not None or config.tilings > 1:
        return (
            f"needs a table of Discrete states (bins=None, tilings=1), got "
            f"bins={config.bins!r}, tilings={config.tilings}: one bin holds "
            f"states that move to different bins, so a model that keeps one "
            f"outcome per pair would be wrong"
        )
    if config.omega is not None:
        return f"uses the constant step alpha: give omega=None, not {config.omega}"
    if config.truncation_is_terminal:
        return (
            "keeps what the world said (terminated) in its model: give "
            "truncation_is_terminal=False"
        )
    return None


def _as_bounds(name: str, value) -> tuple[float | None, ...]:
    try:
        value = list(value)
    except TypeError:
        raise TypeError(
            f"`{name}` must be a sequence of numbers (or None entries), got {value!r}"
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


#: The seed tutorial's Example 2 settings, kept to measure against: it does not
#: solve CartPole-v1 (notebook 04).
TUTORIAL_CARTPOLE = QLearningConfig(
    episodes=5000, alpha=0.1, gamma=0.99,
    epsilon_start=1.0, epsilon_end=0.01, epsilon_decay=0.995,
    bins=20, low=(-4.8, -4.0, -0.42, -4.0), high=(4.8, 4.0, 0.42, 4.0),
)  # fmt: skip

#: Tile coding for MountainCar-v0 (notebook 07): 16 tilings of 16 x 16 tiles,
#: zero weights (optimistic: every reward is -1), tuned on seeds 0-7.
TILES_MOUNTAINCAR = QLearningConfig(
    episodes=5000, alpha=0.2, gamma=1.0,
    epsilon_start=0.0, epsilon_end=0.0, epsilon_decay=1.0, bins=(16, 16), tilings=16,
)  # fmt: skip
