"""Student copies: the transformation, and the real notebooks' copies executed.

The generated copies of the course notebooks are run top to bottom on a fresh
kernel of this interpreter (as ``--nbval-current-env`` does): every cell must
run, and each exercise's check must print its one "not written yet" line
instead of a traceback.
"""

from __future__ import annotations

import ast
import contextlib
import io
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from rlcourse.teaching.student import (
    BEGIN_SOLUTION,
    add_nbgrader_metadata,
    count_exercises,
    main,
    make_student_notebook,
    make_student_source,
    nbgrader_metadata,
    write_student_copies,
)

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT_S = 300
NOT_WRITTEN = "is not written yet"


# ---------------------------------------------------------------------------
# make_student_source
# ---------------------------------------------------------------------------


def test_region_becomes_a_stub_with_the_hint_as_message():
    source = (
        "import numpy as np\n"
        "\n"
        "def td_target(reward, gamma, next_values, terminated):\n"
        '    """The TD target."""\n'
        "    ### BEGIN SOLUTION\n"
        "    # Bootstrap unless the transition is terminal.\n"
        "    if terminated:\n"
        "        return reward\n"
        "    return reward + gamma * np.max(next_values)\n"
        "    ### END SOLUTION\n"
        "\n"
        "print('defined')\n"
    )
    assert make_student_source(source) == (
        "import numpy as np\n"
        "\n"
        "def td_target(reward, gamma, next_values, terminated):\n"
        '    """The TD target."""\n'
        '    raise NotImplementedError("Exercise: Bootstrap unless the transition is '
        'terminal.")\n'
        "\n"
        "print('defined')\n"
    )


def test_without_a_hint_the_message_names_the_function():
    source = "def f(x):\n    ### BEGIN SOLUTION\n    return x\n    ### END SOLUTION\n"
    assert make_student_source(source) == (
        'def f(x):\n    raise NotImplementedError("Exercise: write the body of f()")\n'
    )


def test_a_comment_just_above_the_marker_is_the_hint():
    source = (
        "def f(x):\n"
        "    # Return x squared.\n"
        "    ### BEGIN SOLUTION\n"
        "    return x * x\n"
        "    ### END SOLUTION\n"
    )
    assert make_student_source(source) == (
        "def f(x):\n"
        "    # Return x squared.\n"
        '    raise NotImplementedError("Exercise: Return x squared.")\n'
    )


def test_indentation_is_kept_inside_nested_blocks_and_methods():
    source = (
        "class Agent:\n"
        "    def act(self, q_values):\n"
        "        if q_values is not None:\n"
        "            ### BEGIN SOLUTION\n"
        "            return int(q_values.argmax())\n"
        "            ### END SOLUTION\n"
        "        return 0\n"
    )
    student = make_student_source(source)
    assert student == (
        "class Agent:\n"
        "    def act(self, q_values):\n"
        "        if q_values is not None:\n"
        '            raise NotImplementedError("Exercise: write the body of act()")\n'
        "        return 0\n"
    )
    compile(student, "<student>", "exec")


def test_several_regions_and_multi_line_hints():
    source = (
        "def a():\n"
        "    ### BEGIN SOLUTION\n"
        "    # First line of the hint,\n"
        "    # second line.\n"
        "    return 1\n"
        "    ### END SOLUTION\n"
        "\n"
        "def b():\n"
        "    ### BEGIN SOLUTION\n"
        "    return 2\n"
        "    ### END SOLUTION"
    )
    student = make_student_source(source)
    assert count_exercises(source) == 2
    assert BEGIN_SOLUTION not in student
    assert "Exercise: First line of the hint, second line." in student
    assert student.endswith(
        'raise NotImplementedError("Exercise: write the body of b()")'
    )
    namespace: dict = {}
    exec(compile(student, "<student>", "exec"), namespace)
    for name in ("a", "b"):
        with pytest.raises(NotImplementedError, match="^Exercise: "):
            namespace[name]()


def test_quotes_and_backslashes_in_the_hint_give_valid_python():
    source = (
        "def f():\n"
        "    ### BEGIN SOLUTION\n"
        '    # Use "np.max", not \\n tricks.\n'
        "    return 0\n"
        "    ### END SOLUTION\n"
    )
    namespace: dict = {}
    exec(compile(make_student_source(source), "<student>", "exec"), namespace)
    with pytest.raises(NotImplementedError) as error:
        namespace["f"]()
    assert str(error.value) == 'Exercise: Use "np.max", not \\n tricks.'


def test_source_without_markers_is_unchanged():
    for source in ("", "x = 1", "x = 1\n", "# the solution begins here\n"):
        assert make_student_source(source) == source


