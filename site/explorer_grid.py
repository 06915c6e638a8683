"""The site's live explorers: each explorer's grid of settings, computed ahead.

In a notebook an explorer retrains whenever a control is released; a page of
the course site has no kernel to train with. So ``site/build.py`` works the
settings out ahead of time, in four steps:

1. **Capture.** After a notebook has run, one more cell (:data:`CAPTURE_SOURCE`,
   removed from the page) asks its kernel what every explorer was built with:
   :func:`describe` reads the environment, the starting config, the seeds, the
   evaluation episodes, the controls and their labels from the
   :class:`~rlcourse.explorer.widgets.Explorer` itself, so nothing is re-parsed.
2. **Choose the values.** :func:`site_controls` gives each control the few
   values it takes on the site (:data:`VALUES`, or a lesson's own in
   :data:`LESSON_VALUES`: α in steps of 0.1, a few γ, the bins or tilings the
   lesson compares), always with the explorer's starting value.
3. **Compute.** Every combination (:func:`grid`) is trained, evaluated and
   drawn as a new kernel explorer at that setting would, with the explorer's
   own seeds, episodes, evaluation and figure size (:func:`compute_chunk`, in
   worker processes). Each setting keeps its explorer figure (the PNG a kernel
   explorer at that setting shows, bit for bit), its status line and its alt
   text.
4. **Show.** :func:`live_html` writes the page's controls (native range
   inputs, selects and checkboxes with their labels in words), the figure,
   the status line and the settings' table, which ``static/rlcourse.js``
   connects: a key press swaps the figure, its alt text and the status line,
   with no kernel and no network.

Example (the values a control takes on the site):
    >>> [control.texts for control in site_controls(
    ...     {"controls": [{"name": "gamma", "label": "discount γ",
    ...                    "kind": "slider", "value": 0.95, "format": ".3f",
    ...                    "low": 0.5, "high": 1.0}]})]
    [('0.900', '0.950', '0.990', '1.000')]
"""

from __future__ import annotations

import dataclasses
import hashlib
import html
import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

SITE = Path(__file__).resolve().parent

#: The line before the captured explorers, in the capture cell's output.
MARKER = "rlcourse-site-explorers:"

#: The cell that site/build.py runs last in each notebook's kernel (and then
#: removes): it prints every explorer's description as JSON after MARKER.
CAPTURE_SOURCE = (
    "import runpy\n"
    f"print(runpy.run_path({str(SITE / 'explorer_grid.py')!r})['captured']())\n"
)

#: The values each control takes on the site, by control name, unless the
#: lesson names its own (:data:`LESSON_VALUES`). A slider's values outside
#: its range are left out; its starting value is always added.
VALUES: dict[str, tuple] = {
    "alpha": tuple(round(0.1 * k, 1) for k in range(1, 11)),  # 0.1, 0.2, ..., 1.0
    "gamma": (0.9, 0.99, 1.0),
    "epsilon_decay": (0.99, 0.995, 0.999),
    "epsilon_end": (0.0, 0.01, 0.05, 0.1),
    "tilings": (1, 4, 8, 16),
    "is_slippery": (False, True),
    "planning_steps": (0, 5, 50),  # notebook 08: none, a few, Figure 8.2's most
}

