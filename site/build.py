"""Build the course site: every notebook executed, as a student sees it.

Run it through ``bash .ci/site OUTDIR [--solutions]``, which picks the
interpreter. The steps, all offline:

1. Each notebook in ``notebooks/`` becomes its student copy
   (:func:`rlcourse.teaching.student.make_student_notebook`): the exercises are stubs
   and their checks say "not written yet".
2. The copy is executed top to bottom on a fresh kernel (nbclient), so the
   page holds every figure, animation and printed result the student gets.
   With ``--executed DIR`` a copy that the browser pass already ran in
   JupyterLab and saved there (``tests/browser/test_jupyterlab.py``, with
   what its kernel said of its explorers) is used instead, if its cells are
   this student copy's; ``--done FILE`` says when that pass has ended, so
   that the build waits for each copy until then (at most
   :data:`EXECUTED_WAIT_S` in all) and runs any that never came.
3. Every explorer becomes live (``site/explorer_grid.py``): the kernel that
   ran the notebook says what each was built with, and a grid of its
   settings is trained, evaluated and drawn ahead of time in worker
   processes (while the next notebook runs), with the notebook's seeds,
   episodes and evaluation. The page gets real controls that swap the
   figure, its alt text and the status line, with no kernel.
4. Any other widget (a progress bar) needs a running kernel, which a static
   page has not: it becomes what it showed when the cell ran, under a note
   that says so and how to launch the page on Binder or Colab.
5. The set-up cell (``%pip install`` where the course is missing) moves below
   the title, folded.
6. With ``--solutions`` each exercise cell is followed by its solution,
   folded behind a "Show the solution" toggle and not executed (the outputs
   stay the student's). Without it (the default) the solutions are absent.
7. ``index.md``, the course's table of contents, is written from each
   notebook's title and opening paragraph; Sphinx with myst-nb renders the
   lot (``site/conf.py``: the theme, the launch links); the explorers'
   figures are copied beside the pages (``explorers/``).

Kernels talk to the build over IPC sockets (files only this user may open),
not TCP. The executed notebooks are also what a page's download button gives.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import html
import json
import multiprocessing
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

import explorer_grid  # site/explorer_grid.py: this script's folder is on sys.path
import nbformat
from nbclient import NotebookClient
from traitlets.config import Config

from rlcourse.teaching.student import count_exercises, make_student_notebook

ROOT = Path(__file__).resolve().parents[1]
SITE = Path(__file__).resolve().parent
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
MARKER = re.compile(r"^\s*#+\s*(BEGIN|END) SOLUTION\b.*$")
CELL_TIMEOUT_S = 300
#: The longest wait for the browser pass's executed copies, in all (s).
EXECUTED_WAIT_S = 1800
LAUNCH_NOTE = (
    "A widget: it moves only with a running Python kernel, which this page "
    "has not. Launch the page on Binder or Colab (the rocket button at the "
    "top), or run the notebook on your computer, to see it live; below is "
    "what it showed when the page was built."
)
#: The folder, beside the pages, that holds the live explorers' figures.
FIGURES = "explorers"
#: Worker processes that compute the explorers' grids.
WORKERS = os.cpu_count() or 1


def _source(cell) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def solution_text(source: str) -> str:
    """The instructor's cell without the marker lines, as a reader wants it.

    Example:
        >>> print(solution_text("def f(x):\\n    ### BEGIN SOLUTION\\n"
        ...                     "    return x + 1\\n    ### END SOLUTION\\n"), end="")
        def f(x):
            return x + 1
    """
    kept = [line for line in source.splitlines() if not MARKER.match(line)]
    return "\n".join(kept).rstrip() + "\n"


def with_solutions(instructor: dict, student: dict) -> dict:
    """The student copy with each exercise cell followed by its folded solution.

    An exercise cell is a code cell with a solution region (the student
    copies' own ``count_exercises``; ``make_student_notebook`` keeps every
    cell, in order). A check cell differs too, by its hidden tests, which no
    page shows.
    """
    if len(instructor["cells"]) != len(student["cells"]):
        raise ValueError("the student copy does not have the notebook's cells")
    cells = []
    for theirs, ours in zip(instructor["cells"], student["cells"], strict=True):
        cells.append(ours)
        if ours["cell_type"] == "code" and count_exercises(_source(theirs)):
            solution = nbformat.v4.new_code_cell(solution_text(_source(theirs)))
            solution.metadata["tags"] = ["hide-input", "solution"]
            solution.metadata["mystnb"] = {
                "code_prompt_show": "Show the solution",
                "code_prompt_hide": "Hide the solution",
            }
            cells.append(solution)
    result = copy.deepcopy(student)
    result["cells"] = cells
    return result


def _models(notebook) -> dict:
    state = notebook.metadata.get("widgets", {}).get(WIDGET_STATE, {})
    return state.get("state", {})


def _children(model: dict) -> list[str]:
    found = []
    for value in model.get("state", {}).values():
        items = value if isinstance(value, list) else [value]
        for item in items:
            if isinstance(item, str) and item.startswith("IPY_MODEL_"):
                found.append(item.removeprefix("IPY_MODEL_"))
    return found


def _walk(models: dict, model_id: str, seen: set[str]) -> list[dict]:
    """The models under ``model_id``, depth first, in display order."""
    if model_id in seen or model_id not in models:
        return []
    seen.add(model_id)
    model = models[model_id]
    found = [model]
    for child in _children(model):
        found.extend(_walk(models, child, seen))
    return found


def _static_html(models: dict, model_id: str) -> str | None:
    """What a widget showed, as plain HTML: its images and its texts."""
    parts = []
    for model in _walk(models, model_id, set()):
        name = model.get("model_name", "")
        state = model.get("state", {})
        if name == "ImageModel":
            data = next(
                (b["data"] for b in model.get("buffers", []) if b["path"] == ["value"]),
                None,
            )
            if data:
                kind = state.get("format", "png")
                parts.append(
                    f'<img src="data:image/{kind};base64,{data}" '
                    'alt="the explorer\'s figure at its default settings">'
                )
        elif name in ("HTMLModel", "LabelModel") and state.get("value"):
            value = state["value"]  # an HTML widget's value is HTML already
            text = value if name == "HTMLModel" else html.escape(value)
            parts.append(f"<div>{text}</div>")
        elif name == "OutputModel":
            for output in state.get("outputs", []):
                data = output.get("data", {})
                if "text/html" in data:  # a course figure: <img> with its alt text
                    parts.append("".join(data["text/html"]))
                elif "image/png" in data:
                    png = data["image/png"]
                    alt = output.get("metadata", {}).get("image/png", {}).get("alt")
                    alt = html.escape(alt or "a figure the notebook drew")
                    parts.append(f'<img src="data:image/png;base64,{png}" alt="{alt}">')
                elif "text" in output:
                    parts.append(f"<pre>{html.escape(''.join(output['text']))}</pre>")
    if not parts:
        return None
    return "\n".join(parts)


def freeze_widgets(notebook, live: dict[str, str] | None = None) -> tuple[int, int]:
    """Replace every widget output by a live explorer or by what it showed.

    Args:
        notebook: An executed notebook, with its widgets' state.
        live: Model id -> the HTML of a live explorer
            (:func:`explorer_grid.live_html`); any other widget is frozen:
            what it showed, under :data:`LAUNCH_NOTE`.

    Returns:
        How many widget outputs there were, and how many were made live.
    """
    live = live or {}
    models = _models(notebook)
    count = made_live = 0
    for cell in notebook.cells:
        if cell.cell_type != "code":
            continue
        outputs = []
        for output in cell.get("outputs", []):
            view = output.get("data", {}).get(WIDGET_VIEW)
            if view is None:
                outputs.append(output)
                continue
            count += 1
            if view["model_id"] in live:
                made_live += 1
                shown = live[view["model_id"]]
            else:
                frozen = _static_html(models, view["model_id"])
                if frozen is None:
                    continue
                note = f'<p class="rlcourse-launch-note">{LAUNCH_NOTE}</p>\n'
                shown = f'<div class="rlcourse-frozen-widget">{note}{frozen}</div>'
            outputs.append(
                nbformat.v4.new_output("display_data", data={"text/html": shown})
            )
        cell.outputs = outputs
    notebook.metadata.pop("widgets", None)
    return count, made_live


def title_first(notebook) -> None:
    """Move the code cells above the title (the set-up cell) below it, folded.

    A page then opens with its title; the set-up cell stays on the page and
    in the downloaded notebook, behind "Show the set-up cell".
    """
    cells = notebook.cells
    title = next(
        (i for i, c in enumerate(cells) if c.cell_type == "markdown"
         and any(line.startswith("# ") for line in _source(c).splitlines())),
        None,
    )  # fmt: skip
    if not title:
        return
    above = [c for c in cells[:title] if c.cell_type == "code"]
    for cell in above:
        tags = cell.metadata.setdefault("tags", [])
        if "hide-input" not in tags:
            tags.append("hide-input")
        cell.metadata["mystnb"] = {
            "code_prompt_show": "Show the set-up cell",
            "code_prompt_hide": "Hide the set-up cell",
        }
    rest = [c for c in cells[:title] if c.cell_type != "code"]
    notebook.cells = rest + [cells[title]] + above + cells[title + 1 :]


def _title_and_summary(notebook: dict) -> tuple[str, str]:
    """The notebook's first heading, and the paragraph after it."""
    for cell in notebook["cells"]:
        if cell["cell_type"] != "markdown":
            continue
        lines = _source(cell).splitlines()
        for number, line in enumerate(lines):
            if line.startswith("# "):
                rest = "\n".join(lines[number + 1 :]).strip()
                paragraph = rest.split("\n\n")[0].replace("\n", " ").strip()
                return line[2:].strip(), paragraph
    raise ValueError("the notebook has no '# title' heading")


