import dataclasses
import os
import pathlib
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

import rlcourse.core.training as training
from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import config_for
from rlcourse.core.training import TrainingResult
from rlcourse.engines import evaluate, train
from tests import fake_env  # noqa: F401  (registers Corridor-v0)

CLIFF = QLearningConfig(
    episodes=60,
    alpha=0.5,
    gamma=1.0,
    epsilon_start=0.1,
    epsilon_end=0.1,
    epsilon_decay=1.0,
)


class Stay(gym.Env):
    """One state, +1 every step, never terminates: only the time limit ends it."""

    observation_space = spaces.Discrete(1)
    action_space = spaces.Discrete(1)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return 0, {}

    def step(self, action):
        return 0, 1.0, False, False, {}


gym.register("Stay-v0", entry_point=Stay, max_episode_steps=3)


def train_ref(*args, **kwargs) -> TrainingResult:
    """The reference engine, whose loop these tests are about."""
    return train(*args, engine="gymnasium", **kwargs)


def test_result_has_every_field_with_the_right_shape():
    result = train_ref("CliffWalking-v1", CLIFF, seeds=(0, 1, 2))
    assert isinstance(result, TrainingResult)
    assert result.returns.shape == result.lengths.shape == (3, 60)
    assert result.q.shape == (3, 48, 4)
    assert result.seeds == (0, 1, 2)
    assert result.env_id == "CliffWalking-v1"
    assert result.env_kwargs == {}
    assert result.discretizer is None
    assert result.config is CLIFF
    assert result.steps == result.lengths.sum()
    assert result.seconds > 0
    assert result.engine == "gymnasium"
    assert not result.interrupted
    assert (result.returns <= -13).all()  # the shortest path costs 13


def test_same_seeds_give_identical_results():
    a = train("CliffWalking-v1", CLIFF, seeds=(3, 4), engine="gymnasium")
    b = train("CliffWalking-v1", CLIFF, seeds=(3, 4), engine="gymnasium")
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.returns, b.returns)
    np.testing.assert_array_equal(a.lengths, b.lengths)


def test_different_seeds_differ():
    result = train_ref("CliffWalking-v1", CLIFF, seeds=(0, 1))
    assert not np.array_equal(result.returns[0], result.returns[1])


def test_a_seeds_result_does_not_depend_on_the_other_seeds():
    together = train_ref(
        "FrozenLake-v1", QLearningConfig(episodes=200), seeds=(5, 6, 7)
    )
    alone = train_ref("FrozenLake-v1", QLearningConfig(episodes=200), seeds=(6,))
    np.testing.assert_array_equal(together.q[1], alone.q[0])
    np.testing.assert_array_equal(together.returns[1], alone.returns[0])


def test_a_continuous_observation_is_discretized():
    cfg = QLearningConfig(episodes=30, bins=5, alpha=0.5, gamma=0.9)
    result = train_ref("Corridor-v0", cfg, env_kwargs={"continuous": True})
    assert result.discretizer is not None and result.discretizer.n_states == 5
    assert result.q.shape == (1, 5, 2)
    assert result.env_kwargs == {"continuous": True}


def test_truncation_is_bootstrapped_but_termination_is_not():
    # Stay-v0: Q = 1 + 0.5 Q has the fixed point 2. Treating the time limit as
    # an end would pull Q back to 1 at the last step of every episode.
    cfg = QLearningConfig(
        episodes=40, alpha=1.0, gamma=0.5, epsilon_start=0.0, epsilon_end=0.0
    )
    assert train_ref("Stay-v0", cfg).q[0, 0, 0] == pytest.approx(2.0, abs=1e-6)
    # Corridor: the last move into the goal terminates, so its value is the reward.
    cfg = QLearningConfig(episodes=300, alpha=0.5, gamma=0.9)
    q = train_ref("Corridor-v0", cfg).q[0]
    assert q[4, 1] == pytest.approx(1.0, abs=1e-3)
    assert q[3, 1] == pytest.approx(0.9, abs=1e-2)


def test_env_kwargs_reach_gymnasium():
    cfg = QLearningConfig(episodes=300, alpha=0.5, gamma=0.95, epsilon_decay=0.98)
    result = train_ref("FrozenLake-v1", cfg, env_kwargs={"is_slippery": False})
    assert evaluate(result, episodes=1).mean == 1.0  # a deterministic lake is solved


