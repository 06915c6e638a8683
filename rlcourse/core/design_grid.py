"""A grid for designing an MDP: which discount, slip and living reward give which route.

After the "discount grid" of UC Berkeley's CS188, project 3 (question 3):
:data:`MAP`, drawn by :func:`picture`. A step into an exit or the cliff pays its
number and ends the episode; every other step pays the **living reward**. A move
goes as meant with probability ``1 - noise`` and slips to each side with
``noise / 2``. The **route** of ``(gamma, noise, living_reward)`` is the path the
greedy policy of ``q_*`` *means* to take from S, named by how it ends
(:data:`ROUTES`) and whether it walks beside the cliff.

Example:
    >>> found = optimal_route(gamma=0.9, noise=0.0, living_reward=0.0)
    >>> found.name, found.cells[:3]
    ('the distant exit (+10), risking the cliff', ((3, 0), (3, 1), (3, 2)))
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

import numpy as np

from rlcourse.core.mazes import MOVES, move
from rlcourse.core.planning import value_iteration
from rlcourse.core.validation import check_range

# fmt: off
#: The grid: ``.`` free, ``#`` wall, ``S`` start, ``1`` the close exit (+1),
#: ``T`` the distant exit (+10), ``C`` the cliff (-10).
MAP = (
    ".....",
    ".#...",
    ".#1#T",
    "S....",
    "CCCCC",
)
# fmt: on
ROWS, COLUMNS = len(MAP), len(MAP[0])
#: What a step into each ending cell pays.
ENDINGS = {"1": 1.0, "T": 10.0, "C": -10.0}
#: The actions, in CliffWalking's order; the moves are the mazes' (``MOVES``).
UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
START = next((r, c) for r, row in enumerate(MAP) for c, x in enumerate(row) if x == "S")
#: The row next to the cliff: one slip there can fall in.
CLIFF_SIDE = ROWS - 2
#: How :func:`picture` draws each move.
ARROWS = dict(zip(MOVES, "↑→↓←", strict=True))

CLOSE_RISKY = "the close exit (+1), risking the cliff"
CLOSE_SAFE = "the close exit (+1), avoiding the cliff"
DISTANT_RISKY = "the distant exit (+10), risking the cliff"
DISTANT_SAFE = "the distant exit (+10), avoiding the cliff"
NEVER = "never ending: neither exit nor the cliff"
CLIFF = "the cliff (-10), on purpose"
#: Every route a choice can give.
ROUTES = (CLOSE_RISKY, CLOSE_SAFE, DISTANT_RISKY, DISTANT_SAFE, NEVER, CLIFF)

#: Value iteration's sweeps and last change allowed, and the difference under
#: which two actions tie (both times the largest reward).
MAX_SWEEPS = 100_000
TOLERANCE = 1e-12
TIE = 1e-7


@dataclasses.dataclass(frozen=True)
class Route:
    """Where the greedy policy of ``q_*`` goes from S.

    Attributes:
        name: One of :data:`ROUTES`, or None when tied actions give several.
        cells: The cells ``(row, column)`` it means to visit, S first: an
            ending cell last, or, if it never ends, up to its first repeat.
        ties: The routes tied actions can give, when there are several.
    """

    name: str | None
    cells: tuple[tuple[int, int], ...]
    ties: tuple[str, ...] = ()


def check_design(gamma: Any, noise: Any, living_reward: Any) -> tuple[float, ...]:
    """Return the choice as floats, or raise naming the argument, value and range.

    Example:
        >>> check_design(0.9, 1.0, 0)
        Traceback (most recent call last):
        ...
        ValueError: `noise` must be in [0, 1), got 1.0
    """
    gamma = check_range("gamma", gamma, 0, 1)
    noise = check_range("noise", noise, 0, 1, high_open=True)
    if isinstance(living_reward, bool) or not isinstance(living_reward, numbers.Real):
        raise TypeError(
            f"`living_reward` must be a finite number, got {living_reward!r} "
            f"({type(living_reward).__name__})"
        )
    if not math.isfinite(living_reward):
        raise ValueError(
            f"`living_reward` must be a finite number, got {living_reward!r}"
        )
    return gamma, noise, float(living_reward)


def _moved(cell: tuple[int, int], action: int) -> tuple[int, int]:
    """Where ``action`` takes the agent from ``cell`` when it goes as meant."""
    return divmod(move(MAP, cell[0] * COLUMNS + cell[1], action), COLUMNS)


def transitions(noise: float, living_reward: float) -> dict:
    """The model ``P[s][a] = [(p, next_state, reward, terminated), ...]``; walls,
    exits and the cliff, where no one acts, end at once paying 0.

    Example:
        >>> P = transitions(noise=0.2, living_reward=-1.0)
        >>> P[3 * COLUMNS + 1][RIGHT]  # beside the cliff, heading right; a wall above
        [(0.8, 17, -1.0, False), (0.1, 21, -10.0, True), (0.1, 16, -1.0, False)]
    """
    _, noise, living_reward = check_design(0.0, noise, living_reward)
    P: dict = {}
    for state in range(ROWS * COLUMNS):
        cell = divmod(state, COLUMNS)
        if MAP[cell[0]][cell[1]] not in ".S":
            P[state] = {a: [(1.0, state, 0.0, True)] for a in range(len(MOVES))}
            continue
        P[state] = {}
        for action in range(len(MOVES)):
            sides = ((action + 1) % 4, (action + 3) % 4)  # clockwise first
            outcomes = [(1.0 - noise, action)] + [(noise / 2, a) for a in sides]
            P[state][action] = []
            for p, way in outcomes:
                if p == 0:
                    continue
                row, column = _moved(cell, way)
                ending = ENDINGS.get(MAP[row][column])
                reward = living_reward if ending is None else ending
                next_state = row * COLUMNS + column
                P[state][action].append((p, next_state, reward, ending is not None))
    return P


def solve(gamma: float, noise: float, living_reward: float) -> np.ndarray:
    """``q_*`` of the grid, by value iteration (at most :data:`MAX_SWEEPS` sweeps).

    Raises:
        ValueError: A bad argument; or ``gamma`` 1 with a positive living
            reward, where never ending is worth more than any number.
        RuntimeError: Value iteration did not settle within the sweeps
            (``gamma`` very close to 1).
    """
    gamma, noise, living_reward = check_design(gamma, noise, living_reward)
    if gamma == 1 and living_reward > 0:
        raise ValueError(
            f"with `gamma` = 1 and a positive `living_reward` ({living_reward:g}) "
            f"the agent can walk the top row forever, collecting "
            f"{living_reward:g} per step undiscounted: its return has no limit, "
            f"so value iteration would never converge. With gamma < 1 never "
            f"ending is worth living_reward / (1 - gamma)"
        )
    scale = max(max(abs(r) for r in ENDINGS.values()), abs(living_reward))
    return value_iteration(
        transitions(noise, living_reward),
        gamma,
        tol=TOLERANCE * scale,
        max_iterations=MAX_SWEEPS,
    )


def route_of(q: np.ndarray, tie: float = TIE * 10.0) -> Route:
    """The route of the greedy policy of ``q`` from S, and the routes of its ties:
    of the paths taking a best action (within ``tie``) in each cell."""
    q = np.asarray(q, dtype=np.float64)
    best = q >= q.max(axis=1, keepdims=True) - tie
    endings: set[str] = set()
    start = (START, False)  # (cell, has it walked beside the cliff?)
    edges: dict[tuple, list[tuple]] = {}
    frontier = [start]
    while frontier:  # each of the at most 2 * 25 nodes is expanded once
        node = frontier.pop()
        if node in edges:
            continue
        (row, column), risky = node
        edges[node] = []
        for action in np.flatnonzero(best[row * COLUMNS + column]):
            cell = _moved((row, column), int(action))
            moved = cell != (row, column)
            walked = risky or (moved and cell[0] == CLIFF_SIDE)
            ending = MAP[cell[0]][cell[1]]
            if ending in ENDINGS:
                endings.add(_name(ending, walked))
            else:
                edges[node].append((cell, walked))
                frontier.append((cell, walked))
    if _has_cycle(edges):
        endings.add(NEVER)
    cells = _greedy_path(q)
    if len(endings) > 1:
        return Route(None, cells, tuple(r for r in ROUTES if r in endings))
    return Route(endings.pop(), cells)


def optimal_route(gamma: float, noise: float, living_reward: float) -> Route:
    """The route of ``q_*`` for ``(gamma, noise, living_reward)``; raises as solve."""
    q_star = solve(gamma, noise, living_reward)  # checks the choice, once
    return route_of(q_star, tie=TIE * max(10.0, abs(living_reward)))


def _name(ending: str, walked: bool) -> str:
    if ending == "C":
        return CLIFF
    if ending == "1":
        return CLOSE_RISKY if walked else CLOSE_SAFE
    return DISTANT_RISKY if walked else DISTANT_SAFE


def _has_cycle(edges: dict[tuple, list[tuple]]) -> bool:
    """Whether the graph of tied moves has a cycle: a walk that never ends."""
    state = dict.fromkeys(edges, 0)  # 0 unseen, 1 on the path, 2 done

    def visit(node: tuple) -> bool:
        state[node] = 1
        for after in edges[node]:
            if state[after] == 1 or (state[after] == 0 and visit(after)):
                return True
        state[node] = 2
        return False

    return any(state[node] == 0 and visit(node) for node in edges)


def _greedy_path(q: np.ndarray) -> tuple[tuple[int, int], ...]:
    """The cells the greedy policy (lowest index among ties) means to visit."""
    cells = [START]
    while MAP[cells[-1][0]][cells[-1][1]] not in ENDINGS:
        row, column = cells[-1]
        cells.append(_moved(cells[-1], int(np.argmax(q[row * COLUMNS + column]))))
        if cells[-1] in cells[:-1]:
            break  # the first repeat: from here it goes round
    return tuple(cells)


def picture(cells: tuple[tuple[int, int], ...] = ()) -> str:
    """The grid as text, each cell 4 characters wide, a route's moves as arrows.

    Example:
        >>> print(picture(((3, 0), (3, 1), (3, 2), (2, 2))))
           .   .   .   .   .
           .   #   .   .   .
           .   #  +1   # +10
           →   →   ↑   .   .
         -10 -10 -10 -10 -10
    """
    rows = [[f"{ENDINGS[x]:+g}" if x in ENDINGS else x for x in row] for row in MAP]
    for (r1, c1), (r2, c2) in zip(cells, cells[1:], strict=False):
        stays = (r1, c1) == (r2, c2)
        rows[r1][c1] = "o" if stays else ARROWS[(r2 - r1, c2 - c1)]
    return "\n".join("".join(f"{x:>4s}" for x in row) for row in rows)
