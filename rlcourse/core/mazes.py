"""The mazes of Sutton & Barto's chapter 8, as Gymnasium environments.

Three grids of 6 rows by 9 columns (``S`` the start, ``G`` the goal, ``#`` a
wall), registered as :data:`MAZES`: the Dyna maze (Example 8.1), and the
blocking and shortcut mazes (Examples 8.2 and 8.3), which change once
(:attr:`MazeEnv.total_steps`: the x axis of Figures 8.4 and 8.5). A move into a
wall or off the grid stays put; only the step into G pays (1) and ends the
episode. An observation is the cell ``row * 9 + column``, walls included, so
the numbers never change when a wall moves. The maps agree with ShangtongZhang's
reproduction (github.com/ShangtongZhang/reinforcement-learning-an-introduction).
"""

from __future__ import annotations

import collections
from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rlcourse.core.validation import check_env_step, check_int

ROWS, COLUMNS = 6, 9
#: The actions, in CliffWalking's order, and the move ``(d_row, d_col)`` of each.
UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
MOVES = ((-1, 0), (0, 1), (1, 0), (0, -1))
#: The registered time limit: the Dyna maze's first episode, a random walk,
#: takes 869 steps on average.
MAX_EPISODE_STEPS = 10_000

# fmt: off
#: Example 8.1 (Figure 8.2): S on the left, G in the top right corner, and
#: seven walls.
DYNA_MAZE = (
    ".......#G",
    "..#....#.",
    "S.#....#.",
    "..#......",
    ".....#...",
    ".........",
)
# fmt: on


def _room(wall: str) -> tuple[str, ...]:
    """Examples 8.2 and 8.3's room: G top right, S below a wall with gaps."""
    return ("........G", ".........", ".........", wall, ".........", "...S.....")


#: Example 8.2 (Figure 8.4), for the first 1,000 steps: the gap is on the right.
BLOCKING_MAZE = _room("########.")
#: ... and after them: the gap has moved to the left end.
BLOCKING_MAZE_CHANGED = _room(".########")
#: Example 8.3 (Figure 8.5), for the first 3,000 steps: the gap is on the left.
SHORTCUT_MAZE = BLOCKING_MAZE_CHANGED
#: ... and after them: a second gap, on the right.
SHORTCUT_MAZE_CHANGED = _room(".#######.")

#: Each registered id and the :class:`MazeEnv` keywords it is made with.
MAZES: dict[str, dict] = {
    "rlcourse/DynaMaze-v0": {"before": DYNA_MAZE},
    "rlcourse/BlockingMaze-v0": dict(
        before=BLOCKING_MAZE, after=BLOCKING_MAZE_CHANGED, change_at=1000
    ),
    "rlcourse/ShortcutMaze-v0": dict(
        before=SHORTCUT_MAZE, after=SHORTCUT_MAZE_CHANGED, change_at=3000
    ),
}


def _check_map(name: str, grid: Sequence[str]) -> tuple[str, ...]:
    """``grid`` as a tuple of rows, or raise naming what is wrong."""
    listed = isinstance(grid, Sequence) and not isinstance(grid, str)
    rows = tuple(grid) if listed else ()
    if not 1 <= len(rows) <= 100 or not all(isinstance(r, str) for r in rows):
        raise TypeError(
            f"`{name}` must be a sequence of 1 to 100 strings (rows), got {grid!r}"
        )
    if not 1 <= len(rows[0]) <= 100 or any(len(r) != len(rows[0]) for r in rows):
        raise ValueError(
            f"`{name}` must have rows of one length (1 to 100), got {rows!r}"
        )
    if set("".join(rows)) - set(".#SG"):
        raise ValueError(f"`{name}` may hold only '.', '#', 'S' and 'G', got {rows!r}")
    counts = [sum(r.count(c) for r in rows) for c in "SG"]
    if counts != [1, 1]:
        raise ValueError(
            f"`{name}` must hold one 'S' and one 'G', got {counts[0]} 'S' and "
            f"{counts[1]} 'G' in {rows!r}"
        )
    return rows