def test_box_observations_need_bins():
    with pytest.raises(ValueError, match="needs `bins`"):
        train("MountainCar-v0", QLearningConfig(episodes=1), engine="gymnasium")


def test_infinite_bounds_are_named():
    with pytest.raises(ValueError, match=r"dimensions \[1, 3\]"):
        train("CartPole-v1", QLearningConfig(episodes=1, bins=3), engine="gymnasium")


def test_discrete_observations_refuse_bins():
    with pytest.raises(ValueError, match="already discrete"):
        train("FrozenLake-v1", QLearningConfig(episodes=1, bins=3))


def test_other_action_spaces_are_refused_by_name():
    cfg = QLearningConfig(episodes=1, bins=4)
    with pytest.raises(TypeError, match="Discrete action space.*Box"):
        train("MountainCarContinuous-v0", cfg)


def test_other_observation_spaces_are_refused_by_name():
    with pytest.raises(TypeError, match="Discrete or Box observation space.*Tuple"):
        train("Blackjack-v1", QLearningConfig(episodes=1))


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"seeds": ()}, ValueError, "at least one seed"),
        ({"seeds": (1, 1)}, ValueError, "distinct"),
        (
            {"seeds": (-1,)},
            ValueError,
            r"`seeds` must be an int in \[0, 2\*\*63 - 1\], got -1",
        ),
        # A seed save could not store (an int64) is refused before training.
        (
            {"seeds": (2**63,)},
            ValueError,
            r"\[0, 2\*\*63 - 1\], got 9223372036854775808",
        ),
        ({"seeds": 1.5}, TypeError, "`seeds`"),
        ({"engine": "turbo"}, ValueError, "`engine` must be one of"),
        ({"env_kwargs": [1]}, TypeError, "`env_kwargs` must be a dict"),
        ({"config": {"alpha": 0.1}}, TypeError, "`config` must be a QLearningConfig"),
    ],
)
def test_bad_arguments_are_named(kwargs, error, message):
    with pytest.raises(error, match=message):
        train("FrozenLake-v1", **{"config": QLearningConfig(episodes=1), **kwargs})


def test_one_int_seed_is_accepted():
    assert train("FrozenLake-v1", QLearningConfig(episodes=2), seeds=4).seeds == (4,)


