"""The mazes of Sutton & Barto's chapter 8 (rlcourse.core.mazes): maps, dynamics.

The figures' facts are written here a second time, as cells rather than
strings (Figures 8.2, 8.4 and 8.5 of the 2nd edition: S, G and every wall),
so that a typo in one map cannot pass by matching itself.
"""

import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from rlcourse.core import mazes
from rlcourse.core.environments import ACTION_DELTAS, make_env
from rlcourse.core.mazes import DOWN, LEFT, RIGHT, UP, MazeEnv
from rlcourse.core.planning import value_iteration

mazes.register()

# (id, S, G, walls before, walls after, change after this many steps)
FIGURES = [
    # Figure 8.2: "In each of the 47 states there are four actions".
    ("rlcourse/DynaMaze-v0", (2, 0), (0, 8),
     {(1, 2), (2, 2), (3, 2), (0, 7), (1, 7), (2, 7), (4, 5)}, None, None),
    # Figure 8.4: the gap at the right end, then at the left end, after 1000.
    ("rlcourse/BlockingMaze-v0", (5, 3), (0, 8),
     {(3, c) for c in range(8)}, {(3, c) for c in range(1, 9)}, 1000),
    # Figure 8.5: the gap at the left end; a second opens on the right after 3000.
    ("rlcourse/ShortcutMaze-v0", (5, 3), (0, 8),
     {(3, c) for c in range(1, 9)}, {(3, c) for c in range(1, 8)}, 3000),
]  # fmt: skip
IDS = [f[0] for f in FIGURES]


def cells(grid, mark):
    return {
        (r, c) for r, row in enumerate(grid) for c, x in enumerate(row) if x == mark
    }


@pytest.mark.parametrize(("env_id", "start", "goal", "walls", "after", "at"), FIGURES)
def test_the_maps_are_the_books_figures(env_id, start, goal, walls, after, at):
    env = gym.make(env_id).unwrapped
    assert (len(env.before), len(env.before[0])) == (6, 9)
    assert cells(env.before, "S") == {start} and cells(env.before, "G") == {goal}
    assert cells(env.before, "#") == walls
    assert cells(env.after, "#") == (walls if after is None else after)
    assert cells(env.after, "S") == {start} and cells(env.after, "G") == {goal}
    assert env.change_at == at
    assert env.observation_space == gym.spaces.Discrete(54)
    assert env.action_space == gym.spaces.Discrete(4)


def test_the_dyna_maze_has_the_books_47_states():
    assert 54 - len(cells(mazes.DYNA_MAZE, "#")) == 47


def test_the_blocking_gap_moves_from_the_right_end_to_the_left_end():
    wall_row = [r for r in range(6) if "#" in mazes.BLOCKING_MAZE[r]]
    assert wall_row == [3]
    assert mazes.BLOCKING_MAZE[3].index(".") == 8  # gap: the right end
    assert mazes.BLOCKING_MAZE_CHANGED[3].index(".") == 0  # then the left end
    assert mazes.SHORTCUT_MAZE[3].count(".") == 1 and mazes.SHORTCUT_MAZE[3][0] == "."
    assert [c for c, x in enumerate(mazes.SHORTCUT_MAZE_CHANGED[3]) if x == "."] == [
        0,
        8,
    ]


def path_by_value_iteration(grid):
    """The shortest path's length from q* with gamma 0.95: v(S) = 0.95**(L - 1)."""
    v = value_iteration(MazeEnv(grid), 0.95).max(axis=1)[mazes.find(grid, "S")]
    return 1 + round(math.log(v) / math.log(0.95))


@pytest.mark.parametrize(
    ("grid", "steps"),
    [
        (mazes.DYNA_MAZE, 14),  # Figure 8.2's floor: 14 steps per episode
        (mazes.BLOCKING_MAZE, 10),  # right 5, up 5
        (mazes.BLOCKING_MAZE_CHANGED, 16),  # left 3, up 3, right 8, up 2
        (mazes.SHORTCUT_MAZE, 16),
        (mazes.SHORTCUT_MAZE_CHANGED, 10),  # the shortcut
    ],
)
def test_shortest_paths(grid, steps):
    assert mazes.shortest_path(grid) == steps
    assert path_by_value_iteration(grid) == steps


