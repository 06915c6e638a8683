"""The course site's build, without a browser: widgets, kernels, the explorers' grids.

``site/build.py`` turns each notebook's widget outputs into a live explorer or
a frozen picture with a launch note, moves the set-up cell below the title,
runs kernels over IPC, and asks each kernel what its explorers were built
with; ``site/explorer_grid.py`` computes their settings. These tests run a
tiny notebook on a real kernel and compare the site's figure of each setting
with a kernel explorer's, bit for bit.

With ``RLCOURSE_SITE`` naming a built site (``bash .ci/site artifacts/site``,
as ``.ci/run`` does), :func:`test_built_site_figures_are_the_kernel_explorers`
also checks the built site: for a few settings of every explorer, the page's
PNG, alt text and status line are a kernel explorer's for that setting.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import re
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
pytest.importorskip("nbclient", reason="site/build.py runs notebooks with nbclient")
widgets = pytest.importorskip("rlcourse.explorer.widgets", reason="needs ipywidgets")

from rlcourse.core.config import QLearningConfig  # noqa: E402
from rlcourse.explorer.controls import apply  # noqa: E402
from rlcourse.teaching.student import make_student_notebook  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SITE_DIR = ROOT / "site"
sys.path.insert(0, str(SITE_DIR))  # build.py imports explorer_grid by name
import explorer_grid  # noqa: E402


def _load_build():
    spec = importlib.util.spec_from_file_location(
        "rlcourse_site_build", SITE_DIR / "build.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


build = _load_build()

CLIFF = QLearningConfig(
    episodes=30, alpha=0.5, gamma=1.0, epsilon_start=0.1, epsilon_decay=1.0
)
EXPLORER_CELL = """\
from rlcourse.explorer import widgets
from rlcourse.core.config import QLearningConfig
cliff = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0, epsilon_start=0.1,
                        epsilon_decay=1.0)
widgets.explorer("CliffWalking-v1", cliff, seeds=(0, 1), controls=("alpha", "gamma"),
                 eval_episodes=1, window=10)
