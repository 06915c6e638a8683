"""Student copies of the notebooks: the same notebooks with the exercises blank.

Each region from ``### BEGIN SOLUTION`` to ``### END SOLUTION`` becomes one
``raise NotImplementedError("Exercise: ...")`` line, hidden tests go, and
markdown solutions become ``YOUR ANSWER HERE``, as nbgrader does. ``python -m
rlcourse.teaching.student [SRC_DIR] [DEST_DIR] [--force]`` writes every copy,
or nothing if it refuses a near-miss marker or a target it must not overwrite;
``--nbgrader-metadata NOTEBOOK...`` gives cells :func:`nbgrader_metadata`.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import os
import re
import sys
from itertools import takewhile
from pathlib import Path
from urllib.parse import unquote

import nbformat

from rlcourse import checks
from rlcourse._io import open_regular_file, write_atomically

BEGIN_SOLUTION = "BEGIN SOLUTION"
END_SOLUTION = "END SOLUTION"
BEGIN_HIDDEN_TESTS = "BEGIN HIDDEN TESTS"
END_HIDDEN_TESTS = "END HIDDEN TESTS"
MARKERS = (BEGIN_SOLUTION, END_SOLUTION, BEGIN_HIDDEN_TESTS, END_HIDDEN_TESTS)
MARKDOWN_STUB = "YOUR ANSWER HERE"
#: Points of each autograded check cell.
POINTS_PER_CHECK = 1
_NEAR_MISS = re.compile(r"(?i)\b(begin|end)[\s_\-]*(solution|hidden[\s_\-]*tests?)\b")
_DEF = re.compile(r"^(\s*)(?:async\s+)?def\s+([A-Za-z_]\w*)\s*\(")
_ATTACHMENT = re.compile(r"attachment:([^\s)\"'>]+)")
_RECORD = "rlcourse"  # a student copy's record, in the notebook's metadata


def _marker(line: str, number: int) -> str | None:
    """The marker on ``line`` (nbgrader's order: BEGIN SOLUTION first), or None."""
    marker = next((marker for marker in MARKERS if marker in line), None)
    if marker is None and _NEAR_MISS.search(line):
        raise ValueError(
            f"line {number}: {line.strip()!r} looks like a solution marker but is "
            "not one, so nbgrader would leave what follows in the student copy; "
            "write it exactly (upper case, one space): '### BEGIN SOLUTION', "
            "'### END SOLUTION', '### BEGIN HIDDEN TESTS' or '### END HIDDEN TESTS'"
        )
    return marker


def _indent(line: str) -> str:
    return line[: len(line) - len(line.lstrip())]


def _comment(lines) -> str:
    return " ".join(line.strip().lstrip("#").strip() for line in lines).strip()


def _stub(region: list[str], before: list[str]) -> str:
    """The ``raise NotImplementedError(...)`` line that replaces ``region``."""
    indent = _indent(region[0])
    hint = takewhile(lambda line: line.strip().startswith("#"), region[1:])
    above = takewhile(
        lambda line: line.strip().startswith("#") and _indent(line) == indent,
        reversed(before),
    )
    functions = [m[2] for m in map(_DEF.match, before) if m and len(m[1]) < len(indent)]
    text = "Exercise: " + (
        _comment(hint)
        or _comment(reversed(list(above)))
        or (f"write the body of {functions[-1]}()" if functions else "")
        or "write the code for this cell"
    )
    simple = '"' not in text and "\\" not in text and text.isprintable()
    quoted = f'"{text}"' if simple else repr(text)
    return f"{indent}raise NotImplementedError({quoted})"


def make_student_source(source: str, *, cell_type: str = "code") -> str:
    """Replace each solution region of one cell's source by a stub line
    (``cell_type`` ``"code"``, ``"markdown"`` or ``"raw"``); unbalanced, nested
    or near-miss markers are refused, naming the line.

    Example:
        >>> print(make_student_source('''def double(x):
        ...     ### BEGIN SOLUTION
        ...     # Return twice x.
        ...     return 2 * x
        ...     ### END SOLUTION'''))
        def double(x):
            raise NotImplementedError("Exercise: Return twice x.")
    """
    lines = source.split("\n")
    markers = [_marker(line, number) for number, line in enumerate(lines, 1)]
    out: list[str] = []
    i = 0
    while i < len(lines):
        marker = markers[i]
        if marker is None:
            out.append(lines[i])
            i += 1
            continue
        if marker in (END_SOLUTION, END_HIDDEN_TESTS):
            raise ValueError(f"line {i + 1}: {marker!r} without a matching BEGIN")
        end = END_SOLUTION if marker == BEGIN_SOLUTION else END_HIDDEN_TESTS
        j = next((k for k in range(i + 1, len(lines)) if markers[k]), len(lines))
        if j == len(lines) or markers[j] != end:
            found = "the end of the cell" if j == len(lines) else repr(lines[j].strip())
            raise ValueError(
                f"line {i + 1}: {marker!r} must be closed by {end!r} before any "
                f"other marker, found {found} (line {j + 1})"
            )
        if marker == BEGIN_SOLUTION and cell_type == "code":
            out.append(_stub(lines[i:j], out))
        elif marker == BEGIN_SOLUTION:
            out.append(_indent(lines[i]) + MARKDOWN_STUB)
        i = j + 1
    return "\n".join(out)


def count_exercises(source: str) -> int:
    """Count the solution regions in one cell's source.

    Example:
        >>> count_exercises("x = 1\\n### BEGIN SOLUTION\\nx = 2\\n### END SOLUTION\\n")
        1
    """
    return sum(BEGIN_SOLUTION in line for line in source.split("\n"))


def _source(cell: dict) -> str:
    source = cell.get("source", "")
    if isinstance(source, list) and all(isinstance(line, str) for line in source):
        source = "".join(source)
    if not isinstance(source, str):
        raise ValueError(f"cell {cell.get('id')!r}: its source is {source!r}, not text")
    return source


def make_student_notebook(notebook: dict) -> nbformat.NotebookNode:
    """Return the student copy of a notebook (nbformat 4), leaving it unchanged.

    Outputs, execution counts, widget state and unnamed attachments are dropped.

    Example:
        >>> nb = {"metadata": {}, "cells": [{"cell_type": "code", "metadata": {},
        ...     "source": "### BEGIN SOLUTION\\nx = 1\\n### END SOLUTION",
        ...     "execution_count": 3, "outputs": [{"output_type": "error"}]}]}
        >>> cell = make_student_notebook(nb).cells[0]
        >>> print(cell.source, cell.outputs, cell.execution_count)
        raise NotImplementedError("Exercise: write the code for this cell") [] None
    """
    student = nbformat.from_dict(notebook)  # a deep copy
    student.setdefault("metadata", {}).pop("widgets", None)
    for number, cell in enumerate(student.get("cells", [])):
        kind = cell.get("cell_type")
        if kind not in ("code", "markdown", "raw"):
            continue
        old = _source(cell)
        try:
            new = make_student_source(old, cell_type=kind)
        except ValueError as error:
            raise ValueError(f"cell {cell.get('id', number)!r}, {error}") from None
        if new == old and cell.get("metadata", {}).get("nbgrader", {}).get("solution"):
            new = _stub([""], []) if kind == "code" else MARKDOWN_STUB
        if new != old:
            cell["source"] = new
        if isinstance(cell.get("attachments"), dict):
            named = {n for ref in _ATTACHMENT.findall(new) for n in (ref, unquote(ref))}
            kept = {k: v for k, v in cell["attachments"].items() if k in named}
            cell["attachments"] = kept
            if not kept:
                del cell["attachments"]
        if kind == "code":
            cell["outputs"], cell["execution_count"] = [], None
            cell.get("metadata", {}).pop("execution", None)
    student["metadata"][_RECORD] = {"student_copy": True}
    return student


def read_notebook(path: str | Path) -> nbformat.NotebookNode:
    """Read and validate a notebook file (a regular file only); any problem is a
    one-line ValueError."""
    try:
        with open_regular_file(path) as file:
            raw = file.read()
    except OSError as error:
        raise ValueError(f"{path}: {error.strerror or error}") from None
    except ValueError as error:  # a folder, a device, a FIFO: never read
        raise ValueError(f"{path}: {error}") from None
    try:
        data = nbformat.reader.parse_json(raw.decode("utf-8"))
    except (UnicodeDecodeError, nbformat.reader.NotJSONError):
        raise ValueError(f"{path} is not a notebook: its text is not JSON") from None
    if not isinstance(data, dict) or data.get("nbformat") != 4:
        raise ValueError(f"{path} is not a notebook: no 'nbformat': 4 in it")
    notebook = nbformat.from_dict(data)
    try:
        nbformat.validate(notebook)
    except nbformat.ValidationError as error:
        where = "/".join(map(str, error.absolute_path)) or "the top level"
        message = f"{path} is not a valid notebook: at {where}, {error.message}"
        raise ValueError(message[:300]) from None
    return notebook


def _digest(notebook: nbformat.NotebookNode) -> str:
    """A hash of the notebook as nbformat writes it, the hash itself left out."""
    bare = nbformat.from_dict(notebook)
    if isinstance(bare.metadata.get(_RECORD), dict):
        bare.metadata[_RECORD].pop("written_sha256", None)
    return hashlib.sha256(nbformat.writes(bare).encode()).hexdigest()


def _write(path: str | Path, notebook: nbformat.NotebookNode) -> None:
    write_atomically(path, (nbformat.writes(notebook) + "\n").encode())


def _refuse_dangling(path: Path, what: str) -> None:
    """Refuse a symbolic link to nothing: writing through it creates its target."""
    if path.is_symlink() and not path.exists():
        raise ValueError(
            f"{what} {str(path)!r} is a symbolic link to {os.readlink(path)!r}, "
            "which does not exist; nothing is written through it (that would "
            "create the file it names): remove the link"
        )


def _refuse_to_overwrite(target: Path, force: bool) -> None:
    """Raise ValueError if ``target`` holds solutions or a student's work."""
    try:
        existing = read_notebook(target)
    except ValueError as error:
        raise ValueError(f"{error}; it is not overwritten: move it away") from None
    if any(m in _source(cell) for cell in existing.cells for m in MARKERS):
        raise ValueError(
            f"{target} holds solution markers: it is an instructor's notebook, and "
            "a student copy over it would destroy the solutions. The arguments go "
            "SRC_DIR first (the instructor's notebooks, with the solutions), then "
            "DEST_DIR: python -m rlcourse.teaching.student notebooks student"
        )
    record = existing.metadata.get(_RECORD)
    written = record.get("written_sha256") if isinstance(record, dict) else None
    if written != _digest(existing) and not force:
        raise ValueError(
            f"{target} differs from the copy this command last wrote there (a "
            "student's work?), so it is not overwritten: move it away, or run "
            "again with --force (force=True) to overwrite it"
        )


def write_student_copies(
    src_dir: str | Path = "notebooks",
    dest_dir: str | Path = "student",
    *,
    force: bool = False,
) -> list[Path]:
    """Write the student copy of every ``*.ipynb`` in ``src_dir`` to ``dest_dir``
    (created if missing); return the paths written, in name order.

    Every target is checked first, so a refusal (ValueError) writes nothing.
    ``force`` overwrites copies a student may have edited, never solutions.
    """
    src, dest = Path(src_dir), Path(dest_dir)
    if not src.is_dir():
        raise ValueError(f"src_dir {str(src)!r} is not a folder")
    _refuse_dangling(dest, "dest_dir")
    if dest.exists() and not dest.is_dir():
        raise ValueError(f"dest_dir {str(dest)!r} is a file, not a folder")
    if dest.exists() and dest.resolve() == src.resolve():
        raise ValueError(
            f"dest_dir {str(dest)!r} is the source folder: writing there would "
            "overwrite the solutions; choose another folder"
        )
    copies = []
    for path in sorted(src.glob("*.ipynb")):
        notebook = read_notebook(path)
        try:
            student = make_student_notebook(notebook)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None
        _refuse_dangling(dest / path.name, "the target")
        if (dest / path.name).exists():
            _refuse_to_overwrite(dest / path.name, force)
        student.metadata[_RECORD]["written_sha256"] = _digest(student)
        copies.append((dest / path.name, student))
    dest.mkdir(parents=True, exist_ok=True)
    for target, student in copies:
        _write(target, student)
    return [target for target, _ in copies]


def _checked(source: str) -> str | None:
    """The name a cell's top-level ``rlcourse.checks`` call checks, or None."""
    code = "\n".join(
        _indent(line) + "pass" if line.lstrip().startswith(("%", "!")) else line
        for line in source.split("\n")
    )
    try:
        statements = ast.parse(code).body
    except SyntaxError:
        return None
    known = {name for name in checks.__all__ if name.startswith("check_")}
    for statement in statements:
        call: ast.expr | None
        if isinstance(statement, ast.Assert):
            call = statement.test
        elif isinstance(statement, ast.Expr | ast.Assign | ast.AnnAssign):
            call = statement.value
        else:
            continue
        if isinstance(call, ast.Compare):  # assert check_x(f) is None
            call = call.left
        if not isinstance(call, ast.Call):
            continue
        function = call.func
        if isinstance(function, ast.Attribute):
            qualified = ast.unparse(function.value) in ("checks", "rlcourse.checks")
            name = function.attr if qualified else None
        else:
            name = getattr(function, "id", None)
        if name in known:
            first = call.args[0] if call.args else None
            return first.id if isinstance(first, ast.Name) else name[len("check_") :]
    return None


def nbgrader_metadata(notebook: dict) -> dict[str, dict]:
    """The nbgrader metadata each cell should carry, by cell id.

    A cell with a solution region is a solution cell named for the function it
    defines; a code cell calling a check (``checks.check_q_update(f)``), or
    holding hidden tests, is a locked test cell ``test_f``.

    Example:
        >>> nb = {"cells": [
        ...     {"cell_type": "code", "id": "a", "metadata": {},
        ...      "source": "def f():\\n    ### BEGIN SOLUTION\\n    return 1\\n"
        ...                "    ### END SOLUTION\\n"},
        ...     {"cell_type": "code", "id": "b", "metadata": {},
        ...      "source": "checks.check_q_update(f)  # not: check_q_update(g)"}]}
        >>> meta = nbgrader_metadata(nb)
        >>> meta["a"]["grade_id"], meta["a"]["solution"], meta["b"]["grade_id"]
        ('f', True, 'test_f')
    """
    found: dict[str, dict] = {}
    for number, cell in enumerate(notebook.get("cells", [])):
        source, kind = _source(cell), cell.get("cell_type")
        solution = kind in ("code", "markdown") and count_exercises(source) > 0
        if solution:
            names = [m[2] for m in map(_DEF.match, source.split("\n")) if m]
            name = names[0] if names else f"answer_{number}"
        elif kind == "code" and (checked := _checked(source)):
            name = f"test_{checked}"
        elif kind == "code" and BEGIN_HIDDEN_TESTS in source:
            name = f"test_cell_{number}"  # nbgrader requires such a cell graded
        else:
            continue
        grade_id, n = name, 2
        while grade_id in {meta["grade_id"] for meta in found.values()}:
            grade_id, n = f"{name}_{n}", n + 1
        grade = kind == "markdown" or not solution
        found[cell.get("id", str(number))] = {
            "grade": grade,
            "grade_id": grade_id,
            "locked": not solution,
            "schema_version": 3,
            "solution": solution,
            "task": False,
        } | ({"points": POINTS_PER_CHECK} if grade else {})
    return found


def add_nbgrader_metadata(notebook: dict) -> nbformat.NotebookNode:
    """A copy of ``notebook`` whose cells carry exactly :func:`nbgrader_metadata`."""
    result = nbformat.from_dict(notebook)
    wanted = nbgrader_metadata(result)
    for number, cell in enumerate(result.get("cells", [])):
        meta = cell.setdefault("metadata", {})
        meta.pop("nbgrader", None)
        if cell.get("id", str(number)) in wanted:
            meta["nbgrader"] = wanted[cell.get("id", str(number))]
    return result


def main(argv: list[str] | None = None) -> int:
    """The command ``python -m rlcourse.teaching.student [SRC] [DEST] [--force]``."""
    parser = argparse.ArgumentParser(
        prog="python -m rlcourse.teaching.student",
        description="Write the student copies of the notebooks in SRC_DIR "
        "(default: notebooks) to DEST_DIR (default: student).",
    )
    parser.add_argument("src", nargs="?", metavar="SRC_DIR")
    parser.add_argument("dest", nargs="?", metavar="DEST_DIR")
    force = "overwrite copies that differ from what was written (edits are lost)"
    parser.add_argument("--force", action="store_true", help=force)
    metadata = "instead, give these notebooks' exercise and check cells their "
    metadata += "nbgrader metadata, in place"
    parser.add_argument(
        "--nbgrader-metadata", nargs="+", metavar="NOTEBOOK", help=metadata
    )
    try:
        args = parser.parse_args(argv)
        if args.nbgrader_metadata and (args.force or args.src or args.dest):
            parser.error("--nbgrader-metadata takes notebooks only")
        for name in args.nbgrader_metadata or []:
            if not name.endswith(".ipynb"):
                parser.error(
                    f"--nbgrader-metadata takes notebooks (NAME.ipynb) only, got "
                    f"{name!r}; nothing was written"
                )
    except SystemExit as stop:  # --help, or a usage error (printed)
        return int(stop.code or 0)
    src, dest = args.src or "notebooks", args.dest or "student"
    try:
        # Every notebook is read and marked before the first is written.
        marked = [
            (name, add_nbgrader_metadata(read_notebook(name)))
            for name in args.nbgrader_metadata or []
        ]
        for name, notebook in marked:
            _write(name, notebook)
            print(f"nbgrader metadata written to {name}")
        if args.nbgrader_metadata:
            return 0
        written = write_student_copies(src, dest, force=args.force)
        for path in written:
            cells = read_notebook(Path(src) / path.name).cells
            n = sum(count_exercises(_source(cell)) for cell in cells)
            print(f"wrote {path} ({n} exercise{'s' if n != 1 else ''})")
    except (ValueError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    if not written:
        print(f"error: no notebooks found in {src}", file=sys.stderr)
    return 0 if written else 1


if __name__ == "__main__":
    sys.exit(main())
