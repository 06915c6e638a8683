"""Argument checks: intervals as data, the table-size limit, reproducible envs."""

import re

import numpy as np
import pytest
from gymnasium import spaces

from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import Resolved, check_reproducible_env
from rlcourse.core.training import check_training_memory
from rlcourse.core.validation import MAX_TABLE_BYTES, Interval
from rlcourse.engines import train


def accepts(interval: Interval, value) -> bool:
    """Whether ``interval.check`` takes ``value``."""
    try:
        interval.check(value)
    except (TypeError, ValueError):
        return False
    return True


@pytest.mark.parametrize(
    ("low_open", "high_open", "text", "inside", "outside"),
    [
        (False, False, "[0, 1]", [0, 1, 0.5], [-0.1, 1.1]),
        (False, True, "[0, 1)", [0, 0.5], [1, -0.1]),
        (True, False, "(0, 1]", [1, 0.5], [0, 1.1]),
        (True, True, "(0, 1)", [0.5], [0, 1]),
    ],
)
def test_interval_ends(low_open, high_open, text, inside, outside):
    interval = Interval("x", float, 0, 1, low_open=low_open, high_open=high_open)
    assert str(interval) == text
    assert all(accepts(interval, v) for v in inside)
    assert not any(accepts(interval, v) for v in outside)
    with pytest.raises(ValueError, match=f"`x` must be in {re.escape(text)}"):
        interval.check(outside[0])


def test_interval_int_kind_and_unbounded_ends():
    episodes = Interval("episodes", int, 1, None)
    assert str(episodes) == "int >= 1" and episodes.check(np.int64(5)) == 5
    assert type(episodes.check(np.int64(5))) is int
    with pytest.raises(TypeError, match="`episodes` must be an int"):
        episodes.check(2.0)
    bounded = Interval("n", int, 1, 10)
    assert bounded.check(np.int32(10)) == 10
    with pytest.raises(TypeError, match="`n` must be an int in"):
        bounded.check(2.5)
    with pytest.raises(ValueError, match=r"`n` must be an int in \[1, 10\], got 11"):
        bounded.check(11)


def test_interval_refuses_an_int_field_without_an_included_low():
    with pytest.raises(ValueError, match="included `low`"):
        Interval("n", int, None, 10)
    with pytest.raises(ValueError, match="included `low`"):
        Interval("n", int, 0, 10, low_open=True)


# ---------------------------------------------------------------------------
# The table-size limit
# ---------------------------------------------------------------------------

BOX4 = spaces.Box(-1, 1, shape=(4,))


def test_the_issue_case_is_refused_before_allocating():
    config = QLearningConfig(bins=(100, 100, 100, 100), low=(-1,) * 4, high=(1,) * 4)
    with pytest.raises(ValueError) as info:
        train("CartPole-v1", config, seeds=range(8))
    message = str(info.value)
    assert "11.9 GiB" in message
    assert "bins=(100, 100, 100, 100)" in message
    assert "8 seeds (0, 1, 2, 3, 4, 5, 6, 7)" in message
    assert "max_table_bytes=2147483648" in message
    assert "max_table_bytes=None" in message  # how to override


def test_the_limit_can_be_lowered_or_lifted():
    config = QLearningConfig(episodes=2)
    with pytest.raises(ValueError, match="max_table_bytes=1000"):
        train("CliffWalking-v1", config, seeds=(0, 1), max_table_bytes=1000)
    result = train("CliffWalking-v1", config, seeds=(0, 1), max_table_bytes=None)
    assert result.q.nbytes == 2 * 48 * 4 * 8
    huge = QLearningConfig(bins=10**6)
    check_training_memory(_world(BOX4), huge, range(8), "gymnasium", max_bytes=None)
    with pytest.raises(ValueError, match="max_table_bytes"):
        check_training_memory(_world(BOX4), QLearningConfig(bins=3), (0,),
                              "gymnasium", max_bytes=0)  # fmt: skip


def _world(observation_space: spaces.Space) -> Resolved:
    """An environment's facts with these observations and two actions."""
    return Resolved("World-v0", {}, observation_space, spaces.Discrete(2), None, None)


def test_the_default_limit_is_two_gib():
    assert MAX_TABLE_BYTES == 2 * 1024**3
    config = QLearningConfig(episodes=1)  # returns and lengths: 3 x 8 bytes
    fits = (2 * 1024**3 - 24) // (8 * 2)  # one seed, two actions: at the limit
    check_training_memory(_world(spaces.Discrete(fits)), config, (0,), "fast")
    with pytest.raises(ValueError, match="2.0 GiB"):
        check_training_memory(_world(spaces.Discrete(fits + 1)), config, (0,), "fast")


CONFIG = QLearningConfig(episodes=7)


