"""Sliders that retrain and redraw: the explorer, a thin layer of ipywidgets over
:mod:`~rlcourse.explorer.controls`, :func:`~rlcourse.experiment.run_experiment`
and :class:`~rlcourse.pictures.experiment_figure.ExperimentFigure`.

Example (a slider widens to hold a value outside its usual range):
    >>> slider = make_control("alpha", 0.001)
    >>> slider.value, slider.min, slider.max, slider.readout_format
    (0.001, 0.001, 1.0, '.3f')
"""

from __future__ import annotations

import html
import os
import time
import traceback
from collections import OrderedDict
from collections.abc import Hashable, Mapping, Sequence
from typing import Any

import ipywidgets as widgets

from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import config_or_preset
from rlcourse.core.evaluation import Evaluation
from rlcourse.core.training import TrainingResult
from rlcourse.core.validation import check_int, check_seeds
from rlcourse.experiment import (
    DEFAULT_EVAL_EPISODES,
    DEFAULT_SEEDS,
    Experiment,
    result_key,
    run_experiment,
)
from rlcourse.explorer.controls import (
    CONTROLS,
    DEFAULT_CONTROLS,
    apply,
    bin_labels,
    check_controls,
    starting_values,
)
from rlcourse.pictures.descriptions import img_tag
from rlcourse.pictures.experiment_figure import FIGSIZE, ExperimentFigure
from rlcourse.teaching.announced import ENVIRONMENT_VARIABLE, Announced, load_announced

#: The slider of each kind of :data:`CONTROLS`' rows ("bool" is a checkbox).
WIDGETS = {"float": widgets.FloatSlider, "int": widgets.IntSlider}

#: A widget's tooltip trait: ``description_tooltip`` in ipywidgets 7 (on Colab).
TOOLTIP = (
    "tooltip"
    if widgets.FloatSlider.class_traits().get("tooltip")
    else "description_tooltip"
)


def make_control(name: str, value: Any, label: str | None = None) -> widgets.Widget:
    """The widget of :data:`CONTROLS`' row ``name`` (or ``"bins[i]"``), at ``value``,
    labelled in words (``label``, else the row's), its tooltip the field it sets."""
    control = CONTROLS[name.split("[")[0]]  # "bins[2]" is a row of "bins"
    common = {
        "description": label or control.label,
        TOOLTIP: control.tooltip() + name[len(control.name) :],  # "...bins[2]"
        "style": {"description_width": "initial"},  # the label shown whole
    }
    if control.kind == "bool":
        widget = widgets.Checkbox(value, **common)
    else:
        low, high, step, readout = control.fit(value)
        widget = WIDGETS[control.kind](
            value,
            min=low,
            max=high,
            step=step,
            readout_format=readout,
            continuous_update=False,
            layout={"width": "360px"},
            **common,
        )
    widget.add_class("rlcourse-control")  # what a browser test finds controls by
    widget.add_class("rlcourse-" + name.replace("[", "-").replace("]", ""))
    return widget


def _make_controls(values: dict, env_id: str) -> dict[str, widgets.Widget]:
    """One widget per value; bins a slider per dimension."""
    made = {}
    for name, value in values.items():
        if name != "bins":
            made[name] = make_control(name, value)
            continue
        labels = bin_labels(env_id, len(value))
        for i, (n, label) in enumerate(zip(value, labels, strict=True)):
            made[f"bins[{i}]"] = make_control(f"bins[{i}]", n, label)
    return made


def _columns(sliders: Mapping[str, widgets.Widget]) -> list[widgets.VBox]:
    """Two columns, the bins' and the others' (first if named first), in order."""
    names = list(sliders)
    bins = [n for n in names if n.startswith("bins")]
    others = [n for n in names if n not in bins]
    columns = [[sliders[n] for n in others], [sliders[n] for n in bins]]
    if bins and names[0] in bins:
        columns.reverse()
    return [widgets.VBox(column) for column in columns]


#: The memory an explorer's cache may hold: about 40 MountainCar results of
#: 40 x 40 bins and 10,000 episodes, or 130 of the CartPole preset.
MAX_CACHE_BYTES = 32 * 2**20