"""


def _tqdm_state() -> tuple[dict, str]:
    """The widget state and view id of a finished tqdm bar, as nbclient stores it."""
    state = {
        "box": {
            "model_name": "HBoxModel",
            "state": {
                "children": ["IPY_MODEL_left", "IPY_MODEL_bar", "IPY_MODEL_right"]
            },
        },
        "left": {
            "model_name": "HTMLModel",
            "state": {"value": "Training CartPole-v1: 100%"},
        },
        "bar": {"model_name": "FloatProgressModel", "state": {"value": 10, "max": 10}},
        "right": {"model_name": "HTMLModel", "state": {"value": " 10/10 [00:02]"}},
    }
    return state, "box"


def _widget_notebook(model_id: str, state: dict):
    cell = nbformat.v4.new_code_cell("train(...)")
    view = {"model_id": model_id, "version_major": 2, "version_minor": 0}
    cell.outputs = [
        nbformat.v4.new_output("display_data", data={build.WIDGET_VIEW: view})
    ]
    notebook = nbformat.v4.new_notebook(cells=[cell])
    notebook.metadata["widgets"] = {
        build.WIDGET_STATE: {"state": state, "version_major": 2, "version_minor": 0}
    }
    return notebook


def _html_outputs(notebook) -> list[str]:
    return [
        "".join(output["data"]["text/html"])
        for cell in notebook.cells
        for output in cell.outputs
        if "text/html" in output.get("data", {})
    ]


def test_a_frozen_progress_bar_gets_the_launch_note():
    state, box = _tqdm_state()
    notebook = _widget_notebook(box, state)
    build.freeze_widgets(notebook)
    (shown,) = _html_outputs(notebook)
    assert "Training CartPole-v1: 100%" in shown
    assert 'class="rlcourse-launch-note"' in shown
    assert build.LAUNCH_NOTE in shown
    assert "widgets" not in notebook.metadata


def test_a_live_explorer_replaces_its_widget_without_the_note():
    state, box = _tqdm_state()
    notebook = _widget_notebook(box, state)
    count, made_live = build.freeze_widgets(notebook, {box: "<div>live</div>"})
    assert (count, made_live) == (1, 1)
    assert _html_outputs(notebook) == ["<div>live</div>"]


def test_the_title_comes_first_and_the_set_up_cell_folds_below_it():
    setup = nbformat.v4.new_code_cell("%pip install rlcourse")
    title = nbformat.v4.new_markdown_cell("# 01 · A title\n\nThe opening.")
    rest = nbformat.v4.new_code_cell("print(1)")
    notebook = nbformat.v4.new_notebook(cells=[setup, title, rest])
    build.title_first(notebook)
    assert [c.source for c in notebook.cells] == [
        title.source,
        setup.source,
        rest.source,
    ]
    assert "hide-input" in notebook.cells[1].metadata["tags"]
    assert notebook.cells[1].metadata["mystnb"]["code_prompt_show"] == (
        "Show the set-up cell"
    )
    assert "tags" not in notebook.cells[2].metadata


def test_a_page_without_a_title_is_left_as_it_is():
    cells = [nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_markdown_cell("text")]
    notebook = nbformat.v4.new_notebook(cells=list(cells))
    build.title_first(notebook)
    assert notebook.cells == cells


def test_the_solutions_site_folds_each_solution_and_no_hidden_test():
    instructor = json.loads(
        (ROOT / "notebooks" / "02_q_learning_update.ipynb").read_text(encoding="utf-8")
    )
    student = make_student_notebook(instructor)
    cells = build.with_solutions(instructor, student)["cells"]
    folded = [c for c in cells if "solution" in c.get("metadata", {}).get("tags", [])]
    marked = [
        c for c in instructor["cells"] if "BEGIN SOLUTION" in "".join(c["source"])
    ]
    hidden = [
        c for c in instructor["cells"] if "BEGIN HIDDEN TESTS" in "".join(c["source"])
    ]
    assert hidden, "notebook 02 has hidden tests: this test needs them"
    assert len(folded) == len(marked) > 0
    assert len(cells) == len(student["cells"]) + len(marked)
    for cell in folded:
        assert "SOLUTION" not in cell["source"] and "HIDDEN" not in cell["source"]
    page = "\n".join("".join(c["source"]) for c in cells)
    assert "BEGIN HIDDEN TESTS" not in page


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """A tiny notebook with one explorer, run as the site runs a page."""
    notebook = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell(EXPLORER_CELL)]
    )
    workdir = tmp_path_factory.mktemp("kernel")
    seconds, described = build.execute(notebook, workdir)
    return notebook, described


@pytest.mark.timeout(180)
def test_the_kernel_runs_over_ipc_not_tcp(tmp_path, capfd):
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1")])
    build.execute(notebook, tmp_path)
    assert "without encryption" not in capfd.readouterr().err
    assert notebook.cells[0].outputs[0]["data"]["text/plain"] == "2"


@pytest.mark.timeout(180)
def test_the_capture_describes_the_explorer_the_notebook_built(executed):
    notebook, described = executed
    assert len(notebook.cells) == 1, "the capture cell is removed"
    (description,) = described
    views = [
        o["data"][build.WIDGET_VIEW]["model_id"]
        for o in notebook.cells[0].outputs
        if build.WIDGET_VIEW in o.get("data", {})
    ]
    assert views == [description["model_id"]]
    assert description["env_id"] == "CliffWalking-v1"
    assert description["config"] == json.loads(json.dumps(dataclasses.asdict(CLIFF)))
    assert description["seeds"] == [0, 1]
    assert (description["eval_episodes"], description["window"]) == (1, 10)
    assert description["control_names"] == ["alpha", "gamma"]
    labels = [c["label"] for c in description["controls"]]
    assert labels == ["learning rate α", "discount γ"]
    assert description["runs"] == 1 and description["error"] is None


def _kernel_explorer(description: dict, values: dict):
    """A new kernel explorer at the setting ``values``, built as the notebook's."""
    base = QLearningConfig(
        **{k: tuple(v) if isinstance(v, list) else v
           for k, v in description["config"].items()}
    )  # fmt: skip
    config, env_kwargs = apply(values, base, description["env_kwargs"])
    return widgets.Explorer(
        description["env_id"],
        config,
        seeds=description["seeds"],
        controls=description["control_names"],
        eval_episodes=description["eval_episodes"],
        engine=description["engine"],
        window=description["window"],
        env_kwargs=env_kwargs,
        figsize=tuple(description["figsize"]),
    )


@pytest.mark.timeout(300)
def test_each_site_figure_is_the_kernel_explorers_bit_for_bit(executed, tmp_path):
    _, (description,) = executed
    lesson = {"alpha": (0.3, 0.5), "gamma": (0.9, 1.0)}
    controls = explorer_grid.site_controls(description, lesson)
    assert [c.values for c in controls] == [(0.3, 0.5), (0.9, 1.0)]
    rows = [
        row
        for job in explorer_grid.jobs(description, controls)
        for row in explorer_grid.compute_chunk(description, job, str(tmp_path))
    ]
    settings = explorer_grid.grid(controls)
    assert sorted(row["index"] for row in rows) == list(range(len(settings)))
    pngs = set()
    for row in rows:
        kernel = _kernel_explorer(description, settings[row["index"]])
        assert kernel.last_error is None, kernel.last_error
        png = (tmp_path / row["png"]).read_bytes()
        assert png == kernel.png, settings[row["index"]]
        assert row["alt"] == kernel.picture.description
        assert row["status"] == kernel.experiment.summary()
        pngs.add(png)
    assert len(pngs) == len(settings), "each setting draws its own figure"
    start = rows[explorer_grid.start_index(controls)]
    assert (tmp_path / start["png"]).read_bytes() == kernel_png_of(description)


