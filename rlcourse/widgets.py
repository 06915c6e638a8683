"""Sliders that retrain and redraw: the explorer.

The logic is two plain functions that work without ipywidgets:

* :func:`run_experiment` trains one table per seed and evaluates each greedily;
* :func:`draw_experiment` draws the learning curves and the evaluation.

:func:`explorer` wraps them in a small ipywidgets panel. Each slider uses
``continuous_update=False``: training re-runs when the slider is released,
not at every pixel of a drag.

Example:
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from matplotlib.figure import Figure
    >>> from rlcourse.config import QLearningConfig
    >>> cfg = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0,
    ...                       epsilon_start=0.1, epsilon_decay=1.0)
    >>> experiment = run_experiment("CliffWalking-v1", cfg, seeds=(0, 1),
    ...                             eval_episodes=1)
    >>> experiment.evaluation.returns.shape
    (2, 1)
    >>> len(draw_experiment(experiment, Figure()).axes)
    2
"""

from __future__ import annotations

import dataclasses
import traceback
from collections.abc import Mapping, Sequence

import ipywidgets as widgets
import numpy as np

from rlcourse.config import QLearningConfig, config_or_preset
from rlcourse.evaluation import Evaluation, evaluate
from rlcourse.plots import plot_learning_curves
from rlcourse.training import TrainingResult, train

#: The controls :func:`explorer` knows, in the order they are laid out.
CONTROLS = ("alpha", "gamma", "epsilon_decay", "epsilon_end", "episodes", "bins")


@dataclasses.dataclass(frozen=True, eq=False)
class Experiment:
    """One training run over several seeds and its greedy evaluation.

    Attributes:
        result: What :func:`~rlcourse.training.train` returned.
        evaluation: What :func:`~rlcourse.evaluation.evaluate` returned.
    """

    result: TrainingResult
    evaluation: Evaluation

    def summary(self) -> str:
        """One line: seeds, episodes, time, and the greedy result.

        For example ``trained 4 seeds x 2000 episodes in 0.61 s (fast engine);
        greedy mean 500.0 over 20 real episodes per seed, 4/4 seeds >= 475``.
        """
        result, evaluation = self.result, self.evaluation
        n = len(result.seeds)
        episodes = evaluation.returns.shape[1]
        line = (
            f"trained {n} seed{'s' * (n > 1)} x {result.episodes} episodes in "
            f"{result.seconds:.2f} s ({result.engine} engine); greedy mean "
            f"{evaluation.mean:.1f} over {episodes} real "
            f"episode{'s' * (episodes > 1)} per seed"
        )
        if evaluation.threshold is not None:
            line += (
                f", {int(evaluation.solved.sum())}/{n} seeds >= "
                f"{evaluation.threshold:g}"
            )
        return line


def run_experiment(
    env_id: str,
    config: QLearningConfig,
    seeds: Sequence[int] = (0, 1, 2, 3),
    engine: str = "auto",
    eval_episodes: int = 20,
    *,
    env_kwargs: dict | None = None,
) -> Experiment:
    """Train ``config`` on every seed, then evaluate each table greedily.

    Training may run on the fast engine; the evaluation always plays the real
    Gymnasium environment, the ground truth.
    """
    result = train(env_id, config, seeds, env_kwargs=env_kwargs, engine=engine)
    evaluation = evaluate(result, episodes=eval_episodes, engine="gymnasium")
    return Experiment(result=result, evaluation=evaluation)


def draw_experiment(experiment: Experiment, fig, *, window: int = 100):
    """Draw an experiment on ``fig`` (cleared first) and return the figure.

    Left: the learning curves over seeds (see
    :func:`~rlcourse.plots.plot_learning_curves`). Right: each seed's greedy
    mean return on the real environment, against the environment's
    threshold. (The explorer prints :meth:`Experiment.summary` beside it.)
    """
    result, evaluation = experiment.result, experiment.evaluation
    fig.clear()
    grid = fig.add_gridspec(1, 2, width_ratios=(3, 1))
    curves = fig.add_subplot(grid[0])
    plot_learning_curves(
        result.returns, curves, window=window, threshold=evaluation.threshold
    )
    curves.set_title(f"{result.env_id}: training returns", fontsize="medium")
    greedy = fig.add_subplot(grid[1])
    means = evaluation.seed_means
    colours = np.where(evaluation.solved, "tab:green", "tab:blue")
    greedy.scatter(range(len(means)), means, c=colours, s=60, zorder=3)
    if evaluation.threshold is not None:
        greedy.axhline(
            evaluation.threshold,
            color="green",
            linestyle="--",
            linewidth=1,
            label=f"threshold {evaluation.threshold:g}",
        )
        greedy.legend(loc="best", fontsize="small")
    greedy.set_xticks(range(len(means)), [str(s) for s in result.seeds])
    greedy.set_xlim(-0.5, len(means) - 0.5)
    greedy.set_xlabel("seed")
    episodes = evaluation.returns.shape[1]
    greedy.set_title(
        f"greedy mean\n{episodes} real episode{'s' * (episodes > 1)}",
        fontsize="medium",
    )
    # Its own y range (a grid world's -13 would vanish on a -2,500 scale),
    # always with the threshold in view.
    values = [means.min(), means.max()]
    if evaluation.threshold is not None:
        values.append(evaluation.threshold)
    low, high = min(values), max(values)
    pad = 0.1 * (high - low) or 1.0
    greedy.set_ylim(low - pad, high + pad)
    return fig


