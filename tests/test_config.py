import dataclasses

import pytest

from rlcourse.config import PRESETS, QLearningConfig, config_for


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
        ("episodes", 0, r"`episodes` must be an int >= 1, got 0"),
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
    assert cfg.high[0] == 2.4 and cfg.high[2] == pytest.approx(0.21, abs=0.001)
    assert cfg.epsilon_end == 0.0


def test_taxi_v3_is_mapped_to_v4_with_a_warning():
    with pytest.warns(UserWarning, match="Taxi-v4"):
        assert config_for("Taxi-v3") == PRESETS["Taxi-v4"]


def test_unknown_ids_list_the_presets():
    with pytest.raises(ValueError, match="CartPole-v1"):
        config_for("Pong-v5")