def write_index(pages: list[tuple[str, str, str]], path: Path) -> None:
    """The home page: the course's table of contents."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    title = readme.splitlines()[0].lstrip("# ").strip()
    intro = readme.split("\n\n")[1].replace("\n", " ").strip()
    lines = [f"# {title}", "", intro, "", "## The course", ""]
    for number, (name, heading, summary) in enumerate(pages, start=1):
        lines.append(f"{number}. **[{heading}]({name}.ipynb)**: {summary}")
    lines += [
        "",
        "Every page was executed when the site was built: the figures, ",
        "animations and printed results are the ones a student gets. The "
        "exercises are shown as a student sees them, not yet written, with "
        "their checks saying so. Each page can be launched on Binder or Colab, "
        "or downloaded as a notebook, from the buttons at its top.",
        "",
        "```{toctree}",
        ":hidden:",
        ":maxdepth: 1",
        "",
        *[name for name, _, _ in pages],
        "```",
        "",
    ]
    path.write_text("\n".join(lines), encoding="utf-8")


def execute(notebook, workdir: Path) -> tuple[float, list[dict]]:
    """Run every cell on a fresh kernel; return the seconds and its explorers.

    One more cell, run last and then removed, asks the kernel what every
    explorer was built with (:data:`explorer_grid.CAPTURE_SOURCE`). The
    kernel listens on IPC sockets in ``workdir``, not on TCP.
    """
    started = time.monotonic()
    config = Config()
    config.KernelManager.transport = "ipc"
    config.KernelManager.ip = str(workdir / "kernel")
    notebook.cells.append(nbformat.v4.new_code_cell(explorer_grid.CAPTURE_SOURCE))
    client = NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}},
        store_widget_state=True,
        config=config,
    )
    try:
        client.execute()
    finally:
        capture = notebook.cells.pop()
    return time.monotonic() - started, explorer_grid.read_captured(capture.outputs)


def executed_copy(
    folder: Path, path: Path, student: dict, done: Path | None, deadline: float
) -> tuple[nbformat.NotebookNode, list[dict]] | None:
    """The browser pass's run of ``path``'s student copy, or None.

    Waits until the copy's capture is in ``folder``, ``done`` exists or
    ``deadline`` (``time.monotonic()``) passes. A copy whose cells are not
    ``student``'s (another version of the notebook) is not used.
    """
    capture = folder / f"{path.stem}.capture.json"
    while not capture.exists() and done is not None and not done.exists():
        if time.monotonic() > deadline:
            break
        time.sleep(1)
    if not capture.exists():
        return None
    notebook = nbformat.read(folder / path.name, as_version=4)
    cells = [(cell["cell_type"], _source(cell)) for cell in student["cells"]]
    if [(cell.cell_type, cell.source) for cell in notebook.cells] != cells:
        print(f"{path.name}: the browser pass's copy is another version; executing")
        return None
    return notebook, json.loads(capture.read_text(encoding="utf-8"))


class LiveGrid:
    """One explorer's grid: its jobs in the worker pool, then its page HTML."""

    def __init__(self, pool, page: str, number: int, description: dict, folder: Path):
        self.page, self.description = page, description
        self.explorer_id = f"rlcourse-explorer-{page[:2]}-{number}"
        self.controls = explorer_grid.site_controls(
            description, explorer_grid.LESSON_VALUES.get(page)
        )
        self.size = explorer_grid.check_grid(page, self.controls)
        self.relative = f"{FIGURES}/{page}"
        self.folder = folder / page
        self.folder.mkdir(parents=True, exist_ok=True)
        self.futures: list[Future] = [
            pool.submit(explorer_grid.compute_chunk, description, job, str(self.folder))
            for job in explorer_grid.jobs(description, self.controls)
        ]

    def html(self) -> str:
        """The live explorer, once every setting is computed (waits for them).

        Raises:
            RuntimeError: If the site's figure of the starting setting is not
                the one the notebook's explorer showed.
        """
        rows = sorted(
            (row for future in self.futures for row in future.result()),
            key=lambda row: row["index"],
        )
        if [row["index"] for row in rows] != list(range(self.size)):
            raise RuntimeError(f"{self.page}: the grid's settings came back incomplete")
        start = rows[explorer_grid.start_index(self.controls)]
        shown = self.description["png_sha256"]
        ours = hashlib.sha256((self.folder / start["png"]).read_bytes()).hexdigest()
        if self.description["runs"] == 1 and ours != shown:
            raise RuntimeError(
                f"{self.page}: the site's figure of the explorer's starting "
                f"setting is not the one its kernel showed (SHA-256 {ours[:12]} "
                f"against {shown[:12]}): the grid is not computed as the "
                f"notebook's explorer computes"
            )
        return explorer_grid.live_html(
            self.explorer_id, self.description, self.controls, rows, self.relative
        )