def find(grid: Sequence[str], mark: str) -> int:
    """The cell number of the first ``mark`` in ``grid``, ``row * width + column``.

    Example:
        >>> find(DYNA_MAZE, "S"), find(DYNA_MAZE, "G")  # (2, 0) and (0, 8)
        (18, 8)
    """
    return "".join(grid).index(mark)


def move(grid: Sequence[str], cell: int, action: int) -> int:
    """The cell reached from ``cell`` by ``action``: a wall or the edge stops it.

    Example:
        >>> move(DYNA_MAZE, 19, RIGHT)  # from (2, 1): (2, 2) is a wall, stay
        19
    """
    width = len(grid[0])
    row, column = divmod(cell, width)
    d_row, d_col = MOVES[action]
    r, c = row + d_row, column + d_col
    if 0 <= r < len(grid) and 0 <= c < width and grid[r][c] != "#":
        return r * width + c
    return cell


def transitions(grid: Sequence[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every cell's outcome of every action: ``(next_cell, reward, terminated)``.

    Three ``(n_cells, 4)`` arrays (int64, float64, bool); the goal is absorbing.

    Example:
        >>> next_cell, reward, terminated = transitions(DYNA_MAZE)
        >>> next_cell[17].tolist(), reward[17].tolist()  # (1, 8): up reaches G
        ([8, 17, 26, 17], [1.0, 0.0, 0.0, 0.0])
    """
    n_cells = len(grid) * len(grid[0])
    goal = find(grid, "G")
    next_cell = np.empty((n_cells, len(MOVES)), dtype=np.int64)
    for cell in range(n_cells):
        for action in range(len(MOVES)):
            next_cell[cell, action] = goal if cell == goal else move(grid, cell, action)
    terminated = next_cell == goal
    reward = np.where(terminated, 1.0, 0.0)
    reward[goal] = 0.0  # the absorbing goal pays nothing more
    return next_cell, reward, terminated


def shortest_path(grid: Sequence[str]) -> int:
    """The fewest steps from S to G (breadth-first search); raises if none.

    Example:
        >>> shortest_path(DYNA_MAZE), shortest_path(BLOCKING_MAZE)
        (14, 10)
    """
    start, goal = find(grid, "S"), find(grid, "G")
    steps = {start: 0}
    frontier = collections.deque([start])
    while frontier:  # each cell enters once: at most rows x columns turns
        cell = frontier.popleft()
        if cell == goal:
            return steps[cell]
        for action in range(len(MOVES)):
            reached = move(grid, cell, action)
            if reached not in steps:
                steps[reached] = steps[cell] + 1
                frontier.append(reached)
    raise ValueError(f"no path leads from S to G in {tuple(grid)!r}")


def render_map(grid: Sequence[str]) -> str:
    """The map as text, one row a line.

    Example:
        >>> print(render_map(["S.#", "..G"]))
        S.#
        ..G
    """
    return "\n".join(grid)


def _maps(before, after, change_at) -> tuple:
    """``(before, after, change_at)`` checked: ``after`` is ``before`` if None."""
    before = _check_map("before", before)
    if after is None:
        if change_at is not None:
            raise ValueError(
                f"`change_at`={change_at!r} needs a map to change to: give `after`"
            )
        return before, before, None
    after = _check_map("after", after)
    if (len(after), len(after[0])) != (len(before), len(before[0])):
        raise ValueError(
            f"`after` must be as large as `before` ({len(before)} x "
            f"{len(before[0])}), got {len(after)} x {len(after[0])}"
        )
    for mark in "SG":
        if find(after, mark) != find(before, mark):
            raise ValueError(f"`after` must keep {mark!r} where `before` has it")
    if change_at is None:
        raise ValueError("`after` needs `change_at`, the step count of the change")
    return before, after, check_int("change_at", change_at, minimum=0)


class MazeEnv(gym.Env):
    """A grid maze, deterministic, that may change once after some steps.

    Args:
        before: The map: 1 to 100 rows of one length (1 to 100) of ``.``
            (free), ``#`` (wall), one ``S`` and one ``G``.
        after: The map after the change, or None for a maze that never
            changes; ``S`` and ``G`` stay where they were.
        change_at: With ``after``, the number of steps after which it holds,
            counted since the environment was made (an int >= 0).

    Attributes:
        total_steps: The steps taken since the environment was made, across
            episodes: the clock of the change.

    Example:
        >>> env = MazeEnv(BLOCKING_MAZE, BLOCKING_MAZE_CHANGED, change_at=1000)
        >>> divmod(env.reset(seed=0)[0], COLUMNS), env.step(UP)[:3]  # up to (4, 3)
        ((5, 3), (39, 0.0, False))
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        before: Sequence[str] = DYNA_MAZE,
        after: Sequence[str] | None = None,
        change_at: int | None = None,
    ):
        self.before, self.after, self.change_at = _maps(before, after, change_at)
        self.observation_space = spaces.Discrete(len(self.before) * len(self.before[0]))
        self.action_space = spaces.Discrete(len(MOVES))
        self.start, self.goal = find(self.before, "S"), find(self.before, "G")
        self.total_steps = 0
        self.position: int | None = None  # None: before reset, or after the goal

    @property
    def changed(self) -> bool:
        """Whether the map in force is ``after``: ``change_at`` steps have passed."""
        return self.change_at is not None and self.total_steps >= self.change_at

    @property
    def grid(self) -> tuple[str, ...]:
        """The map in force now."""
        return self.after if self.changed else self.before

    @property
    def P(self) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]:
        """The map in force as a toy-text table: ``P[s][a] = [(1.0, s', r, done)]``."""
        cells, rewards, ends = (array.tolist() for array in transitions(self.grid))
        return {
            s: {a: [(1.0, cells[s][a], rewards[s][a], ends[s][a])] for a in range(4)}
            for s in range(len(cells))
        }

    @property
    def initial_state_distrib(self) -> np.ndarray:
        """Where episodes start, as toy-text worlds say it: all on S."""
        distribution = np.zeros(len(self.before) * len(self.before[0]))
        distribution[self.start] = 1.0
        return distribution

    def reset(
        self, *, seed: int | None = None, options: dict | None = None
    ) -> tuple[int, dict]:
        super().reset(seed=seed)  # nothing here is random; kept for the API
        self.position = self.start
        return self.start, {}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict]:
        position, action = check_env_step(self.action_space, self.position, action)
        reached = move(self.grid, position, action)  # the map of now,
        self.total_steps += 1  # then the clock moves on
        terminated = reached == self.goal
        self.position = None if terminated else reached
        return reached, 1.0 if terminated else 0.0, terminated, False, {}


