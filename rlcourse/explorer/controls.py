"""The explorer's controls as data: what each one sets, and its slider's range.

Plain Python, tested without widgets; :mod:`rlcourse.explorer.widgets` turns each row
of :data:`CONTROLS` into an ipywidget.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

from rlcourse.core.config import CONSTRAINTS, QLearningConfig
from rlcourse.core.environments import OBSERVATION_NAMES, make_env

Bound = float | Callable[[float], float] | None


class SliderRange(NamedTuple):
    """Where a slider starts and ends, its step and its readout's format."""

    low: float
    high: float
    step: float
    format: str


@dataclasses.dataclass(frozen=True)
class Control:
    """One row of :data:`CONTROLS`.

    Attributes:
        name, label: The config field or the environment's keyword argument;
            the control's label in words.
        kind: ``"float"`` or ``"int"`` (a slider), or ``"bool"`` (a checkbox).
        low, high, step: The slider's usual ends and step, each a number or a
            function of the starting value; a None end is the field's own
            (:data:`~rlcourse.core.config.CONSTRAINTS`, one step inside if open).
            The readout shows a float to its step's decimals.
        sets: ``"config"`` (a config field) or ``"env"`` (``gymnasium.make``).
    """

    name: str
    kind: str
    low: Bound = None
    high: Bound = None
    step: Bound = None
    sets: str = "config"
    label: str = ""

    def tooltip(self) -> str:
        """Where the control's value goes, by name: the config field or keyword."""
        if self.sets == "env":
            return f"gymnasium.make(..., {self.name}=...)"
        return f"QLearningConfig.{self.name}"

    def fit(self, value: float) -> SliderRange:
        """The slider's range for the start ``value``, widened and refined to fit it.

        Example:
            >>> CONTROLS["alpha"].fit(0.001)
            SliderRange(low=0.001, high=1.0, step=0.001, format='.3f')
        """
        low, high = _at(self.low, value), _at(self.high, value)
        step = _at(self.step, value)
        if step is None:
            raise ValueError(f"The `{self.name}` control has no step")
        interval = CONSTRAINTS.get(self.name)
        if low is None:  # the field's own end, one step inside if excluded
            if interval is None or interval.low is None:
                raise ValueError(f"The `{self.name}` control needs a lower end")
            low = interval.low + step * interval.low_open
        if high is None:
            if interval is None or interval.high is None:
                raise ValueError(f"The `{self.name}` control needs an upper end")
            high = interval.high - step * interval.high_open
        low, high = min(low, value), max(high, value)
        if self.kind == "int":
            low = value - step * ((value - low) // step)  # the value is on the grid
            return SliderRange(low, high, step, "d")
        if _decimals(value) > _decimals(step) or not _on_grid(value, low, step):
            step = 10.0 ** -max(_decimals(value), _decimals(step))  # holds the value
        return SliderRange(low, high, step, f".{_decimals(step)}f")


def _doubled(floor: int) -> Callable[[float], float]:
    """An upper end of twice the starting value, and at least ``floor``."""
    return lambda n: max(floor, 2 * n)


#: Every control; ``bins`` is one slider per dimension.
CONTROLS: dict[str, Control] = {
    c.name: c
    for c in (
        Control("alpha", "float", low=0.01, step=0.01, label="learning rate α"),
        Control("omega", "float", step=0.01, label="step-size exponent ω"),
        Control("gamma", "float", low=0.5, step=0.001, label="discount γ"),
        Control(
            "epsilon_decay", "float", low=0.9, step=0.0005, label="ε decay per episode"
        ),
        Control("epsilon_end", "float", high=0.5, step=0.005, label="ε floor"),
        Control(
            "episodes",
            "int",
            high=lambda n: 4 * n,
            step=lambda n: max(1, n // 20),
            label="training episodes",
        ),
        Control("bins", "int", 1, _doubled(30), 1, label="bins per dimension"),
        Control("tilings", "int", 1, 32, 1, label="number of tilings"),
        Control("planning_steps", "int", 0, _doubled(50), 1, label="planning steps n"),
        Control("is_slippery", "bool", sets="env", label="slippery ice"),
    )
}


def bin_labels(env_id: str, n_dims: int) -> list[str]:
    """The label of each bins slider: ``"bins: pole angle"``, ...

    Example:
        >>> bin_labels("MountainCar-v0", 2)
        ['bins: position', 'bins: velocity']
    """
    names: Sequence[str] = OBSERVATION_NAMES.get(env_id, ())
    if len(names) != n_dims:
        names = [f"dimension {i}" for i in range(n_dims)]
    return [f"bins: {name}" for name in names]


#: The controls an explorer shows unless told otherwise.
DEFAULT_CONTROLS = ("alpha", "gamma", "bins")


def check_controls(controls: str | Sequence[str]) -> tuple[str, ...]:
    """``controls`` as a tuple of :data:`CONTROLS`' names, each once (one string
    is one name).

    Example:
        >>> check_controls(["gamma", "alpha"])
        ('gamma', 'alpha')
    """
    controls = (controls,) if isinstance(controls, str) else tuple(controls)
    unknown = [name for name in controls if name not in CONTROLS]
    if unknown:
        raise ValueError(
            f"Unknown controls {unknown}; `controls` may hold any of {tuple(CONTROLS)}"
        )
    twice = sorted({name for name in controls if controls.count(name) > 1})
    if twice:
        raise ValueError(
            f"`controls` names {twice} more than once, got {controls}; give each "
            f"control once, in the order it should appear"
        )
    return controls


def starting_values(
    names: Sequence[str],
    env_id: str,
    config: QLearningConfig,
    env_kwargs: Mapping | None = None,
) -> dict:
    """Each control's starting value, in the order of ``names``.

    Config fields start at ``config``'s value (``bins`` one per dimension,
    none for a discrete space); keyword arguments at ``env_kwargs``' value,
    else the environment's default.

    Raises:
        ValueError: ``omega`` with ``config.omega`` None, or a keyword the
            environment does not take.

    Example:
        >>> from rlcourse.core.environments import config_for
        >>> lake = config_for("FrozenLake-v1")
        >>> starting_values(("gamma", "is_slippery"), "FrozenLake-v1", lake)
        {'gamma': 0.99, 'is_slippery': True}
    """
    values = {}
    for name in check_controls(names):
        if CONTROLS[name].sets == "env":
            values[name] = _env_default(env_id, name, env_kwargs or {})
        elif name == "omega" and config.omega is None:
            raise ValueError(
                "The `omega` control needs a config with `omega` set (a number "
                f"in {CONSTRAINTS['omega']}), got omega=None"
            )
        elif name == "bins" and config.bins is not None:
            with make_env(env_id, dict(env_kwargs or {})) as env:
                n_dims = math.prod(env.observation_space.shape or ())
            bins = config.bins
            values[name] = (bins,) * n_dims if isinstance(bins, int) else bins
        elif name != "bins":
            values[name] = getattr(config, name)
    return values


def apply(
    values: Mapping, config: QLearningConfig, env_kwargs: Mapping | None = None
) -> tuple[QLearningConfig, dict]:
    """The config and env kwargs that the controls' ``values`` describe (bins
    as ``"bins"``, a tuple, or as ``"bins[0]"``, ``"bins[1]"``, ...).

    Example:
        >>> from rlcourse.core.environments import config_for
        >>> config, kwargs = apply({"alpha": 0.5, "is_slippery": False},
        ...                        config_for("FrozenLake-v1"))
        >>> config.alpha, kwargs
        (0.5, {'is_slippery': False})
    """
    changes: dict[str, Any] = {}
    env = dict(env_kwargs or {})
    per_dim = [v for name, v in values.items() if name.startswith("bins[")]
    for name, value in values.items():
        if name.startswith("bins"):
            continue
        target = env if CONTROLS[name].sets == "env" else changes
        target[name] = value
    if "bins" in values or per_dim:
        changes["bins"] = tuple(values.get("bins", per_dim))
    return dataclasses.replace(config, **changes), env


def _env_default(env_id: str, name: str, env_kwargs: Mapping) -> Any:
    """``env_kwargs[name]``, else the default of ``gymnasium.make(env_id)``."""
    if name in env_kwargs:
        return env_kwargs[name]
    spec = gym.spec(env_id)
    if name in spec.kwargs:
        return spec.kwargs[name]
    entry = spec.entry_point
    creator = load_env_creator(entry) if isinstance(entry, str) else entry
    if not callable(creator):
        raise ValueError(f"{env_id} has no entry point to read `{name}` from")
    parameters = inspect.signature(creator).parameters
    if name not in parameters or parameters[name].default is inspect.Parameter.empty:
        raise ValueError(
            f"The `{name}` control needs an environment that takes `{name}`; "
            f"{env_id} does not (it takes {sorted(parameters)})"
        )
    return parameters[name].default


def _at(bound: Bound, value: float) -> float | None:
    """A bound or step for the starting ``value``: a number, or a function of it."""
    return bound(value) if callable(bound) else bound


def _decimals(x: float) -> int:
    """The decimals that write ``x`` exactly, at most 6: 0.005 -> 3."""
    return next((d for d in range(6) if abs(round(x, d) - x) < 1e-12), 6)


def _on_grid(value: float, low: float, step: float) -> bool:
    """Is ``value`` one of ``low``, ``low + step``, ``low + 2 * step``, ...?"""
    steps = (value - low) / step
    return abs(steps - round(steps)) < 1e-9