@pytest.mark.parametrize(
    "begin, end",
    [
        ("#### BEGIN SOLUTION", "#### END SOLUTION"),
        ("# BEGIN SOLUTION", "# END SOLUTION"),
        ("BEGIN SOLUTION", "END SOLUTION"),
        ("### BEGIN SOLUTIONS", "### END SOLUTIONS"),  # nbgrader: a substring
        ("x = 1  # BEGIN SOLUTION here", "pass  # END SOLUTION"),
    ],
)
def test_any_line_holding_the_delimiter_is_a_marker_as_in_nbgrader(begin, end):
    source = f"def f():\n    {begin}\n    return 42\n    {end}\nprint(f)\n"
    student = make_student_source(source)
    assert "42" not in student and "SOLUTION" not in student
    assert student == (
        'def f():\n    raise NotImplementedError("Exercise: write the body of f()")\n'
        "print(f)\n"
    )


@pytest.mark.parametrize(
    "line",
    [
        "### Begin Solution",
        "### begin solution",
        "### BEGIN  SOLUTION",
        "### BEGIN_SOLUTION",
        "# End Solution",
        "### begin hidden tests",
    ],
)
def test_a_near_miss_marker_is_refused_with_its_line(line):
    source = f"def f():\n    {line}\n    return 42\n"
    with pytest.raises(ValueError, match=f"line 2: {re.escape(repr(line))} looks"):
        make_student_source(source)


def test_lines_are_split_on_newlines_only_as_nbgrader_does():
    # A line separator other than \n (here U+2028) does not end a line for
    # nbgrader, so the marker's line includes the text after it.
    source = "x = 1\n### BEGIN SOLUTION\u2028secret = 1\nhidden = 2\n### END SOLUTION\n"
    assert "secret" not in make_student_source(source)


def test_hidden_tests_are_removed():
    source = (
        "check(f)\n### BEGIN HIDDEN TESTS\nassert f(2) == 4\n### END HIDDEN TESTS\n"
    )
    assert make_student_source(source) == "check(f)\n"


HIDDEN_VARIANTS = [
    "check(f)\n### BEGIN HIDDEN TESTS\nassert f(2) == 4\n### END HIDDEN TESTS",
    "### BEGIN HIDDEN TESTS\nassert f(2) == 4\n### END HIDDEN TESTS\ncheck(f)\n",
    "a\n    ### BEGIN HIDDEN TESTS\n    b\n    ### END HIDDEN TESTS\n\nc",
    "x = 1  # BEGIN HIDDEN TESTS, inline\ny = 2\nz = 3  # END HIDDEN TESTS\n",
    "a\r\n### BEGIN HIDDEN TESTS\r\nb\r\n### END HIDDEN TESTS\r\nc\r\n",
    "def f():\n    ### BEGIN SOLUTION\n    return 2\n    ### END SOLUTION\n"
    "### BEGIN HIDDEN TESTS\nassert f() == 2\n### END HIDDEN TESTS",
]
#: What nbgrader's ClearHiddenTests leaves: it splits on "\n", drops every
#: line from the BEGIN line to the END line (both included) and joins on "\n".
HIDDEN_EXPECTED = [
    "check(f)",
    "check(f)\n",
    "a\n\nc",
    "",
    "a\r\nc\r\n",
    'def f():\n    raise NotImplementedError("Exercise: write the body of f()")',
]


@pytest.mark.parametrize(
    "source, expected", list(zip(HIDDEN_VARIANTS, HIDDEN_EXPECTED, strict=True))
)
def test_hidden_tests_are_removed_line_for_line_as_nbgrader_does(source, expected):
    assert make_student_source(source) == expected


@pytest.mark.parametrize("source", HIDDEN_VARIANTS)
def test_hidden_tests_agree_with_nbgrader_itself(source):
    nbformat = pytest.importorskip("nbformat")
    preprocessors = pytest.importorskip("nbgrader.preprocessors")
    cell = nbformat.v4.new_code_cell(source)
    preprocessors.ClearHiddenTests()._remove_hidden_test_region(cell)
    stub = 'raise NotImplementedError("Exercise: write the body of f()")'
    preprocessors.ClearSolutions(code_stub={"python": stub})._replace_solution_region(
        cell, "python"
    )
    assert make_student_source(source) == cell.source


@pytest.mark.parametrize(
    "line",
    [
        "### BEGIN HIDDEN TEST",
        "### Begin Hidden Tests",
        "### BEGIN  HIDDEN TESTS",
        "### BEGIN_HIDDEN_TESTS",
        "### END HIDDEN-TESTS",
    ],
)
def test_a_near_miss_hidden_tests_marker_is_refused(line):
    source = f"check(f)\n{line}\nassert f(2) == 4\n"
    with pytest.raises(ValueError, match=f"line 2: {re.escape(repr(line))} looks"):
        make_student_source(source)


@pytest.mark.parametrize(
    "source",
    [
        "### BEGIN HIDDEN TESTS\n### BEGIN SOLUTION\nx\n### END SOLUTION\n"
        "### END HIDDEN TESTS\n",
        "### BEGIN HIDDEN TESTS\nx\n",
        "x\n### END HIDDEN TESTS\n",
    ],
)
def test_unbalanced_or_mixed_hidden_tests_are_refused(source):
    with pytest.raises(ValueError, match="line"):
        make_student_source(source)


