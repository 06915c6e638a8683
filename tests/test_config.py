import dataclasses

import numpy as np
import pytest

from rlcourse.core.config import CONSTRAINTS, OPTIONAL, QLearningConfig
from rlcourse.core.environments import CARTPOLE_BOUNDS, FACTS, config_for
from tests.test_validation import accepts


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("alpha", 0, r"`alpha` must be in \(0, 1\], got 0"),
        ("alpha", 1.5, r"`alpha` must be in \(0, 1\], got 1.5"),
        ("gamma", -0.1, r"`gamma` must be in \[0, 1\], got -0.1"),
        ("gamma", 1.01, r"`gamma` must be in \[0, 1\], got 1.01"),
        ("epsilon_start", 2, r"`epsilon_start` must be in \[0, 1\], got 2"),
        ("epsilon_end", -1, r"`epsilon_end` must be in \[0, 1\], got -1"),
        ("epsilon_decay", 0, r"`epsilon_decay` must be in \(0, 1\], got 0"),
        ("epsilon_decay", 1.1, r"`epsilon_decay` must be in \(0, 1\], got 1.1"),
        ("episodes", 0, r"`episodes` must be an int in \[1, 50_000_000\], got 0"),
        ("bins", 0, r"`bins` must hold ints >= 1, got 0"),
        ("bins", (3, -1), r"`bins` must hold ints >= 1, got \(3, -1\)"),
        ("alpha", float("nan"), r"`alpha` must be in \(0, 1\], got nan"),
    ],
)
def test_bad_values_name_the_field_the_value_and_the_range(field, value, message):
    with pytest.raises(ValueError, match=message):
        QLearningConfig(**{field: value})


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("episodes", 10.0),
        ("episodes", True),
        ("alpha", "0.1"),
        ("bins", 2.5),
        ("bins", "3"),
    ],
)
def test_wrong_types_raise_type_error(field, value):
    with pytest.raises(TypeError, match=f"`{field}`"):
        QLearningConfig(**{field: value})


def test_replace_validates_too():
    with pytest.raises(ValueError, match="`gamma`"):
        dataclasses.replace(QLearningConfig(), gamma=2.0)


def test_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        QLearningConfig().alpha = 0.5


def test_sequences_are_stored_as_tuples_and_one_int_stays_an_int():
    cfg = QLearningConfig(bins=[3, 4], low=[0, -1], high=[1, 1])
    assert cfg.bins == (3, 4) and cfg.low == (0.0, -1.0) and cfg.high == (1.0, 1.0)
    assert QLearningConfig(bins=5).bins == 5
    hash(cfg)  # usable as a dict key for sweeps


def test_bounds_need_bins_and_matching_lengths():
    with pytest.raises(ValueError, match="`bins` is None"):
        QLearningConfig(low=(0.0,))
    with pytest.raises(ValueError, match="one entry per dimension"):
        QLearningConfig(bins=(2, 2), low=(0.0,), high=(1.0,))
    with pytest.raises(ValueError, match=r"`high\[0\]` must be greater"):
        QLearningConfig(bins=2, low=(1.0,), high=(0.0,))
    with pytest.raises(ValueError, match="finite"):
        QLearningConfig(bins=2, low=(float("-inf"),), high=(1.0,))


def test_none_entries_in_bounds_keep_the_space_bound():
    cfg = QLearningConfig(bins=2, low=(None, -3.0), high=(None, 3.0))
    assert cfg.low == (None, -3.0)


def test_presets_cover_the_course_environments():
    for env_id in (
        "CartPole-v1",
        "MountainCar-v0",
        "FrozenLake-v1",
        "CliffWalking-v1",
        "Taxi-v4",
    ):
        assert isinstance(config_for(env_id), QLearningConfig)


def test_cartpole_preset_bounds_match_the_termination_limits():
    cfg = config_for("CartPole-v1")
    assert (cfg.low, cfg.high) == CARTPOLE_BOUNDS
    assert cfg.high[0] == 2.4 and cfg.high[2] == pytest.approx(0.21, abs=0.001)
    assert cfg.epsilon_end == 0.0


def test_taxi_v3_is_mapped_to_v4_with_a_warning():
    with pytest.warns(UserWarning, match="Taxi-v4"):
        assert config_for("Taxi-v3") == FACTS["Taxi-v4"].preset


def test_unknown_ids_list_the_presets():
    with pytest.raises(ValueError, match="CartPole-v1"):
        config_for("Pong-v5")


# ---------------------------------------------------------------------------
# Bad inputs generated from the constraints table
# ---------------------------------------------------------------------------