def _usable(description: dict) -> bool:
    """An explorer that drew its figure: the others stay frozen, with the note."""
    return description["error"] is None and description["runs"] >= 1


def prepare(
    source_dir: Path,
    out: Path,
    solutions: bool,
    figures: Path,
    executed: Path | None = None,
    executed_done: Path | None = None,
) -> list[tuple[str, str, str]]:
    """Write the executed pages into ``out``; return (name, title, summary) per page.

    The explorers' grids are computed by :data:`WORKERS` processes while the
    next notebooks run; their figures go to ``figures``. ``executed`` and
    ``executed_done``: the browser pass's copies (:func:`executed_copy`).
    """
    pages, done = [], []
    deadline = time.monotonic() + EXECUTED_WAIT_S
    context = multiprocessing.get_context("spawn")  # no fork of a zmq client
    with ProcessPoolExecutor(
        WORKERS, mp_context=context, initializer=explorer_grid.quiet_worker
    ) as pool:
        for path in sorted(source_dir.glob("*.ipynb")):
            instructor = json.loads(path.read_text(encoding="utf-8"))
            student = make_student_notebook(instructor)
            copy = None
            if executed is not None:
                copy = executed_copy(executed, path, student, executed_done, deadline)
            if copy is not None:
                notebook, described = copy
                how = "run in the browser pass (JupyterLab), its saved copy used"
            else:
                notebook = nbformat.reads(json.dumps(student), as_version=4)
                with tempfile.TemporaryDirectory() as workdir:
                    seconds, described = execute(notebook, Path(workdir))
                how = f"executed in {seconds:.1f} s"
            grids = [
                LiveGrid(pool, path.stem, number, description, figures)
                for number, description in enumerate(described)
                if _usable(description)
            ]
            sizes = ", ".join(str(grid.size) for grid in grids) or "no"
            print(
                f"{path.name}: {how}; {sizes} settings of "
                f"{len(grids)} explorer(s) queued"
            )
            done.append((path, instructor, notebook, grids))
        for path, instructor, notebook, grids in done:
            live = {grid.description["model_id"]: grid.html() for grid in grids}
            count, made_live = freeze_widgets(notebook, live)
            if solutions:  # after the run: the outputs stay the student's
                notebook = nbformat.from_dict(with_solutions(instructor, notebook))
            title_first(notebook)
            nbformat.write(notebook, out / path.name)
            pages.append((path.stem, *_title_and_summary(instructor)))
            settings = sum(grid.size for grid in grids)
            print(
                f"{path.name}: {count} widget outputs, {made_live} live "
                f"({settings} settings precomputed)"
            )
    return pages


