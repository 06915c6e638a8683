"""The environments: one table of their facts, and making them.

Tabular Q-learning needs ``Discrete`` actions and numbered states: a
``Discrete`` observation space numbers them, a ``Box`` is cut into bins by a
:class:`~rlcourse.core.discretization.Discretizer`. Each environment id is one row
of :data:`FACTS` (plus its physics in :mod:`rlcourse.fast` for the fast
engine); time limits and "solved" levels come from ``gym.spec``. :func:`resolve`
checks an environment once for every entry point.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from typing import Any, cast

import gymnasium as gym
from gymnasium import spaces

from rlcourse.core.config import QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.mazes import MOVES
from rlcourse.core.tiles import TileCoder
from rlcourse.core.validation import INT64_MAX, check_env_kwargs, check_int, table_shape

#: The step limit of environments that have none of their own (CliffWalking-v1),
#: so that a policy walking in circles cannot hang a notebook.
DEFAULT_MAX_STEPS = 1000

#: CartPole's bins: at the termination limits (x 2.4, theta 0.2095 rad) and
#: at velocities that cover what an episode visits, as ``(low, high)``.
CARTPOLE_BOUNDS = ((-2.4, -3.0, -0.21, -3.5), (2.4, 3.0, 0.21, 3.5))


@dataclasses.dataclass(frozen=True)
class EnvFacts:
    """What the package knows about one environment id (a row of :data:`FACTS`).

    Attributes:
        preset: The tuned :class:`~rlcourse.core.config.QLearningConfig`, or None.
        former_id: A retired id that now means this one (with a warning).
        observation_names, action_names: For axis labels and legends.
        action_deltas: The grid move ``(d_row, d_col)`` of each action.
        fast: The fast-engine kernel (``"cartpole"``, ``"mountaincar"``,
            ``"toytext"``), or None; ``fast_kwargs`` the ``gym.make`` keywords
            it reproduces, besides ``max_episode_steps``.
        fixed_map: Refuse ``map_name=None`` without a ``desc`` (FrozenLake).
    """

    preset: QLearningConfig | None = None
    former_id: str | None = None
    observation_names: tuple[str, ...] = ()
    action_names: tuple[str, ...] = ()
    action_deltas: tuple[tuple[int, int], ...] = ()
    fast: str | None = None
    fast_kwargs: frozenset[str] = frozenset()
    fixed_map: bool = False


_LAKE = EnvFacts(
    action_deltas=MOVES[::-1],  # left, down, right, up
    fast="toytext",
    fast_kwargs=frozenset(
        {"desc", "map_name", "is_slippery", "success_rate", "reward_schedule"}
    ),
    fixed_map=True,
)
# CliffWalking and the mazes: up, right, down, left
_CLIFF = EnvFacts(
    action_deltas=MOVES, fast="toytext", fast_kwargs=frozenset({"is_slippery"})
)
_MAZE = EnvFacts(action_deltas=MOVES)
_CARTPOLE = EnvFacts(
    observation_names=("cart position", "cart velocity", "pole angle",
                       "pole angular velocity"),
    action_names=("push left", "push right"),
    fast="cartpole",
)  # fmt: skip

#: Every environment the package knows, by Gymnasium id.
# fmt: off
FACTS: dict[str, EnvFacts] = {
    # Few bins on the cart, more on the pole. Tuned on training seeds 0-31;
    # notebook 04 judges it on seeds 100-107, never used for tuning.
    "CartPole-v1": dataclasses.replace(
        _CARTPOLE,
        preset=QLearningConfig(
            episodes=2000, alpha=0.1, gamma=0.995,
            epsilon_start=1.0, epsilon_end=0.0, epsilon_decay=0.995,
            bins=(3, 3, 8, 12), low=CARTPOLE_BOUNDS[0], high=CARTPOLE_BOUNDS[1],
        ),
    ),
    "CartPole-v0": _CARTPOLE,
    # Every reward is -1, so a zero table is optimistic: epsilon = 0 explores
    # by itself. Tuned on seeds 0-7; notebook 05 judges it on seeds 100-107.
    "MountainCar-v0": EnvFacts(
        preset=QLearningConfig(
            episodes=200_000, alpha=0.2, gamma=0.999,
            epsilon_start=0.0, epsilon_end=0.0, epsilon_decay=1.0, bins=(80, 80),
        ),
        observation_names=("position", "velocity"),
        action_names=("push left", "no push", "push right"),
        fast="mountaincar",
    ),
    # Slippery 4x4 lake: a long, slowly decaying schedule.
    "FrozenLake-v1": dataclasses.replace(
        _LAKE,
        preset=QLearningConfig(
            episodes=10_000, alpha=0.05, gamma=0.99,
            epsilon_start=1.0, epsilon_end=0.01, epsilon_decay=0.9995,
        ),
    ),
    "FrozenLake8x8-v1": _LAKE,
    # Sutton & Barto, Example 6.6 states a constant epsilon 0.1 and no
    # discounting; alpha 0.5 and 500 episodes are our choice (notebook 02).
    "CliffWalking-v1": dataclasses.replace(
        _CLIFF,
        former_id="CliffWalking-v0",
        preset=QLearningConfig(
            episodes=500, alpha=0.5, gamma=1.0,
            epsilon_start=0.1, epsilon_end=0.1, epsilon_decay=1.0,
        ),
    ),
    "CliffWalkingSlippery-v1": _CLIFF,
    # Taxi's fickle_passenger draws random numbers outside the transition
    # tables, so the fast engine does not take it.
    "Taxi-v4": EnvFacts(
        preset=QLearningConfig(
            episodes=3000, alpha=0.5, gamma=0.99,
            epsilon_start=1.0, epsilon_end=0.01, epsilon_decay=0.995,
        ),
        former_id="Taxi-v3",
        fast="toytext",
        fast_kwargs=frozenset({"is_rainy", "rainy_probability"}),
    ),
    # Sutton & Barto's chapter 8. The other two mazes change, which no table
    # says: gym.make runs them, and for Dyna-Q rlcourse.fast.dyna.
    "rlcourse/DynaMaze-v0": dataclasses.replace(_MAZE, fast="toytext"),
    "rlcourse/BlockingMaze-v0": _MAZE,
    "rlcourse/ShortcutMaze-v0": _MAZE,
}
# fmt: on

_FORMER = {f.former_id: env_id for env_id, f in FACTS.items() if f.former_id}

#: Views of :data:`FACTS`: names per observation dimension, per action, and
#: grid moves per action (for :func:`~rlcourse.pictures.maps.plot_grid_values`).
OBSERVATION_NAMES = {
    k: f.observation_names for k, f in FACTS.items() if f.observation_names
}
ACTION_NAMES = {k: f.action_names for k, f in FACTS.items() if f.action_names}
ACTION_DELTAS = {k: f.action_deltas for k, f in FACTS.items() if f.action_deltas}


def resolve_env_id(env_id: str, stacklevel: int = 3) -> str:
    """Return the current Gymnasium id for ``env_id``, warning on a retired one."""
    if not isinstance(env_id, str):
        raise TypeError(f"`env_id` must be a string, got {env_id!r}")
    if env_id in _FORMER:
        new = _FORMER[env_id]
        warnings.warn(
            f"{env_id} is retired in Gymnasium 1.x; using {new} instead",
            stacklevel=stacklevel,
        )
        return new
    return env_id


def config_for(env_id: str) -> QLearningConfig:
    """The tuned configuration of a Gymnasium id (else a ValueError listing them).

    Example:
        >>> config_for("CartPole-v1").bins
        (3, 3, 8, 12)
    """
    env_id = resolve_env_id(env_id)
    preset = FACTS[env_id].preset if env_id in FACTS else None
    if preset is None:
        presets = sorted(k for k, f in FACTS.items() if f.preset)
        raise ValueError(
            f"No preset for `env_id`={env_id!r}; presets exist for {presets}. "
            f"Pass your own QLearningConfig instead."
        )
    return preset


def config_or_preset(
    env_id: str, config: QLearningConfig | None
) -> tuple[str, QLearningConfig]:
    """Return ``(current env id, config)``, taking the preset when config is None.

    Example:
        >>> config_or_preset("CliffWalking-v1", None)[1].alpha
        0.5
    """
    env_id = resolve_env_id(env_id)
    if config is None:
        return env_id, config_for(env_id)
    if not isinstance(config, QLearningConfig):
        raise TypeError(
            f"`config` must be a QLearningConfig or None, got "
            f"{type(config).__name__}: {config!r}"
        )
    return env_id, config


def make_env(env_id: str, env_kwargs: dict | None = None, **extra: Any) -> gym.Env:
    """Create ``env_id`` with :func:`gymnasium.make`, capped at a time limit.

    A spec without ``max_episode_steps`` gets :data:`DEFAULT_MAX_STEPS` unless
    ``env_kwargs`` sets one; no time limit at all is refused.

    Example:
        >>> make_env("CliffWalking-v1").spec.max_episode_steps  # DEFAULT_MAX_STEPS
        1000
    """
    env_id = resolve_env_id(env_id)
    return gym.make(env_id, **make_kwargs(env_id, {**(env_kwargs or {}), **extra}))


def make_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """Keywords :func:`make_env` gives ``gym.make``, a time limit checked or added."""
    kwargs = dict(env_kwargs)
    spec = gym.spec(env_id)
    if "max_episode_steps" not in kwargs:
        if spec.max_episode_steps is None:
            kwargs["max_episode_steps"] = DEFAULT_MAX_STEPS
    elif kwargs["max_episode_steps"] is None:
        if spec.max_episode_steps is None:
            raise ValueError(
                f"`env_kwargs['max_episode_steps']`=None leaves {env_id} with no "
                f"time limit, so an episode could run forever; give an int >= 1, "
                f"or leave it out to get {DEFAULT_MAX_STEPS}"
            )
    else:  # at most what the fast engine's compiled loops hold
        limit = kwargs["max_episode_steps"]
        check_int("env_kwargs['max_episode_steps']", limit, 1, INT64_MAX)
    return kwargs


def time_limit(env: gym.Env) -> int | None:
    """The number of steps after which ``env`` truncates an episode."""
    return env.spec.max_episode_steps if env.spec is not None else None


def reward_threshold(env_id: str) -> float | None:
    """The ``reward_threshold`` of the registered spec: the "solved" level.

    Example:
        >>> reward_threshold("CartPole-v1")
        475.0
    """
    return gym.spec(env_id).reward_threshold


def _random_map(env_id: str, env_kwargs: dict) -> bool:
    """Whether ``gym.make(env_id, **env_kwargs)`` draws a new random map."""
    facts = FACTS.get(env_id)
    if facts is None or not facts.fixed_map:
        return False
    kwargs = {**gym.spec(env_id).kwargs, **env_kwargs}
    return kwargs.get("map_name") is None and kwargs.get("desc") is None


def check_reproducible_env(env_id: str, env_kwargs: dict) -> None:
    """Refuse environments that draw a new random world at every ``make``."""
    if _random_map(env_id, env_kwargs):
        raise ValueError(
            f"{env_id} with `env_kwargs`={env_kwargs!r} and no `desc` draws a new "
            f"random map for every environment, so training and evaluation would "
            f"each play different maps. Give map_name='4x4' or '8x8', or a fixed "
            f"map as desc=[...] (gymnasium.envs.toy_text.frozen_lake."
            f"generate_random_map(size, seed=...) makes one)."
        )


def unsupported_reason(env_id: str, env_kwargs: dict[str, Any] | None) -> str | None:
    """Why the fast engine cannot reproduce this ``gym.make``, or None if it can."""
    env_kwargs = env_kwargs or {}
    facts = FACTS.get(env_id)
    if facts is None or facts.fast is None:
        supported = [k for k, f in FACTS.items() if f.fast]
        return f"{env_id!r} is not one of the supported environments {supported}"
    extra = sorted(set(env_kwargs) - facts.fast_kwargs - {"max_episode_steps"})
    if extra:
        allowed = sorted(facts.fast_kwargs | {"max_episode_steps"})
        return f"{env_id} is supported with the env_kwargs {allowed} only, got {extra}"
    if env_kwargs.get("max_episode_steps", 1) is None:
        if gym.spec(env_id).max_episode_steps is None:  # None: the spec's limit
            return f"{env_id} with max_episode_steps=None has no time limit"
    if _random_map(env_id, env_kwargs):
        return f"{env_id} with map_name=None and no desc draws a new random map"
    return None


#: Says why a kernel cannot run ``(env_id, env_kwargs)``, or None if it can.
Reasons = Callable[[str, dict[str, Any] | None], str | None]


def check_supported(
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    unsupported: Reasons = unsupported_reason,
) -> None:
    """Raise a ValueError saying why, unless the fast engine reproduces it
    (``unsupported``: a kernel's reasons, by default Q-learning's)."""
    reason = unsupported(env_id, env_kwargs)
    if reason is not None:
        raise ValueError(
            f"engine='fast' cannot run {env_id!r} with env_kwargs={env_kwargs!r}: "
            f"{reason}. Use engine='gymnasium' or engine='auto'."
        )


def encoder(
    env: gym.Env, discretizer: Discretizer | None
) -> tuple[Callable[[Any], int], int]:
    """Return ``(encode, n_states)``: ``encode(obs)`` is the row of a Q-table;
    ``discretizer`` is None for a ``Discrete`` space, else the tables'.

    Example:
        >>> encode, n_states = encoder(make_env("CliffWalking-v1"), None)
        >>> encode(36), n_states
        (36, 48)
    """
    space = env.observation_space
    name = env.spec.id if env.spec else env
    if isinstance(space, spaces.Discrete):
        if discretizer is not None:
            raise ValueError(
                f"{name} observes a Discrete space; pass discretizer=None, got "
                f"{discretizer!r}"
            )
        start = int(space.start)
        return (lambda obs: int(obs) - start), int(space.n)
    if not isinstance(discretizer, Discretizer):
        raise TypeError(
            f"{name} observes {space}; pass the `discretizer` the tables were "
            f"trained with, got {discretizer!r}"
        )
    return discretizer.index, discretizer.n_states


@dataclasses.dataclass(frozen=True, eq=False)
class Resolved:
    """An environment checked once, by :func:`resolve` at the entry (``train``,
    ``evaluate_tables``), and handed down so that nothing below checks it again;
    :meth:`fit` adds a config, checked once against the spaces, and its shape."""

    env_id: str
    env_kwargs: dict[str, Any]
    observation_space: gym.Space
    action_space: gym.Space
    time_limit: int | None
    threshold: float | None
    make_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    config: QLearningConfig | None = None
    shape: tuple[int, int] | None = None

    def make(self) -> gym.Env:
        """A new environment, as :func:`make_env` makes it (nothing checked again)."""
        return gym.make(self.env_id, **self.make_kwargs)

    def fit(self, config: QLearningConfig) -> Resolved:
        """This environment with ``config``, checked once to fit its spaces
        (:func:`~rlcourse.core.validation.table_shape`).

        Example:
            >>> resolve("MountainCar-v0").fit(QLearningConfig(bins=(12, 12))).shape
            (144, 3)
        """
        return dataclasses.replace(self, config=config, shape=self.table_shape(config))

    def table_shape(self, config: QLearningConfig) -> tuple[int, int]:
        """``(n_states, n_actions)`` of ``config``'s table, checked unless fitted."""
        if self.shape is not None and config == self.config:
            return self.shape
        return table_shape(
            self.observation_space, self.action_space, config.bins, config.tilings
        )

    def coder(self, config: QLearningConfig) -> Discretizer | TileCoder | None:
        """What numbers the rows of ``config``'s table: None for a Discrete
        space, else a :class:`Discretizer` (``tilings=1``) or a :class:`TileCoder`.

        Example:
            >>> cfg = QLearningConfig(bins=12, tilings=16)
            >>> resolve("MountainCar-v0").coder(cfg).n_features
            2704
        """
        self.table_shape(config)  # refuses a config that does not fit, once
        space = self.observation_space
        if isinstance(space, spaces.Discrete):
            return None
        bins = cast(int | tuple[int, ...], config.bins)  # set for a Box: checked
        if config.tilings > 1:
            return TileCoder.from_space(
                space, bins, config.tilings, config.low, config.high
            )
        return Discretizer.from_space(space, bins, config.low, config.high)


def resolve(
    env_id: str, env_kwargs: dict | None = None, engine: str = "auto"
) -> Resolved:
    """Check ``env_id`` and ``env_kwargs`` once and read the facts a call needs.

    With ``engine="fast"``, what the fast engine cannot run is refused first.

    Example:
        >>> env = resolve("CliffWalking-v1")
        >>> env.time_limit, env.threshold, env.observation_space
        (1000, None, Discrete(48))
    """
    env_id = resolve_env_id(env_id, stacklevel=4)
    env_kwargs = check_env_kwargs(env_kwargs)
    check_reproducible_env(env_id, env_kwargs)
    if engine == "fast":
        check_supported(env_id, env_kwargs)
    kwargs = make_kwargs(env_id, env_kwargs)
    with gym.make(env_id, **kwargs) as env:
        spaces_and_limit = env.observation_space, env.action_space, time_limit(env)
    threshold = reward_threshold(env_id)
    return Resolved(env_id, env_kwargs, *spaces_and_limit, threshold, kwargs)