def _outside(constraint):
    """Values just outside ``constraint``'s interval (and its open ends)."""
    values = []
    if constraint.low is not None:
        values.append(constraint.low - (1 if constraint.kind is int else 1e-9))
        if constraint.low_open:
            values.append(constraint.kind(constraint.low))
    if constraint.high is not None:
        values.append(constraint.high + (1 if constraint.kind is int else 1e-9))
        if constraint.high_open:
            values.append(constraint.kind(constraint.high))
    if constraint.kind is float:
        values += [float("nan"), float("inf"), -float("inf")]
    return values


def _inside(constraint):
    """Values inside: each closed end, and a point between the ends."""
    low = constraint.low if constraint.low is not None else -10
    high = constraint.high if constraint.high is not None else low + 10
    values = [(low + high) / 2 if constraint.kind is float else int(low) + 1]
    if not constraint.low_open and constraint.low is not None:
        values.append(constraint.kind(constraint.low))
    if not constraint.high_open and constraint.high is not None:
        values.append(constraint.kind(constraint.high))
    return values


BAD_VALUES = [(name, value) for name, c in CONSTRAINTS.items() for value in _outside(c)]
GOOD_VALUES = [(name, value) for name, c in CONSTRAINTS.items() for value in _inside(c)]


def test_the_table_covers_every_numeric_field():
    numeric = {
        f.name
        for f in dataclasses.fields(QLearningConfig)
        if f.name not in ("bins", "low", "high", "truncation_is_terminal", "algorithm")
    }
    assert set(CONSTRAINTS) == numeric
    for name, constraint in CONSTRAINTS.items():
        assert constraint.name == name


@pytest.mark.parametrize(("field", "value"), BAD_VALUES)
def test_values_outside_the_table_are_refused_with_the_field_and_range(field, value):
    with pytest.raises(ValueError) as info:
        QLearningConfig(**{field: value})
    message = str(info.value)
    assert f"`{field}`" in message and str(CONSTRAINTS[field]) in message
    assert not accepts(CONSTRAINTS[field], value)


@pytest.mark.parametrize(("field", "value"), GOOD_VALUES)
def test_values_inside_the_table_are_accepted(field, value):
    assert getattr(QLearningConfig(**{field: value}), field) == value
    assert accepts(CONSTRAINTS[field], value)


@pytest.mark.parametrize("field", list(CONSTRAINTS))
@pytest.mark.parametrize("value", ["0.5", None, True, [1], 1j])
def test_wrong_types_from_the_table_raise_type_error(field, value):
    if value is None and field in OPTIONAL:
        assert getattr(QLearningConfig(**{field: None}), field) is None
        return
    with pytest.raises(TypeError, match=f"`{field}`"):
        QLearningConfig(**{field: value})


@pytest.mark.parametrize(("field", "value"), GOOD_VALUES)
def test_numpy_scalars_become_python_numbers(field, value):
    kind = CONSTRAINTS[field].kind
    numpy_value = np.int64(value) if kind is int else np.float64(value)
    stored = getattr(QLearningConfig(**{field: numpy_value}), field)
    assert type(stored) is kind and stored == value


def test_numpy_bins_keep_their_meaning():
    assert QLearningConfig(bins=np.int64(3)).bins == 3
    assert type(QLearningConfig(bins=np.int64(3)).bins) is int
    assert QLearningConfig(bins=np.array([3, 4])).bins == (3, 4)
    assert all(type(b) is int for b in QLearningConfig(bins=np.arange(2, 5)).bins)


def test_a_config_from_an_arange_sweep_saves_and_loads(tmp_path):
    from rlcourse.engines import train
    from rlcourse.storage import load, save

    for episodes in np.arange(2, 4):
        config = QLearningConfig(episodes=episodes, alpha=np.float64(0.5))
        result = train("FrozenLake-v1", config)
        save(result, tmp_path / "sweep.npz")
        assert load(tmp_path / "sweep.npz").config == config


@pytest.mark.parametrize("value", [1, 0, "yes", None, 1.0])
def test_truncation_is_terminal_must_be_a_bool(value):
    with pytest.raises(
        TypeError, match="`truncation_is_terminal` must be True or False"
    ):
        QLearningConfig(truncation_is_terminal=value)


def test_truncation_is_terminal_is_stored_as_a_python_bool():
    cfg = QLearningConfig(truncation_is_terminal=np.bool_(True))
    assert cfg.truncation_is_terminal is True
    assert QLearningConfig().truncation_is_terminal is False


def test_q_init_defaults_to_zero_and_takes_any_finite_float():
    assert QLearningConfig().q_init == 0.0
    assert QLearningConfig(q_init=-100).q_init == -100.0
    with pytest.raises(ValueError, match=r"`q_init` must be in \(-inf, inf\), got nan"):
        QLearningConfig(q_init=float("nan"))
