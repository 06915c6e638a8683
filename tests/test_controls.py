"""Tests for rlcourse.explorer.controls: the explorer's controls as data, no widgets."""

from __future__ import annotations

import dataclasses

import pytest

from rlcourse.core.config import CONSTRAINTS, QLearningConfig
from rlcourse.core.environments import config_for
from rlcourse.explorer.controls import (
    CONTROLS,
    apply,
    bin_labels,
    check_controls,
    starting_values,
)
from tests.test_validation import accepts

CLIFF = config_for("CliffWalking-v1")
CARTPOLE = config_for("CartPole-v1")
LAKE = config_for("FrozenLake-v1")


def test_open_bounds_come_from_the_constraints_one_step_inside():
    for name in ("alpha", "gamma", "epsilon_decay", "omega"):
        control = CONTROLS[name]
        interval = CONSTRAINTS[name]
        fitted = control.fit(0.95)
        assert control.high is None and fitted.high == interval.high == 1.0
    omega = CONTROLS["omega"].fit(0.8)
    assert omega.low == 0.51  # 0.5 is excluded: the slider starts a step above
    assert not accepts(CONSTRAINTS["omega"], 0.5)
    assert accepts(CONSTRAINTS["omega"], omega.low)
    assert CONTROLS["epsilon_end"].fit(0.1).low == CONSTRAINTS["epsilon_end"].low
    episodes = CONTROLS["episodes"].fit(500)  # episodes >= 1, on the value's grid
    assert 1 <= episodes.low < 1 + episodes.step and (500 - episodes.low) % 25 == 0


def test_a_range_widens_and_refines_to_hold_its_starting_value():
    assert CONTROLS["alpha"].fit(0.001) == (0.001, 1.0, 0.001, ".3f")
    gamma = CONTROLS["gamma"].fit(0.9995)
    assert gamma.step == 0.0001 and gamma.format == ".4f"
    episodes = CONTROLS["episodes"].fit(43)
    assert episodes.high == 4 * 43 and (43 - episodes.low) % episodes.step == 0


def test_starting_values_follow_the_order_given_and_the_environment():
    values = starting_values(("bins", "gamma", "alpha"), "CartPole-v1", CARTPOLE)
    assert values == {"alpha": 0.1, "gamma": 0.995, "bins": (3, 3, 8, 12)}
    assert list(values) == ["bins", "gamma", "alpha"]  # issue 32: not CONTROLS'
    order = ("epsilon_end", "gamma", "epsilon_decay", "alpha")
    assert list(starting_values(order, "CartPole-v1", CARTPOLE)) == list(order)
    one_int = dataclasses.replace(CARTPOLE, bins=5, low=None, high=None)
    assert starting_values("bins", "CartPole-v1", one_int) == {"bins": (5,) * 4}
    # A discrete observation space has no bins to slide.
    assert starting_values(("alpha", "bins"), "CliffWalking-v1", CLIFF) == {
        "alpha": 0.5
    }


def test_an_env_control_starts_at_env_kwargs_else_at_the_envs_default():
    assert starting_values("is_slippery", "FrozenLake-v1", LAKE) == {
        "is_slippery": True
    }
    assert starting_values("is_slippery", "CliffWalking-v1", CLIFF) == {
        "is_slippery": False
    }
    given = starting_values(
        "is_slippery", "FrozenLake-v1", LAKE, {"is_slippery": False}
    )
    assert given == {"is_slippery": False}
    with pytest.raises(ValueError, match="is_slippery.*CartPole-v1 does not"):
        starting_values("is_slippery", "CartPole-v1", CARTPOLE)


def test_the_omega_control_needs_a_config_with_omega():
    with pytest.raises(ValueError, match="omega.*got omega=None"):
        starting_values("omega", "FrozenLake-v1", LAKE)
    with_omega = dataclasses.replace(LAKE, omega=0.7)
    assert starting_values("omega", "FrozenLake-v1", with_omega) == {"omega": 0.7}


def test_apply_sets_config_fields_and_env_kwargs_apart():
    config, kwargs = apply(
        {"alpha": 0.3, "is_slippery": False, "bins[0]": 2, "bins[1]": 4},
        QLearningConfig(bins=(9, 9)),
        {"map_name": "8x8"},
    )
    assert config == QLearningConfig(alpha=0.3, bins=(2, 4))
    assert kwargs == {"map_name": "8x8", "is_slippery": False}
    config, kwargs = apply({"bins": (3, 3)}, QLearningConfig(bins=(9, 9)))
    assert config.bins == (3, 3) and kwargs == {}
    with pytest.raises(ValueError, match="alpha"):
        apply({"alpha": 0.0}, LAKE)  # checked like every config


def test_check_controls_takes_one_name_or_several():
    assert check_controls("alpha") == ("alpha",)
    assert check_controls(["alpha", "is_slippery"]) == ("alpha", "is_slippery")
    with pytest.raises(ValueError, match=r"Unknown controls \['alfa'\]"):
        check_controls(("alfa",))
    assert check_controls(("gamma", "alpha")) == ("gamma", "alpha")
    with pytest.raises(ValueError, match=r"names \['alpha'\] more than once"):
        check_controls(("alpha", "gamma", "alpha"))


def test_every_row_is_a_known_kind_and_target():
    for name, control in CONTROLS.items():
        assert control.name == name
        assert control.kind in ("float", "int", "bool")
        assert control.sets in ("config", "env")
        if control.sets == "config":
            assert name in {f.name for f in dataclasses.fields(QLearningConfig)}


def test_the_planning_steps_control_goes_from_no_planning_to_the_books_50():
    # Figure 8.2's n = 0, 5 and 50 all lie on the slider that starts at 5.
    fitted = CONTROLS["planning_steps"].fit(5)
    assert (fitted.low, fitted.high, fitted.step) == (0, 50, 1)
    assert CONTROLS["planning_steps"].fit(80).high == 160  # widened to hold it
    config, _ = apply(
        {"planning_steps": 0}, dataclasses.replace(CLIFF, planning_steps=5)
    )
    assert config == dataclasses.replace(CLIFF, planning_steps=0)


def test_bins_sliders_unnamed_by_the_environment_are_numbered():
    assert bin_labels("rlcourse/Unknown-v0", 1) == ["bins: dimension 0"]
    assert bin_labels("MountainCar-v0", 3) == [f"bins: dimension {i}" for i in range(3)]