class ResultCache:
    """Results already shown, at most ``max_bytes`` of them, the least recently
    used forgotten first (an LRU cache): training is seeded, so going back to a
    setting needs no training. Keys are :func:`~rlcourse.experiment.result_key`'s.

    Args:
        max_bytes: The bound on the sum of the values' stated sizes. A value
            larger than it is not kept at all.

    Attributes:
        bytes: The sizes of the values held now, summed.

    Example:
        >>> cache = ResultCache(max_bytes=100)
        >>> cache.put("a", b"x" * 60, size=60)
        >>> cache.put("b", b"y" * 60, size=60)  # over 100 bytes: "a" goes
        >>> cache.get("a") is None, cache.get("b")[:2], cache.bytes
        (True, b'yy', 60)
    """

    def __init__(self, max_bytes: int = MAX_CACHE_BYTES) -> None:
        self.max_bytes = check_int("max_bytes", max_bytes, minimum=0)
        self._items: OrderedDict[Hashable, tuple[Any, int]] = OrderedDict()
        self.bytes = 0

    def __len__(self) -> int:
        return len(self._items)

    def get(self, key: Hashable) -> Any:
        """The value under ``key`` (now the most recently used), or None."""
        if key not in self._items:
            return None
        self._items.move_to_end(key)
        return self._items[key][0]

    def put(self, key: Hashable, value: Any, size: int) -> None:
        """Keep ``value`` (of ``size`` bytes) under ``key``, forgetting old ones."""
        size = check_int("size", size, minimum=0)
        if key in self._items:
            self.bytes -= self._items.pop(key)[1]
        if size > self.max_bytes:
            return
        while self.bytes + size > self.max_bytes:
            self.bytes -= self._items.popitem(last=False)[1][1]
        self._items[key] = (value, size)
        self.bytes += size