def test_an_interruption_returns_the_finished_episodes(monkeypatch):
    full = train("CliffWalking-v1", CLIFF, seeds=(0, 1), engine="gymnasium")
    real = training.train_one_episode
    calls = {"n": 0}

    def interrupted_after_25(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 25:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(training, "train_one_episode", interrupted_after_25)
    with pytest.warns(UserWarning, match="interrupted: returning the 12 of 60"):
        result = train_ref("CliffWalking-v1", CLIFF, seeds=(0, 1))
    assert result.interrupted
    assert result.returns.shape == (2, 12)  # 25 episodes = 12 full rounds of 2 seeds
    assert result.steps == result.lengths.sum()
    # The finished episodes are exactly those of an uninterrupted run.
    np.testing.assert_array_equal(result.returns, full.returns[:, :12])


def test_progress_bar_does_not_change_the_result():
    quiet = train_ref("FrozenLake-v1", QLearningConfig(episodes=50), seeds=(0, 1))
    shown = train(
        "FrozenLake-v1", QLearningConfig(episodes=50), seeds=(0, 1), progress=True
    )
    np.testing.assert_array_equal(quiet.q, shown.q)


def test_taxi_v3_trains_as_taxi_v4():
    with pytest.warns(UserWarning, match="Taxi-v4"):
        result = train("Taxi-v3", QLearningConfig(episodes=2))
    assert result.env_id == "Taxi-v4"


@pytest.mark.slow
def test_the_cartpole_preset_solves_on_the_reference_engine():
    result = train(
        "CartPole-v1", config_for("CartPole-v1"), seeds=(0,), engine="gymnasium"
    )
    evaluation = evaluate(result, episodes=100)
    assert evaluation.threshold == 475.0
    assert evaluation.seed_means[0] >= 475
    assert evaluation.solved.all()


def test_auto_falls_back_where_the_fast_engine_cannot_run_and_says_why():
    from rlcourse.engines import choose_engine

    no_limit = {"max_episode_steps": None}
    assert choose_engine("auto", "CliffWalking-v1", no_limit) == "gymnasium"
    assert choose_engine("auto", "CliffWalking-v1", {}) == "fast"
    assert choose_engine("auto", "Acrobot-v1", {}) == "gymnasium"
    with pytest.raises(ValueError, match="no time limit"):
        train("CliffWalking-v1", CLIFF, engine="fast", env_kwargs=no_limit)
    # auto goes to the reference engine, which refuses the missing limit clearly
    with pytest.raises(ValueError, match="no time limit, so an episode could run"):
        train("CliffWalking-v1", CLIFF, env_kwargs=no_limit)
    with pytest.raises(ValueError, match=r"env_kwargs \['max_episode_steps'\] only"):
        train("CartPole-v1", engine="fast", env_kwargs={"sutton_barto_reward": True})


# ---------------------------------------------------------------------------
# q_init and truncation_is_terminal, on both engines
# ---------------------------------------------------------------------------

MOUNTAINCAR_SHORT = QLearningConfig(
    episodes=30, alpha=0.5, gamma=0.99, epsilon_start=0.2, epsilon_decay=1.0,
    bins=(10, 10),
)  # fmt: skip


def test_truncation_as_terminal_is_the_tutorial_target():
    # Stay-v0 (3 steps, +1 each, gamma 0.5, alpha 1): with the tutorial's
    # target the last step's target is the reward alone, 1, every episode.
    cfg = QLearningConfig(
        episodes=40, alpha=1.0, gamma=0.5, epsilon_start=0.0, epsilon_end=0.0,
        truncation_is_terminal=True,
    )  # fmt: skip
    assert train_ref("Stay-v0", cfg).q[0, 0, 0] == 1.0


def test_q_init_fills_the_table_before_learning():
    # Stay-v0 visits its one pair; a two-state corridor leaves pairs untouched.
    cfg = QLearningConfig(episodes=1, alpha=0.5, gamma=0.9, q_init=-5.0)
    q = train_ref("Corridor-v0", cfg).q[0]
    assert q[5].tolist() == [-5.0, -5.0]  # the goal row is never updated
    assert (q != -5.0).any()


@pytest.mark.parametrize("q_init", [-5.0, 1.0])
@pytest.mark.parametrize(
    ("env_id", "config", "env_kwargs"),
    [
        ("MountainCar-v0", MOUNTAINCAR_SHORT, None),
        ("CliffWalking-v1", CLIFF, {"max_episode_steps": 25}),
        ("Taxi-v4", QLearningConfig(episodes=30, alpha=0.5), {"max_episode_steps": 40}),
    ],
    ids=["mountaincar", "cliff", "taxi"],
)
def test_q_init_is_the_same_on_both_engines(env_id, config, env_kwargs, q_init):
    from rlcourse import fast

    if not fast.available():
        pytest.skip("numba is missing")
    cfg = dataclasses.replace(config, q_init=q_init)
    kwargs = {"seeds": (0, 3), "env_kwargs": env_kwargs}
    quick = train(env_id, cfg, engine="fast", **kwargs)
    slow = train(env_id, cfg, engine="gymnasium", **kwargs)
    np.testing.assert_array_equal(quick.q, slow.q)
    np.testing.assert_array_equal(quick.returns, slow.returns)
    np.testing.assert_array_equal(quick.lengths, slow.lengths)
    zero = train(env_id, dataclasses.replace(cfg, q_init=0.0), engine="fast", **kwargs)
    assert not np.array_equal(zero.q, quick.q)  # q_init really is used


@pytest.mark.parametrize(
    ("env_id", "config", "env_kwargs"),
    [
        # Every early MountainCar episode is cut at 200 steps; a CliffWalking
        # limit of 25 truncates most episodes.
        ("MountainCar-v0", MOUNTAINCAR_SHORT, None),
        ("CliffWalking-v1", CLIFF, {"max_episode_steps": 25}),
    ],
    ids=["mountaincar", "cliff"],
)
def test_truncation_as_terminal_is_the_same_on_both_engines(env_id, config, env_kwargs):
    from rlcourse import fast

    if not fast.available():
        pytest.skip("numba is missing")
    cfg = dataclasses.replace(config, truncation_is_terminal=True)
    kwargs = {"seeds": (0, 3), "env_kwargs": env_kwargs}
    quick = train(env_id, cfg, engine="fast", **kwargs)
    slow = train(env_id, cfg, engine="gymnasium", **kwargs)
    np.testing.assert_array_equal(quick.q, slow.q)
    np.testing.assert_array_equal(quick.returns, slow.returns)
    np.testing.assert_array_equal(quick.lengths, slow.lengths)
    right = train(env_id, config, engine="fast", **kwargs)
    assert not np.array_equal(right.q, quick.q)  # the flag really is used


def test_q_init_and_truncation_is_terminal_survive_save_and_load(tmp_path):
    from rlcourse.storage import load, save

    cfg = dataclasses.replace(
        CLIFF, episodes=3, q_init=-2.5, truncation_is_terminal=True
    )
    result = train_ref("CliffWalking-v1", cfg, seeds=(0,))
    save(result, tmp_path / "run.npz")
    loaded = load(tmp_path / "run.npz")
    assert loaded.config == cfg
    assert loaded.config.q_init == -2.5 and loaded.config.truncation_is_terminal is True


# Trains one 41 MB table (40**4 states x 2 actions, float64) for one episode in a
# fresh interpreter and prints how far the resident peak (VmHWM) rose meanwhile.
# /proc/self/clear_refs "5" resets the peak to the current size (Linux >= 4.0).
_PEAK_SCRIPT = """
import dataclasses, sys
import rlcourse
def status(key):
    with open("/proc/self/status") as f:
        return next(int(l.split()[1]) * 1024 for l in f if l.startswith(key))
engine = sys.argv[1]
preset = rlcourse.config_for("CartPole-v1")
rlcourse.train("CartPole-v1", dataclasses.replace(preset, episodes=1), engine=engine)
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")
start = status("VmRSS:")
result = rlcourse.train(
    "CartPole-v1", dataclasses.replace(preset, episodes=1, bins=40), engine=engine
)
print(status("VmHWM:") - start, result.q.nbytes)
"""


@pytest.mark.skipif(
    not os.path.exists("/proc/self/clear_refs"), reason="needs Linux's /proc"
)
@pytest.mark.parametrize("engine", ["gymnasium", "fast"])
def test_training_without_omega_holds_one_table_not_two(engine):
    # The visit counts are only written when config.omega is set. np.zeros
    # leaves the untouched pages unmapped; np.zeros_like wrote every one,
    # which made a 20**4 CartPole run peak at twice its table (notebook 04).
    if engine == "fast":
        pytest.importorskip("numba")
    out = subprocess.run(
        [sys.executable, "-c", _PEAK_SCRIPT, engine],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": str(pathlib.Path(__file__).parents[1])},
    ).stdout
    rise, table = map(int, out.split())
    assert table == 40**4 * 2 * 8
    assert table <= rise < 1.5 * table


def _refused_with_peak(**kwargs) -> tuple[str, int]:
    """Train, expecting a refusal: its message and the memory held meanwhile."""
    import tracemalloc

    import rlcourse.fast  # noqa: F401  (numba's own memory is not the run's)

    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="Training would take") as info:
            train(**kwargs)
        return str(info.value), tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_episode_arrays_count_against_the_limit_before_they_exist():
    # 200,000 episodes: a 1.5 kB table but 4.6 MiB of returns, lengths and
    # epsilons, which train used to allocate whatever the limit.
    config = dataclasses.replace(CLIFF, episodes=200_000)
    message, peak = _refused_with_peak(
        env_id="CliffWalking-v1", config=config, max_table_bytes=2**20
    )
    assert (
        "Training would take 4.6 MiB (Q-tables 1.5 KiB: 1 seed x 48 states" in message
    )
    assert "returns and lengths 4.6 MiB" in message and "200000 episodes" in message
    assert "max_table_bytes=1048576 (1.0 MiB)" in message
    assert peak < 2**19, f"held {peak} bytes before refusing"