def test_markdown_region_becomes_your_answer_here():
    source = "**Why?**\n\n### BEGIN SOLUTION\nBecause.\n### END SOLUTION\n"
    assert make_student_source(source, cell_type="markdown") == (
        "**Why?**\n\nYOUR ANSWER HERE\n"
    )


@pytest.mark.parametrize(
    "source, message",
    [
        ("### BEGIN SOLUTION\nx = 1\n", "must be closed"),
        ("x = 1\n### END SOLUTION\n", "without a matching BEGIN"),
        (
            "### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION\n",
            "must be closed",
        ),
        ("### BEGIN SOLUTION\n### END HIDDEN TESTS\n", "line 2"),
    ],
)
def test_unbalanced_markers_are_refused_with_the_line(source, message):
    with pytest.raises(ValueError, match=message):
        make_student_source(source)


# ---------------------------------------------------------------------------
# Notebooks and the command line
# ---------------------------------------------------------------------------


def _notebook(*sources, outputs=True):
    cells = []
    for source in sources:
        cells.append(
            {
                "cell_type": "code",
                "id": f"cell-{len(cells)}",
                "metadata": {
                    "tags": ["keep"],
                    "execution": {"iopub.status.idle": "2026-01-01T00:00:00Z"},
                },
                "execution_count": 7 if outputs else None,
                "outputs": (
                    [{"output_type": "stream", "name": "stdout", "text": "old"}]
                    if outputs
                    else []
                ),
                "source": source.splitlines(keepends=True),
            }
        )
    cells.append(
        {"cell_type": "markdown", "id": "md", "metadata": {}, "source": ["# Title"]}
    )
    return {"nbformat": 4, "nbformat_minor": 5, "metadata": {"k": 1}, "cells": cells}


def test_notebook_copy_clears_outputs_keeps_the_rest_and_leaves_the_input_alone():
    notebook = _notebook(
        "def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION\n",
        "print(1)\n",
    )
    before = json.dumps(notebook, sort_keys=True)
    student = make_student_notebook(notebook)
    assert json.dumps(notebook, sort_keys=True) == before
    first, second, markdown = student["cells"]
    assert "NotImplementedError" in "".join(first["source"])
    assert "".join(second["source"]) == "print(1)\n"
    for cell in (first, second):
        assert cell["outputs"] == [] and cell["execution_count"] is None
        assert cell["metadata"] == {"tags": ["keep"]}
    assert markdown == notebook["cells"][2]
    assert student["metadata"]["k"] == 1
    assert student["metadata"]["rlcourse"]["student_copy"] is True
    assert [c["id"] for c in student["cells"]] == ["cell-0", "cell-1", "md"]


