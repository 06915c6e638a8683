"""The checks of turning observations into features: notebook 05's MountainCar
``discretize_mc``, and notebook 07's ``tile_indices`` and ``semi_gradient_update``.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable
from typing import Any
from unittest import mock

import numpy as np

from rlcourse.checks._framework import (
    Case,
    ExerciseError,
    Mistake,
    Verdict,
    _diagnose,
    _is_int,
    _observations,
    _replaced,
    _run_table,
    _run_update_check,
)
from rlcourse.core.discretization import Discretizer
from rlcourse.core.tiles import TileCoder, semi_gradient_q_update

#: The discretization that :func:`check_mountaincar_discretize` expects.
MOUNTAINCAR_BINS = 40
MOUNTAINCAR_LOW = (-1.2, -0.07)
MOUNTAINCAR_HIGH = (0.6, 0.07)

_DISC = Discretizer(MOUNTAINCAR_LOW, MOUNTAINCAR_HIGH, MOUNTAINCAR_BINS)
_WIDTH = (_DISC.high - _DISC.low) / MOUNTAINCAR_BINS


def _at(*bins: float) -> np.ndarray:
    """The point ``bins`` tile widths above ``low`` in each dimension."""
    return _DISC.low + np.array(bins) * _WIDTH


# (case, observations (None: a real episode's), hint)
DISCRETIZE_CASES: list[tuple[Any, ...]] = [
    ("bin centres", [_at(i + 0.5, j + 0.5) for i, j in
                     [(0, 0), (5, 17), (20, 20), (39, 39), (33, 2)]],
     "each dimension's bin = floor((x - low) / width)"),
    ("just either side of interior bin edges",
     [_at(i + d, i + d) for i in (1, 10, 27, 39) for d in (-1e-4, 1e-4)],
     "40 equal bins need 41 boundaries, np.linspace(low, high, 41), i.e. 39 "
     "interior edges; np.linspace(low, high, 40) as in the tutorial gives bins of "
     "the wrong width"),
    ("the range's own bounds: low is bin 0, high is bin 39",
     [[-1.2, -0.07], [0.6, 0.07], [-1.2, 0.07], [0.6, -0.07]],
     "x == high belongs to the last bin (39), not to a bin 40"),
    ("outside the range: the nearest edge bin, never -1 or 40",
     [[-1.5, 0.0], [0.9, 0.0], [0.0, -0.1], [0.0, 0.1], [-2.0, -1.0], [1.0, 1.0]],
     "clip each bin index to 0..39; np.digitize(...) - 1 gives -1 below the range, "
     "and -1 silently indexes the LAST bin"),
    ("the dimension order: position_bin * 40 + velocity_bin", [_at(3.5, 30.5)],
     "position is obs[0], velocity obs[1]; the row is position_bin * 40 + "
     "velocity_bin"),
    ("real float32 observations of a seeded MountainCar-v0 episode", None,
     "cut [-1.2, 0.6] x [-0.07, 0.07] into 40 x 40 equal bins"),
]  # fmt: skip


def _tutorial(obs: np.ndarray) -> int:
    n, low, high = MOUNTAINCAR_BINS, MOUNTAINCAR_LOW, MOUNTAINCAR_HIGH
    edges = [np.linspace(low[i], high[i], n) for i in range(2)]
    p, v = (int(np.clip(np.digitize(obs[i], edges[i]) - 1, 0, n - 1)) for i in (0, 1))
    return p * n + v


def _swapped(obs: np.ndarray) -> int:
    p, v = divmod(_DISC(obs), MOUNTAINCAR_BINS)
    return int(v * MOUNTAINCAR_BINS + p)


#: The usual mistakes, as buggy discretizers, with their hints.
DISCRETIZE_MISTAKES = [
    (_tutorial, "this is the tutorial's np.digitize(x, np.linspace(low, high, 40)) "
     "- 1: 40 points make only 39 bins between them (the 40th holds x >= high "
     "alone). 40 equal bins need np.linspace(low, high, 41)[1:-1] as interior "
     "edges, or floor((x - low) / width)"),
    (_swapped, "the row is position_bin * 40 + velocity_bin (position is obs[0])"),
]  # fmt: skip


def check_mountaincar_discretize(fn: Callable[..., Any]) -> Verdict:
    """Check ``discretize_mc(obs) -> int`` against ``rlcourse.Discretizer((-1.2,
    -0.07), (0.6, 0.07), bins=40)``; no point lies on an interior edge.

    Example:
        >>> check_mountaincar_discretize(lambda obs: 0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: discretize_mc, case 'bin centres':
        ...
          hint: each dimension's bin = floor((x - low) / width)
    """
    rows, check = DISCRETIZE_CASES, "check_mountaincar_discretize"
    return _run_table(
        "discretize_mc", fn, _discretize_case, rows, check=check, answers=[Discretizer]
    )


def _discretize_case(
    fn: Callable[..., Any], name: str, observations: list[Any] | None, hint: str
) -> None:
    for point in observations or _observations("MountainCar-v0", 5):
        obs = np.asarray(point, dtype=np.float64 if isinstance(point, list) else None)
        expected = _DISC(obs)
        shown = np.array2string(obs.astype(np.float64), precision=8, separator=", ")
        case = Case("discretize_mc", name, f"discretize_mc({shown})")
        got = case.call(fn, obs.copy())
        case.require(
            not isinstance(got, (tuple, list))
            and not (isinstance(got, np.ndarray) and got.size > 1),
            f"one int, position_bin * 40 + velocity_bin = {expected}",
            repr(got),
            "return the flat row of the (1600, 3) table, not a tuple of bins",
        )
        if isinstance(got, np.ndarray):
            got = got.reshape(()).item()
        case.require(_is_int(got), f"an int: {expected}", repr(got), "return int(...)")
        if int(got) != expected:
            p, v = divmod(expected, MOUNTAINCAR_BINS)
            gp, gv = divmod(int(got), MOUNTAINCAR_BINS)
            inside = 0 <= int(got) < MOUNTAINCAR_BINS**2
            case.fail(
                f"{expected} (position bin {p}, velocity bin {v})",
                f"{got} (position bin {gp}, velocity bin {gv})"
                if inside
                else f"{got} (outside 0..1599)",
                _diagnose(DISCRETIZE_MISTAKES, lambda buggy: buggy(obs) == got, hint),  # noqa: B023
            )


#: How close (in tile widths) a point may come to a tile edge (rounding differs).
EDGE_MARGIN = 1e-6

NAME = "tile_indices"
_MC = ((-1.2, -0.07), (0.6, 0.07))  # MountainCar's box
_CP = ((-2.4, -3.0, -0.21, -3.5), (2.4, 3.0, 0.21, 3.5))  # a CartPole box

# (case, low, high, bins, tilings, the points: None for 40 at random in the box)
CASES: list[tuple[Any, ...]] = [
    ("one dimension, 4 tiles, 2 tilings", (0.0,), (1.0,), 4, 2, None),
    ("MountainCar's box, 8 x 8 tiles, 8 tilings", *_MC, 8, 8, None),
    ("just inside the box's edges", *_MC, 6, 4, "edges"),
    ("outside the box: the nearest edge tile", *_MC, 6, 4, "outside"),
    ("four dimensions of different widths", *_CP, 3, 8, None),
    ("real float32 observations of a seeded MountainCar-v0 episode", *_MC, 12, 16,
     "episode"),
]  # fmt: skip


def check_tile_indices(fn: Callable[..., Any]) -> Verdict:
    """Check ``tile_indices(obs, low, high, bins, tilings) -> one int per tiling``.

    As :meth:`rlcourse.core.tiles.TileCoder.indices` (switched off meanwhile),
    the asymmetric tilings of Sutton & Barto 2nd ed., §9.5.4; no point lies
    within :data:`EDGE_MARGIN` of a tile edge.

    Example:
        >>> wrong = lambda obs, low, high, bins, tilings: [0] * tilings
        >>> check_tile_indices(wrong)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: tile_indices, case 'one dimension, 4 tiles, ...
        ...
          hint: tile coordinate i = clip(floor((x - (low - offset_t)) / width), ...
    """
    rng = np.random.default_rng(7)
    answers = (TileCoder, TileCoder.index, TileCoder.indices)
    rows = [(rng, *row) for row in CASES]
    return _run_table(NAME, fn, _case, rows, answers=answers)


def _points(rng: np.random.Generator, low: Any, high: Any, kind: str | None) -> Any:
    low, high = np.asarray(low), np.asarray(high)
    span = high - low
    if kind is None:
        return rng.uniform(low, high, size=(20 if low.size == 1 else 40, low.size))
    if kind == "episode":
        return _observations("MountainCar-v0", 5)  # float32, as the env gives them
    if kind == "edges":  # a ten-thousandth of the box inside each corner
        corners = np.array([[0, 0], [1, 1], [0, 1], [1, 0]])
        return low + span * np.where(corners, 1 - 1e-4, 1e-4)
    # outside: below and above each dimension in turn, and both at once
    inside = rng.uniform(low, high, size=(4, low.size))
    points = []
    for i in range(low.size):
        for k, far in enumerate((low[i] - 0.37 * span[i], high[i] + 1.93 * span[i])):
            point = inside[2 * i + k].copy()
            point[i] = far
            points.append(point)
    return np.array([*points, low - 1.41 * span, high + 0.59 * span])


def _away_from_edges(coder: TileCoder, obs: np.ndarray) -> bool:
    """Whether ``obs`` lies at least EDGE_MARGIN tile widths from every tile edge."""
    for start in coder.low - coder.offsets:
        position = (obs - start) / coder.tile_width
        if np.any(np.abs(position - np.round(position)) < EDGE_MARGIN):
            return False
    return True


def _package_switched_off() -> contextlib.AbstractContextManager[Any]:
    """TileCoder's own answers raise while the student's function runs."""

    def refuse(*args: Any, **kwargs: Any) -> None:
        raise ExerciseError(
            "tile_indices must compute the tiles itself: it may not call "
            "rlcourse.core.tiles.TileCoder (that is the answer the check compares with)"
        )

    return mock.patch.multiple(TileCoder, index=refuse, indices=refuse, __init__=refuse)


def _case(
    fn: Callable[..., Any], rng: np.random.Generator, name: str, *box: Any
) -> None:
    low, high, bins, tilings, kind = box
    coder = TileCoder(low, high, bins, tilings)
    for obs in _points(rng, low, high, kind):
        if not _away_from_edges(coder, np.asarray(obs, dtype=np.float64)):
            continue
        expected = coder.indices(obs).tolist()
        shown = np.array2string(obs.astype(np.float64), precision=8, separator=", ")
        given = f"({shown}, low={low}, high={high}, bins={bins}, tilings={tilings})"
        case = Case(NAME, name, NAME + given)
        with _package_switched_off():
            got = case.call(fn, obs.copy(), low, high, bins, tilings)
        answer = _ints(got) or []  # not ints: none at all
        case.require(
            len(answer) == tilings,
            f"{tilings} ints, one per tiling: {expected}",
            repr(got),
            "return a list (or array) of ints, one active feature per tiling, in order",
        )
        if answer != expected:
            case.fail(expected, answer, _hint(fn, answer, obs, *box[:4]))


def _ints(got: Any) -> list[int] | None:
    """The answer as a list of ints, or None if it is not a sequence of ints."""
    if isinstance(got, (str, bytes)):
        return None
    try:
        answer = [v.item() if isinstance(v, np.generic) else v for v in np.ravel(got)]
    except Exception:
        return None
    return [int(v) for v in answer] if all(map(_is_int, answer)) else None


def _tiles(
    obs: Any,
    low: Any,
    high: Any,
    bins: int,
    tilings: int,
    *,
    offsets: str = "asymmetric",
    sign: int = -1,
    clip: bool = True,
    number: bool = True,
    tiles: str | None = None,
) -> list[int]:
    """The features, computed with one of the usual mistakes (for the hints)."""
    obs, low, high = (np.asarray(v, dtype=np.float64) for v in (obs, low, high))
    width = (high - low) / bins
    n = bins if tiles == "bins" else bins + 1
    d = obs.size
    odd = 2 * np.arange(d) + 1 if offsets == "asymmetric" else np.ones(d, dtype=int)
    features = []
    for t in range(tilings):
        shift = 0.0 if offsets == "none" else (t * odd % tilings) / tilings * width
        tile = np.floor((obs - (low + sign * shift)) / width).astype(np.int64)
        if clip:
            tile = np.clip(tile, 0, n - 1)
        flat = 0
        for i in tile:
            flat = flat * n + int(i)
        features.append((t * n**d if number else 0) + flat)
    return features


_NO_OFFSETS = (
    "every tiling is the same grid: shift tiling t by ((t * (1, 3, ...)) mod "
    "tilings) / tilings of a tile width, or the tilings add nothing"
)

#: The usual mistakes, as flags of :func:`_tiles`, with their hints.
_FLAGS: list[tuple[dict[str, Any], str]] = [
    ({"offsets": "none", "tiles": "bins"}, _NO_OFFSETS),
    ({"offsets": "none", "number": False}, _NO_OFFSETS),
    ({"offsets": "none"}, _NO_OFFSETS),
    ({"offsets": "uniform"}, "the same shift in every dimension lines the tilings up "
     "along the diagonal; use the asymmetric displacement (1, 3, 5, ...) per "
     "dimension"),
    ({"number": False}, "the tilings share their features: number tiling t's tiles "
     "after the t * (bins + 1)**d features of the tilings before it"),
    ({"clip": False}, "clip each tile coordinate to 0 .. bins: a value outside the "
     "box belongs to the nearest edge tile (an unclipped index reads another tile's "
     "weight)"),
    ({"tiles": "bins"}, "a shifted tiling needs bins + 1 tiles per dimension to cover "
     "the box"),
    ({"sign": 1}, "tiling t starts at low - offset_t (shifted down, so it still "
     "covers low)"),
]  # fmt: skip
MISTAKES = [(functools.partial(_tiles, **flags), hint) for flags, hint in _FLAGS]


def _hint(fn: Callable[..., Any], answer: list[int], obs: Any, *box: Any) -> str:
    """The mistake giving ``answer`` here and the function's answers on 12 more."""
    lo, hi = (np.asarray(v, dtype=np.float64) for v in box[:2])
    span = hi - lo
    rng = np.random.default_rng(11)
    points = [np.asarray(obs, dtype=np.float64)]
    points += list(rng.uniform(lo - 0.5 * span, hi + 0.5 * span, size=(12, lo.size)))
    answers = [answer]
    with _package_switched_off():
        for point in points[1:]:
            try:
                answers.append([int(v) for v in np.ravel(fn(point, *box))])
            except Exception:
                break
    pairs = list(zip(points, answers, strict=False))
    default = "tile coordinate i = clip(floor((x - (low - offset_t)) / width), 0, "
    default += "bins) per dimension, row-major over (bins + 1) tiles per dimension, "
    default += "plus t * (bins + 1)**d"
    first = _diagnose(MISTAKES, lambda buggy: buggy(obs, *box) == answer, default)
    every = lambda buggy: all(buggy(p, *box) == a for p, a in pairs)  # noqa: E731
    return _diagnose(MISTAKES, every, first)


# (case, features, action, reward, next_features, terminated, alpha, gamma);
# weights 12 x 3, zeros in the first case, a seeded spread in the others.
UPDATE_CASES = [
    ("zero weights, 4 tilings", [0, 4, 7, 10], 1, -1.0, [1, 5, 8, 11], False, 0.5, 1.0),
    ("bootstrap from the best summed value of s'", [0, 3, 6, 9], 2, -1.0,
     [1, 4, 7, 10], False, 0.4, 0.9),
    ("a terminal transition: no bootstrap", [2, 5, 8, 11], 0, 1.0, [1, 4, 7, 10],
     True, 0.4, 0.9),
    ("s and s' share tiles: delta before the update", [0, 3, 6, 9], 1, -1.0,
     [0, 3, 7, 10], False, 0.8, 1.0),
    ("one tiling: the tabular update", [5], 2, 0.5, [6], False, 0.3, 0.9),
]  # fmt: skip


def _recomputed(w: np.ndarray, f: list[int], a: int, r: float, *rest: Any) -> None:
    """The update with delta recomputed after each weight moves."""
    next_features, terminated, alpha, gamma = rest
    target = r if terminated else r + gamma * w[next_features].sum(axis=0).max()
    for feature in f:
        w[feature, a] += alpha / len(f) * (target - w[f, a].sum())


def _single_max(w: np.ndarray, f: list[int], a: int, r: float, *rest: Any) -> None:
    """The update bootstrapping from the largest single weight of s'."""
    next_features, terminated, alpha, gamma = rest
    target = r if terminated else r + gamma * w[next_features].max()
    w[f, a] += alpha / len(f) * (target - w[f, a].sum())


#: The usual mistakes of the update, as buggy versions of it, with their hints.
UPDATE_MISTAKES: list[Mistake] = [
    (_replaced(semi_gradient_q_update, alpha=lambda x: x["alpha"] * len(x["features"])),
     "divide alpha by the number of tilings: each of the n active weights moves "
     "(alpha / n) * delta, so that Q(s, a) moves alpha * delta"),
    (_recomputed, "compute delta once, before any weight moves: each active weight "
     "moves by the same (alpha / n) * delta"),
    (_replaced(semi_gradient_q_update, terminated=False),
     "a terminal transition has no future: the target is just the reward"),
    (_single_max, "bootstrap from max over a' of Q(s', a'), each Q(s', a') the SUM of "
     "the next features' weights of a', not the largest single weight"),
]  # fmt: skip


def check_semi_gradient_update(fn: Callable[..., Any]) -> Verdict:
    """Check ``semi_gradient_update(weights, features, action, reward,
    next_features, terminated, alpha, gamma) -> delta`` (exercise 7.2) against
    :func:`rlcourse.core.tiles.semi_gradient_q_update`, which it may not call.

    Example:
        >>> wrong = lambda weights, *transition: 0.0
        >>> check_semi_gradient_update(wrong)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        rlcourse.checks.ExerciseError: semi_gradient_update, case 'zero weights, 4 ...
        ...
          hint: write into the table you were given ...
    """
    spread = np.random.default_rng(3).normal(size=(12, 3)).round(2)
    rows = [(row[0], np.zeros((12, 3)), *row[1:]) for row in UPDATE_CASES[:1]]
    rows += [(row[0], spread, *row[1:]) for row in UPDATE_CASES[1:]]
    default = "only weights[f, action] of the active features f of s move, each by "
    default += "(alpha / len(features)) * delta"
    return _run_update_check(
        fn,
        rows,
        semi_gradient_q_update,
        UPDATE_MISTAKES,
        default,
        name="semi_gradient_update",
        label="weights",
        one_entry=False,
    )