class Explorer(widgets.VBox):
    """A panel of controls that retrains and redraws whenever one is released.

    Trained once when made: show it as a cell's value. ``explorer("FrozenLake-v1",
    controls=("alpha", "is_slippery"))`` gives a slider for alpha and a checkbox
    for slippery ice. An error is shown in its status line rather than raised.

    Args:
        config: The starting (and "reset") values; None takes the preset.
        seeds: The seeds trained at every change: one int, or several.
        controls: Names from :data:`~rlcourse.explorer.controls.CONTROLS`: config
            fields (``"bins"`` is ignored for a discrete observation space)
            and keyword arguments of the environment (``"is_slippery"``).
        eval_episodes: Greedy evaluation episodes per seed.
        engine: The training engine, passed to :func:`~rlcourse.engines.train`.
        window: Episodes in the learning curves' rolling mean.
        env_kwargs: Keyword arguments for ``gymnasium.make`` (where the
            checkboxes start).
        cache_bytes: The memory kept for settings already shown: going back to
            one shows it again from memory, with no training.
        announced: An announced-settings file (:mod:`rlcourse.teaching.announced`);
            None reads the one named by ``$RLCOURSE_ANNOUNCED``, if any.

    Attributes:
        sliders: Control name -> widget (``"bins[0]"``, ``"bins[1]"``, ...).
        status, details: The student's summary or the error, in an ARIA live
            region; its tooltip, for instructors and tests.
        image, png, error: The figure as an ``<img>`` with alt text, its PNG
            bytes; the latest error's traceback.
        figure, runs, seconds: The figure; the completed trainings; the
            latest update's wall times.
        source: Where the latest result came from: ``"trained"``,
            ``"memory"`` (the cache) or ``"announced"``.
        experiment, result, evaluation, last_error: The latest run and its
            parts; the latest failed run's exception, else None.
    """

    def __init__(
        self,
        env_id: str,
        config: QLearningConfig | None = None,
        *,
        seeds: int | Sequence[int] = DEFAULT_SEEDS,
        controls: str | Sequence[str] = DEFAULT_CONTROLS,
        eval_episodes: int = DEFAULT_EVAL_EPISODES,
        engine: str = "auto",
        window: int = 100,
        env_kwargs: dict | None = None,
        figsize: tuple[float, float] = FIGSIZE,
        cache_bytes: int = MAX_CACHE_BYTES,
        announced: str | os.PathLike | None = None,
    ) -> None:
        self.seeds, self.eval_episodes = check_seeds(seeds), eval_episodes
        self.cache, self.source = ResultCache(cache_bytes), ""
        self.announced: dict[tuple, Announced] = {}
        self.announced_note = ""
        announced = announced or os.environ.get(ENVIRONMENT_VARIABLE)
        if announced:
            try:
                self.announced = load_announced(announced)
            except (OSError, ValueError) as error:  # trains as if it were absent
                self.announced_note = f"announced settings not used: {error}"
        self.engine, self.window, self._env_kwargs = engine, window, env_kwargs
        self.runs = 0
        self.experiment: Experiment | None = None
        self.result: TrainingResult | None = None
        self.evaluation: Evaluation | None = None
        self.seconds: dict[str, float] = {}
        self.details = ""
        self.last_error: Exception | None = None
        self._setup_error: Exception | None = None
        controls, self.sliders = check_controls(controls), {}
        try:  # an unknown environment is shown in the panel, like later errors
            env_id, config = config_or_preset(env_id, config)
            values = starting_values(controls, env_id, config, env_kwargs)
            self.sliders = _make_controls(values, env_id)
        except Exception as error:
            self._setup_error = error
        self.env_id, self.defaults = env_id, config
        self._default_values = {name: w.value for name, w in self.sliders.items()}
        self._resetting = False
        # A fixed width, or the HBox squeezes the label to "Reset to de...".
        self.reset_button = widgets.Button(
            description="Reset to defaults",
            icon="undo",
            tooltip="Reset to defaults",
            layout={"width": "170px", "min_width": "170px"},
        )
        self.reset_button.add_class("rlcourse-reset")
        self.reset_button.on_click(lambda _button: self.reset())
        # An <img> whose HTML is replaced, not an Output widget: nothing that
        # headless runners (nbclient, nbgrader) must echo back to the kernel.
        self.status, self.error, self.image = (widgets.HTML() for _ in range(3))
        self.status.add_class("rlcourse-status")
        self.image.add_class("rlcourse-figure")
        self.png = b""
        self.output = widgets.VBox([self.image, self.error])
        # An explorer of the tilings draws the cost-to-go map at tilings=1 too.
        tilings = "tilings" in self.sliders
        self.picture = ExperimentFigure(figsize=figsize, grid_maps=tilings)
        self.figure = self.picture.figure
        for slider in self.sliders.values():
            slider.observe(self._on_change, names="value")
        panel = widgets.HBox(_columns(self.sliders))
        footer = widgets.HBox([self.reset_button, self.status])
        super().__init__([panel, footer, self.output])
        self.add_class("rlcourse-explorer")
        self.update()

    @property
    def config(self) -> QLearningConfig:
        """The configuration the controls describe (defaults for the rest)."""
        return self._described()[0]

    @property
    def env_kwargs(self) -> dict:
        """The keyword arguments for ``gymnasium.make`` the controls describe."""
        return self._described()[1]

    def _described(self) -> tuple[QLearningConfig, dict]:
        if self.defaults is None:  # the environment could not be set up
            raise ValueError(f"This explorer has no configuration: {self._setup_error}")
        values = {name: _shown_value(w) for name, w in self.sliders.items()}
        return apply(values, self.defaults, self._env_kwargs)

    def update(self) -> None:
        """Train with the current controls and redraw; show any error."""
        start = time.perf_counter()
        if self._setup_error is not None:  # e.g. an unknown environment
            return self._show_error(self._setup_error)
        self._say("<i>training...</i>")
        try:
            config, env_kwargs = self._described()
            run: dict[str, Any] = {  # what trains, and so the result's key
                "seeds": self.seeds,
                "eval_episodes": self.eval_episodes,
                "engine": self.engine,
                "env_kwargs": env_kwargs,
            }
            key = result_key(self.env_id, config, **run)
            shown = self.cache.get(key)
            announced = None if shown is not None else self.announced.get(key)
            if shown is not None:  # already drawn: the same image again
                experiment, png, description = shown
                self.source = "memory"
            elif announced is not None:
                experiment, self.source = announced.experiment, "announced"
            else:
                self.source = "trained"
                # A retrain takes under a second: no progress bar.
                experiment = run_experiment(self.env_id, config, **run, progress=False)
            drawing = time.perf_counter()
            self.picture.draw(experiment, window=self.window)  # keeps `figure` true
            if shown is None:
                # An announced picture is shown as stored if drawn alike.
                if (
                    announced
                    and announced.drawn_as == self.picture.drawn_as(self.window)
                    and self.picture.draws_as_default(experiment)
                ):
                    png = announced.png
                else:
                    png = self.picture.png()
                description = self.picture.description
                self.cache.put(
                    key, (experiment, png, description), _bytes(experiment, png)
                )
        except Exception as error:  # shown to the user, never swallowed
            return self._show_error(error)
        self.png, self.error.value = png, ""
        # Never wider than the output: a keyboard cannot scroll a box sideways
        # (axe's scrollable-region-focusable, WCAG 2.1.1).
        fit = "max-width: 100%; height: auto"
        self.image.value = img_tag(png, description, style=fit)
        self.image.layout.display = None  # shown again after an error
        self.experiment, self.last_error, self.runs = experiment, None, self.runs + 1
        self.result, self.evaluation = experiment.result, experiment.evaluation
        end = time.perf_counter()
        trained = self.source == "trained"
        self.seconds = {
            "total": end - start,
            "train": experiment.train_seconds * trained,
            "evaluate": experiment.evaluate_seconds * trained,
            "draw": end - drawing,
        }
        self.details = details_line(
            experiment, self.source, self.seconds, self.announced_note
        )
        self._say(html.escape(experiment.summary()), details=self.details)

    def reset(self) -> None:
        """Put every control back to its default value, then retrain once."""
        self._resetting = True
        try:
            for name, value in self._default_values.items():
                self.sliders[name].value = value
        finally:
            self._resetting = False
        self.update()

    def _on_change(self, _change: object) -> None:
        if not self._resetting:
            self.update()

    def _say(self, text: str, details: str = "") -> None:
        """Show ``text`` (HTML) in the status line, ``details`` as its tooltip."""
        title = f' title="{html.escape(details)}"' * bool(details)
        self.status.value = (
            f'<div role="status" aria-live="polite" aria-atomic="true"{title}>'
            f"{text}</div>"
        )

    def _show_error(self, error: Exception) -> None:
        """The error in the status line, its traceback below it."""
        self.last_error, self.details = error, ""
        self._say(
            f"<b style='color:#b00'>Error:</b> {type(error).__name__}: "
            f"{html.escape(str(error))}"
        )
        trace = "".join(traceback.format_exception(error))
        self.error.value = f"<pre>{html.escape(trace)}</pre>"
        self.image.layout.display = "none"  # not the figure of another setting


