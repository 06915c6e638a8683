"""Tests for rlcourse.explorer.widgets: the explorer's callbacks, with no browser.

Setting a slider's ``value`` runs its callback just as a drag would; the tests
then look at the run counter and at the data drawn in the figure (an Output
widget is only filled by a front end).
"""

from __future__ import annotations

import dataclasses
import html
import re

import matplotlib

matplotlib.use("Agg")

import ipywidgets  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from rlcourse.core.config import QLearningConfig  # noqa: E402
from rlcourse.experiment import run_experiment  # noqa: E402
from rlcourse.explorer import widgets  # noqa: E402
from rlcourse.explorer.controls import CONTROLS  # noqa: E402
from rlcourse.pictures import tile_plots  # noqa: E402
from rlcourse.pictures.plots import smooth  # noqa: E402
from tests.configs import CARTPOLE, CLIFF  # noqa: E402


def said(explorer) -> str:
    """The status line's text, inside its ARIA live region."""
    value = explorer.status.value
    opening = '<div role="status" aria-live="polite" aria-atomic="true"'
    assert value.startswith(opening) and value.endswith("</div>"), value
    return value[value.index(">") + 1 : -len("</div>")]


def tooltip(explorer) -> str:
    """The status line's tooltip (its ``title``), as a browser shows it."""
    found = re.search(r' title="([^"]*)"', explorer.status.value.split(">")[0])
    return html.unescape(found.group(1)) if found else ""


def curve(explorer) -> np.ndarray:
    """The rolling-mean line of the learning curves, as drawn."""
    return np.asarray(explorer.figure.axes[0].lines[1].get_ydata()).copy()


@pytest.fixture
def cliff():
    return widgets.explorer(
        "CliffWalking-v1",
        CLIFF,
        seeds=(0, 1),
        controls=("alpha", "gamma"),
        eval_episodes=1,
        engine="gymnasium",
        window=10,
    )


def test_explorer_trains_once_when_built(cliff):
    assert cliff.runs == 1
    assert cliff.last_error is None
    assert cliff.result.seeds == (0, 1)
    assert cliff.evaluation.returns.shape == (2, 1)
    assert set(cliff.sliders) == {"alpha", "gamma"}
    assert cliff.config == CLIFF
    assert "trained 2 seeds x 40 episodes" in cliff.status.value
    assert said(cliff).startswith(html.escape(cliff.experiment.summary()))


def test_the_status_line_says_what_was_trained_and_how_it_scored_no_more():
    # Issue: "fast engine; 1 of 1 episode per seed replayed on gym.make:
    # identical" and "0.67 s: train 0.03, ..." on the student's line.
    panel = widgets.explorer(
        "CartPole-v1", CARTPOLE, seeds=(0, 1), controls=("alpha",), eval_episodes=2
    )
    line = said(panel)
    assert re.fullmatch(
        r"trained 2 seeds x 20 episodes; greedy mean [\d.]+ over 2 episodes per "
        r"seed, [0-2]/2 seeds ≥ 475",
        line,
    ), line
    assert panel.details == tooltip(panel)  # kept for instructors and tests
    for fact in ("fast engine", "replayed on gym.make: identical", " s: train "):
        assert fact not in line and fact in panel.details


def test_a_greedy_policy_that_loops_is_said_so_in_words(cliff):
    # Alpha 0.5 on 40 episodes: both seeds' greedy walks go round until the
    # step limit, a greedy mean of -1000.
    assert cliff.evaluation.seed_means.tolist() == [-1000.0, -1000.0]
    assert said(cliff).endswith(
        "; on every seed the greedy policy never reaches the goal: it loops "
        "until the 1,000-step limit"
    )
    cliff.sliders["gamma"].value = 0.9  # seed 0 now walks to the goal in 17
    assert cliff.evaluation.seed_means.tolist() == [-17.0, -1000.0]
    assert said(cliff).endswith(
        "; on seed 1 the greedy policy never reaches the goal: it loops until "
        "the 1,000-step limit"
    )


def test_moving_a_slider_retrains_and_redraws(cliff):
    before = curve(cliff)
    cliff.sliders["alpha"].value = 0.1
    assert cliff.runs == 2
    assert cliff.result.config.alpha == 0.1
    assert not np.array_equal(curve(cliff), before)
    cliff.sliders["gamma"].value = 0.9
    assert cliff.runs == 3
    assert cliff.config == dataclasses.replace(CLIFF, alpha=0.1, gamma=0.9)