#: A lesson's own values, by notebook (its file name without ``.ipynb``):
#: the ones its text asks the student to try. ``"bins"`` lists whole tuples,
#: one choice each (a product of one slider per dimension would be too many).
LESSON_VALUES: dict[str, dict[str, tuple]] = {
    # "Try γ across the slider's range (0.5 to 1)"; α 0.1 against 0.5.
    "02_q_learning_update": {"gamma": (0.5, 0.7, 0.9, 0.99, 1.0)},
    # Decay 0.99, 0.995 and 0.999; floors 0.01, 0.05 and 0.1; "α and γ".
    "03_exploration_and_epsilon_decay": {
        "alpha": (0.05, 0.1, 0.2, 0.5),
        "gamma": (0.9, 0.99, 1.0),
    },
    # γ 0.9 (the prediction); α 0.5 and 0.02; one bin for the cart, more
    # for the pole, then far too many; the tutorial's 20⁴.
    "04_discretization_and_bin_tuning": {
        "alpha": (0.02, 0.05, 0.1, 0.2, 0.5, 1.0),
        "gamma": (0.9, 0.99, 1.0),
        "bins": (
            (3, 3, 8, 12),
            (1, 1, 8, 12),
            (3, 3, 16, 24),
            (3, 3, 40, 60),
            (20, 20, 20, 20),
        ),
    },
    # γ 0.99 against 0.999 (the prediction); 10 × 10, 40 × 40 and 80 × 80
    # bins; α 0.05 against 0.5.
    "05_mountaincar": {
        "alpha": (0.05, 0.1, 0.2, 0.5),
        "gamma": (0.99, 0.999, 1.0),
        "bins": ((10, 10), (20, 20), (40, 40), (80, 80)),
    },
    # α 0.5 against 0.02 on slippery ice; γ 0.9 against 0.999.
    "06_stochastic_worlds": {
        "alpha": (0.02, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
        "gamma": (0.9, 0.99, 0.999),
    },
    # 1 tiling (the prediction), 8, and the preset's 16 of 16 × 16 tiles; a
    # larger α; γ below 1.
    "07_tile_coding": {
        "tilings": (1, 4, 8, 16),
        "bins": ((8, 8), (16, 16)),
        "alpha": (0.1, 0.2, 0.5, 1.0),
        "gamma": (0.9, 0.99, 1.0),
    },
}

#: What a page's table keeps of an explorer's description: enough to build a
#: kernel explorer at any of its settings (tests/test_site_grid.py does).
SETUP = (
    "env_id",
    "config",
    "env_kwargs",
    "seeds",
    "eval_episodes",
    "engine",
    "window",
    "figsize",
    "control_names",
)

#: Most settings one explorer may have on the site (its grid's product).
MAX_GRID = 256

#: Settings in one worker's job.
CHUNK = 12


@dataclasses.dataclass(frozen=True)
class SiteControl:
    """One control of a live explorer on the site.

    Attributes:
        name: The control's name: a config field, ``"is_slippery"``, or
            ``"bins"`` (a tuple, even where the notebook has one slider per
            dimension).
        label: What it sets, in words, as the notebook labels it.
        kind: ``"range"`` (a slider over ``values``), ``"select"``,
            ``"checkbox"``, or ``"fixed"`` (one value only: shown, not moved).
        values: The values it takes on the site, in order.
        texts: Each value as the page writes and speaks it.
        start: The index of the explorer's starting value in ``values``.
    """

    name: str
    label: str
    kind: str
    values: tuple
    texts: tuple[str, ...]
    start: int


def describe(explorer: Any) -> dict:
    """What an explorer was built with, and where it stands, as plain JSON data.

    Run in the kernel that built ``explorer`` (a
    :class:`~rlcourse.explorer.widgets.Explorer`), after its notebook has run.

    Returns:
        ``model_id`` (its widget's, as the cell's output names it),
        ``env_id``, ``config`` (its starting config's fields), ``env_kwargs``,
        ``seeds``, ``eval_episodes``, ``engine``, ``window``, ``figsize``,
        ``drawn_as``, ``grid_maps`` (whether its figure maps a plain grid's
        cost to go), ``control_names`` (as passed to ``controls=``),
        ``controls`` (each widget's name, label, kind, value, and range or
        options), ``runs``, ``png_sha256`` (of the figure it shows) and
        ``error`` (its latest error, or None).
    """
    controls = []
    for name, widget in explorer.sliders.items():
        control: dict[str, Any] = {
            "name": name,
            "label": widget.description,
            "value": _plain(widget.value),
        }
        if hasattr(widget, "readout_format"):
            control.update(
                kind="slider",
                format=widget.readout_format,
                low=widget.min,
                high=widget.max,
            )
        elif hasattr(widget, "options"):
            control.update(
                kind="choice",
                options=[[label, _plain(value)] for label, value in widget.options],
            )
        else:
            control["kind"] = "checkbox"
        controls.append(control)
    width, height = explorer.figure.get_size_inches()
    error = explorer.last_error
    return {
        "model_id": explorer.model_id,
        "env_id": explorer.env_id,
        "config": _plain(dataclasses.asdict(explorer.defaults)),
        "env_kwargs": _plain(explorer.env_kwargs),
        "seeds": list(explorer.seeds),
        "eval_episodes": explorer.eval_episodes,
        "engine": explorer.engine,
        "window": explorer.window,
        "figsize": [float(width), float(height)],
        "drawn_as": _plain(explorer.picture.drawn_as(explorer.window)),
        "grid_maps": explorer.picture.grid_maps,
        "control_names": list(dict.fromkeys(n.split("[")[0] for n in explorer.sliders)),
        "controls": controls,
        "runs": explorer.runs,
        "png_sha256": hashlib.sha256(explorer.png).hexdigest(),
        "error": None if error is None else f"{type(error).__name__}: {error}",
    }


def captured() -> str:
    """Every live explorer in this kernel, described, after :data:`MARKER`.

    An explorer is found among the objects the garbage collector tracks, so
    one shown as a cell's value and never named is found too. Notebooks
    that never imported :mod:`rlcourse.explorer.widgets` have none.
    """
    import gc
    import sys

    widgets = sys.modules.get("rlcourse.explorer.widgets")
    found = []
    if widgets is not None:
        explorers = [
            o for o in gc.get_objects() if issubclass(type(o), widgets.Explorer)
        ]
        found = [describe(e) for e in explorers if e.defaults is not None]
    return MARKER + json.dumps(found)


def read_captured(outputs: Sequence[Mapping]) -> list[dict]:
    """The explorers that the capture cell printed, from its outputs.

    Raises:
        ValueError: If the outputs hold no line starting with :data:`MARKER`
            (the cell failed, or printed something else).
    """
    text = "".join(
        "".join(o.get("text", "")) for o in outputs if o.get("name") == "stdout"
    )
    for line in text.splitlines():
        if line.startswith(MARKER):
            return json.loads(line[len(MARKER) :])
    shown = json.dumps(list(outputs))[:2000]
    raise ValueError(f"the capture cell printed no {MARKER!r} line; it gave {shown}")


def _plain(value: Any) -> Any:
    """``value`` as JSON data: tuples as lists, numpy numbers as Python's."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "item"):  # a numpy scalar
        return value.item()
    return value


def _tuples(value: Any) -> Any:
    """JSON data back as the config holds it: lists as tuples."""
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


def _decimals(readout: str) -> int:
    """The decimals of a slider's readout format: ``".3f"`` -> 3, ``"d"`` -> 0."""
    return int(readout[1:-1]) if readout.endswith("f") else 0


def site_controls(
    description: Mapping, lesson: Mapping[str, Sequence] | None = None
) -> list[SiteControl]:
    """Each control of a described explorer, with the values it takes on the site.

    Args:
        description: What :func:`describe` returned (only ``"controls"`` is read).
        lesson: A lesson's own values by control name (see
            :data:`LESSON_VALUES`); the others come from :data:`VALUES`.

    Returns:
        The controls in the notebook's order; the bins' sliders (one per
        dimension) become one ``"bins"`` control at the first one's place.
    """
    lesson = lesson or {}
    controls = list(description["controls"])
    per_dim = [c for c in controls if c["name"].startswith("bins[")]
    made = []
    for control in controls:
        name = control["name"]
        if name.startswith("bins["):
            if control is per_dim[0]:
                made.append(_bins_control(per_dim, lesson.get("bins")))
            continue
        if control["kind"] == "choice":
            made.append(_choice_control(control, lesson.get(name)))
        elif control["kind"] == "checkbox":
            values = tuple(lesson.get(name, VALUES.get(name, ())))
            made.append(
                _make(
                    name,
                    control["label"],
                    "checkbox",
                    values,
                    control["value"],
                    _on_off,
                )
            )
        else:
            made.append(_slider_control(control, lesson.get(name)))
    return made


def _make(name, label, kind, values, start, text) -> SiteControl:
    """A control whose values hold ``start``; ``"fixed"`` if that is all."""
    values = tuple(values) if start in values else (start, *values)
    if kind != "select":
        values = tuple(sorted(set(values)))
    kind = kind if len(values) > 1 else "fixed"
    texts = tuple(text(v) for v in values)
    return SiteControl(name, label, kind, values, texts, values.index(start))


def _on_off(value: bool) -> str:
    return "on" if value else "off"


def _slider_control(control: Mapping, values: Sequence | None) -> SiteControl:
    name, readout = control["name"], control["format"]
    decimals = _decimals(readout)
    chosen = values if values is not None else VALUES.get(name, ())
    low, high = control["low"], control["high"]
    inside = [round(v, decimals) for v in chosen if low <= v <= high]
    start = round(control["value"], decimals)
    return _make(
        name, control["label"], "range", inside, start, lambda v: format(v, readout)
    )


def _bins_text(bins: Sequence[int]) -> str:
    return " × ".join(str(n) for n in bins)


def _bins_control(per_dim: Sequence[Mapping], values: Sequence | None) -> SiteControl:
    """One choice of whole bin tuples, for the notebook's slider per dimension."""
    start = tuple(c["value"] for c in per_dim)
    names = [c["label"].removeprefix("bins: ") for c in per_dim]
    label = f"bins per dimension ({' × '.join(names)})"
    chosen = [tuple(v) for v in (values or ()) if len(v) == len(start)]
    return _make("bins", label, "select", chosen, start, _bins_text)


def _choice_control(control: Mapping, values: Sequence | None) -> SiteControl:
    """The notebook's dropdown: its own options, or the lesson's among them."""
    options = {
        tuple(v) if isinstance(v, list) else v: label for label, v in control["options"]
    }
    start = _tuples(control["value"])
    chosen = [_tuples(_plain(v)) for v in values] if values else list(options)
    return _make(
        control["name"],
        control["label"],
        "select",
        chosen,
        start,
        lambda v: options.get(v, _bins_text(v)),
    )


def grid(controls: Sequence[SiteControl]) -> list[dict]:
    """Every combination of the controls' values, the last control varying fastest.

    Example:
        >>> a = SiteControl("alpha", "α", "range", (0.1, 0.5), ("0.1", "0.5"), 1)
        >>> g = SiteControl("gamma", "γ", "range", (0.9, 1.0), ("0.9", "1.0"), 0)
        >>> grid([a, g])[1]
        {'alpha': 0.1, 'gamma': 1.0}
    """
    return [
        {c.name: v for c, v in zip(controls, combination, strict=True)}
        for combination in itertools.product(*(c.values for c in controls))
    ]


def grid_values(table: Mapping, index: int) -> dict:
    """The control values of setting ``index`` in a page's table (see :func:`grid`).

    Example:
        >>> table = {"controls": [{"name": "alpha", "values": [0.1, 0.5]},
        ...                       {"name": "bins", "values": [[3, 3], [6, 6]]}]}
        >>> grid_values(table, 3)
        {'alpha': 0.5, 'bins': (6, 6)}
    """
    values = {}
    for control in reversed(table["controls"]):
        index, position = divmod(index, len(control["values"]))
        values[control["name"]] = _tuples(control["values"][position])
    return dict(reversed(values.items()))


def start_index(controls: Sequence[SiteControl]) -> int:
    """The grid index of the explorer's starting setting (see :func:`grid`)."""
    index = 0
    for control in controls:
        index = index * len(control.values) + control.start
    return index


def check_grid(page: str, controls: Sequence[SiteControl]) -> int:
    """The grid's size, if it is within :data:`MAX_GRID`.

    Raises:
        ValueError: Naming the page, the size and each control's count.
    """
    size = math.prod(len(c.values) for c in controls)
    if size > MAX_GRID:
        counts = ", ".join(f"{c.name} {len(c.values)}" for c in controls)
        raise ValueError(
            f"{page}: an explorer's site grid has {size} settings ({counts}), more "
            f"than MAX_GRID={MAX_GRID}: give its controls fewer values in "
            f"site/explorer_grid.py's LESSON_VALUES"
        )
    return size


def setting_of(description: Mapping, values: Mapping) -> tuple[Any, dict, dict]:
    """The config and env kwargs a kernel explorer gives for these control values.

    Returns:
        ``(config, env_kwargs, changes)``: the
        :class:`~rlcourse.core.config.QLearningConfig`, exactly as the explorer's
        controls describe it (:func:`rlcourse.explorer.controls.apply`), the keyword
        arguments for ``gymnasium.make``, and the config's fields that differ
        from the starting config.
    """
    from rlcourse.core.config import QLearningConfig
    from rlcourse.explorer.controls import apply

    fields = {k: _tuples(v) for k, v in description["config"].items()}
    base = QLearningConfig(**fields)
    config, env_kwargs = apply(values, base, description["env_kwargs"])
    changes = {
        f.name: getattr(config, f.name)
        for f in dataclasses.fields(config)
        if getattr(config, f.name) != getattr(base, f.name)
    }
    return config, env_kwargs, changes


def jobs(description: Mapping, controls: Sequence[SiteControl]) -> list[list]:
    """The grid, cut into :func:`compute_chunk`'s jobs of at most :data:`CHUNK`
    settings: ``[(index, values), ...]``."""
    settings = [(index, _plain(values)) for index, values in enumerate(grid(controls))]
    return [settings[start : start + CHUNK] for start in range(0, len(settings), CHUNK)]


#: What the figures this worker process drew so far were laid out on: the
#: places of their axes and their backgrounds (``ExperimentFigure.png``'s
#: ``layouts``), at most :data:`MAX_LAYOUTS` of them (1.2 MB each at 900 x 324).
LAYOUTS: dict[tuple, tuple] = {}
MAX_LAYOUTS = 64


def quiet_worker() -> None:
    """Start a worker process with no progress bars (tqdm reads TQDM_DISABLE)."""
    os.environ["TQDM_DISABLE"] = "1"


def compute_chunk(description: Mapping, job: Sequence, folder: str) -> list[dict]:
    """Train, evaluate and draw some settings of a grid; store their figures.

    Each setting is what a new kernel explorer at those control values shows:
    :func:`rlcourse.experiment.run_experiment` with the explorer's seeds,
    evaluation episodes, engine and environment, drawn once on a new
    :class:`~rlcourse.pictures.experiment_figure.ExperimentFigure` of its size
    and window. The PNG is written to ``folder`` under its SHA-256 (equal
    figures share a file); its alt text is the same drawing's description.

    Args:
        description: What :func:`describe` returned.
        job: ``[(index, values), ...]``, from :func:`jobs`.
        folder: Where the PNG files go.

    Returns:
        One ``{"index", "png", "status", "alt"}`` per setting, in order.

    Raises:
        ValueError: If this process would draw otherwise than the kernel's
            explorer (another size, dpi or projector scale).
        KeyboardInterrupt: If a training was interrupted (a part of one is
            not shown).
    """
    from rlcourse.experiment import run_experiment
    from rlcourse.pictures.experiment_figure import DPI, ExperimentFigure

    figsize = tuple(description["figsize"])
    drawn_as = ExperimentFigure(figsize=figsize, dpi=DPI).drawn_as(
        description["window"]
    )
    if _plain(drawn_as) != description["drawn_as"]:
        raise ValueError(
            f"the site would draw {description['env_id']}'s explorer as {drawn_as}, "
            f"its kernel as {description['drawn_as']}: the figures would differ"
        )
    rows = []
    for k, values in job:
        config, env_kwargs, _ = setting_of(description, _tuples_in(values))
        experiment = run_experiment(
            description["env_id"],
            config,
            tuple(description["seeds"]),
            description["engine"],
            description["eval_episodes"],
            env_kwargs=env_kwargs,
            progress=False,
        )
        if experiment.result.interrupted:
            raise KeyboardInterrupt
        picture = ExperimentFigure(
            figsize=figsize, dpi=DPI, grid_maps=description["grid_maps"]
        )
        picture.draw(experiment, window=description["window"])
        if len(LAYOUTS) >= MAX_LAYOUTS:
            del LAYOUTS[next(iter(LAYOUTS))]  # the oldest
        png = picture.png(LAYOUTS)
        name = hashlib.sha256(png).hexdigest()[:20] + ".png"
        (Path(folder) / name).write_bytes(png)
        rows.append(
            {
                "index": k,
                "png": name,
                "status": experiment.summary(),  # as the kernel's explorer
                "alt": picture.description,
            }
        )
    return rows


def _tuples_in(values: Mapping) -> dict:
    return {name: _tuples(value) for name, value in values.items()}


def _script_json(data: Any) -> str:
    """JSON that may sit inside a ``<script>`` element."""
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"))
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def live_html(
    explorer_id: str,
    description: Mapping,
    controls: Sequence[SiteControl],
    rows: Sequence[Mapping],
    png_folder: str,
) -> str:
    """The page's live explorer: the note, the controls, the status line, the figure.

    Args:
        explorer_id: A name unique on the page, for the elements' ids.
        description: What :func:`describe` returned.
        controls: From :func:`site_controls`.
        rows: Each setting's ``{"png", "status", "alt"}``, in grid order.
        png_folder: The PNG files' folder, relative to the page.
    """
    start = rows[start_index(controls)]
    seeds = description["seeds"]
    config = description["config"]
    n_seeds = len(seeds)
    episodes = description["eval_episodes"]
    note = (
        f"Precomputed on this page: {len(rows)} settings (every combination of "
        f"the values below), each trained on the notebook's {n_seeds} "
        f"seed{'s' * (n_seeds > 1)} ({', '.join(map(str, seeds))}) for "
        f"{config['episodes']:,} episodes and evaluated over {episodes} greedy "
        f"episode{'s' * (episodes > 1)} per seed, as in the notebook. Binder, "
        f"Colab (the rocket button at the top) or a local install trains any "
        f"setting."
    )
    parts = [
        f'<div class="rlcourse-live-explorer" id="{explorer_id}">',
        f'<p class="rlcourse-live-note">{html.escape(note)}</p>',
        '<div class="rlcourse-live-controls">',
    ]
    for control in controls:
        parts.append(_control_html(explorer_id, control))
    parts += [
        "</div>",
        '<p class="rlcourse-live-status" role="status" aria-live="polite" '
        f'aria-atomic="true">{_status(start["status"], len(rows))}</p>',
        f'<img class="rlcourse-live-figure" src="{png_folder}/{start["png"]}" '
        f'alt="{html.escape(start["alt"])}" width="{_pixels(description, 0)}" '
        f'height="{_pixels(description, 1)}">',
    ]
    table = {
        "folder": png_folder,
        "controls": [
            {
                "name": c.name,
                "kind": c.kind,
                "texts": c.texts,
                "start": c.start,
                "values": _plain(c.values),
            }
            for c in controls
        ],
        "settings": [[row["png"], row["status"], row["alt"]] for row in rows],
        "setup": {key: description[key] for key in SETUP},
    }
    parts.append(
        f'<script type="application/json" class="rlcourse-live-grid">'
        f"{_script_json(table)}</script>"
    )
    parts.append("</div>")
    return "\n".join(parts)


def _pixels(description: Mapping, axis: int) -> int:
    _, width, height, dpi, _ = description["drawn_as"]
    return round((width, height)[axis] * dpi)


def _status(summary: str, count: int) -> str:
    """The status line: the run's summary, and where it came from."""
    return (
        f'<span class="rlcourse-live-summary">{html.escape(summary)}</span><br>'
        f"precomputed when the site was built (one of {count} settings): no "
        f"training in your browser"
    )


def _control_html(explorer_id: str, control: SiteControl) -> str:
    """One control: a labelled range, select or checkbox; or a fixed value."""
    ident = f"{explorer_id}-{control.name}"
    label = html.escape(control.label)
    shown = html.escape(control.texts[control.start])
    data = f'data-control="{html.escape(control.name)}"'
    if control.kind == "fixed":
        return (
            f'<div class="rlcourse-live-control rlcourse-live-fixed">{label}: '
            f"<strong>{shown}</strong> (fixed on this page)</div>"
        )
    if control.kind == "checkbox":
        checked = " checked" if control.values[control.start] else ""
        return (
            f'<div class="rlcourse-live-control rlcourse-live-checkbox">'
            f'<input type="checkbox" id="{ident}" {data}{checked}>'
            f'<label for="{ident}">{label}</label></div>'
        )
    if control.kind == "select":
        options = "".join(
            f'<option value="{i}"{" selected" if i == control.start else ""}>'
            f"{html.escape(text)}</option>"
            for i, text in enumerate(control.texts)
        )
        return (
            f'<div class="rlcourse-live-control">'
            f'<label for="{ident}">{label}</label>'
            f'<select id="{ident}" {data}>{options}</select></div>'
        )
    return (
        f'<div class="rlcourse-live-control">'
        f'<label for="{ident}">{label}</label>'
        f'<input type="range" id="{ident}" {data} min="0" '
        f'max="{len(control.values) - 1}" step="1" value="{control.start}" '
        f'aria-valuetext="{shown}">'
        f'<output for="{ident}" aria-hidden="true">{shown}</output></div>'
    )
