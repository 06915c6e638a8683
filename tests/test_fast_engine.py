"""The fast engine trains and evaluates exactly like the Gymnasium engine.

"Exactly" means ``np.array_equal`` on Q-tables, returns and lengths: the
compiled loop makes the same random draws and the same floating-point
operations as the reference loop on ``gym.make``. Also checked: a seed's
result does not depend on the seeds, threads or chunk sizes beside it, a
Ctrl-C keeps the finished episodes, and training falls back gracefully when
numba is missing.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from rlcourse import fast
from rlcourse.core.config import TUTORIAL_CARTPOLE, QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import config_for, unsupported_reason
from rlcourse.core.exploration import epsilon_schedule
from rlcourse.engines import evaluate, train
from rlcourse.fast import parallel

CARTPOLE = dataclasses.replace(config_for("CartPole-v1"), episodes=120)
# Coarse bins, so that some episodes reach the flag within a short test.
MOUNTAINCAR = QLearningConfig(
    episodes=150,
    alpha=0.5,
    gamma=0.99,
    epsilon_start=0.0,
    epsilon_end=0.0,
    epsilon_decay=1.0,
    bins=(10, 10),
)
TUTORIAL = dataclasses.replace(TUTORIAL_CARTPOLE, episodes=60)

pytestmark = pytest.mark.skipif(not fast.available(), reason="numba is missing")


def assert_same_training(a, b):
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.returns, b.returns)
    np.testing.assert_array_equal(a.lengths, b.lengths)
    assert a.steps == b.steps


@pytest.fixture(scope="module")
def cartpole_runs():
    seeds = (0, 1, 5)
    return (
        train("CartPole-v1", CARTPOLE, seeds, engine="fast"),
        train("CartPole-v1", CARTPOLE, seeds, engine="gymnasium"),
    )


@pytest.fixture(scope="module")
def mountaincar_runs():
    seeds = (0, 3)
    return (
        train("MountainCar-v0", MOUNTAINCAR, seeds, engine="fast"),
        train("MountainCar-v0", MOUNTAINCAR, seeds, engine="gymnasium"),
    )


def test_cartpole_fast_equals_gymnasium(cartpole_runs):
    fast_run, reference = cartpole_runs
    assert fast_run.engine == "fast" and reference.engine == "gymnasium"
    assert_same_training(fast_run, reference)
    assert fast_run.returns.max() > 100  # it learned something along the way


def test_mountaincar_fast_equals_gymnasium(mountaincar_runs):
    fast_run, reference = mountaincar_runs
    assert_same_training(fast_run, reference)
    assert (reference.lengths < 200).any()  # some episodes reached the flag


def test_mountaincar_preset_grid_fast_equals_gymnasium():
    """The preset's 80 x 80 bins on MountainCar's float32 observation box."""
    cfg = dataclasses.replace(config_for("MountainCar-v0"), episodes=15)
    a = train("MountainCar-v0", cfg, (1,), engine="fast")
    b = train("MountainCar-v0", cfg, (1,), engine="gymnasium")
    assert_same_training(a, b)


def test_tutorial_settings_fast_equal_gymnasium():
    """20 bins a dimension on the tutorial's bounds, epsilon with a floor."""
    a = train("CartPole-v1", TUTORIAL, (2,), engine="fast")
    b = train("CartPole-v1", TUTORIAL, (2,), engine="gymnasium")
    assert_same_training(a, b)


@pytest.mark.filterwarnings("ignore:.*CartPole-v0 is out of date")
def test_cartpole_v0_fast_equals_gymnasium():
    cfg = dataclasses.replace(CARTPOLE, episodes=40)
    a = train("CartPole-v0", cfg, (4,), engine="fast")
    b = train("CartPole-v0", cfg, (4,), engine="gymnasium")
    assert_same_training(a, b)


def test_evaluation_fast_equals_gymnasium(cartpole_runs, mountaincar_runs):
    for trained, _ in (cartpole_runs, mountaincar_runs):
        on_gym = evaluate(trained, episodes=4, engine="gymnasium")
        on_fast = evaluate(trained, episodes=4, engine="fast")
        np.testing.assert_array_equal(on_fast.returns, on_gym.returns)
        np.testing.assert_array_equal(on_fast.lengths, on_gym.lengths)
        np.testing.assert_array_equal(on_fast.terminated, on_gym.terminated)


def test_evaluate_greedy_accepts_one_table(cartpole_runs):
    trained, _ = cartpole_runs
    one = fast.evaluate_greedy(
        "CartPole-v1", {}, trained.q[1], trained.discretizer, 3, 9
    )
    many = fast.evaluate_greedy("CartPole-v1", {}, trained.q, trained.discretizer, 3, 9)
    np.testing.assert_array_equal(one.returns[0], many.returns[1])