def _slider(kind, name: str, value, **kwargs):
    """A slider named ``name``, with a CSS class a browser test can find."""
    slider = kind(
        value=value,
        description=name,
        continuous_update=False,
        style={"description_width": "initial"},
        layout=widgets.Layout(width="320px"),
        **kwargs,
    )
    slider.add_class("rlcourse-control")
    slider.add_class("rlcourse-" + name.replace("[", "-").replace("]", ""))
    return slider


def _make_controls(
    config: QLearningConfig,
    controls: Sequence[str],
    n_dims: int | None,
    bin_choices: Mapping[str, tuple[int, ...]] | None,
) -> dict[str, widgets.Widget]:
    unknown = [c for c in controls if c not in CONTROLS]
    if unknown:
        raise ValueError(
            f"Unknown controls {unknown}; `controls` may hold any of {CONTROLS}"
        )
    made = {}
    if "alpha" in controls:
        made["alpha"] = _slider(
            widgets.FloatSlider, "alpha", config.alpha, min=0.01, max=1.0, step=0.01
        )
    if "gamma" in controls:
        made["gamma"] = _slider(
            widgets.FloatSlider,
            "gamma",
            config.gamma,
            min=min(0.5, config.gamma),
            max=1.0,
            step=0.001,
            readout_format=".3f",
        )
    if "epsilon_decay" in controls:
        made["epsilon_decay"] = _slider(
            widgets.FloatSlider,
            "epsilon_decay",
            config.epsilon_decay,
            min=min(0.9, config.epsilon_decay),
            max=1.0,
            step=0.0005,
            readout_format=".4f",
        )
    if "epsilon_end" in controls:
        made["epsilon_end"] = _slider(
            widgets.FloatSlider,
            "epsilon_end",
            config.epsilon_end,
            min=0.0,
            max=max(0.5, config.epsilon_end),
            step=0.005,
            readout_format=".3f",
        )
    if "episodes" in controls:
        step = max(1, config.episodes // 20)
        made["episodes"] = _slider(
            widgets.IntSlider,
            "episodes",
            config.episodes,
            min=step,
            max=4 * config.episodes,
            step=step,
        )
    if "bins" in controls and n_dims is not None:
        if bin_choices is not None:
            options = {name: tuple(bins) for name, bins in bin_choices.items()}
            default = _bins_tuple(config.bins, n_dims)
            if default not in options.values():
                options = {f"default {default}": default, **options}
            dropdown = widgets.Dropdown(
                options=list(options.items()), value=default, description="bins"
            )
            dropdown.add_class("rlcourse-control")
            dropdown.add_class("rlcourse-bins")
            made["bins"] = dropdown
        else:
            for i, n in enumerate(_bins_tuple(config.bins, n_dims)):
                made[f"bins[{i}]"] = _slider(
                    widgets.IntSlider, f"bins[{i}]", n, min=1, max=max(30, 2 * n)
                )
    return made


def _bins_tuple(bins, n_dims: int) -> tuple[int, ...]:
    return (bins,) * n_dims if isinstance(bins, int) else tuple(bins)


class Explorer(widgets.VBox):
    """A panel of sliders that retrains and redraws whenever one is released.

    Build it with :func:`explorer`. Attributes useful to tests and to curious
    students:

    Attributes:
        sliders: Control name -> widget (``"alpha"``, ``"gamma"``,
            ``"bins[0]"``, ...; ``"bins"`` for a dropdown of bin tuples).
        reset_button: Puts every control back to its default and retrains.
        output: The Output widget where the figure (or an error) is shown.
        status: A one-line label: the run's summary, or the error.
        figure: The Matplotlib figure, redrawn by every run.
        runs: How many trainings have completed.
        result: The latest :class:`~rlcourse.training.TrainingResult`.
        evaluation: The latest :class:`~rlcourse.evaluation.Evaluation`.
        experiment: The latest :class:`Experiment`.
        last_error: The exception of the latest failed run, else None.
    """

    def __init__(
        self,
        env_id: str,
        config: QLearningConfig,
        *,
        seeds: Sequence[int],
        controls: Sequence[str],
        eval_episodes: int,
        engine: str,
        window: int,
        env_kwargs: dict | None = None,
        bin_choices: Mapping[str, tuple[int, ...]] | None = None,
        figsize: tuple[float, float] = (10.0, 3.6),
    ) -> None:
        from matplotlib.figure import Figure

        from rlcourse.environments import make_env

        env = make_env(env_id, env_kwargs)
        shape = env.observation_space.shape
        env.close()
        n_dims = None if config.bins is None else int(np.prod(shape))
        self.env_id = env_id
        self.defaults = config
        self.seeds = tuple(seeds)
        self.eval_episodes = eval_episodes
        self.engine = engine
        self.window = window
        self.env_kwargs = env_kwargs
        self.sliders = _make_controls(config, controls, n_dims, bin_choices)
        self._default_values = {name: w.value for name, w in self.sliders.items()}
        self.reset_button = widgets.Button(
            description="Reset to defaults",
            icon="undo",
            tooltip="Reset to defaults",
            # A fixed width, or the HBox squeezes the label to "Reset to de...".
            layout=widgets.Layout(width="170px", min_width="170px"),
        )
        self.reset_button.add_class("rlcourse-reset")
        self.status = widgets.HTML()
        self.output = widgets.Output()
        self.figure = Figure(figsize=figsize, layout="constrained")
        self.runs = 0
        self.result = None
        self.evaluation = None
        self.experiment = None
        self.last_error = None
        self._resetting = False
        for slider in self.sliders.values():
            slider.observe(self._on_change, names="value")
        self.reset_button.on_click(self._on_reset)
        hyper = [w for n, w in self.sliders.items() if not n.startswith("bins")]
        bins = [w for n, w in self.sliders.items() if n.startswith("bins")]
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
        changes = {
            name: values[name]
            for name in ("alpha", "gamma", "epsilon_decay", "epsilon_end", "episodes")
            if name in values
        }
        if "bins" in values:
            changes["bins"] = tuple(values["bins"])
        else:
            per_dim = [v for n, v in values.items() if n.startswith("bins[")]
            if per_dim:
                changes["bins"] = tuple(per_dim)
        return dataclasses.replace(self.defaults, **changes)

    def update(self) -> None:
        """Train with the current controls and redraw; show any error."""
        from IPython.display import Image, clear_output, display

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
            draw_experiment(experiment, self.figure, window=self.window)
            png = _png(self.figure)
        except Exception as error:  # shown to the user, never swallowed
            self.last_error = error
            self.status.value = (
                f"<b style='color:#b00'>Error:</b> {type(error).__name__}: "
                f"{_escape(str(error))}"
            )
            with self.output:
                clear_output(wait=True)
                print(traceback.format_exc())
            return
        self.experiment = experiment
        self.result, self.evaluation = experiment.result, experiment.evaluation
        self.last_error = None
        self.runs += 1
        self.status.value = _escape(experiment.summary())
        with self.output:
            clear_output(wait=True)
            display(Image(data=png, format="png"))

    def reset(self) -> None:
        """Put every control back to its default value, then retrain once."""
        self._resetting = True
        try:
            for name, value in self._default_values.items():
                self.sliders[name].value = value
        finally:
            self._resetting = False
        self.update()

    def _on_change(self, change) -> None:
        if not self._resetting:
            self.update()

    def _on_reset(self, _button) -> None:
        self.reset()


def _png(fig) -> bytes:
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    return buffer.getvalue()


def _escape(text: str) -> str:
    import html

    return html.escape(text)


def explorer(
    env_id: str,
    config: QLearningConfig | None = None,
    *,
    seeds: Sequence[int] = (0, 1, 2, 3),
    controls: Sequence[str] = ("alpha", "gamma", "bins"),
    eval_episodes: int = 20,
    engine: str = "auto",
    window: int = 100,
    env_kwargs: dict | None = None,
    bin_choices: Mapping[str, tuple[int, ...]] | None = None,
) -> Explorer:
    """Sliders for ``config``'s hyperparameters; each change retrains and redraws.

    Args:
        env_id: The Gymnasium environment.
        config: The starting (and "reset") values; None uses
            :func:`~rlcourse.config.config_for`.
        seeds: The seeds trained at every change.
        controls: Any of ``"alpha"``, ``"gamma"``, ``"bins"``,
            ``"epsilon_decay"``, ``"epsilon_end"``, ``"episodes"``. ``"bins"``
            gives one slider per observation dimension (ignored for discrete
            observation spaces).
        eval_episodes: Greedy evaluation episodes per seed.
        engine: Passed to :func:`~rlcourse.training.train`.
        window: Episodes in the learning curves' rolling mean.
        env_kwargs: Extra keyword arguments for ``gymnasium.make``.
        bin_choices: Instead of one slider per dimension, a dropdown of named
            bin tuples, e.g. ``{"tutorial 20^4": (20, 20, 20, 20)}``.

    Returns:
        An :class:`Explorer` (an ``ipywidgets.VBox``): display it as a cell's
        last expression. It has trained once already.
    """
    env_id, config = config_or_preset(env_id, config)
    return Explorer(
        env_id,
        config,
        seeds=seeds,
        controls=controls,
        eval_episodes=eval_episodes,
        engine=engine,
        window=window,
        env_kwargs=env_kwargs,
        bin_choices=bin_choices,
    )