@pytest.mark.timeout(300)
def test_a_tile_explorers_one_tiling_figure_keeps_its_map(tmp_path):
    """At tilings=1 a tile explorer still maps the cost to go (a plain grid of
    bins), which the stored hub picture leaves out: the site draws it too."""
    tiles = QLearningConfig(
        episodes=20, alpha=0.2, gamma=1.0, epsilon_start=0.0, epsilon_end=0.0,
        epsilon_decay=1.0, bins=(4, 4), tilings=2,
    )  # fmt: skip
    explorer = widgets.explorer(
        "MountainCar-v0", tiles, seeds=(0,), controls=("tilings",),
        eval_episodes=1, window=10,
    )  # fmt: skip
    description = explorer_grid.describe(explorer)  # as a page's kernel would
    assert description["grid_maps"] is True
    controls = explorer_grid.site_controls(description, {"tilings": (1, 2)})
    settings = explorer_grid.grid(controls)
    rows = [
        row
        for job in explorer_grid.jobs(description, controls)
        for row in explorer_grid.compute_chunk(description, job, str(tmp_path))
    ]
    assert [values["tilings"] for values in settings] == [1, 2]
    assert len(rows) == len(settings)
    for row in rows:
        values = settings[row["index"]]
        kernel = _kernel_explorer(description, values)
        assert kernel.picture.values is not None, values  # the map is drawn
        png = (tmp_path / row["png"]).read_bytes()
        assert png == kernel.png, values
        assert row["alt"] == kernel.picture.description, values


def kernel_png_of(description: dict) -> bytes:
    """The figure the notebook's explorer showed, from its own description."""
    values = {c["name"]: c["value"] for c in description["controls"]}
    return _kernel_explorer(description, values).png


def _description(controls: list[dict]) -> dict:
    return {"controls": controls}


def test_bins_sliders_become_one_choice_of_the_lessons_tuples():
    per_dim = [
        {"name": f"bins[{i}]", "label": f"bins: {n}", "kind": "slider",
         "value": v, "format": "d", "low": 1, "high": 30}
        for i, (n, v) in enumerate((("position", 40), ("velocity", 40)))
    ]  # fmt: skip
    alpha = {"name": "alpha", "label": "learning rate α", "kind": "slider",
             "value": 0.2, "format": ".2f", "low": 0.01, "high": 1.0}  # fmt: skip
    lesson = {"bins": ((10, 10), (80, 80), (3, 3, 3)), "alpha": (0.05, 0.5, 2.0)}
    made = explorer_grid.site_controls(_description([alpha, *per_dim]), lesson)
    assert [c.name for c in made] == ["alpha", "bins"]
    assert made[0].values == (0.05, 0.2, 0.5)  # 2.0 is beyond the slider's range
    assert made[0].texts[made[0].start] == "0.20"
    assert made[1].label == "bins per dimension (position × velocity)"
    assert made[1].values == ((40, 40), (10, 10), (80, 80))  # the start, first
    assert made[1].texts == ("40 × 40", "10 × 10", "80 × 80")
    assert made[1].kind == "select" and made[1].start == 0


def test_a_control_with_one_value_is_shown_fixed():
    episodes = {"name": "episodes", "label": "training episodes", "kind": "slider",
                "value": 500, "format": "d", "low": 25, "high": 2000}  # fmt: skip
    (made,) = explorer_grid.site_controls(_description([episodes]))
    assert (made.kind, made.values) == ("fixed", (500,))
    assert "fixed on this page" in explorer_grid._control_html("x", made)


def test_a_grid_too_large_is_refused_by_name():
    many = explorer_grid.SiteControl("alpha", "α", "range", tuple(range(300)),
                                     tuple(map(str, range(300))), 0)  # fmt: skip
    with pytest.raises(
        ValueError, match=r"07_tile_coding: .* 300 settings .*alpha 300"
    ):
        explorer_grid.check_grid("07_tile_coding", [many])