def run_seeds(seeds, episodes=80, **kwargs):
    disc = Discretizer(CARTPOLE.low, CARTPOLE.high, CARTPOLE.bins)
    cfg = dataclasses.replace(CARTPOLE, episodes=episodes)
    return fast.train_seeds(
        "CartPole-v1", {}, cfg, seeds, disc, epsilon_schedule(cfg), **kwargs
    )


def test_a_seed_does_not_depend_on_its_neighbours_threads_or_chunks():
    alone = run_seeds([3], n_threads=1)
    crowd = run_seeds([8, 3, 0, 1], n_threads=2)
    tiny_chunks = run_seeds([3, 8], n_threads=2, chunk_seconds=1e-6)
    for other, row in ((crowd, 1), (tiny_chunks, 0)):
        np.testing.assert_array_equal(other.q[row], alone.q[0])
        np.testing.assert_array_equal(other.returns[row], alone.returns[0])
        np.testing.assert_array_equal(other.lengths[row], alone.lengths[0])
    assert crowd.steps == crowd.lengths.sum()
    assert not np.array_equal(crowd.q[0], crowd.q[1])  # seeds do differ


def test_seeds_run_in_turn_within_a_pool_task_train_as_they_would_alone(
    monkeypatch,
):
    # 20 seeds on 2 threads: a chunk is 7 pool tasks of up to 3 seeds, not 20.
    tasks = []
    run_in_turn = parallel._run_in_turn
    monkeypatch.setattr(
        parallel,
        "_run_in_turn",
        lambda jobs: (tasks.append(len(jobs)), run_in_turn(jobs)),
    )
    seeds = list(range(20))
    crowd = run_seeds(seeds, episodes=30, n_threads=2, chunk_seconds=1e-6)
    chunks = len(tasks) // 7
    assert tasks == [3, 3, 3, 3, 3, 3, 2] * chunks and chunks > 1
    monkeypatch.undo()
    for row in (0, 2, 3, 19):  # first and last of a task, a task's first, the end
        alone = run_seeds([seeds[row]], episodes=30, n_threads=1)
        np.testing.assert_array_equal(crowd.q[row], alone.q[0])
        np.testing.assert_array_equal(crowd.returns[row], alone.returns[0])
    assert crowd.returns.shape == (20, 30) and crowd.episodes_done == 30


def test_on_chunk_counts_every_episode_of_every_seed():
    counted = []
    run = run_seeds([0, 1, 2], episodes=50, on_chunk=counted.append, chunk_seconds=1e-6)
    assert sum(counted) == 3 * 50 and len(counted) > 1
    assert run.episodes_done == 50 and run.returns.shape == (3, 50)


def test_keyboard_interrupt_keeps_the_finished_episodes():
    calls = []

    def interrupt_on_third_chunk(n):
        calls.append(n)
        if len(calls) == 3:
            raise KeyboardInterrupt

    run = run_seeds(
        [0, 1], episodes=200, on_chunk=interrupt_on_third_chunk, chunk_seconds=1e-6
    )
    done = run.episodes_done
    assert 0 < done < 200 and sum(calls) == 2 * done
    assert run.returns.shape == run.lengths.shape == (2, done)
    # What was kept is exactly the start of an uninterrupted run of `done` episodes.
    full = run_seeds([0, 1], episodes=done)
    np.testing.assert_array_equal(run.q, full.q)
    np.testing.assert_array_equal(run.returns, full.returns)


def test_unsupported_environments_are_refused():
    assert unsupported_reason("CartPole-v1", {}) is None
    assert unsupported_reason("MountainCar-v0", None) is None
    assert unsupported_reason("CartPole-v1", {"sutton_barto_reward": True})
    assert unsupported_reason("MountainCar-v0", {"goal_velocity": 0.1})
    assert unsupported_reason("Taxi-v4", {"fickle_passenger": True})
    assert unsupported_reason("FrozenLake-v1", {"render_mode": "ansi"})
    assert unsupported_reason("FrozenLake-v1", {"map_name": None})  # random maps
    drawn = {"map_name": None, "desc": ["SF", "FG"]}
    assert unsupported_reason("FrozenLake-v1", drawn) is None
    with pytest.raises(ValueError, match="engine='gymnasium'"):
        fast.train_seeds(
            "Acrobot-v1", {}, CARTPOLE, [0], None, epsilon_schedule(CARTPOLE)
        )


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="epsilons"):
        disc = Discretizer(CARTPOLE.low, CARTPOLE.high, CARTPOLE.bins)
        fast.train_seeds("CartPole-v1", {}, CARTPOLE, [0], disc, np.ones(3))
    with pytest.raises(ValueError, match="n_threads"):
        run_seeds([0], episodes=2, n_threads=0)


