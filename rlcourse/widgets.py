"""Sliders that retrain and redraw: the explorer.

A thin layer of ipywidgets over two pieces that work without them:
:func:`~rlcourse.experiment.run_experiment` trains and evaluates, and
:class:`~rlcourse.plots.ExperimentFigure` draws. The controls are built from
the table :data:`CONTROLS`. Each slider uses ``continuous_update=False``:
training re-runs when the slider is released, not at every pixel of a drag.

Example (a slider widens to hold a value outside its usual range):
    >>> slider = CONTROLS["alpha"].make("alpha", 0.001)
    >>> slider.value, slider.min, slider.max, slider.readout_format
    (0.001, 0.001, 1.0, '.3f')
"""

from __future__ import annotations

import dataclasses
import html
import math
import time
import traceback
from collections.abc import Callable, Mapping, Sequence

import ipywidgets as widgets

from rlcourse.config import QLearningConfig, config_or_preset
from rlcourse.environments import make_env
from rlcourse.experiment import run_experiment
from rlcourse.plots import ExperimentFigure
from rlcourse.training import check_seeds


@dataclasses.dataclass(frozen=True)
class Control:
    """One row of :data:`CONTROLS`: a slider's kind, range, step and readout.

    A bound or the step may be a function of the starting value. The range
    widens to hold the starting value, and step and readout get as fine as
    its decimals: a slider never changes the value it was given.
    """

    kind: type  # widgets.FloatSlider or widgets.IntSlider
    low: float | Callable[[float], float]
    high: float | Callable[[float], float]
    step: float | Callable[[float], float]
    format: str  # the readout's format, as in format(value, "...")

    def make(self, name: str, value) -> widgets.Widget:
        """A slider named ``name`` that starts at ``value``."""
        low, high, step = (
            f(value) if callable(f) else f for f in (self.low, self.high, self.step)
        )
        low, high, readout = min(low, value), max(high, value), self.format
        if self.kind is widgets.IntSlider:
            low = value - step * ((value - low) // step)  # the value is on the grid
        elif _decimals(value) > _decimals(step) or not _on_grid(value, low, step):
            decimals = max(_decimals(value), _decimals(step))
            step, readout = 10.0**-decimals, f".{decimals}f"  # a grid with the value
        slider = self.kind(
            value=value,
            min=low,
            max=high,
            step=step,
            readout_format=readout,
            description=name,
            continuous_update=False,
            style={"description_width": "initial"},
            layout={"width": "320px"},
        )
        return _named(slider, name)


#: Every control the explorer knows, in the order they are laid out. ``bins``
#: gives one slider per observation dimension, ``bins[0]``, ``bins[1]``, ...
CONTROLS: dict[str, Control] = {
    "alpha": Control(widgets.FloatSlider, 0.01, 1.0, 0.01, ".2f"),
    "gamma": Control(widgets.FloatSlider, 0.5, 1.0, 0.001, ".3f"),
    "epsilon_decay": Control(widgets.FloatSlider, 0.9, 1.0, 0.0005, ".4f"),
    "epsilon_end": Control(widgets.FloatSlider, 0.0, 0.5, 0.005, ".3f"),
    "episodes": Control(
        widgets.IntSlider, 1, lambda n: 4 * n, lambda n: max(1, n // 20), "d"
    ),
    "bins": Control(widgets.IntSlider, 1, lambda n: max(30, 2 * n), 1, "d"),
}


def _decimals(x: float) -> int:
    """The decimals that write ``x`` exactly, at most 6: 0.005 -> 3."""
    return next((d for d in range(6) if abs(round(x, d) - x) < 1e-12), 6)


def _on_grid(value: float, low: float, step: float) -> bool:
    """Is ``value`` one of ``low``, ``low + step``, ``low + 2 * step``, ...?"""
    steps = (value - low) / step
    return abs(steps - round(steps)) < 1e-9


def _named(widget: widgets.Widget, name: str) -> widgets.Widget:
    """Add the CSS classes that a browser test finds the controls by."""
    widget.add_class("rlcourse-control")
    widget.add_class("rlcourse-" + name.replace("[", "-").replace("]", ""))
    return widget


def _check_controls(controls) -> tuple[str, ...]:
    """``controls`` as a tuple of names: one string is one name."""
    controls = (controls,) if isinstance(controls, str) else tuple(controls)
    unknown = [name for name in controls if name not in CONTROLS]
    if unknown:
        raise ValueError(
            f"Unknown controls {unknown}; `controls` may hold any of {tuple(CONTROLS)}"
        )
    return controls


def _make_controls(config, names, env_id, env_kwargs, bin_choices) -> dict:
    """The widgets for ``names``, in the table's order."""
    made = {
        name: CONTROLS[name].make(name, getattr(config, name))
        for name in CONTROLS
        if name in names and name != "bins"
    }
    if "bins" not in names or config.bins is None:
        return made
    with make_env(env_id, env_kwargs) as env:
        n_dims = math.prod(env.observation_space.shape)
    bins = config.bins
    bins = (bins,) * n_dims if isinstance(bins, int) else tuple(bins)
    if bin_choices is None:
        for i, n in enumerate(bins):
            made[f"bins[{i}]"] = CONTROLS["bins"].make(f"bins[{i}]", n)
        return made
    options = {label: tuple(choice) for label, choice in bin_choices.items()}
    if bins not in options.values():
        options = {f"default {bins}": bins, **options}
    dropdown = widgets.Dropdown(
        options=list(options.items()), value=bins, description="bins"
    )
    made["bins"] = _named(dropdown, "bins")
    return made


class Explorer(widgets.VBox):
    """A panel of sliders that retrains and redraws whenever one is released.

    Args:
        env_id: The Gymnasium environment.
        config: The starting (and "reset") values; None uses
            :func:`~rlcourse.config.config_for`.
        seeds: The seeds trained at every change: one int, or several.
        controls: One name from :data:`CONTROLS`, or several. ``"bins"`` is
            ignored for a discrete observation space.
        eval_episodes: Greedy evaluation episodes per seed.
        engine: The training engine, passed to :func:`~rlcourse.training.train`.
        window: Episodes in the learning curves' rolling mean.
        env_kwargs: Extra keyword arguments for ``gymnasium.make``.
        bin_choices: Instead of one slider per dimension, a dropdown of named
            bin tuples, e.g. ``{"tutorial 20^4": (20, 20, 20, 20)}``.
        figsize: The figure's width and height in inches.

    Attributes:
        sliders: Control name -> widget (``"alpha"``, ``"bins[0]"``, ...;
            ``"bins"`` for a dropdown of bin tuples).
        reset_button: Puts every control back to its default and retrains.
        output: The Output widget where the figure (or an error) is shown.
        status: The run's summary and where its time went, or the error.
        figure: The Matplotlib figure, redrawn in place by every run.
        runs: How many trainings have completed.
        seconds: Where the latest update's wall time went: ``"total"``,
            ``"train"``, ``"evaluate"`` and ``"draw"`` (with the PNG).
        result, evaluation, experiment: The latest run's
            :class:`~rlcourse.experiment.Experiment` and its two parts.
        last_error: The exception of the latest failed run, else None.
    """

    def __init__(
        self,
        env_id: str,
        config: QLearningConfig | None = None,
        *,
        seeds: int | Sequence[int] = (0, 1, 2, 3),
        controls: str | Sequence[str] = ("alpha", "gamma", "bins"),
        eval_episodes: int = 20,
        engine: str = "auto",
        window: int = 100,
        env_kwargs: dict | None = None,
        bin_choices: Mapping[str, tuple[int, ...]] | None = None,
        figsize: tuple[float, float] = (10.0, 3.6),
    ) -> None:
        self.seeds, self.eval_episodes = check_seeds(seeds), eval_episodes
        self.engine, self.window, self.env_kwargs = engine, window, env_kwargs
        self.runs, self.result, self.evaluation, self.experiment = 0, None, None, None
        self.seconds: dict[str, float] = {}
        self.last_error = self._setup_error = None
        controls, self.sliders = _check_controls(controls), {}
        try:  # an unknown environment is shown in the panel, like later errors
            env_id, config = config_or_preset(env_id, config)
            self.sliders = _make_controls(
                config, controls, env_id, env_kwargs, bin_choices
            )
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
        self.status, self.output = widgets.HTML(), widgets.Output()
        self.picture = ExperimentFigure(figsize=figsize)
        self.figure = self.picture.figure
        for slider in self.sliders.values():
            slider.observe(self._on_change, names="value")
        self.reset_button.on_click(lambda _button: self.reset())
        bins = [w for n, w in self.sliders.items() if n.startswith("bins")]
        hyper = [w for w in self.sliders.values() if w not in bins]
        super().__init__(
            [
                widgets.HBox([widgets.VBox(hyper), widgets.VBox(bins)]),
                widgets.HBox([self.reset_button, self.status]),
                self.output,
            ]
        )
        self.add_class("rlcourse-explorer")
        self.update()

    @property
    def config(self) -> QLearningConfig:
        """The configuration the controls describe (defaults for the rest)."""
        values = {name: w.value for name, w in self.sliders.items()}
        changes = {n: v for n, v in values.items() if not n.startswith("bins")}
        per_dim = [v for n, v in values.items() if n.startswith("bins[")]
        if "bins" in values or per_dim:
            changes["bins"] = tuple(values.get("bins", per_dim))
        return dataclasses.replace(self.defaults, **changes)

    def update(self) -> None:
        """Train with the current controls and redraw; show any error."""
        from IPython.display import Image, clear_output, display

        start = time.perf_counter()
        if self._setup_error is not None:  # e.g. an unknown environment
            return self._show_error(self._setup_error)
        self.status.value = "<i>training...</i>"
        try:
            experiment = run_experiment(
                self.env_id,
                self.config,
                self.seeds,
                self.engine,
                self.eval_episodes,
                env_kwargs=self.env_kwargs,
            )
            drawing = time.perf_counter()
            self.picture.draw(experiment, window=self.window)
            png = self.picture.png()
        except Exception as error:  # shown to the user, never swallowed
            return self._show_error(error)
        with self.output:
            clear_output(wait=True)
            display(Image(data=png, format="png"))
        self.experiment, self.last_error, self.runs = experiment, None, self.runs + 1
        self.result, self.evaluation = experiment.result, experiment.evaluation
        end = time.perf_counter()
        self.seconds = {
            "total": end - start,
            "train": experiment.train_seconds,
            "evaluate": experiment.evaluate_seconds,
            "draw": end - drawing,
        }
        self.status.value = html.escape(experiment.summary()) + (
            "<br>{total:.2f} s: train {train:.2f}, evaluate {evaluate:.2f}, "
            "draw {draw:.2f}".format(**self.seconds)
        )

    def reset(self) -> None:
        """Put every control back to its default value, then retrain once."""
        self._resetting = True
        try:
            for name, value in self._default_values.items():
                self.sliders[name].value = value
        finally:
            self._resetting = False
        self.update()

    def _on_change(self, _change) -> None:
        if not self._resetting:
            self.update()

    def _show_error(self, error: Exception) -> None:
        """The error in the status line, its traceback in the output area."""
        from IPython.display import clear_output

        self.last_error = error
        self.status.value = (
            f"<b style='color:#b00'>Error:</b> {type(error).__name__}: "
            f"{html.escape(str(error))}"
        )
        with self.output:
            clear_output(wait=True)
            print("".join(traceback.format_exception(error)))


def explorer(env_id: str, config: QLearningConfig | None = None, **options) -> Explorer:
    """Sliders for ``config``'s hyperparameters; each change retrains and redraws.

    The arguments are :class:`Explorer`'s. It returns an :class:`Explorer` (an
    ``ipywidgets.VBox``) that has trained once already: display it as a
    cell's last expression. An error, such as an unknown environment, is
    shown in its status line rather than raised.
    """
    return Explorer(env_id, config, **options)
