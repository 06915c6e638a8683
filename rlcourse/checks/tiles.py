"""The checks of notebook 07's exercises: the tile indices, ``tile_indices``,
and the semi-gradient update, ``semi_gradient_update``.

The expected features come from :class:`rlcourse.tiles.TileCoder`, and the
expected update is :func:`rlcourse.tiles.semi_gradient_q_update`'s; the
student's functions may not call them: the point is to write them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from rlcourse.checks._framework import (
    ExerciseError,
    Verdict,
    _call,
    _fail,
    _is_int,
    _run_check,
    _td_error,
)
from rlcourse.tiles import TileCoder, semi_gradient_q_update

#: How close (in tile widths) a test point may come to any tile edge: on an
#: edge, ``floor`` and a search among ``linspace`` edges may round apart, and
#: either answer is right.
EDGE_MARGIN = 1e-6


def check_tile_indices(fn: Callable) -> Verdict:
    """Check ``tile_indices(obs, low, high, bins, tilings) -> one int per tiling``.

    The exercise of notebook 07. ``obs``, ``low`` and ``high`` are sequences
    of ``d`` floats, ``bins`` an int (tiles per dimension across the box) and
    ``tilings`` an int >= 2. With the tile width ``w = (high - low) / bins``:

    * tiling ``t`` is shifted by ``offset_t = ((t * (1, 3, 5, ...)) mod
      tilings) / tilings * w``, the asymmetric displacement of Sutton & Barto
      section 9.5.4, and starts at ``low - offset_t``;
    * it has ``bins + 1`` tiles per dimension, so that it still covers the
      box; a value outside falls into the nearest edge tile (clip to
      ``0 .. bins``);
    * its tiles are numbered row-major (the last dimension fastest), after the
      ``t * (bins + 1)**d`` features of the tilings before it.

    The answer may be a list, tuple or array of ints, in tiling order. This
    is :meth:`rlcourse.tiles.TileCoder.indices`, which the function may not
    call (it is switched off while the check runs).

    The cases: one dimension, MountainCar's box, points just inside the box's
    edges, points outside it, four dimensions of different widths, and real
    float32 observations of a seeded MountainCar-v0 episode. No point lies
    within a millionth of a tile of a tile edge, where rounding may go either
    way. A wrong answer is compared with the usual mistakes (no offsets, the
    same shift in every dimension, tilings that share features, no clipping,
    ``bins`` tiles instead of ``bins + 1``, a shift in the wrong direction)
    to name the one made.

    Args:
        fn: The student's ``tile_indices``.

    Returns:
        A :class:`~rlcourse.checks.Verdict`, true if every case passes, false
        if ``fn`` still raises ``NotImplementedError``.

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> def tile_indices(obs, low, high, bins, tilings):
        ...     obs, low, high = (np.asarray(v, dtype=float) for v in (obs, low, high))
        ...     width = (high - low) / bins
        ...     odd = 2 * np.arange(obs.size) + 1
        ...     n = bins + 1  # tiles per dimension of one tiling
        ...     features = []
        ...     for t in range(tilings):
        ...         start = low - (t * odd % tilings) / tilings * width
        ...         tile = np.clip(np.floor((obs - start) / width), 0, bins).astype(int)
        ...         flat = 0
        ...         for i in tile:
        ...             flat = flat * n + int(i)
        ...         features.append(t * n**obs.size + flat)
        ...     return features
        >>> check_tile_indices(tile_indices)
        ✓ tile_indices passes all 6 checks
    """
    name = "tile_indices"
    rng = np.random.default_rng(7)
    mc_low, mc_high = (-1.2, -0.07), (0.6, 0.07)
    cp_low, cp_high = (-2.4, -3.0, -0.21, -3.5), (2.4, 3.0, 0.21, 3.5)
    scripts = [
        ("one dimension, 4 tiles, 2 tilings", (0.0,), (1.0,), 4, 2, _inside(rng, 20)),
        ("MountainCar's box, 8 x 8 tiles, 8 tilings", mc_low, mc_high, 8, 8, None),
        ("just inside the box's edges", mc_low, mc_high, 6, 4, "edges"),
        ("outside the box: the nearest edge tile", mc_low, mc_high, 6, 4, "outside"),
        ("four dimensions of different widths", cp_low, cp_high, 3, 8, None),
    ]
    cases = [lambda s=script: _case(fn, name, rng, *s) for script in scripts]
    cases.append(lambda: _real_case(fn, name))
    return _run_check(
        name,
        fn,
        cases,
        check="check_tile_indices",
        answers=(TileCoder, TileCoder.index, TileCoder.indices),
    )


def _inside(rng, n, low=(0.0,), high=(1.0,)):
    return rng.uniform(low, high, size=(n, len(low)))


def _points(rng, low, high, kind):
    low, high = np.asarray(low), np.asarray(high)
    span = high - low
    if kind is None:
        return rng.uniform(low, high, size=(40, low.size))
    if kind == "edges":  # a ten-thousandth of the box inside each corner
        inner = 1e-4 * span
        return np.array(
            [
                low + inner,
                high - inner,
                [low[0] + inner[0], high[1] - inner[1]],
                [high[0] - inner[0], low[1] + inner[1]],
            ]
        )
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


def _case(fn, name, rng, case, low, high, bins, tilings, points):
    if not isinstance(points, np.ndarray):
        points = _points(rng, low, high, points)
    coder = TileCoder(low, high, bins, tilings)
    for obs in points:
        if _away_from_edges(coder, obs):
            _compare(fn, name, case, coder, obs, low, high, bins, tilings)


def _real_case(fn, name):
    case = "real float32 observations of a seeded MountainCar-v0 episode"
    low, high, bins, tilings = (-1.2, -0.07), (0.6, 0.07), 12, 16
    coder = TileCoder(low, high, bins, tilings)
    env = gym.make("MountainCar-v0")
    try:
        obs, _ = env.reset(seed=5)
        env.action_space.seed(5)
        observations = [obs]
        for _ in range(200):
            obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
            observations.append(obs)
            if terminated or truncated:
                break
    finally:
        env.close()
    for obs in observations:
        if _away_from_edges(coder, np.asarray(obs, dtype=np.float64)):
            _compare(fn, name, case, coder, obs, low, high, bins, tilings)


@contextlib.contextmanager
def _package_switched_off():
    """TileCoder's own answers raise while the student's function runs."""

    def refuse(*args, **kwargs):
        raise ExerciseError(
            "tile_indices must compute the tiles itself: it may not call "
            "rlcourse.tiles.TileCoder (that is the answer the check compares with)"
        )

    saved = {
        attr: getattr(TileCoder, attr) for attr in ("index", "indices", "__init__")
    }
    try:
        for attr in saved:
            setattr(TileCoder, attr, refuse)
        yield
    finally:
        for attr, method in saved.items():
            setattr(TileCoder, attr, method)


def _compare(fn, name, case, coder, obs, low, high, bins, tilings):
    obs = np.asarray(obs)
    expected = coder.indices(obs).tolist()
    shown = np.array2string(
        np.asarray(obs, dtype=np.float64), precision=8, separator=", "
    )
    given = (
        f"tile_indices({shown}, low={low}, high={high}, bins={bins}, tilings={tilings})"
    )
    with _package_switched_off():
        got = _call(name, case, fn, obs.copy(), low, high, bins, tilings)
    try:
        answer = [v.item() if isinstance(v, np.generic) else v for v in np.ravel(got)]
    except Exception:
        answer = None
    if answer is None or isinstance(got, (str, bytes)) or not all(map(_is_int, answer)):
        _fail(
            name,
            case,
            given,
            f"one int per tiling: {expected}",
            repr(got),
            "return a list (or array) of ints, one per tiling",
        )
    if len(answer) != tilings:
        _fail(
            name,
            case,
            given,
            f"{tilings} ints: {expected}",
            repr(got),
            "one active feature per tiling, in tiling order",
        )
    answer = [int(v) for v in answer]
    if answer != expected:
        _fail(
            name,
            case,
            given,
            expected,
            answer,
            _hint(fn, answer, obs, low, high, bins, tilings),
        )


def _tiles(
    obs,
    low,
    high,
    bins,
    tilings,
    *,
    offsets="asymmetric",
    sign=-1,
    clip=True,
    number=True,
    tiles=None,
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

_MISTAKES = [
    ({"offsets": "none", "tiles": "bins"}, _NO_OFFSETS),
    ({"offsets": "none", "number": False}, _NO_OFFSETS),
    ({"offsets": "none"}, _NO_OFFSETS),
    (
        {"offsets": "uniform"},
        "the same shift in every dimension lines the tilings up along the "
        "diagonal; use the asymmetric displacement (1, 3, 5, ...) per dimension",
    ),
    (
        {"number": False},
        "the tilings share their features: number tiling t's tiles after the "
        "t * (bins + 1)**d features of the tilings before it",
    ),
    (
        {"clip": False},
        "clip each tile coordinate to 0 .. bins: a value outside the box belongs "
        "to the nearest edge tile (an unclipped index reads another tile's weight)",
    ),
    (
        {"tiles": "bins"},
        "a shifted tiling needs bins + 1 tiles per dimension to cover the box",
    ),
    (
        {"sign": 1},
        "tiling t starts at low - offset_t (shifted down, so it still covers low)",
    ),
]


def _hint(fn, answer, obs, low, high, bins, tilings) -> str:
    """Name the mistake: the one that gives every answer the function gives.

    One point may not tell two mistakes apart, so the function is also asked
    about a few more points (in and outside the box) of the same tilings.
    """
    rng = np.random.default_rng(11)
    lo, hi = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
    span = hi - lo
    more = [np.asarray(obs, dtype=np.float64)]
    more += list(rng.uniform(lo - 0.5 * span, hi + 0.5 * span, size=(12, span.size)))
    answers = [answer]
    with _package_switched_off():
        for point in more[1:]:
            try:
                answers.append(
                    [int(v) for v in np.ravel(fn(point, low, high, bins, tilings))]
                )
            except Exception:
                break
    points = more[: len(answers)]
    first = None
    for flags, hint in _MISTAKES:
        with contextlib.suppress(Exception):
            same = [
                a == _tiles(p, low, high, bins, tilings, **flags)
                for p, a in zip(points, answers, strict=True)
            ]
            if all(same):
                return hint
            if same[0] and first is None:
                first = hint
    if first is not None:
        return first
    return (
        "tile coordinate i = clip(floor((x - (low - offset_t)) / width), 0, bins) "
        "per dimension, row-major over (bins + 1) tiles per dimension, plus "
        "t * (bins + 1)**d"
    )


def check_semi_gradient_update(fn: Callable) -> Verdict:
    """Check ``semi_gradient_update(weights, features, action, reward,
    next_features, terminated, alpha, gamma) -> the TD error``.

    Exercise 7.2 of notebook 07, with the signature of
    :func:`rlcourse.tiles.semi_gradient_q_update` (which it may not call).
    ``weights`` is ``(n_features, n_actions)`` and changes in place;
    ``features`` and ``next_features`` list the active features of ``s`` and
    ``s'``, one per tiling. With ``Q(s, a)`` the sum of ``weights[f, a]`` over
    the active features ``f`` of ``s``:

    * ``delta = reward + gamma * max_a' Q(s', a') - Q(s, a)``, or
      ``reward - Q(s, a)`` when ``terminated``, computed before any weight
      moves;
    * each active weight of the action taken, ``weights[f, action]``, moves by
      ``(alpha / len(features)) * delta``; no other weight moves;
    * the function returns ``delta``.

    The cases: zero weights, bootstrapping from the best action of the
    summed next values, a terminal transition, ``s`` and ``s'`` sharing
    tiles (the TD error must come before the update), and one tiling (the
    tabular update). A wrong answer is compared with the usual mistakes
    (alpha not divided by the number of tilings, a TD error recomputed after
    each weight, a bootstrap at a termination, the max over ``s'`` of single
    weights instead of summed values) to name the one made.

    Args:
        fn: The student's ``semi_gradient_update``.

    Returns:
        A :class:`~rlcourse.checks.Verdict`.

    Raises:
        ExerciseError: On the first wrong answer, naming the case.

    Example:
        >>> def semi_gradient_update(weights, features, action, reward,
        ...                          next_features, terminated, alpha, gamma):
        ...     q = weights[features, action].sum()
        ...     target = reward
        ...     if not terminated:
        ...         target += gamma * weights[next_features].sum(axis=0).max()
        ...     delta = target - q
        ...     weights[features, action] += alpha / len(features) * delta
        ...     return delta
        >>> check_semi_gradient_update(semi_gradient_update)
        ✓ semi_gradient_update passes all 5 checks
    """
    name = "semi_gradient_update"
    rng = np.random.default_rng(3)
    spread = rng.normal(size=(12, 3)).round(2)
    # (case, weights, features, action, reward, next_features, terminated, alpha, gamma)
    scripts = [
        ("zero weights, 4 tilings", np.zeros((12, 3)), [0, 4, 7, 10], 1, -1.0,
         [1, 5, 8, 11], False, 0.5, 1.0),
        ("bootstrap from the best summed value of s'", spread, [0, 3, 6, 9], 2, -1.0,
         [1, 4, 7, 10], False, 0.4, 0.9),
        ("a terminal transition: no bootstrap", spread, [2, 5, 8, 11], 0, 1.0,
         [1, 4, 7, 10], True, 0.4, 0.9),
        ("s and s' share tiles: delta before the update", spread, [0, 3, 6, 9], 1,
         -1.0, [0, 3, 7, 10], False, 0.8, 1.0),
        ("one tiling: the tabular update", spread, [5], 2, 0.5, [6], False, 0.3, 0.9),
    ]  # fmt: skip
    cases = [lambda s=script: _update_case(fn, name, *s) for script in scripts]
    return _run_check(
        name,
        fn,
        cases,
        check="check_semi_gradient_update",
        answers=(semi_gradient_q_update,),
    )


def _update_variants(
    weights, features, action, reward, next_features, terminated, alpha, gamma
) -> dict[str, tuple[np.ndarray, float]]:
    """The right update ("right") and the usual mistakes, on copies."""
    out = {}
    for kind in ("right", "undivided", "recomputed", "bootstraps", "single_max"):
        w = weights.copy()
        q = w[features, action].sum()
        if terminated and kind != "bootstraps":
            target = reward
        elif kind == "single_max":
            target = reward + gamma * w[next_features].max()
        else:
            target = reward + gamma * w[next_features].sum(axis=0).max()
        delta = target - q
        step = alpha if kind == "undivided" else alpha / len(features)
        for f in features:
            if kind == "recomputed":
                delta = target - w[features, action].sum()
            w[f, action] += step * delta
        out[kind] = (w, float(target - q))
    return out


_UPDATE_HINTS = {
    "undivided": "divide alpha by the number of tilings: each of the n active "
    "weights moves (alpha / n) * delta, so that Q(s, a) moves alpha * delta",
    "recomputed": "compute delta once, before any weight moves: each active weight "
    "moves by the same (alpha / n) * delta",
    "bootstraps": "a terminal transition has no future: the target is just the reward",
    "single_max": "bootstrap from max over a' of Q(s', a'), each Q(s', a') the SUM "
    "of the next features' weights of a', not the largest single weight",
}


def _update_case(
    fn,
    name,
    case,
    weights,
    features,
    action,
    reward,
    next_features,
    terminated,
    alpha,
    gamma,
):
    args = (features, action, reward, next_features, terminated, alpha, gamma)
    variants = _update_variants(weights, *args)
    expected_w, expected_td = variants["right"]
    w = weights.copy()
    given = (
        f"{name}(weights (12 x 3), features={features}, action={action}, "
        f"reward={reward}, next_features={next_features}, terminated={terminated}, "
        f"alpha={alpha}, gamma={gamma})"
    )
    td = _call(
        name,
        case,
        fn,
        w,
        list(features),
        action,
        reward,
        list(next_features),
        terminated,
        alpha,
        gamma,
    )
    if not np.allclose(w, expected_w, rtol=1e-9, atol=1e-12):
        hint = next(
            (
                _UPDATE_HINTS[k]
                for k, (vw, _) in variants.items()
                if k != "right" and np.allclose(w, vw, rtol=1e-9, atol=1e-12)
            ),
            "only weights[f, action] of the active features f of s move, each by "
            "(alpha / len(features)) * delta",
        )
        if np.array_equal(w, weights) and not np.array_equal(expected_w, weights):
            hint = "change the weights in place (weights[f, action] += ...)"
        moved = np.argwhere(~np.isclose(w, expected_w, rtol=1e-9, atol=1e-12))[0]
        f, a = (int(i) for i in moved)
        _fail(
            name,
            case,
            given,
            f"weights[{f}, {a}] == {expected_w[f, a]:g}",
            f"weights[{f}, {a}] == {w[f, a]:g}",
            hint,
        )
    _td_error(name, case, given, td, expected_td, table="weights")