def details_line(
    experiment: Experiment, source: str, seconds: Mapping[str, float], note: str = ""
) -> str:
    """What instructors and tests read: engines, the referee, the time.

    For example ``trained on the fast engine; evaluated: fast engine; 1 of 1
    episode per seed replayed on gym.make: identical. 0.27 s: train 0.03,
    evaluate 0.03, draw 0.20``, then ``note``.
    """
    timing = {
        "trained": "train {train:.2f}, evaluate {evaluate:.2f}, draw {draw:.2f}",
        "memory": "from memory, shown before in this kernel (no training)",
        "announced": "announced by the instructor, trained beforehand; draw {draw:.2f}",
    }[source]
    line = (
        f"{experiment.engines()}. "
        + "{total:.2f} s: ".format(**seconds)
        + timing.format(**seconds)
    )
    return f"{line}. {note}" if note else line


def _shown_value(widget: widgets.Widget) -> Any:
    """The value its readout shows: a browser may send 0.30000000000000004 for 0.3."""
    if isinstance(widget, widgets.FloatSlider):
        return round(widget.value, int(widget.readout_format[1:-1]))  # ".2f"
    return widget.value


def _bytes(experiment: Experiment, png: bytes) -> int:
    """The memory a cached result holds: its arrays and its image."""
    result, evaluation = experiment.result, experiment.evaluation
    arrays = (result.q, result.returns, result.lengths, *vars(evaluation).values())
    return len(png) + sum(a.nbytes for a in arrays if hasattr(a, "nbytes"))


#: The notebooks' name for :class:`Explorer`.
explorer = Explorer
