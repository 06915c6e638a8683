"""Tests for the explorer's result cache, and an explorer going back to a setting."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rlcourse.experiment import (
    result_key,  # noqa: E402
    run_experiment,  # noqa: E402
)
from rlcourse.explorer import widgets  # noqa: E402
from rlcourse.explorer.widgets import ResultCache
from rlcourse.pictures.curves import curve_layers  # noqa: E402
from tests.configs import CLIFF  # noqa: E402


def same_arrays(a, b) -> bool:
    """Every array of two experiments equal, bit for bit and dtype."""
    pairs = [(a.result, b.result, ("q", "returns", "lengths"))]
    pairs.append((a.evaluation, b.evaluation, ("returns", "lengths", "terminated")))
    return all(
        getattr(x, n).dtype == getattr(y, n).dtype
        and getattr(x, n).tobytes() == getattr(y, n).tobytes()
        for x, y, names in pairs
        for n in names
    )


def test_the_least_recently_used_goes_first_and_the_bound_holds():
    cache = ResultCache(max_bytes=250)
    for key in "abc":
        cache.put(key, key.upper(), size=80)
    assert cache.get("a") == "A"  # now "b" is the least recently used
    cache.put("d", "D", size=80)
    assert cache.get("b") is None and [cache.get(k) for k in "acd"] == ["A", "C", "D"]
    assert cache.bytes == 240 <= cache.max_bytes and len(cache) == 3
    cache.put("a", "A2", size=200)  # replacing a key frees its old size first
    assert cache.bytes <= 250 and cache.get("a") == "A2"
    cache.put("huge", "H", size=251)  # larger than the bound: not kept
    assert cache.get("huge") is None and cache.bytes <= 250


def test_bad_bounds_are_refused_by_name():
    with pytest.raises(ValueError, match="max_bytes"):
        ResultCache(max_bytes=-1)
    with pytest.raises(ValueError, match="size"):
        ResultCache().put("a", 1, size=-5)


def test_the_key_holds_everything_a_result_depends_on():
    base = ("CliffWalking-v1", CLIFF, (0, 1), 1, "auto", None)
    key = result_key(*base)
    for k, other in enumerate(
        ("FrozenLake-v1", CLIFF.__class__(episodes=41), (0, 2), 2, "fast", {"x": 1})
    ):
        changed = list(base)
        changed[k] = other
        assert result_key(*changed) != key, k


def test_going_back_redraws_from_memory_bit_for_bit():
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, seeds=(0, 1), controls=("alpha",), eval_episodes=1
    )
    first, first_png = panel.experiment, panel.png
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "trained"
    panel.sliders["alpha"].value = 0.5
    assert panel.source == "memory" and "from memory" in panel.status.value
    assert panel.experiment is first and panel.png == first_png
    assert panel.seconds["train"] == 0 and panel.runs == 3
    fresh = run_experiment("CliffWalking-v1", CLIFF, (0, 1), "auto", 1)
    assert same_arrays(panel.experiment, fresh)
    drawn = np.asarray(panel.figure.axes[0].lines[1].get_ydata())  # the figure too
    assert np.array_equal(drawn, curve_layers(fresh.result.returns, 100).mean[1])


def test_an_explorer_keeps_within_its_cache_bytes():
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, seeds=(0,), controls=("alpha",), eval_episodes=1,
        cache_bytes=60_000,
    )  # fmt: skip
    for alpha in (0.1, 0.2, 0.3, 0.4, 0.6):
        panel.sliders["alpha"].value = alpha
        assert panel.cache.bytes <= 60_000
    assert 0 < len(panel.cache) < 6  # some were forgotten to keep the bound
    panel.sliders["alpha"].value = 0.1  # forgotten: trained again, the same
    assert panel.source == "trained"


def test_a_browser_rounding_error_is_the_same_setting():
    panel = widgets.explorer(
        "CliffWalking-v1", CLIFF, seeds=(0,), controls=("alpha",), eval_episodes=1
    )
    panel.sliders["alpha"].value = 0.30000000000000004  # as a front end may send
    assert panel.config.alpha == 0.3
    panel.sliders["alpha"].value = 0.3
    assert panel.source == "memory"


def _two_maps(kind: str) -> tuple[np.ndarray, np.ndarray]:
    """Two 40 x 40 FrozenLake maps whose arrays print alike but differ inside."""
    from gymnasium.envs.toy_text.frozen_lake import generate_random_map

    a = np.array([list(row) for row in generate_random_map(size=40, seed=0)])
    b = a.copy()
    b[3:-3, 3:-3] = "F"  # numpy's repr of 1,600 cells shows only the border
    assert repr(a) == repr(b) and (a != b).sum() > 100
    return a.astype(kind), b.astype(kind)


@pytest.mark.parametrize("kind", ["U1", "S1"])
def test_two_maps_that_print_alike_get_two_keys_and_each_its_own_result(kind):
    from rlcourse.engines import train

    config = CLIFF.__class__(episodes=5)
    cache = ResultCache()

    def shown(desc):  # what an explorer does: the cache, else train and keep
        kwargs = {"desc": desc, "map_name": None}
        key = result_key("FrozenLake-v1", config, (0,), 1, "auto", kwargs)
        if cache.get(key) is None:
            result = train("FrozenLake-v1", config, env_kwargs=kwargs)
            cache.put(key, result, size=result.q.nbytes)
        return cache.get(key)

    a, b = _two_maps(kind)
    first, second = shown(a), shown(b)
    alone = train("FrozenLake-v1", config, env_kwargs={"desc": b, "map_name": None})
    assert len(cache) == 2 and second is not first
    assert np.array_equal(second.env_kwargs["desc"], b)  # map B's, not map A's
    assert np.array_equal(second.lengths, alone.lengths)
    assert np.array_equal(second.q, alone.q)
    assert shown(a.copy()) is first  # equal contents: the same key


@pytest.mark.parametrize(
    ("one", "other"),
    [
        (1, 1.0),
        (1, True),
        (0.0, -0.0),
        (0.1, 0.1 + 2**-56),  # one ulp apart: repr tells them apart
        ({1: "a"}, {"1": "a"}),
        ([np.arange(3)], [np.arange(3.0)]),  # same values, another dtype
        (np.zeros((2, 3)), np.zeros((3, 2))),
        ([{"x": [1, 2]}], [{"x": [1, 2.0]}]),  # deep inside lists and dicts
    ],
)
def test_numbers_keep_their_types_and_exact_values_all_the_way_down(one, other):
    def key(value):
        return result_key("CliffWalking-v1", CLIFF, (0,), 1, "auto", {"v": value})

    assert key(one) != key(other)
    assert key(one) == key(one) and hash(key(one)) == hash(key(one))


def test_a_top_level_numpy_number_keys_as_the_number_gym_make_gets():
    def key(value):
        return result_key("CliffWalking-v1", CLIFF, (0,), 1, "auto", {"v": value})

    assert key(np.int64(50)) == key(50) and key(np.float64(0.5)) == key(0.5)
    assert key(np.float32(0.1)) != key(0.1)  # not the same number
    assert key(object()) != key(object())  # no content to key: never shared