def test_sliders_are_named_in_words_and_do_not_update_while_dragging(cliff):
    shown = {name: slider.description for name, slider in cliff.sliders.items()}
    assert shown == {"alpha": "learning rate α", "gamma": "discount γ"}
    for name, slider in cliff.sliders.items():
        assert (
            getattr(slider, widgets.TOOLTIP) == f"QLearningConfig.{name}"
        )  # the name, on hover
        assert slider.continuous_update is False
        assert f"rlcourse-{name}" in slider._dom_classes


def test_no_control_is_labelled_with_a_bare_name_or_an_index():
    explorer = widgets.explorer(
        "CartPole-v1",
        CARTPOLE,
        seeds=(0,),
        controls=tuple(c for c in CONTROLS if c not in ("omega", "is_slippery")),
        eval_episodes=1,
    )
    labels = [w.description for w in explorer.sliders.values()]
    first_bin = list(explorer.sliders).index("bins[0]")
    assert labels[first_bin : first_bin + 4] == [
        "bins: cart position",
        "bins: cart velocity",
        "bins: pole angle",
        "bins: pole angular velocity",
    ]
    for name, widget in explorer.sliders.items():
        assert widget.description != name and "[" not in widget.description
        assert getattr(widget, widgets.TOOLTIP) == f"QLearningConfig.{name}"


def test_the_status_line_is_a_live_region_and_the_figure_has_changing_alt_text(cliff):
    assert 'role="status"' in cliff.status.value
    assert 'aria-live="polite"' in cliff.status.value
    alt = re.search(r'alt="([^"]*)"', cliff.image.value).group(1)
    assert alt == html.escape(cliff.picture.description, quote=True)
    assert "CliffWalking-v1, 2 seeds x 40 episodes" in alt
    means = ", ".join(f"{m:.3g}" for m in cliff.evaluation.seed_means)
    assert means in alt
    cliff.sliders["alpha"].value = 0.05
    changed = re.search(r'alt="([^"]*)"', cliff.image.value).group(1)
    assert changed != alt


def test_reset_restores_defaults_and_retrains_once(cliff):
    first = curve(cliff)
    cliff.sliders["alpha"].value = 0.2
    cliff.sliders["gamma"].value = 0.8
    runs = cliff.runs
    cliff.reset_button.click()
    assert cliff.runs == runs + 1
    assert cliff.sliders["alpha"].value == CLIFF.alpha
    assert cliff.sliders["gamma"].value == CLIFF.gamma
    assert cliff.config == CLIFF
    np.testing.assert_array_equal(curve(cliff), first)  # seeded: same as at first