def register() -> None:
    """Register the ids of :data:`MAZES` with Gymnasium, once each, with the
    time limit :data:`MAX_EPISODE_STEPS` so that nothing hangs."""
    for env_id, kwargs in MAZES.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="rlcourse.core.mazes:MazeEnv",
                kwargs=kwargs,
                max_episode_steps=MAX_EPISODE_STEPS,
            )


def cumulative_reward(
    returns: np.ndarray, lengths: np.ndarray, horizon: int
) -> np.ndarray:
    """The reward gathered by each time step ``1 .. horizon``, one row per seed.

    Figures 8.4 and 8.5's curves, from :class:`~rlcourse.TrainingResult`'s
    ``returns`` and ``lengths``: each return counted at its episode's last step
    (exact here: the goal pays the only reward). Too few steps are refused.

    Example:
        >>> cumulative_reward(np.array([[1.0, 1.0]]), np.array([[3, 2]]), 5)
        array([[0., 0., 1., 1., 2.]])
    """
    returns, lengths = np.atleast_2d(returns), np.atleast_2d(lengths)
    horizon = check_int("horizon", horizon, minimum=1)
    if returns.shape != lengths.shape:
        raise ValueError(
            f"`returns` and `lengths` must have one shape, got {returns.shape} "
            f"and {lengths.shape}"
        )
    gathered = np.zeros((returns.shape[0], horizon))
    for row, (paid, took) in enumerate(zip(returns, lengths, strict=True)):
        ends = np.cumsum(took)  # the time step of each episode's end
        if took.sum() < horizon:
            raise ValueError(
                f"row {row} took {int(took.sum())} steps in {took.size} episodes, "
                f"fewer than `horizon`={horizon}: train more episodes"
            )
        inside = ends <= horizon
        np.add.at(gathered[row], ends[inside] - 1, paid[inside])
    return np.cumsum(gathered, axis=1)
