import gymnasium as gym
import pytest

from rlcourse.core.environments import (
    DEFAULT_MAX_STEPS,
    encoder,
    make_env,
    reward_threshold,
)


def test_make_env_accepts_a_retired_id_with_a_warning():
    with pytest.warns(UserWarning, match="Taxi-v4"):
        env = make_env("Taxi-v3")
    assert env.spec.id == "Taxi-v4"


def test_an_env_without_a_time_limit_is_capped_unless_told_otherwise():
    assert make_env("CliffWalking-v1").spec.max_episode_steps == DEFAULT_MAX_STEPS
    env = make_env("CliffWalking-v1", {"max_episode_steps": 30})
    assert env.spec.max_episode_steps == 30
    assert make_env("CartPole-v1").spec.max_episode_steps == 500  # official limit kept


def test_extra_keywords_reach_gym_make():
    env = make_env("CartPole-v1", render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == (400, 600, 3)


def test_reward_thresholds_come_from_the_spec():
    assert reward_threshold("CartPole-v1") == 475.0
    assert reward_threshold("MountainCar-v0") == -110.0
    assert reward_threshold("CliffWalking-v1") is None


def test_discrete_observations_are_their_own_state_index():
    encode, n_states = encoder(gym.make("FrozenLake-v1"), None)
    assert (encode(7), n_states) == (7, 16)


@pytest.mark.parametrize(
    ("steps", "error", "message"),
    [
        (None, ValueError, "no time limit, so an episode could run forever"),
        (0, ValueError, r"`env_kwargs\['max_episode_steps'\]` must be an int in \[1,"),
        (2.5, TypeError, r"`env_kwargs\['max_episode_steps'\]` must be an int"),
    ],
)
def test_a_missing_or_bad_time_limit_is_refused(steps, error, message):
    with pytest.raises(error, match=message):
        make_env("CliffWalking-v1", {"max_episode_steps": steps})


def test_none_keeps_the_specs_own_limit_where_there_is_one():
    assert make_env("CartPole-v1", {"max_episode_steps": None}).spec.max_episode_steps
    assert (
        make_env("CliffWalking-v1", {"max_episode_steps": 7}).spec.max_episode_steps
        == 7
    )


@pytest.mark.parametrize("steps", [2**63, 10**30])
def test_a_time_limit_beyond_int64_is_refused_by_name(steps):
    with pytest.raises(
        ValueError,
        match=rf"`env_kwargs\['max_episode_steps'\]` must be an int in "
        rf"\[1, 2\*\*63 - 1\], got {steps}",
    ):
        make_env("CliffWalking-v1", {"max_episode_steps": steps})
    assert make_env("CliffWalking-v1", {"max_episode_steps": 2**63 - 1})


def test_the_fast_engine_reads_max_episode_steps_none_as_the_specs_limit():
    from rlcourse.core.environments import unsupported_reason

    assert unsupported_reason("FrozenLake-v1", {"max_episode_steps": None}) is None
    assert "no time limit" in unsupported_reason(
        "CliffWalking-v1", {"max_episode_steps": None}
    )