def test_an_error_in_a_callback_is_shown_and_kept(cliff, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("the environment exploded")

    figure = cliff.png
    assert figure.startswith(b"\x89PNG")
    assert cliff.image.value.startswith('<img src="data:image/png;base64,')
    monkeypatch.setattr(widgets, "run_experiment", broken)
    cliff.sliders["alpha"].value = 0.3
    assert isinstance(cliff.last_error, RuntimeError)
    assert cliff.runs == 1  # the failed run is not counted
    assert "the environment exploded" in cliff.status.value
    # The traceback is shown below, in place of the figure of another setting.
    shown = cliff.error.value
    assert "Traceback" in shown and "RuntimeError: the environment exploded" in shown
    assert cliff.image.layout.display == "none"
    monkeypatch.undo()
    cliff.sliders["alpha"].value = 0.4
    assert cliff.last_error is None and cliff.runs == 2
    assert cliff.error.value == "" and cliff.image.layout.display is None
    assert cliff.png != figure  # a new figure for alpha 0.4


def test_bins_get_one_slider_per_dimension():
    explorer = widgets.explorer(
        "CartPole-v1", CARTPOLE, seeds=(0,), eval_episodes=1, engine="gymnasium"
    )
    assert [n for n in explorer.sliders if n.startswith("bins")] == [
        "bins[0]",
        "bins[1]",
        "bins[2]",
        "bins[3]",
    ]
    assert explorer.sliders["bins[2]"].value == 4
    assert "rlcourse-bins-2" in explorer.sliders["bins[2]"]._dom_classes
    explorer.sliders["bins[3]"].value = 3
    assert explorer.runs == 2
    assert explorer.result.discretizer.bins == (1, 1, 4, 3)


def _shown(column) -> list[str]:
    """The descriptions of a column's widgets, top to bottom."""
    return [w.description for w in column.children]


def test_controls_appear_in_the_order_given():
    # Issue 32: notebook 03 asks for decay and floor first; they came last.
    order = ("epsilon_decay", "epsilon_end", "alpha", "gamma")
    explorer = widgets.explorer(
        "CliffWalking-v1",
        CLIFF,
        seeds=(0,),
        controls=order,
        eval_episodes=1,
        engine="gymnasium",
    )
    assert list(explorer.sliders) == list(order)
    panel = explorer.children[0]
    left, right = panel.children
    assert _shown(left) == [CONTROLS[name].label for name in order]
    assert _shown(right) == []


def test_the_bins_column_comes_first_when_bins_are_named_first():
    def columns(controls):
        explorer = widgets.explorer(
            "CartPole-v1",
            CARTPOLE,
            seeds=(0,),
            controls=controls,
            eval_episodes=1,
            engine="gymnasium",
        )
        return [_shown(column) for column in explorer.children[0].children]

    bins = [f"bins: {name}" for name in ("cart position", "cart velocity")]
    first = columns(("bins", "gamma", "alpha"))
    assert first[0][:2] == bins and first[1] == ["discount γ", "learning rate α"]
    later = columns(("gamma", "bins", "alpha"))
    assert later[0] == ["discount γ", "learning rate α"] and later[1][:2] == bins


def test_discrete_spaces_have_no_bins_and_unknown_controls_fail():
    explorer = widgets.explorer(
        "CliffWalking-v1",
        CLIFF,
        seeds=(0,),
        controls=("alpha", "bins", "epsilon_decay", "epsilon_end", "episodes"),
        eval_episodes=1,
        engine="gymnasium",
    )
    assert set(explorer.sliders) == {
        "alpha",
        "epsilon_decay",
        "epsilon_end",
        "episodes",
    }
    explorer.sliders["episodes"].value = 20
    assert explorer.result.returns.shape == (1, 20)
    with pytest.raises(ValueError, match="Unknown controls \\['beta'\\]"):
        widgets.explorer("CliffWalking-v1", CLIFF, controls=("beta",))


def test_logic_modules_do_not_need_ipywidgets():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['ipywidgets'] = None\n"
        "import rlcourse, rlcourse.pictures.plots, rlcourse.pictures.animation\n"
        "import rlcourse.explorer.controls\n"
        "import rlcourse.experiment, rlcourse.pictures.experiment_figure\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_details_split_the_wall_time_of_the_update(cliff):
    cliff.sliders["alpha"].value = 0.3
    timing = cliff.details.split(". ")[1]
    match = re.fullmatch(
        r"(\d+\.\d\d) s: train (\d+\.\d\d), evaluate (\d+\.\d\d), "
        r"draw (\d+\.\d\d)",
        timing,
    )
    assert match, timing
    names = ("total", "train", "evaluate", "draw")
    shown = dict(zip(names, match.groups(), strict=True))
    assert shown == {part: f"{cliff.seconds[part]:.2f}" for part in shown}
    assert cliff.seconds["train"] == cliff.experiment.train_seconds
    parts = sum(cliff.seconds[part] for part in ("train", "evaluate", "draw"))
    assert parts <= cliff.seconds["total"]  # the parts fit in the whole


def test_a_redraw_updates_the_figure_in_place(cliff):
    axes = list(cliff.figure.axes)
    mean_line = axes[0].lines[1]
    cliff.sliders["alpha"].value = 0.2
    assert cliff.figure.axes == axes and axes[0].lines[1] is mean_line
    np.testing.assert_allclose(
        mean_line.get_ydata(), smooth(cliff.result.returns.mean(axis=0), 10)
    )
    dots = axes[1].collections[0].get_offsets()[:, 1]
    np.testing.assert_allclose(dots, cliff.evaluation.seed_means)


def test_a_value_outside_the_usual_range_is_kept_not_clamped():
    small = dataclasses.replace(CLIFF, alpha=0.001, gamma=0.9995)
    explorer = widgets.explorer(
        "CliffWalking-v1", small, seeds=(0,), controls=("alpha", "gamma")
    )
    alpha, gamma = explorer.sliders["alpha"], explorer.sliders["gamma"]
    assert alpha.value == 0.001 and alpha.min <= 0.001 and alpha.max == 1.0
    assert alpha.readout_format == ".3f"  # 0.001 does not read as 0.00
    assert gamma.value == 0.9995 and gamma.readout_format == ".4f"
    assert explorer.config == small == explorer.defaults
    assert explorer.result.config.alpha == 0.001
    # The usual values stay on the slider's grid.
    assert round((0.5 - alpha.min) / alpha.step, 9) % 1 == 0
    decay = widgets.make_control("epsilon_decay", 0.9993)
    assert decay.value == 0.9993 and decay.step == 0.0001  # 0.0005 would skip it
    assert decay.readout_format == ".4f"


def test_episodes_and_bins_sliders_hold_their_starting_values():
    odd = dataclasses.replace(CARTPOLE, episodes=43, bins=(1, 1, 4, 40))
    explorer = widgets.explorer(
        "CartPole-v1", odd, seeds=0, controls=("episodes", "bins"), eval_episodes=1
    )
    episodes = explorer.sliders["episodes"]
    assert episodes.value == 43 and episodes.min >= 1 and episodes.max == 4 * 43
    assert (43 - episodes.min) % episodes.step == 0  # on the slider's grid
    assert explorer.sliders["bins[3]"].value == 40
    assert explorer.sliders["bins[3]"].max >= 40
    assert explorer.config == odd


def test_every_row_of_the_controls_table_makes_its_widget():
    for name, control in CONTROLS.items():
        widget = widgets.make_control(name, STARTS[control.kind])
        assert widget.value == STARTS[control.kind]
        assert widget.description == control.label != name
        assert {"rlcourse-control", f"rlcourse-{name}"} <= set(widget._dom_classes)
        if control.kind == "bool":
            assert isinstance(widget, ipywidgets.Checkbox)
            continue
        assert isinstance(widget, widgets.WIDGETS[control.kind])
        assert widget.min <= widget.value <= widget.max
        # 0.95 is on every grid: a float's readout has its step's decimals.
        decimals = str(control.step).partition(".")[2]
        readout = "d" if control.kind == "int" else f".{len(decimals)}f"
        assert widget.readout_format == readout
        assert widget.continuous_update is False


STARTS = {"int": 10, "float": 0.95, "bool": False}


LAKE = QLearningConfig(episodes=300, alpha=0.5, gamma=0.99, epsilon_decay=0.99)


def lake_explorer(**options):
    return widgets.explorer(
        "FrozenLake-v1", LAKE, seeds=(0, 1), eval_episodes=5, window=20, **options
    )


def test_the_is_slippery_checkbox_retrains_on_the_other_lake():
    explorer = lake_explorer(controls=("alpha", "is_slippery"))
    box = explorer.sliders["is_slippery"]
    assert isinstance(box, ipywidgets.Checkbox) and box.value is True  # the default
    assert {"rlcourse-control", "rlcourse-is_slippery"} <= set(box._dom_classes)
    assert explorer.result.env_kwargs == {"is_slippery": True}
    slippery = curve(explorer)
    box.value = False
    assert explorer.runs == 2 and explorer.last_error is None
    assert explorer.result.env_kwargs == explorer.env_kwargs == {"is_slippery": False}
    assert explorer.result.config == LAKE  # the ice changed, not the config
    assert not np.array_equal(curve(explorer), slippery)
    explorer.reset()
    assert box.value is True and explorer.result.env_kwargs == {"is_slippery": True}
    np.testing.assert_array_equal(curve(explorer), slippery)  # seeded


def test_an_env_control_starts_at_the_given_env_kwargs_and_keeps_the_rest():
    kwargs = {"is_slippery": False, "map_name": "8x8"}
    explorer = lake_explorer(controls="is_slippery", env_kwargs=kwargs)
    assert explorer.sliders["is_slippery"].value is False
    assert explorer.result.env_kwargs == kwargs
    explorer.sliders["is_slippery"].value = True
    assert explorer.result.env_kwargs == {"is_slippery": True, "map_name": "8x8"}
    assert kwargs == {"is_slippery": False, "map_name": "8x8"}  # not changed


def test_an_env_control_the_environment_does_not_take_is_shown_as_an_error():
    explorer = widgets.explorer(
        "CartPole-v1", CARTPOLE, seeds=0, controls="is_slippery", eval_episodes=1
    )
    assert explorer.runs == 0 and isinstance(explorer.last_error, ValueError)
    assert (
        "is_slippery" in explorer.status.value and "CartPole" in explorer.status.value
    )


def test_the_omega_slider_needs_a_config_with_omega_and_retrains():
    explorer = lake_explorer(controls=("alpha", "omega"))
    assert explorer.runs == 0 and "omega" in str(explorer.last_error)
    explorer = widgets.explorer(
        "FrozenLake-v1",
        dataclasses.replace(LAKE, alpha=1.0, omega=0.8),
        seeds=(0, 1),
        controls=("alpha", "omega"),
        eval_episodes=5,
        window=20,
    )
    omega = explorer.sliders["omega"]
    assert omega.value == 0.8 and 0.5 < omega.min and omega.max == 1.0
    before = curve(explorer)
    omega.value = 0.6
    assert explorer.runs == 2 and explorer.result.config.omega == 0.6
    assert not np.array_equal(curve(explorer), before)


def test_one_int_seed_is_one_seed():
    explorer = widgets.explorer("CliffWalking-v1", CLIFF, seeds=5, eval_episodes=1)
    assert explorer.seeds == (5,) and explorer.result.seeds == (5,)
    with pytest.raises(ValueError, match="seeds"):
        widgets.explorer("CliffWalking-v1", CLIFF, seeds=(1, 1))


def test_one_control_name_is_one_control_not_its_letters():
    explorer = widgets.explorer(
        "CliffWalking-v1", CLIFF, seeds=0, controls="alpha", eval_episodes=1
    )
    assert list(explorer.sliders) == ["alpha"]
    with pytest.raises(ValueError, match="Unknown controls \\['alfa'\\]"):
        widgets.explorer("CliffWalking-v1", CLIFF, controls="alfa")


@pytest.mark.parametrize("config", [CLIFF, None])
def test_an_unknown_environment_is_shown_in_the_panel(config):
    explorer = widgets.explorer("NoSuchWorld-v0", config, eval_episodes=1)
    assert explorer.runs == 0 and explorer.result is None
    assert explorer.last_error is not None
    assert "NoSuchWorld" in str(explorer.last_error)
    assert said(explorer).startswith("<b style='color:#b00'>Error:</b>")
    assert "NoSuchWorld" in explorer.status.value


def test_a_tile_explorer_has_a_tilings_control_and_draws_the_value_map():
    from rlcourse.core.config import TILES_MOUNTAINCAR

    config = dataclasses.replace(TILES_MOUNTAINCAR, episodes=20, tilings=4, bins=(4, 4))
    panel = widgets.explorer(
        "MountainCar-v0", config, seeds=(0,), eval_episodes=1,
        controls=("tilings", "bins", "alpha", "gamma"),
    )  # fmt: skip
    assert panel.last_error is None and panel.picture.values is not None
    assert "cost to go" in panel.picture.description
    panel.sliders["tilings"].value = 8
    coder = panel.result.discretizer
    assert coder.tilings == 8 and panel.result.q.shape[1] == coder.n_features
    mesh = panel.picture.values.collections[0]
    assert mesh.get_array().size == 48 * 48  # the map redrawn, in place
    # Issue: one tiling is a plain grid, and its map was not drawn.
    panel.sliders["tilings"].value = 1
    assert panel.last_error is None and panel.picture.values is not None
    grid = panel.result.discretizer
    assert grid.bins == (4, 4) and panel.result.q.shape[1] == 16
    np.testing.assert_allclose(
        mesh.get_array(), -tile_plots.value_grid(panel.result.q[0], grid, 48)[2]
    )
    assert "seed 0's table" in panel.picture.description


def test_the_details_name_the_engines_the_referee_and_the_time():
    cliff = run_experiment("CliffWalking-v1", CLIFF, (0, 1), "auto", 1)
    seconds = {"total": 0.5, "train": 0.25, "evaluate": 0.125, "draw": 0.0625}
    assert widgets.details_line(cliff, "trained", seconds) == (
        "trained on the fast engine; evaluated: fast engine; 1 of 1 episode per "
        "seed replayed on gym.make: identical. 0.50 s: train 0.25, evaluate "
        "0.12, draw 0.06"
    )
    line = widgets.details_line(cliff, "memory", seconds, "announced settings not used")
    assert line.endswith(
        "0.50 s: from memory, shown before in this kernel (no training). "
        "announced settings not used"
    )