def test_no_path_is_a_clear_error():
    with pytest.raises(ValueError, match="no path leads from S to G"):
        mazes.shortest_path(("S#G",))


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasiums_env_checker_passes(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # not even a warning
        check_env(gym.make(env_id).unwrapped)


def test_registered_with_a_time_limit_and_idempotently():
    mazes.register()  # again: nothing changes
    for env_id in IDS:
        assert gym.spec(env_id).max_episode_steps == mazes.MAX_EPISODE_STEPS
        assert make_env(env_id).spec.max_episode_steps == mazes.MAX_EPISODE_STEPS


def test_the_grid_moves_follow_the_facts_table():
    for env_id in IDS:
        assert ACTION_DELTAS[env_id] == mazes.MOVES
    assert mazes.MOVES[UP] == (-1, 0) and mazes.MOVES[RIGHT] == (0, 1)
    assert mazes.MOVES[DOWN] == (1, 0) and mazes.MOVES[LEFT] == (0, -1)


def walk(env, actions):
    """Step ``actions`` from a reset; return every (obs, reward, terminated)."""
    env.reset(seed=0)
    return [env.step(a)[:3] for a in actions]


def test_walls_and_edges_stop_a_move_and_only_the_goal_pays():
    env = MazeEnv()  # the Dyna maze, S at (2, 0)
    # left off the grid, right to (2, 1), right into the wall (2, 2): stay
    assert walk(env, [LEFT, RIGHT, RIGHT]) == [(18, 0.0, False), (19, 0.0, False),
                                                (19, 0.0, False)]  # fmt: skip
    # up twice to (0, 0), up again off the top: stay
    assert [o for o, _, _ in walk(env, [UP, UP, UP])] == [9, 0, 0]


def test_the_optimal_path_reaches_the_goal_in_14_steps_and_ends():
    # (2, 0) down to (3, 0)... the path of value iteration's greedy policy
    env = MazeEnv()
    q = value_iteration(env, 0.95)
    env.reset(seed=0)
    state, rewards = env.start, []
    for _ in range(14):
        state, reward, terminated, truncated, _ = env.step(int(q[state].argmax()))
        rewards.append(reward)
    assert rewards == [0.0] * 13 + [1.0] and terminated and not truncated
    assert state == env.goal == 8
    with pytest.raises(RuntimeError, match="reset"):
        env.step(UP)


def test_step_before_reset_and_a_bad_action_are_refused():
    env = MazeEnv()
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(UP)
    env.reset()
    for bad in (4, -1, 1.0, "up"):
        with pytest.raises(ValueError, match="`action` must be an int in 0..3"):
            env.step(bad)


def steps_to_below_the_gap(env):
    """From S (5, 3) of the blocking maze to (4, 8), under the right-hand gap."""
    env.reset(seed=0)
    for action in [RIGHT] * 5 + [UP]:
        env.step(action)
    assert env.position == 4 * 9 + 8


@pytest.mark.parametrize("last", [1000, 1001])
def test_the_blocking_maze_changes_after_exactly_1000_steps(last):
    env = MazeEnv(**mazes.MAZES["rlcourse/BlockingMaze-v0"])
    steps_to_below_the_gap(env)  # 6 steps
    for _ in range(last - 7):
        env.step(RIGHT)  # against the east edge: stay
    assert env.total_steps == last - 1
    reached = env.step(UP)[0]  # step number `last`, up through the old gap
    assert env.total_steps == last
    if last <= 1000:  # the first 1000 steps: the old map, the gap open
        assert reached == 3 * 9 + 8
    else:  # from step 1001 on: blocked
        assert reached == 4 * 9 + 8 and env.changed


def test_the_count_runs_across_episodes_and_time_limits():
    env = gym.make("rlcourse/ShortcutMaze-v0", max_episode_steps=7)
    total, episodes = 0, 0
    while total < 2999:  # episodes cut at 7 steps, each reset
        env.reset(seed=0 if episodes == 0 else None)
        episodes += 1
        for _ in range(min(7, 2999 - total)):
            _, _, terminated, truncated, _ = env.step(DOWN)  # stay on row 5
            total += 1
            if terminated or truncated:
                break
    world = env.unwrapped
    assert episodes > 400 and world.total_steps == 2999 and not world.changed
    assert world.grid == mazes.SHORTCUT_MAZE
    env.reset()
    env.step(DOWN)  # step 3000: still the old map; the change holds after it
    assert world.changed and world.grid == mazes.SHORTCUT_MAZE_CHANGED


def test_the_shortcut_opens_on_the_right_after_3000_steps():
    env = MazeEnv(**mazes.MAZES["rlcourse/ShortcutMaze-v0"])
    env.reset()
    for action in [RIGHT] * 5 + [UP]:  # to (4, 8), under the wall's right end
        env.step(action)
    assert env.step(UP)[0] == 4 * 9 + 8  # blocked
    while env.total_steps < 3000:
        env.step(RIGHT)
    assert env.step(UP)[0] == 3 * 9 + 8  # step 3001: through the shortcut


def test_an_agent_inside_a_new_wall_walks_out():
    env = MazeEnv(**mazes.MAZES["rlcourse/BlockingMaze-v0"])
    steps_to_below_the_gap(env)
    env.step(UP)  # into the gap (3, 8), step 7
    while env.total_steps < 1000:
        env.step(RIGHT)  # stay in the gap
    assert env.grid[3][8] == "#" and env.position == 3 * 9 + 8
    assert env.step(UP)[0] == 2 * 9 + 8  # out, upwards


def test_p_is_the_map_in_force_and_agrees_with_step():
    env = MazeEnv(**mazes.MAZES["rlcourse/BlockingMaze-v0"])
    assert env.P[4 * 9 + 8][UP] == [(1.0, 3 * 9 + 8, 0.0, False)]
    assert env.P[1 * 9 + 8][UP] == [(1.0, 8, 1.0, True)]
    env.total_steps = 1000
    assert env.P[4 * 9 + 8][UP] == [(1.0, 4 * 9 + 8, 0.0, False)]
    assert env.initial_state_distrib.argmax() == env.start == 5 * 9 + 3
    for state in range(54):  # every cell and action, against step itself
        for action in range(4):
            if "".join(env.grid)[state] == "G":
                continue
            world = MazeEnv(mazes.BLOCKING_MAZE_CHANGED)
            world.reset()
            world.position = state
            ((_, s2, r, t),) = env.P[state][action]
            assert world.step(action)[:3] == (s2, r, t)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"before": ["S.#", "..."]}, ValueError, "one 'S' and one 'G', got 1 'S'"),
        ({"before": ["S.G", ".."]}, ValueError, "rows of one length"),
        ({"before": ["S.X", "..G"]}, ValueError, "only '.', '#', 'S' and 'G'"),
        ({"before": "S.G"}, TypeError, "a sequence of 1 to 100 strings"),
        ({"before": [1, 2]}, TypeError, "a sequence of 1 to 100 strings"),
        ({"before": 5}, TypeError, "a sequence of 1 to 100 strings"),
        ({"after": mazes.BLOCKING_MAZE}, ValueError, "`after` must keep 'S'"),
        ({"before": mazes.BLOCKING_MAZE, "after": mazes.BLOCKING_MAZE_CHANGED},
         ValueError, "needs `change_at`"),
        ({"change_at": 5}, ValueError, "needs a map to change to"),
        ({"before": mazes.BLOCKING_MAZE, "after": mazes.SHORTCUT_MAZE_CHANGED,
          "change_at": -1}, ValueError, "`change_at` must be an int >= 0, got -1"),
        ({"before": ["S.G"], "after": ["S.G", "..."], "change_at": 1}, ValueError,
         "as large as `before`"),
    ],
)  # fmt: skip
def test_bad_mazes_are_refused_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        MazeEnv(**kwargs)