def test_lesson_values_name_real_notebooks_and_real_choices():
    """A lesson's values are for a notebook that exists, two or more each."""
    for page, values in explorer_grid.LESSON_VALUES.items():
        assert (ROOT / "notebooks" / f"{page}.ipynb").is_file(), page
        sizes = [len(v) for v in values.values()]
        assert all(size >= 2 for size in sizes), (page, values)


def test_the_page_names_its_controls_and_speaks_their_values():
    alpha = explorer_grid.SiteControl("alpha", "learning rate α", "range",
                                      (0.1, 0.5), ("0.10", "0.50"), 1)  # fmt: skip
    ice = explorer_grid.SiteControl("is_slippery", "slippery ice", "checkbox",
                                    (False, True), ("off", "on"), 1)  # fmt: skip
    description = {
        "env_id": "FrozenLake-v1", "config": {"episodes": 30}, "env_kwargs": {},
        "seeds": [0, 1], "eval_episodes": 1, "engine": "auto", "window": 10,
        "figsize": [10.0, 3.6], "control_names": ["alpha", "is_slippery"],
        "drawn_as": [10, 10.0, 3.6, 90, 1.0],
    }  # fmt: skip
    rows = [{"png": f"{k}.png", "status": f"run {k} </script>", "alt": f"figure {k}"}
            for k in range(4)]  # fmt: skip
    page = explorer_grid.live_html("ex", description, [alpha, ice], rows, "explorers/p")
    assert '<label for="ex-alpha">learning rate α</label>' in page
    assert 'aria-valuetext="0.50"' in page and 'max="1"' in page
    assert (
        '<input type="checkbox" id="ex-is_slippery" data-control="is_slippery" checked>'
        in page
    )
    assert 'src="explorers/p/3.png" alt="figure 3" width="900" height="324"' in page
    assert "4 settings" in page and "2 seeds (0, 1)" in page
    table = re.search(r'rlcourse-live-grid">(.*?)</script>', page, re.S).group(1)
    table = json.loads(table)
    assert table["settings"][3] == ["3.png", "run 3 </script>", "figure 3"]
    assert explorer_grid.grid_values(table, 2) == {"alpha": 0.5, "is_slippery": False}
    assert table["setup"]["control_names"] == ["alpha", "is_slippery"]


SITE = os.environ.get("RLCOURSE_SITE")


def _tables(page: Path) -> list[dict]:
    text = page.read_text(encoding="utf-8")
    found = re.findall(
        r'<script type="application/json" class="rlcourse-live-grid">(.*?)</script>',
        text,
        re.S,
    )
    return [json.loads(table) for table in found]


@pytest.mark.timeout(900)
@pytest.mark.skipif(
    not SITE, reason="set RLCOURSE_SITE to a site built by bash .ci/site (.ci/run does)"
)
def test_built_site_figures_are_the_kernel_explorers():
    """For every explorer on the site: its first and last settings' figures,
    alt texts and status lines are a kernel explorer's for those settings."""
    root = Path(SITE)
    checked = 0
    for notebook in sorted((ROOT / "notebooks").glob("*.ipynb")):
        source = notebook.read_text(encoding="utf-8")
        page = root / f"{notebook.stem}.html"
        assert page.is_file(), f"{SITE} has no {page.name}: build it from notebooks/"
        tables = _tables(page)
        assert len(tables) == source.count("widgets.explorer("), notebook.stem
        for table in tables:
            setup = table["setup"]
            for index in (0, len(table["settings"]) - 1):
                values = explorer_grid.grid_values(table, index)
                kernel = _kernel_explorer(setup, values)
                png, status, alt = table["settings"][index]
                shown = (root / table["folder"] / png).read_bytes()
                assert shown == kernel.png, (notebook.stem, values)
                assert alt == kernel.picture.description, (notebook.stem, values)
                expected = kernel.experiment.summary()
                assert status == expected, (notebook.stem, values)
                checked += 1
    assert checked >= 2 * 6, checked


#: The course site's budget (issue 30).
MAX_SITE_BYTES = 80 * 2**20


@pytest.mark.skipif(
    not SITE, reason="set RLCOURSE_SITE to a site built by bash .ci/site (.ci/run does)"
)
def test_built_site_is_within_its_size_budget():
    root = Path(SITE)
    files = [f for f in root.rglob("*") if f.is_file()]
    size = sum(f.stat().st_size for f in files)
    figures = sum(f.stat().st_size for f in (root / build.FIGURES).rglob("*.png"))
    assert figures > 0, "the site has no explorer figures"
    assert size <= MAX_SITE_BYTES, (
        f"the site holds {size / 2**20:.1f} MB ({figures / 2**20:.1f} MB of explorer "
        f"figures), more than {MAX_SITE_BYTES / 2**20:.0f} MB"
    )