def test_write_student_copies_and_the_command(tmp_path, capsys):
    src = tmp_path / "notebooks"
    src.mkdir()
    notebook = _notebook(
        "def f():\n    ### BEGIN SOLUTION\n    pass\n    ### END SOLUTION\n"
    )
    (src / "01_a.ipynb").write_text(json.dumps(notebook))
    (src / "02_b.ipynb").write_text(json.dumps(_notebook("x = 1\n")))
    written = write_student_copies(src, tmp_path / "student")
    assert [p.name for p in written] == ["01_a.ipynb", "02_b.ipynb"]
    copy = json.loads(written[0].read_text())
    assert "NotImplementedError" in "".join(copy["cells"][0]["source"])

    assert main([str(src), str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "01_a.ipynb (1 exercise)" in printed
    assert "02_b.ipynb (0 exercises)" in printed
    assert (tmp_path / "out" / "02_b.ipynb").exists()


def test_refuses_to_overwrite_the_solutions(tmp_path):
    (tmp_path / "a.ipynb").write_text(json.dumps(_notebook("x = 1\n")))
    with pytest.raises(ValueError, match="overwrite the solutions"):
        write_student_copies(tmp_path, tmp_path)
    assert main([str(tmp_path), str(tmp_path)]) == 1


def test_raw_cells_and_attachments_inside_solutions_do_not_leak():
    image = {"image/png": "c2VjcmV0"}
    notebook = {
        "nbformat": 4,
        "nbformat_minor": 5,
        "metadata": {},
        "cells": [
            {
                "cell_type": "raw",
                "id": "r",
                "metadata": {},
                "source": [
                    "### BEGIN SOLUTION\n",
                    "the answer is 42\n",
                    "### END SOLUTION",
                ],
            },
            {
                "cell_type": "markdown",
                "id": "m",
                "metadata": {},
                "attachments": {"answer.png": image, "figure.png": image},
                "source": [
                    "![figure](attachment:figure.png)\n",
                    "### BEGIN SOLUTION\n",
                    "![answer](attachment:answer.png)\n",
                    "### END SOLUTION\n",
                ],
            },
        ],
    }
    raw, markdown = make_student_notebook(notebook)["cells"]
    assert "".join(raw["source"]) == "YOUR ANSWER HERE"
    assert list(markdown["attachments"]) == ["figure.png"]
    assert "answer" not in "".join(markdown["source"])


def test_an_attachment_is_kept_only_when_a_kept_reference_names_it_exactly():
    image = {"image/png": "c2VjcmV0"}
    cell = {
        "cell_type": "markdown",
        "id": "m",
        "metadata": {},
        # "attachment:answer.png.small.png" contains "attachment:answer.png".
        "attachments": {"answer.png": image, "answer.png.small.png": image},
        "source": [
            "![hint](attachment:answer.png.small.png)\n",
            "### BEGIN SOLUTION\n",
            "![answer](attachment:answer.png)\n",
            "### END SOLUTION\n",
        ],
    }
    (markdown,) = make_student_notebook({"metadata": {}, "cells": [cell]})["cells"]
    assert list(markdown["attachments"]) == ["answer.png.small.png"]


def test_the_notebooks_widget_state_is_dropped():
    notebook = _notebook("x = 1\n")
    state = {"application/vnd.jupyter.widget-state+json": {"state": {"42": {}}}}
    notebook["metadata"]["widgets"] = state
    student = make_student_notebook(notebook)
    assert "widgets" not in student["metadata"]
    assert student["metadata"]["k"] == 1
    assert notebook["metadata"]["widgets"] == state  # the input is not modified


def _one_line_error(capsys, *names):
    error = capsys.readouterr().err
    assert "Traceback" not in error
    assert error.startswith("error: ") and error.count("\n") == 1, error
    for name in names:
        assert name in error, error
    return error


def test_a_destination_that_is_a_file_is_a_one_line_error(tmp_path, capsys):
    src = tmp_path / "notebooks"
    src.mkdir()
    (src / "a.ipynb").write_text(json.dumps(_notebook("x = 1\n")))
    (tmp_path / "out").write_text("not a folder")
    assert main([str(src), str(tmp_path / "out")]) == 1
    _one_line_error(capsys, str(tmp_path / "out"), "not a folder")


@pytest.mark.parametrize(
    "text, says",
    [
        ("{not json", "JSON"),
        ("[1, 2]", "not a notebook"),
        ("{}", "not a notebook"),
        (
            json.dumps(
                {
                    "nbformat": 4,
                    "nbformat_minor": 5,
                    "metadata": {},
                    "cells": [
                        {
                            "cell_type": "code",
                            "id": "c",
                            "metadata": {},
                            "execution_count": None,
                            "outputs": [],
                            "source": None,
                        }
                    ],
                }
            ),
            "cells/0/source",
        ),
    ],
    ids=["bad-json", "a-list", "empty-object", "source-null"],
)
def test_a_broken_source_notebook_is_a_one_line_error(tmp_path, capsys, text, says):
    src = tmp_path / "notebooks"
    src.mkdir()
    (src / "a.ipynb").write_text(text)
    assert main([str(src), str(tmp_path / "out")]) == 1
    _one_line_error(capsys, str(src / "a.ipynb"), says)
    assert not (tmp_path / "out").exists()
    capsys.readouterr()
    assert main(["--nbgrader-metadata", str(src / "a.ipynb")]) == 1
    _one_line_error(capsys, str(src / "a.ipynb"), says)
    assert (src / "a.ipynb").read_text() == text


def test_a_solution_cell_without_markers_becomes_a_stub_as_in_nbgrader():
    cell = {
        "cell_type": "code",
        "id": "s",
        "metadata": {"nbgrader": {"solution": True, "grade_id": "s"}},
        "execution_count": None,
        "outputs": [],
        "source": ["x = 42\n"],
    }
    student = make_student_notebook({"metadata": {}, "cells": [cell]})
    assert "42" not in "".join(student["cells"][0]["source"])


def _instructor_and_student_folders(tmp_path):
    src = tmp_path / "notebooks"
    src.mkdir()
    solution = "def f():\n    ### BEGIN SOLUTION\n    return 42\n    ### END SOLUTION\n"
    (src / "01_a.ipynb").write_text(json.dumps(_notebook(solution)))
    assert main([str(src), str(tmp_path / "student")]) == 0
    return src, tmp_path / "student"


def test_swapped_folders_are_refused_and_the_solutions_survive(tmp_path, capsys):
    src, student = _instructor_and_student_folders(tmp_path)
    before = (src / "01_a.ipynb").read_bytes()
    capsys.readouterr()
    assert main([str(student), str(src)]) == 1
    error = capsys.readouterr().err
    assert "holds solution markers" in error
    assert "SRC_DIR first (the instructor's notebooks" in error
    assert "python -m rlcourse.teaching.student notebooks student" in error
    assert (src / "01_a.ipynb").read_bytes() == before


def _edit_the_code(copy: Path) -> None:
    work = json.loads(copy.read_text())
    work["cells"][0]["source"] = ["def f():\n", "    return 41 + 1\n"]
    copy.write_text(json.dumps(work))


def _run_a_cell(copy: Path) -> None:
    work = json.loads(copy.read_text())
    work["cells"][0]["outputs"] = [
        {"output_type": "stream", "name": "stdout", "text": ["my output\n"]}
    ]
    copy.write_text(json.dumps(work, indent=1))


def _write_another_notebook(copy: Path) -> None:
    copy.write_text(json.dumps(_notebook("my own notes = 1\n", outputs=False)))


@pytest.mark.parametrize(
    "change", [_edit_the_code, _run_a_cell, _write_another_notebook]
)
@pytest.mark.parametrize("source_newer", [False, True])
def test_a_copy_that_differs_from_what_was_written_is_never_overwritten(
    tmp_path, capsys, change, source_newer
):
    src, student = _instructor_and_student_folders(tmp_path)
    copy = student / "01_a.ipynb"
    change(copy)
    if source_newer:  # an edit, a git pull or a touch of the instructor's notebook
        later = copy.stat().st_mtime + 10
        os.utime(src / "01_a.ipynb", (later, later))
    before = copy.read_bytes()
    with pytest.raises(ValueError, match="01_a.ipynb.*--force"):
        write_student_copies(src, student)
    capsys.readouterr()
    assert main([str(src), str(student)]) == 1
    error = capsys.readouterr().err
    assert str(copy) in error and "--force" in error
    assert copy.read_bytes() == before
    # --force overwrites it, as asked.
    assert main([str(src), str(student), "--force"]) == 0
    assert copy.read_bytes() != before
    assert "raise NotImplementedError" in copy.read_text()


def test_an_untouched_copy_is_rewritten_however_new_and_however_formatted(tmp_path):
    src, student = _instructor_and_student_folders(tmp_path)
    copy = student / "01_a.ipynb"
    os.utime(copy, (copy.stat().st_mtime + 100,) * 2)  # newer than its source
    assert main([str(src), str(student)]) == 0
    # Re-serialised (other indentation, key order): the same content.
    copy.write_text(json.dumps(json.loads(copy.read_text()), indent=4, sort_keys=False))
    assert write_student_copies(src, student) == [copy]


def test_force_never_writes_over_the_solutions(tmp_path, capsys):
    src, student = _instructor_and_student_folders(tmp_path)
    before = (src / "01_a.ipynb").read_bytes()
    assert main([str(student), str(src), "--force"]) == 1
    assert "holds solution markers" in capsys.readouterr().err
    assert (src / "01_a.ipynb").read_bytes() == before


def test_force_is_in_the_help(capsys):
    assert main(["--help"]) == 0
    assert "--force" in capsys.readouterr().out


def test_a_refusal_writes_nothing(tmp_path):
    src, student = _instructor_and_student_folders(tmp_path)
    (src / "02_b.ipynb").write_text(json.dumps(_notebook("x = 1\n")))
    (student / "02_b.ipynb").write_text(
        json.dumps(_notebook("### BEGIN SOLUTION\nx\n### END SOLUTION\n"))
    )
    listing = sorted((p.name, p.read_bytes()) for p in student.iterdir())
    with pytest.raises(ValueError, match="02_b.ipynb holds solution markers"):
        write_student_copies(src, student)
    assert sorted((p.name, p.read_bytes()) for p in student.iterdir()) == listing


def test_missing_source_folder(tmp_path, capsys):
    assert main([str(tmp_path / "nope"), str(tmp_path / "out")]) == 1
    assert "is not a folder" in capsys.readouterr().err


# ---------------------------------------------------------------------------
# The real notebooks
# ---------------------------------------------------------------------------

needs_notebooks = pytest.mark.skipif(
    not NOTEBOOKS, reason="notebooks/ has no notebooks yet"
)


@needs_notebooks
def test_every_notebook_has_exercises_and_its_copy_has_no_solutions(tmp_path):
    written = write_student_copies(ROOT / "notebooks", tmp_path)
    assert len(written) == len(NOTEBOOKS)
    for original, copy in zip(NOTEBOOKS, written, strict=True):
        source = json.loads(original.read_text(encoding="utf-8"))
        student = json.loads(copy.read_text(encoding="utf-8"))
        n_exercises = sum(
            count_exercises("".join(c["source"])) for c in source["cells"]
        )
        assert n_exercises >= 1, f"{original.name} has no exercise"
        text = json.dumps(student)
        assert "BEGIN SOLUTION" not in text and "END SOLUTION" not in text
        assert text.count("raise NotImplementedError(") >= n_exercises
        assert len(student["cells"]) == len(source["cells"])
        for old, new in zip(source["cells"], student["cells"], strict=True):
            kept = "".join(old["source"])
            if BEGIN_SOLUTION not in kept and "BEGIN HIDDEN TESTS" not in kept:
                assert new["source"] == old["source"] or (
                    "".join(new["source"]) == "".join(old["source"])
                )


def _current_env_kernel():
    """A kernel manager for this interpreter, as nbval's --nbval-current-env."""
    import ipykernel.kernelspec
    from jupyter_client.kernelspec import KernelSpecManager
    from jupyter_client.manager import KernelManager

    class CurrentEnv(KernelSpecManager):
        def get_kernel_spec(self, kernel_name):
            return self.kernel_spec_class(
                resource_dir=ipykernel.kernelspec.RESOURCES,
                **ipykernel.kernelspec.get_kernel_dict(),
            )

    return KernelManager(kernel_name="current-env", kernel_spec_manager=CurrentEnv())


def _checks(name: str, source: str) -> bool:
    """Whether ``source`` passes the function ``name`` to an exercise check."""
    return re.search(rf"check_\w+\(\s*{re.escape(name)}\b", source) is not None


def _stream_text(cell) -> str:
    return "".join(
        output.get("text", "")
        for output in cell.get("outputs", [])
        if output.get("output_type") == "stream"
    )


@pytest.mark.slow
@needs_notebooks
@pytest.mark.skipif(
    os.environ.get("RLCOURSE_BROWSER_TEST") == "1"
    and os.environ.get("RLCOURSE_BROWSER_STUDENT") == "1",
    reason="the browser pass runs the student copies in JupyterLab and checks the "
    "same 'not written yet' lines (tests/browser/test_jupyterlab.py)",
)
@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda path: path.stem)
def test_student_copy_runs_and_every_check_says_not_written_yet(notebook, tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    assert sys.executable  # the kernel runs this interpreter

    source = json.loads(notebook.read_text(encoding="utf-8"))
    n_exercises = sum(count_exercises("".join(c["source"])) for c in source["cells"])
    (tmp_path / "notebooks").mkdir()
    (copy,) = write_student_copies(
        _single(notebook, tmp_path / "src"), tmp_path / "notebooks"
    )
    nb = nbformat.read(copy, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        km=_current_env_kernel(),
        timeout=CELL_TIMEOUT_S,
        allow_errors=False,
        resources={"metadata": {"path": str(tmp_path / "notebooks")}},
    )
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as error:
        pytest.fail(f"a cell of the student copy of {notebook.name} failed:\n{error}")

    names = _exercise_functions(source)
    assert len(names) >= n_exercises, (notebook.name, names)
    calls = re.compile(r"check_\w+\(\s*(" + "|".join(map(re.escape, names)) + r")\b")
    check_cells = [
        cell
        for cell in nb.cells
        if cell.cell_type == "code" and calls.search(cell.source)
    ]
    # An ungraded exercise (04's my_grid) has no check: the cell that calls it
    # must say it is not written yet.
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    unchecked = [n for n in names if not any(_checks(n, c.source) for c in code)]
    for name in unchecked:
        callers = [
            c
            for c in code
            if re.search(rf"\b{name}\(", c.source) and f"def {name}(" not in c.source
        ]
        assert any(NOT_WRITTEN in _stream_text(c) for c in callers), (
            f"{notebook.name}: {name} has no check, and no cell calling it says "
            f"'{NOT_WRITTEN}'"
        )
    assert len(check_cells) >= n_exercises - len(unchecked), (
        f"{notebook.name}: {n_exercises} exercises but {len(check_cells)} check cells"
    )
    said = [_stream_text(cell) for cell in check_cells]
    for cell, text in zip(check_cells, said, strict=True):
        assert NOT_WRITTEN in text, (
            f"{notebook.name}: the check cell {cell.source!r} printed {text!r}, "
            f"not a '{NOT_WRITTEN}' line"
        )
        assert "Traceback" not in text
    total = sum(text.count(NOT_WRITTEN) for text in said)
    assert total >= n_exercises - len(unchecked), (notebook.name, said)


def _single(notebook: Path, folder: Path) -> Path:
    """A folder holding only ``notebook`` (write_student_copies takes folders)."""
    folder.mkdir()
    (folder / notebook.name).write_bytes(notebook.read_bytes())
    return folder


def _exercise_functions(notebook: dict) -> list[str]:
    """Names of the functions whose bodies hold a solution region."""
    names = []
    for cell in notebook["cells"]:
        source = "".join(cell["source"])
        if cell["cell_type"] != "code" or BEGIN_SOLUTION not in source:
            continue
        lines = source.splitlines()
        markers = [i + 1 for i, line in enumerate(lines) if BEGIN_SOLUTION in line]
        # IPython magics are not Python: keep their lines (and so the numbers).
        code = [
            line[: len(line) - len(line.lstrip())] + "pass"
            if line.lstrip().startswith(("%", "!"))
            else line
            for line in lines
        ]
        tree = ast.parse("\n".join(code))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if any(node.lineno < m <= node.end_lineno for m in markers):
                    names.append(node.name)
    return names


# ---------------------------------------------------------------------------
# nbgrader metadata
# ---------------------------------------------------------------------------


def test_nbgrader_metadata_marks_solutions_and_checks():
    notebook = _notebook(
        "def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION\n",
        "checks.check_q_update(f)\n",
        "print('no metadata here')\n",
        "def f():\n    ### BEGIN SOLUTION\n    return 2\n    ### END SOLUTION\n",
    )
    notebook["cells"][2]["metadata"]["nbgrader"] = {"grade": True}  # stale
    meta = nbgrader_metadata(notebook)
    assert meta["cell-0"]["solution"] and not meta["cell-0"]["grade"]
    assert meta["cell-0"]["grade_id"] == "f" and meta["cell-3"]["grade_id"] == "f_2"
    check = meta["cell-1"]
    assert check["grade"] and check["locked"] and check["points"] == 1
    assert check["grade_id"] == "test_f" and not check["solution"]
    assert "cell-2" not in meta
    marked = add_nbgrader_metadata(notebook)
    assert "nbgrader" not in marked["cells"][2]["metadata"]
    assert [c["source"] for c in marked["cells"]] == [
        c["source"] for c in notebook["cells"]
    ]


@pytest.mark.parametrize(
    "source",
    [
        "checks.check_q_update(q_update)\n",
        "check_q_update(q_update)\n",
        "rlcourse.checks.check_q_update(q_update)\n",
        "%matplotlib inline\nchecks.check_q_update(q_update)  # graded\n",
        "assert checks.check_q_update(q_update)\n",
        "assert checks.check_q_update(q_update) is None\n",
        "result = checks.check_q_update(q_update)\n",
        "checks.check_q_update(q_update)\n### BEGIN HIDDEN TESTS\n"
        "assert q_update is not None\n### END HIDDEN TESTS\n",
    ],
)
def test_a_top_level_call_of_a_known_check_makes_a_test_cell(source):
    meta = nbgrader_metadata(_notebook(source))
    assert meta["cell-0"]["grade"] and meta["cell-0"]["locked"]
    assert meta["cell-0"]["grade_id"] == "test_q_update"


@pytest.mark.parametrize(
    "source",
    [
        "# later: check_q_update(q_update)\n",
        "note = 'call check_q_update(q_update) when done'\n",
        '"""checks.check_q_update(q_update)"""\n',
        "def check_mine(f):\n    return True\n",
        "check_mine(q_update)\n",
        "checks.check_mine(q_update)\n",
        "def later():\n    checks.check_q_update(q_update)\n",
        "if False:\n    checks.check_q_update(q_update)\n",
        "later = lambda: checks.check_q_update(q_update)\n",
        "print(checks.check_q_update)\n",
        "checks.check_q_update(q_update\n",  # a syntax error: not a test cell
        "!pip install rlcourse\n%time x = 1\n",
    ],
)
def test_a_mention_of_a_check_is_not_a_test_cell(source):
    assert nbgrader_metadata(_notebook(source)) == {}


def test_a_hidden_tests_region_makes_a_test_cell_as_nbgrader_requires():
    source = "### BEGIN HIDDEN TESTS\nassert f(2) == 4\n### END HIDDEN TESTS\n"
    meta = nbgrader_metadata(_notebook(source))
    assert meta["cell-0"]["grade"] and not meta["cell-0"]["solution"]


def _marked(path: Path) -> dict:
    return json.loads(path.read_text())["cells"][1]["metadata"]["nbgrader"]


def test_nbgrader_metadata_keeps_the_files_mode(tmp_path, capsys):
    path = tmp_path / "01_a.ipynb"
    solution = "def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION\n"
    path.write_text(json.dumps(_notebook(solution, "checks.check_q_update(f)\n")))
    path.chmod(0o600)
    assert main(["--nbgrader-metadata", str(path)]) == 0
    assert path.stat().st_mode & 0o777 == 0o600
    assert _marked(path)["grade"]


def test_nbgrader_metadata_writes_through_a_symlink(tmp_path):
    real = tmp_path / "real" / "01_a.ipynb"
    real.parent.mkdir()
    real.write_text(json.dumps(_notebook("checks.check_q_update(f)\n", "x\n")))
    link = tmp_path / "01_a.ipynb"
    link.symlink_to(real)
    notebook = json.loads(real.read_text())
    notebook["cells"].insert(0, notebook["cells"].pop())
    real.write_text(json.dumps(notebook))
    assert main(["--nbgrader-metadata", str(link)]) == 0
    assert link.is_symlink() and link.resolve() == real
    assert _marked(real)["grade_id"] == "test_f"


def test_nbgrader_metadata_without_files_is_a_usage_error(capsys):
    assert main(["--nbgrader-metadata"]) == 2
    error = capsys.readouterr().err
    assert error.startswith("usage:") and "--nbgrader-metadata" in error


def test_nbgrader_metadata_of_a_missing_file_is_a_one_line_error(tmp_path, capsys):
    assert main(["--nbgrader-metadata", str(tmp_path / "nope.ipynb")]) == 1
    _one_line_error(capsys, str(tmp_path / "nope.ipynb"))


def _command(*args, cwd):
    """``python -m rlcourse.teaching.student ARGS`` in ``cwd``: its exit status
    and output, from its ``main`` in this process (``tests/test_ci.py`` runs
    the command itself, as an instructor would)."""
    from rlcourse.teaching.student import main

    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(arg) for arg in args])
            except SystemExit as stop:  # argparse's usage errors
                code = stop.code if isinstance(stop.code, int) else 1
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def _tree(folder: Path) -> dict:
    """Every path under ``folder`` (links not followed), with its bytes."""
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
        if not p.is_symlink()
    }