def test_unavailable_numba_falls_back_to_gymnasium(monkeypatch):
    monkeypatch.setattr(fast, "available", lambda: False)
    cfg = dataclasses.replace(CARTPOLE, episodes=3)
    with pytest.warns(UserWarning, match="numba"):
        result = train("CartPole-v1", cfg, engine="auto")
    assert result.engine == "gymnasium"
    with pytest.raises(RuntimeError, match="numba"):
        train("CartPole-v1", cfg, engine="fast")


def test_package_imports_without_numba():
    """With numba unimportable, ``rlcourse.fast`` imports and says so."""
    script = textwrap.dedent(
        """
        import sys
        sys.modules["numba"] = None  # makes `import numba` raise ImportError
        import numpy as np
        from rlcourse import fast
        from rlcourse.fast import cartpole
        assert fast.available() is False
        assert "numba" in fast.import_error()
        state = np.empty(4)
        cartpole.reset(state, np.random.default_rng(0))  # plain Python now
        print(cartpole.step(state, 1))
        """
    )
    root = Path(fast.__file__).resolve().parents[2]  # the folder holding rlcourse/
    path = os.pathsep.join(filter(None, [str(root), os.environ.get("PYTHONPATH")]))
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ, "PYTHONPATH": path},
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "(1.0, False)"


def test_ctrl_c_during_a_chunk_waits_for_it_and_keeps_it(ctrl_c_raises):
    """A real SIGINT while the workers run: the chunk finishes and is kept."""
    cfg = config_for("MountainCar-v0")  # 100,000 episodes: far more than we wait
    disc = Discretizer.from_space(
        gym.make("MountainCar-v0").observation_space, cfg.bins
    )
    started = threading.Event()

    def press_ctrl_c() -> None:
        started.wait()
        time.sleep(0.02)  # inside the next chunk by now
        os.kill(os.getpid(), signal.SIGINT)

    sender = threading.Thread(target=press_ctrl_c)
    sender.start()
    try:
        run = fast.train_seeds(
            "MountainCar-v0", {}, cfg, [0, 1], disc, epsilon_schedule(cfg),
            on_chunk=lambda n: started.set(), chunk_seconds=0.3,
        )  # fmt: skip
    finally:
        started.set()
        sender.join()
    done = run.episodes_done
    assert 0 < done < cfg.episodes
    short = dataclasses.replace(cfg, episodes=done)
    full = fast.train_seeds(
        "MountainCar-v0", {}, short, [0, 1], disc, epsilon_schedule(short)
    )
    np.testing.assert_array_equal(run.q, full.q)
    np.testing.assert_array_equal(run.lengths, full.lengths)


@pytest.mark.parametrize(
    ("env_id", "config", "env_kwargs"),
    [
        ("CartPole-v1", dataclasses.replace(CARTPOLE, omega=0.8), None),
        ("MountainCar-v0", dataclasses.replace(MOUNTAINCAR, omega=1.0), None),
        (
            "FrozenLake-v1",
            QLearningConfig(episodes=400, alpha=1.0, gamma=0.95, omega=0.6),
            {"is_slippery": True},
        ),
    ],
    ids=["cartpole", "mountaincar", "slippery-lake"],
)
def test_a_shrinking_step_is_the_same_on_both_engines(env_id, config, env_kwargs):
    kwargs = {"seeds": (0, 3), "env_kwargs": env_kwargs}
    quick = train(env_id, config, engine="fast", **kwargs)
    assert_same_training(quick, train(env_id, config, engine="gymnasium", **kwargs))
    constant = train(env_id, dataclasses.replace(config, omega=None), **kwargs)
    assert not np.array_equal(quick.q, constant.q)  # omega really is used


def test_the_public_fast_functions_refuse_a_table_or_discretizer_that_does_not_fit():
    # The kernels index the table unchecked, so fast.* checks before calling them.
    cfg = dataclasses.replace(config_for("CartPole-v1"), episodes=2)
    disc = Discretizer(cfg.low, cfg.high, cfg.bins)
    with pytest.raises(ValueError, match=r"`q` must have shape \(n_tables, 864, 2\)"):
        fast.evaluate_greedy("CartPole-v1", {}, np.zeros((10, 2)), disc, 1, seed=0)
    two_dims = Discretizer([-1.0, -1.0], [1.0, 1.0], (3, 3))
    with pytest.raises(ValueError, match="needs a discretizer with 4 dimensions"):
        fast.train_seeds("CartPole-v1", {}, cfg, [0], two_dims, epsilon_schedule(cfg))