def test_training_bytes_counts_each_part_it_allocates():
    from rlcourse.core.training import training_bytes
    from rlcourse.core.validation import EDGE_BYTES

    cfg = QLearningConfig(episodes=100, bins=(3, 3, 8, 12))
    table = 4 * 864 * 2 * 8
    edges = (2 + 2 + 7 + 11) * EDGE_BYTES
    episodes = (2 * 4 + 1) * 100 * 8  # returns, lengths and the epsilons
    assert training_bytes(BOX4, spaces.Discrete(2), cfg, 4, "gymnasium") == {
        "Q-tables": table,
        "returns and lengths": episodes,
        "discretizer": edges,
    }
    fast = training_bytes(BOX4, spaces.Discrete(2), cfg, 4, "fast")
    assert fast["fast engine's edges"] == 4 * 11 * 8  # 4 rows of the widest, 11
    omega = QLearningConfig(episodes=100, bins=(3, 3, 8, 12), omega=0.8)
    assert (
        training_bytes(BOX4, spaces.Discrete(2), omega, 4, "fast")["visit counts"]
        == table
    )  # written as it learns, so resident
    tiles = QLearningConfig(episodes=100, bins=4, tilings=8)
    parts = training_bytes(BOX4, spaces.Discrete(2), tiles, 1, "gymnasium")
    assert parts["Q-tables"] == 8 * 5**4 * 2 * 8
    assert parts["discretizer"] == (4 * 3 + 8 * 4 * 4) * EDGE_BYTES
    assert training_bytes(
        spaces.Discrete(48), spaces.Discrete(4), CONFIG, 2, "fast"
    ) == {
        "Q-tables": 2 * 48 * 4 * 8,
        "returns and lengths": 5 * CONFIG.episodes * 8,
    }


# ---------------------------------------------------------------------------
# Environments that would draw a new world at every make
# ---------------------------------------------------------------------------


def test_frozen_lake_with_a_random_map_is_refused():
    with pytest.raises(ValueError, match="new random map for every environment"):
        train(
            "FrozenLake-v1", QLearningConfig(episodes=2), env_kwargs={"map_name": None}
        )


def test_frozen_lake_with_a_fixed_map_is_fine():
    from gymnasium.envs.toy_text.frozen_lake import generate_random_map

    desc = generate_random_map(size=5, seed=3)
    kwargs = {"map_name": None, "desc": desc}
    check_reproducible_env("FrozenLake-v1", kwargs)
    first = train("FrozenLake-v1", QLearningConfig(episodes=30), env_kwargs=kwargs)
    again = train("FrozenLake-v1", QLearningConfig(episodes=30), env_kwargs=kwargs)
    assert first.q.shape == (1, 25, 4)
    np.testing.assert_array_equal(first.q, again.q)
    check_reproducible_env("FrozenLake8x8-v1", {})
    check_reproducible_env("CartPole-v1", {"map_name": None})


def test_episodes_are_bounded_like_the_table():
    from rlcourse.core.validation import MAX_EPISODES

    assert QLearningConfig(episodes=MAX_EPISODES).episodes == MAX_EPISODES
    with pytest.raises(
        ValueError, match=rf"`episodes` must be an int in \[1, {MAX_EPISODES:_}\], got"
    ):
        QLearningConfig(episodes=10**12)
    # The per-episode arrays of one seed (returns, lengths, epsilons) fit the
    # table's memory limit.
    assert MAX_EPISODES * 3 * 8 <= MAX_TABLE_BYTES


@pytest.mark.parametrize(
    ("observation_space", "action_space", "bins", "shape"),
    [
        (spaces.Discrete(48), spaces.Discrete(4), None, (48, 4)),
        (spaces.Box(-1, 1, shape=(2,)), spaces.Discrete(3), (4, 5), (20, 3)),
        (spaces.Box(-1, 1, shape=(4,)), spaces.Discrete(2), 3, (81, 2)),
    ],
)
def test_table_shape_is_one_row_per_state_and_one_column_per_action(
    observation_space, action_space, bins, shape
):
    from rlcourse.core.validation import table_shape

    assert table_shape(observation_space, action_space, bins) == shape


@pytest.mark.parametrize(
    ("observation_space", "action_space", "bins", "error", "message"),
    [
        (spaces.Discrete(4), spaces.Box(-1, 1), None, TypeError, "Discrete action"),
        (spaces.Discrete(4), spaces.Discrete(2), 3, ValueError, "already discrete"),
        (spaces.Box(-1, 1, shape=(2,)), spaces.Discrete(2), None, ValueError, "bins"),
        (spaces.Box(-1, 1, shape=(2,)), spaces.Discrete(2), (3,), ValueError, "one e"),
        (spaces.MultiBinary(3), spaces.Discrete(2), None, TypeError, "Discrete or Box"),
    ],
)
def test_table_shape_names_what_is_not_tabular(
    observation_space, action_space, bins, error, message
):
    from rlcourse.core.validation import table_shape

    with pytest.raises(error, match=message):
        table_shape(observation_space, action_space, bins)