def test_the_command_writes_nothing_through_a_dangling_symlink(tmp_path):
    src, dest, elsewhere = tmp_path / "notebooks", tmp_path / "student", tmp_path / "x"
    for folder in (src, dest, elsewhere):
        folder.mkdir()
    for name in ("01_a.ipynb", "02_b.ipynb"):
        (src / name).write_text(json.dumps(_notebook("x = 1\n")))
    # A link where a copy goes, naming a file that does not exist (such as
    # /etc/profile.d/x.sh): writing the copy would create that file.
    (dest / "02_b.ipynb").symlink_to(elsewhere / "x.sh")
    run = _command(src, dest, cwd=tmp_path)
    assert run.returncode == 1 and run.stdout == ""
    assert run.stderr.startswith("error: the target ") and run.stderr.count("\n") == 1
    assert f"is a symbolic link to '{elsewhere / 'x.sh'}', which does not exist" in (
        run.stderr
    )
    assert not os.path.lexists(elsewhere / "x.sh") and _tree(elsewhere) == {}
    assert sorted(os.listdir(dest)) == ["02_b.ipynb"]  # 01_a not written either
    assert (dest / "02_b.ipynb").is_symlink()
    # The force flag does not write through it either.
    assert _command(src, dest, "--force", cwd=tmp_path).returncode == 1
    assert not os.path.lexists(elsewhere / "x.sh")