@pytest.mark.parametrize(
    ("engine", "extra"), [("gymnasium", ""), ("fast", "; fast engine's edges 3.1 MiB")]
)
def test_the_discretizer_counts_against_the_limit_before_it_is_built(engine, extra):
    # 200,000 bins: a 4.6 MiB table within 8 MiB, but the discretizer's edges
    # (9.2 MiB, and a packed copy on the fast engine) are not.
    if engine == "fast":
        pytest.importorskip("numba")
    config = QLearningConfig(episodes=1, bins=(200_000, 1))
    message, peak = _refused_with_peak(
        env_id="MountainCar-v0", config=config, engine=engine, max_table_bytes=2**23
    )
    assert f"returns and lengths 24.0 bytes; discretizer 9.2 MiB{extra})" in message
    assert peak < 2**20, f"held {peak} bytes before refusing"


# Trains MountainCar with 500,000 bins (a 12 MB table, 24 MB of edges) for one
# episode with max_table_bytes at what training_bytes counts, in a fresh
# interpreter, and prints the resident peak's rise and the count.
_COUNTED_SCRIPT = """
import sys
import rlcourse
from rlcourse.core.environments import resolve
from rlcourse.core.training import training_bytes
def status(key):
    with open("/proc/self/status") as f:
        return next(int(l.split()[1]) * 1024 for l in f if l.startswith(key))
engine = sys.argv[1]
warm = rlcourse.QLearningConfig(episodes=1, bins=4)
rlcourse.train("MountainCar-v0", warm, engine=engine)
config = rlcourse.QLearningConfig(episodes=1, bins=(500_000, 1))
env = resolve("MountainCar-v0")
parts = training_bytes(env.observation_space, env.action_space, config, 1, engine)
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")
start = status("VmRSS:")
rlcourse.train("MountainCar-v0", config, engine=engine,
               max_table_bytes=sum(parts.values()))
print(status("VmHWM:") - start, sum(parts.values()))
"""