def test_cumulative_reward_counts_each_goal_at_its_time_step():
    returns = np.array([[1.0, 1.0, 1.0], [0.0, 1.0, 1.0]])  # row 1: a time-out
    lengths = np.array([[3, 2, 4], [2, 1, 5]])
    got = mazes.cumulative_reward(returns, lengths, 6)
    assert got.tolist() == [[0, 0, 1, 1, 2, 2], [0, 0, 1, 1, 1, 1]]
    with pytest.raises(ValueError, match="row 0 took 9 steps in 3 episodes"):
        mazes.cumulative_reward(returns, lengths, 10)
    with pytest.raises(ValueError, match="one shape"):
        mazes.cumulative_reward(returns, lengths[:, :2], 3)


def test_cumulative_reward_matches_a_walk_through_the_real_maze():
    rng = np.random.default_rng(0)
    env = gym.make("rlcourse/BlockingMaze-v0", max_episode_steps=300)
    returns, lengths, by_step = [], [], []
    while sum(lengths) < 2000:  # a random walk, across the change
        env.reset(seed=0 if not lengths else None)
        paid, took = 0.0, 0
        while True:
            _, r, terminated, truncated, _ = env.step(int(rng.integers(4)))
            paid, took = paid + r, took + 1
            by_step.append(r)
            if terminated or truncated:
                break
        returns.append(paid)
        lengths.append(took)
    got = mazes.cumulative_reward(np.array([returns]), np.array([lengths]), 2000)
    assert np.array_equal(got[0], np.cumsum(by_step)[:2000])
    assert got[0, -1] >= 1  # the walk did reach the goal


def random_walk(grid):
    """The Dyna maze's first episode: each of the 4 moves with probability 1/4.

    Returns the transitions among the cells other than G, and S's index."""
    next_cell, _, _ = mazes.transitions(grid)
    goal = mazes.find(grid, "G")
    cells = [c for c in range(54) if "".join(grid)[c] != "#" and c != goal]
    index = {c: i for i, c in enumerate(cells)}
    moves = np.zeros((len(cells), len(cells)))
    for c in cells:
        for action in range(4):
            if int(next_cell[c, action]) in index:
                moves[index[c], index[int(next_cell[c, action])]] += 0.25
    return moves, index[mazes.find(grid, "S")]


def test_the_time_limit_hardly_ever_cuts_the_first_random_walk():
    moves, start = random_walk(mazes.DYNA_MAZE)
    steps = np.linalg.solve(np.eye(len(moves)) - moves, np.ones(len(moves)))
    assert round(steps[start]) == 869  # the mean first episode; the book: ~1700
    alive = np.linalg.matrix_power(moves, mazes.MAX_EPISODE_STEPS)[start].sum()
    assert alive < 1e-5  # 3.4e-6: P(not at G after 10,000 steps)


def test_importing_rlcourse_registers_the_mazes():
    # A fresh process: nothing but `import rlcourse` has run.
    code = (
        "import gymnasium as gym, rlcourse\n"
        "for name in ('DynaMaze', 'BlockingMaze', 'ShortcutMaze'):\n"
        "    gym.spec(f'rlcourse/{name}-v0')\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