def _size(folder: Path) -> int:
    return sum(f.stat().st_size for f in folder.rglob("*") if f.is_file())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir", type=Path, help="where the HTML site goes")
    parser.add_argument(
        "--solutions",
        action="store_true",
        help="add each exercise's solution, folded behind a toggle",
    )
    parser.add_argument("--notebooks", type=Path, default=ROOT / "notebooks")
    parser.add_argument(
        "--executed",
        type=Path,
        help="a folder of student copies the browser pass ran and saved",
    )
    parser.add_argument(
        "--done", type=Path, help="a file that exists once that pass has ended"
    )
    args = parser.parse_args(argv)
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="rlcourse-site-") as tmp:
        source = Path(tmp) / "source"
        source.mkdir()
        figures = Path(tmp) / FIGURES
        figures.mkdir()
        pages = prepare(
            args.notebooks, source, args.solutions, figures, args.executed, args.done
        )
        if not pages:
            print(f"no notebooks in {args.notebooks}", file=sys.stderr)
            return 2
        write_index(pages, source / "index.md")
        if args.outdir.exists():
            shutil.rmtree(args.outdir)
        # -c: the configuration stays in site/; -W: any warning fails the build.
        command = [sys.executable, "-m", "sphinx", "-b", "html", "-q", "-W"]
        command += ["--keep-going", "-c", str(SITE), str(source), str(args.outdir)]
        subprocess.run(command, check=True)
        shutil.copytree(figures, args.outdir / FIGURES)
    megabytes = _size(args.outdir) / 2**20
    print(
        f"site written to {args.outdir} in {time.monotonic() - started:.0f} s: "
        f"{megabytes:.1f} MB ({_size(args.outdir / FIGURES) / 2**20:.1f} MB of "
        f"explorer figures)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
