"""Build the course site: every notebook executed, as a student sees it.

Run it through ``bash .ci/site OUTDIR [--solutions]``, which picks the
interpreter. The steps, all offline:

1. Each notebook in ``notebooks/`` becomes its student copy
   (:func:`rlcourse.student.make_student_notebook`): the exercises are stubs
   and their checks say "not written yet".
2. The copy is executed top to bottom on a fresh kernel (nbclient), so the
   page holds every figure, animation and printed result the student gets.
3. Widgets need a running kernel, which a static page has not. Each widget
   output becomes what it showed when the cell ran (the explorer's figure,
   its status line, a progress bar's text) and a note that the sliders move
   once the page is launched on Binder or Colab.
4. With ``--solutions`` each exercise cell is followed by its solution,
   folded behind a "Show the solution" toggle and not executed (the outputs
   stay the student's). Without it (the default) the solutions are absent.
5. ``index.md``, the course's table of contents, is written from each
   notebook's title and opening paragraph, and Sphinx with myst-nb renders
   the lot (``site/conf.py``: the theme, the launch links).

The executed notebooks are also what a page's download button gives.
"""

from __future__ import annotations

import argparse
import copy
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

from rlcourse.student import make_student_notebook

ROOT = Path(__file__).resolve().parents[1]
SITE = Path(__file__).resolve().parent
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
WIDGET_STATE = "application/vnd.jupyter.widget-state+json"
MARKER = re.compile(r"^\s*#+\s*(BEGIN|END) SOLUTION\b.*$")
CELL_TIMEOUT_S = 300
LAUNCH_NOTE = (
    "Interactive explorer: its controls need a running Python kernel. "
    "Launch this page on Binder or Colab (the rocket button at the top) to "
    "move them; below is what it showed at its default settings."
)


def _source(cell) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def solution_text(source: str) -> str:
    """The instructor's cell without the marker lines, as a reader wants it.

    Example:
        >>> print(solution_text("def f(x):\\n    ### BEGIN SOLUTION\\n"
        ...                     "    return x + 1\\n    ### END SOLUTION\\n"))
        def f(x):
            return x + 1
    """
    kept = [line for line in source.splitlines() if not MARKER.match(line)]
    return "\n".join(kept).rstrip() + "\n"


def with_solutions(instructor: dict, student: dict) -> dict:
    """The student copy with each exercise cell followed by its folded solution.

    An exercise cell is a code cell whose student source differs from the
    instructor's (``make_student_notebook`` keeps every cell, in order).
    """
    if len(instructor["cells"]) != len(student["cells"]):
        raise ValueError("the student copy does not have the notebook's cells")
    cells = []
    for theirs, ours in zip(instructor["cells"], student["cells"], strict=True):
        cells.append(ours)
        if ours["cell_type"] == "code" and _source(theirs) != _source(ours):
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


def freeze_widgets(notebook) -> int:
    """Replace every widget output by what it showed; return how many there were."""
    models = _models(notebook)
    count = 0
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
            shown = _static_html(models, view["model_id"])
            if shown is None:
                continue
            is_explorer = any(
                m.get("model_name") == "ImageModel"
                for m in _walk(models, view["model_id"], set())
            )
            note = f'<p class="rlcourse-launch-note">{LAUNCH_NOTE}</p>\n'
            body = (note if is_explorer else "") + shown
            frozen = f'<div class="rlcourse-frozen-widget">{body}</div>'
            outputs.append(
                nbformat.v4.new_output("display_data", data={"text/html": frozen})
            )
        cell.outputs = outputs
    notebook.metadata.pop("widgets", None)
    return count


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


def execute(notebook, workdir: Path) -> float:
    started = time.monotonic()
    client = NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}},
        store_widget_state=True,
    )
    client.execute()
    return time.monotonic() - started


def prepare(source_dir: Path, out: Path, solutions: bool) -> list[tuple[str, str, str]]:
    """Write the executed pages into ``out``; return (name, title, summary) per page."""
    pages = []
    for path in sorted(source_dir.glob("*.ipynb")):
        instructor = json.loads(path.read_text(encoding="utf-8"))
        student = make_student_notebook(instructor)
        notebook = nbformat.reads(json.dumps(student), as_version=4)
        with tempfile.TemporaryDirectory() as workdir:
            seconds = execute(notebook, Path(workdir))
        frozen = freeze_widgets(notebook)
        if solutions:  # after the run: the outputs stay the student's
            notebook = nbformat.from_dict(with_solutions(instructor, notebook))
        nbformat.write(notebook, out / path.name)
        pages.append((path.stem, *_title_and_summary(instructor)))
        print(f"{path.name}: executed in {seconds:.1f} s, {frozen} widget outputs")
    return pages


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdir", type=Path, help="where the HTML site goes")
    parser.add_argument(
        "--solutions",
        action="store_true",
        help="add each exercise's solution, folded behind a toggle",
    )
    parser.add_argument("--notebooks", type=Path, default=ROOT / "notebooks")
    args = parser.parse_args(argv)
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="rlcourse-site-") as tmp:
        source = Path(tmp) / "source"
        source.mkdir()
        pages = prepare(args.notebooks, source, args.solutions)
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
    print(f"site written to {args.outdir} in {time.monotonic() - started:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
