"""Student copies of the notebooks: the same notebooks with the exercises blank.

The instructor's notebooks hold the solutions between nbgrader-style markers,
inside the body of the function the student is asked to write::

    def q_update(q, state, action, reward, next_state, terminated, alpha, gamma):
        ### BEGIN SOLUTION
        # Compute the TD target, then move q[state, action] towards it.
        target = ...
        ### END SOLUTION

In the student copy that region becomes a stub, with the same indentation::

    def q_update(q, state, action, reward, next_state, terminated, alpha, gamma):
        # Compute the TD target, then move q[state, action] towards it.
        raise NotImplementedError("Exercise: Compute the TD target, then ...")

The stub's text is the comment right after ``### BEGIN SOLUTION`` when there
is one (the comment stays, as the exercise's instructions), else the comment
right above the marker, and otherwise names the enclosing function. Everything
else is unchanged, except that outputs are cleared and ``### BEGIN HIDDEN
TESTS`` ... ``### END HIDDEN TESTS`` regions are removed. Markdown cells may
hold a solution region too; it becomes ``YOUR ANSWER HERE``, as in nbgrader.
The markers are nbgrader's own, so an instructor who grades with nbgrader can
use the notebooks as they are.

Write the copies from the command line (default: ``notebooks/`` to
``student/``)::

    python -m rlcourse.student [SRC_DIR] [DEST_DIR]
"""

from __future__ import annotations

import copy
import json
import re
import sys
from pathlib import Path

BEGIN_SOLUTION = "### BEGIN SOLUTION"
END_SOLUTION = "### END SOLUTION"
BEGIN_HIDDEN_TESTS = "### BEGIN HIDDEN TESTS"
END_HIDDEN_TESTS = "### END HIDDEN TESTS"
MARKDOWN_STUB = "YOUR ANSWER HERE"

_DEF = re.compile(r"^(\s*)(?:async\s+)?def\s+([A-Za-z_]\w*)\s*\(")


def _marker(line: str) -> str | None:
    """Return the marker on ``line`` (one of the four constants), or None."""
    stripped = line.strip()
    for marker in (BEGIN_SOLUTION, END_SOLUTION, BEGIN_HIDDEN_TESTS, END_HIDDEN_TESTS):
        if stripped == marker:
            return marker
    return None


def _indent(line: str) -> str:
    return line[: len(line) - len(line.lstrip())]


def _python_string(text: str) -> str:
    """Quote ``text`` as a Python string literal, with double quotes if simple."""
    if '"' not in text and "\\" not in text and text.isprintable():
        return f'"{text}"'
    return repr(text)


def _comment_text(lines: list[str]) -> str:
    return " ".join(line.strip().lstrip("#").strip() for line in lines).strip()


def _exercise_text(hint_lines: list[str], before: list[str], begin_indent: str) -> str:
    """The stub's message: the hint comment, else the enclosing function's name.

    The hint is the comment right after ``### BEGIN SOLUTION``; failing that,
    the comment right above it (at the same indentation).
    """
    hint = _comment_text(hint_lines)
    if hint:
        return hint
    above: list[str] = []
    for line in reversed(before):
        if _indent(line) != begin_indent or not line.strip().startswith("#"):
            break
        above.insert(0, line)
    hint = _comment_text(above)
    if hint:
        return hint
    for line in reversed(before):
        match = _DEF.match(line)
        if match and len(match.group(1)) < len(begin_indent):
            return f"write the body of {match.group(2)}()"
    return "write the code for this cell"


def make_student_source(source: str, *, cell_type: str = "code") -> str:
    """Replace each solution region of one cell's source by a stub.

    A code cell's region (the ``### BEGIN SOLUTION`` and ``### END SOLUTION``
    lines and everything between them) becomes
    ``raise NotImplementedError("Exercise: ...")`` at the marker's indentation,
    after the hint comment that followed ``### BEGIN SOLUTION``, if any (the
    message is that comment, else the comment just above the marker, else the
    enclosing function's name). A
    markdown cell's region becomes ``YOUR ANSWER HERE``. Hidden-test regions
    are removed with their markers. Every other line is kept as it is.

    Args:
        source: The cell's source text.
        cell_type: ``"code"`` or ``"markdown"``.

    Returns:
        The student version of the source (the same text if it has no markers).

    Raises:
        ValueError: If the markers are unbalanced or nested; the message gives
            the line number.

    Example:
        >>> solution = '''def double(x):
        ...     ### BEGIN SOLUTION
        ...     # Return twice x.
        ...     return 2 * x
        ...     ### END SOLUTION
        ... '''
        >>> print(make_student_source(solution))
        def double(x):
            # Return twice x.
            raise NotImplementedError("Exercise: Return twice x.")
        <BLANKLINE>
        >>> print(make_student_source('''def half(x):
        ...     ### BEGIN SOLUTION
        ...     return x / 2
        ...     ### END SOLUTION'''))
        def half(x):
            raise NotImplementedError("Exercise: write the body of half()")
    """
    lines = source.splitlines(keepends=True)
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        marker = _marker(line)
        if marker is None:
            out.append(line)
            i += 1
            continue
        if marker in (END_SOLUTION, END_HIDDEN_TESTS):
            raise ValueError(f"line {i + 1}: {marker!r} without a matching BEGIN")
        end_marker = END_SOLUTION if marker == BEGIN_SOLUTION else END_HIDDEN_TESTS
        j = i + 1
        while j < len(lines) and _marker(lines[j]) is None:
            j += 1
        if j == len(lines) or _marker(lines[j]) != end_marker:
            found = "the end of the cell" if j == len(lines) else repr(lines[j].strip())
            raise ValueError(
                f"line {i + 1}: {marker!r} must be closed by {end_marker!r} "
                f"before any other marker, found {found} (line {j + 1})"
            )
        # A stub ends with a newline if the region's last line did.
        newline = "\n" if lines[j].endswith("\n") else ""
        if marker == BEGIN_SOLUTION and cell_type == "markdown":
            out.append(_indent(line) + MARKDOWN_STUB + newline)
        elif marker == BEGIN_SOLUTION:
            indent = _indent(line)
            body = lines[i + 1 : j]
            hints: list[str] = []
            for body_line in body:
                if not body_line.strip().startswith("#"):
                    break
                hints.append(body_line)
            text = _exercise_text(hints, out, indent)
            out.extend(h if h.endswith("\n") else h + "\n" for h in hints)
            stub = f"raise NotImplementedError({_python_string('Exercise: ' + text)})"
            out.append(indent + stub + newline)
        i = j + 1
    return "".join(out)


