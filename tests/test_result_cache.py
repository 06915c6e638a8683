"""Tests for rlcourse.result_cache, and an explorer going back to a setting."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rlcourse import widgets  # noqa: E402
from rlcourse.curves import curve_layers  # noqa: E402
from rlcourse.experiment import run_experiment  # noqa: E402
from rlcourse.result_cache import ResultCache, result_key  # noqa: E402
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