def test_a_destination_folder_that_is_a_dangling_symlink_is_refused(tmp_path):
    src = tmp_path / "notebooks"
    src.mkdir()
    (src / "01_a.ipynb").write_text(json.dumps(_notebook("x = 1\n")))
    (tmp_path / "student").symlink_to(tmp_path / "nowhere")
    with pytest.raises(
        ValueError, match=r"dest_dir .* is a symbolic link to .*nowhere"
    ):
        write_student_copies(src, tmp_path / "student")
    assert not os.path.lexists(tmp_path / "nowhere")


def test_a_fifo_in_place_of_a_copy_is_refused_not_read_forever(tmp_path):
    src, dest = tmp_path / "notebooks", tmp_path / "student"
    src.mkdir(), dest.mkdir()
    (src / "01_a.ipynb").write_text(json.dumps(_notebook("x = 1\n")))
    os.mkfifo(dest / "01_a.ipynb")
    run = _command(src, dest, cwd=tmp_path)  # used to block on the FIFO
    assert run.returncode == 1
    assert "it is not a regular file but a FIFO (named pipe)" in run.stderr
    assert not (dest / "01_a.ipynb").is_file()


def test_nbgrader_metadata_with_a_stray_argument_writes_nothing(tmp_path):
    path = tmp_path / "01_a.ipynb"
    solution = "def f():\n    ### BEGIN SOLUTION\n    return 1\n    ### END SOLUTION\n"
    path.write_text(json.dumps(_notebook(solution, "checks.check_q_update(f)\n")))
    before = path.read_bytes()
    run = _command("--nbgrader-metadata", path.name, "extra", cwd=tmp_path)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.startswith("usage:")
    assert "takes notebooks (NAME.ipynb) only, got 'extra'; nothing was written" in (
        run.stderr
    )
    assert path.read_bytes() == before
    # A second notebook that cannot be read: the first is not written either.
    run = _command("--nbgrader-metadata", path.name, "missing.ipynb", cwd=tmp_path)
    assert run.returncode == 1 and run.stdout == ""
    assert run.stderr == "error: missing.ipynb: No such file or directory\n"
    assert path.read_bytes() == before
    # Both readable: both written.
    other = tmp_path / "02_b.ipynb"
    other.write_bytes(before)
    run = _command("--nbgrader-metadata", path.name, other.name, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert _marked(path)["grade"] and _marked(other)["grade"]


@needs_notebooks
@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda path: path.stem)
def test_committed_notebooks_carry_the_derived_nbgrader_metadata(notebook):
    source = json.loads(notebook.read_text(encoding="utf-8"))
    wanted = nbgrader_metadata(source)
    found = {
        cell.get("id"): cell["metadata"]["nbgrader"]
        for cell in source["cells"]
        if "nbgrader" in cell.get("metadata", {})
    }
    assert found == wanted, (
        f"{notebook.name}: the nbgrader metadata is not what the markers and "
        f"checks give; run: flock /tmp/team/nb.lock .venv/bin/python -m "
        f"rlcourse.teaching.student --nbgrader-metadata {notebook.relative_to(ROOT)}"
    )
    assert any(m["solution"] for m in wanted.values())
    assert any(m["grade"] and not m["solution"] for m in wanted.values())