def count_exercises(source: str) -> int:
    """Count the solution regions in one cell's source.

    Example:
        >>> count_exercises("x = 1\\n### BEGIN SOLUTION\\nx = 2\\n### END SOLUTION\\n")
        1
    """
    return sum(_marker(line) == BEGIN_SOLUTION for line in source.splitlines())


def _cell_source(cell: dict) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def make_student_notebook(notebook: dict) -> dict:
    """Return the student copy of a notebook given as its JSON dict (nbformat 4).

    Solution regions become stubs (see :func:`make_student_source`), code
    outputs and execution counts are cleared, and everything else (cell ids,
    metadata, tags, markdown) is kept. The input is not modified.

    Example:
        >>> nb = {"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": [
        ...     {"cell_type": "code", "metadata": {}, "execution_count": 3,
        ...      "outputs": [{"output_type": "stream", "name": "stdout",
        ...                   "text": "4"}],
        ...      "source": ["def f(x):\\n", "    ### BEGIN SOLUTION\\n",
        ...                 "    return x + 1\\n", "    ### END SOLUTION\\n"]}]}
        >>> cell = make_student_notebook(nb)["cells"][0]
        >>> print("".join(cell["source"]))
        def f(x):
            raise NotImplementedError("Exercise: write the body of f()")
        <BLANKLINE>
        >>> cell["outputs"], cell["execution_count"]
        ([], None)
    """
    student = copy.deepcopy(notebook)
    for cell in student.get("cells", []):
        cell_type = cell.get("cell_type")
        if cell_type in ("code", "markdown"):
            new = make_student_source(_cell_source(cell), cell_type=cell_type)
            cell["source"] = new.splitlines(keepends=True)
        if cell_type == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
            cell.get("metadata", {}).pop("execution", None)
    return student


def write_student_copies(
    src_dir: str | Path = "notebooks", dest_dir: str | Path = "student"
) -> list[Path]:
    """Write the student copy of every ``*.ipynb`` in ``src_dir`` to ``dest_dir``.

    Args:
        src_dir: The folder of instructor notebooks (with solutions).
        dest_dir: The folder to write to; created if missing. Existing files
            with the same names are overwritten.

    Returns:
        The paths written, in name order.

    Raises:
        ValueError: If ``dest_dir`` is ``src_dir`` (that would overwrite the
            solutions), or a notebook's markers are unbalanced.
        FileNotFoundError: If ``src_dir`` does not exist.
    """
    src, dest = Path(src_dir), Path(dest_dir)
    if not src.is_dir():
        raise FileNotFoundError(f"src_dir {str(src)!r} is not a folder")
    if dest.resolve() == src.resolve():
        raise ValueError(
            f"dest_dir {str(dest)!r} is the source folder: writing there would "
            "overwrite the solutions; choose another folder"
        )
    dest.mkdir(parents=True, exist_ok=True)
    written = []
    for path in sorted(src.glob("*.ipynb")):
        notebook = json.loads(path.read_text(encoding="utf-8"))
        try:
            student = make_student_notebook(notebook)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None
        target = dest / path.name
        text = json.dumps(student, indent=1, ensure_ascii=False) + "\n"
        target.write_text(text, encoding="utf-8")
        written.append(target)
    return written


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m rlcourse.student [SRC_DIR] [DEST_DIR]``."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) > 2 or any(arg in ("-h", "--help") for arg in args):
        print(__doc__.strip().splitlines()[0])
        print("usage: python -m rlcourse.student [SRC_DIR] [DEST_DIR]")
        print("       (defaults: notebooks student)")
        return 0 if args and args[0] in ("-h", "--help") else 2
    src = args[0] if args else "notebooks"
    dest = args[1] if len(args) > 1 else "student"
    try:
        written = write_student_copies(src, dest)
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    for path in written:
        source = json.loads((Path(src) / path.name).read_text(encoding="utf-8"))
        n = sum(count_exercises(_cell_source(c)) for c in source.get("cells", []))
        print(f"wrote {path} ({n} exercise{'s' if n != 1 else ''})")
    if not written:
        print(f"no notebooks found in {src}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