@pytest.mark.skipif(
    not os.path.exists("/proc/self/clear_refs"), reason="needs Linux's /proc"
)
@pytest.mark.parametrize("engine", ["gymnasium", "fast"])
def test_what_train_counts_is_what_it_holds(engine):
    # Counted: the table and the discretizer, and on the fast engine its
    # packed edges (a 305 MiB CartPole table used to peak at 2,018 MiB).
    if engine == "fast":
        pytest.importorskip("numba")
    out = subprocess.run(
        [sys.executable, "-c", _COUNTED_SCRIPT, engine],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": str(pathlib.Path(__file__).parents[1])},
    ).stdout
    rise, counted = map(int, out.split())
    assert 0.9 * counted < rise < counted + 2**20, (rise, counted)


def test_train_one_episode_with_omega_needs_counts():
    from rlcourse.core.environments import make_env
    from rlcourse.core.exploration import agent_rng
    from rlcourse.core.training import train_one_episode

    q = np.zeros((48, 4))
    with pytest.raises(ValueError, match="`omega` needs `counts`"):
        train_one_episode(make_env("CliffWalking-v1"), int, q, 0.1, 0.5, 1.0,
                          agent_rng(0), 0, omega=0.8)  # fmt: skip


@pytest.mark.parametrize("failing", ["encoder", "train_one_episode"])
def test_every_environment_the_reference_loop_makes_is_closed_when_it_fails(
    monkeypatch, failing
):
    from rlcourse.core.environments import Resolved

    made, closed, make = [], [], Resolved.make

    def recorded(self):
        env = make(self)
        close = env.close
        env.close = lambda: (closed.append(env), close())  # what __exit__ calls
        made.append(env)
        return env

    def broken(*args, **kwargs):
        raise RuntimeError("a failing episode")

    monkeypatch.setattr(Resolved, "make", recorded)
    monkeypatch.setattr(training, failing, broken)  # before the loop, or in it
    with pytest.raises(RuntimeError, match="a failing episode"):
        train("FrozenLake-v1", QLearningConfig(episodes=3), seeds=(0, 1, 2),
              engine="gymnasium")  # fmt: skip
    assert len(made) == 3 and sorted(map(id, closed)) == sorted(map(id, made))
