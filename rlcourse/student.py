"""Student copies of the notebooks: the same notebooks with the exercises blank.

The instructor's notebooks hold the solutions between nbgrader's markers,
inside the body of the function the student is asked to write::

    def q_update(q, state, action, reward, next_state, terminated, alpha, gamma):
        ### BEGIN SOLUTION
        # Compute the TD target, then move q[state, action] towards it.
        target = ...
        ### END SOLUTION

In the student copy that region becomes a stub, with the same indentation::

    def q_update(q, state, action, reward, next_state, terminated, alpha, gamma):
        raise NotImplementedError("Exercise: Compute the TD target, then ...")

Markers are matched as nbgrader matches them: any line holding
``BEGIN SOLUTION`` (``END SOLUTION``, ``BEGIN HIDDEN TESTS``, ``END HIDDEN
TESTS``) anywhere, case-sensitive, is a marker, and the lines removed are
exactly the lines nbgrader removes (the test suite compares the two with
real nbgrader). A line that looks like a marker but is not one (``### Begin
Solution``) is refused, since nbgrader would leave the solution after it in
the student's copy. The stub's message is the comment that opened the
region, else the comment right above the marker, else names the enclosing
function. Markdown and raw cells may hold a solution region too; it becomes
``YOUR ANSWER HERE``, as in nbgrader, and attachments only the region used
are dropped. Outputs are cleared; everything else is unchanged.

This is for instructors without nbgrader. With nbgrader, use its own
``nbgrader generate_assignment``: the exercise cells carry nbgrader metadata,
derived by :func:`nbgrader_metadata`.

Write the copies from the command line (default: ``notebooks/`` to
``student/``)::

    python -m rlcourse.student [SRC_DIR] [DEST_DIR]

It never overwrites a notebook that holds solution markers (the folders
given the wrong way round), nor one that is newer than its source unless it
is an untouched student copy.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import re
import sys
import tempfile
from pathlib import Path

# nbgrader's delimiters: a line holding one of these texts anywhere is a marker
# (case-sensitive), exactly as nbgrader's ClearSolutions and ClearHiddenTests
# match them; "#### BEGIN SOLUTION" and "# BEGIN SOLUTION" are markers too.
BEGIN_SOLUTION = "BEGIN SOLUTION"
END_SOLUTION = "END SOLUTION"
BEGIN_HIDDEN_TESTS = "BEGIN HIDDEN TESTS"
END_HIDDEN_TESTS = "END HIDDEN TESTS"
MARKDOWN_STUB = "YOUR ANSWER HERE"
#: Lines that look like a marker to a reader but that nbgrader would not
#: match ("### Begin Solution", "BEGIN  SOLUTION", "BEGIN_SOLUTION"): refused,
#: because nbgrader would leave the solution in the student's copy.
_NEAR_MISS = re.compile(r"(?i)\b(begin|end)[\s_\-]*(solution|hidden[\s_\-]*tests?)\b")
_METADATA_KEY = "rlcourse"

_DEF = re.compile(r"^(\s*)(?:async\s+)?def\s+([A-Za-z_]\w*)\s*\(")


def _marker(line: str, number: int) -> str | None:
    """Return the marker on ``line`` (one of the four constants), or None.

    The order is nbgrader's: a line holding ``BEGIN SOLUTION`` is a begin
    marker whatever else it holds.

    Raises:
        ValueError: For a line that looks like a marker but is not one.
    """
    for marker in (BEGIN_SOLUTION, END_SOLUTION, BEGIN_HIDDEN_TESTS, END_HIDDEN_TESTS):
        if marker in line:
            return marker
    if _NEAR_MISS.search(line):
        raise ValueError(
            f"line {number}: {line.strip()!r} looks like a solution marker but is "
            f"not one, so nbgrader would leave what follows in the student copy; "
            f"write the marker exactly (upper case, one space): '### BEGIN "
            f"SOLUTION', '### END SOLUTION', '### BEGIN HIDDEN TESTS' or "
            f"'### END HIDDEN TESTS'"
        )
    return None


def _lines(source: str) -> list[str]:
    """Split on "\\n" only, as nbgrader does, keeping the line ends."""
    parts = source.split("\n")
    return [part + "\n" for part in parts[:-1]] + ([parts[-1]] if parts[-1] else [])


def _indent(line: str) -> str:
    return re.match(r"\s*", line).group(0).rstrip("\n")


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

    A region is every line from one holding ``BEGIN SOLUTION`` to the next
    one holding ``END SOLUTION``, both included: the lines nbgrader removes.
    In a code cell it becomes one line,
    ``raise NotImplementedError("Exercise: ...")``, at the marker's
    indentation; the message is the comment that opened the region, else
    the comment just above the marker, else names the enclosing function. In
    a markdown or raw cell it becomes ``YOUR ANSWER HERE``. Hidden-test
    regions are removed with their markers. Every other line is kept.

    Args:
        source: The cell's source text.
        cell_type: ``"code"``, ``"markdown"`` or ``"raw"``.

    Returns:
        The student version of the source (the same text if it has no markers).

    Raises:
        ValueError: If the markers are unbalanced or nested, or a line looks
            like a marker but is not one; the message gives the line number.

    Example:
        >>> solution = '''def double(x):
        ...     ### BEGIN SOLUTION
        ...     # Return twice x.
        ...     return 2 * x
        ...     ### END SOLUTION
        ... '''
        >>> print(make_student_source(solution))
        def double(x):
            raise NotImplementedError("Exercise: Return twice x.")
        <BLANKLINE>
        >>> print(make_student_source('''def half(x):
        ...     ### BEGIN SOLUTION
        ...     return x / 2
        ...     ### END SOLUTION'''))
        def half(x):
            raise NotImplementedError("Exercise: write the body of half()")
    """
    lines = _lines(source)
    markers = [_marker(line, n + 1) for n, line in enumerate(lines)]
    out: list[str] = []
    i = 0
    while i < len(lines):
        line, marker = lines[i], markers[i]
        if marker is None:
            out.append(line)
            i += 1
            continue
        if marker in (END_SOLUTION, END_HIDDEN_TESTS):
            raise ValueError(f"line {i + 1}: {marker!r} without a matching BEGIN")
        end_marker = END_SOLUTION if marker == BEGIN_SOLUTION else END_HIDDEN_TESTS
        j = i + 1
        while j < len(lines) and markers[j] is None:
            j += 1
        if j == len(lines) or markers[j] != end_marker:
            found = "the end of the cell" if j == len(lines) else repr(lines[j].strip())
            raise ValueError(
                f"line {i + 1}: {marker!r} must be closed by {end_marker!r} "
                f"before any other marker, found {found} (line {j + 1})"
            )
        # A stub ends with a newline if the region's last line did.
        newline = "\n" if lines[j].endswith("\n") else ""
        if marker == BEGIN_SOLUTION and cell_type != "code":
            out.append(_indent(line) + MARKDOWN_STUB + newline)
        elif marker == BEGIN_SOLUTION:
            indent = _indent(line)
            hints: list[str] = []
            for body_line in lines[i + 1 : j]:
                if not body_line.strip().startswith("#"):
                    break
                hints.append(body_line)
            text = _exercise_text(hints, out, indent)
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
    return sum(BEGIN_SOLUTION in line for line in source.split("\n"))


def _cell_source(cell: dict) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def has_solutions(notebook: dict) -> bool:
    """Whether any cell of ``notebook`` holds a solution or hidden-test marker."""
    return any(
        marker in _cell_source(cell)
        for cell in notebook.get("cells", [])
        for marker in (BEGIN_SOLUTION, END_SOLUTION, BEGIN_HIDDEN_TESTS)
    )


def _is_solution_cell(cell: dict) -> bool:
    return bool(cell.get("metadata", {}).get("nbgrader", {}).get("solution"))


def _sources_digest(notebook: dict) -> str:
    """A hash of every cell's type and source: changes when anyone edits a cell."""
    digest = hashlib.sha256()
    for cell in notebook.get("cells", []):
        digest.update(json.dumps([cell.get("cell_type"), _cell_source(cell)]).encode())
    return digest.hexdigest()


def make_student_notebook(notebook: dict) -> dict:
    """Return the student copy of a notebook given as its JSON dict (nbformat 4).

    Solution regions become stubs (see :func:`make_student_source`) in code,
    markdown and raw cells alike; a cell marked as a solution in its nbgrader
    metadata but without markers becomes a stub whole, as nbgrader does.
    Attachments that only the removed regions referred to are dropped, code
    outputs and execution counts are cleared, and everything else (cell ids,
    metadata, tags, markdown) is kept. The notebook's metadata records that it
    is a student copy, with a hash of its sources, so that
    :func:`write_student_copies` can tell an untouched copy from a student's
    work. The input is not modified.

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
        old = _cell_source(cell)
        if cell_type in ("code", "markdown", "raw"):
            try:
                new = make_student_source(old, cell_type=cell_type)
            except ValueError as error:
                where = cell.get("id", "?")
                raise ValueError(f"cell {where!r}, {error}") from None
            if new == old and _is_solution_cell(cell):
                new = (
                    'raise NotImplementedError("Exercise: write the code for this '
                    'cell")\n'
                    if cell_type == "code"
                    else MARKDOWN_STUB
                )
            cell["source"] = new.splitlines(keepends=True)
            if isinstance(cell.get("attachments"), dict):
                cell["attachments"] = {
                    name: data
                    for name, data in cell["attachments"].items()
                    if f"attachment:{name}" in new
                }
                if not cell["attachments"]:
                    del cell["attachments"]
        if cell_type == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
            cell.get("metadata", {}).pop("execution", None)
    student.setdefault("metadata", {})[_METADATA_KEY] = {
        "student_copy": True,
        "sources_sha256": _sources_digest(student),
    }
    return student


def _is_untouched_copy(notebook: dict) -> bool:
    """Whether ``notebook`` is a student copy nobody has edited since it was made."""
    record = notebook.get("metadata", {}).get(_METADATA_KEY, {})
    return bool(record.get("student_copy")) and record.get(
        "sources_sha256"
    ) == _sources_digest(notebook)


_ARGUMENT_ORDER = (
    "The arguments go SRC_DIR first (the instructor's notebooks, with the "
    "solutions), then DEST_DIR (where the student copies go): "
    "python -m rlcourse.student notebooks student"
)


def _check_target(source: Path, target: Path) -> None:
    """Refuse to overwrite an instructor's notebook or a student's work."""
    if not target.exists():
        return
    try:
        existing = json.loads(target.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise ValueError(
            f"{target} exists and is not a notebook this command wrote ({error}); "
            f"move it away first"
        ) from None
    if not isinstance(existing, dict):
        raise ValueError(f"{target} exists and is not a notebook; move it away first")
    if has_solutions(existing):
        raise ValueError(
            f"{target} holds solution markers: it is an instructor's notebook, "
            f"and writing a student copy over it would destroy the solutions. "
            + _ARGUMENT_ORDER
        )
    if target.stat().st_mtime > source.stat().st_mtime and not _is_untouched_copy(
        existing
    ):
        raise ValueError(
            f"{target} is newer than its source {source} and is not an untouched "
            f"student copy (someone's work?); it is not overwritten. Move it away "
            f"first. " + _ARGUMENT_ORDER
        )


def _write_atomically(path: Path, text: str) -> None:
    fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_student_copies(
    src_dir: str | Path = "notebooks", dest_dir: str | Path = "student"
) -> list[Path]:
    """Write the student copy of every ``*.ipynb`` in ``src_dir`` to ``dest_dir``.

    Every copy is made, and every existing target checked, before anything
    is written, so a refusal leaves ``dest_dir`` as it was. An existing file
    is overwritten only if it holds no solution markers and is either older
    than its source or a student copy that nobody has edited.

    Args:
        src_dir: The folder of instructor notebooks (with solutions).
        dest_dir: The folder to write to; created if missing.

    Returns:
        The paths written, in name order.

    Raises:
        ValueError: If ``dest_dir`` is ``src_dir``, a target holds solution
            markers (the folders were given the wrong way round) or is newer
            than its source, or a notebook's markers are unbalanced.
        FileNotFoundError: If ``src_dir`` does not exist.
    """
    src, dest = Path(src_dir), Path(dest_dir)
    if not src.is_dir():
        raise FileNotFoundError(f"src_dir {str(src)!r} is not a folder")
    if dest.exists() and dest.resolve() == src.resolve():
        raise ValueError(
            f"dest_dir {str(dest)!r} is the source folder: writing there would "
            "overwrite the solutions; choose another folder"
        )
    copies = []
    for path in sorted(src.glob("*.ipynb")):
        notebook = json.loads(path.read_text(encoding="utf-8"))
        try:
            student = make_student_notebook(notebook)
        except ValueError as error:
            raise ValueError(f"{path}: {error}") from None
        target = dest / path.name
        _check_target(path, target)
        copies.append((target, json.dumps(student, indent=1, ensure_ascii=False)))
    dest.mkdir(parents=True, exist_ok=True)
    for target, text in copies:
        _write_atomically(target, text + "\n")
    return [target for target, _ in copies]


# ---------------------------------------------------------------------------
# nbgrader metadata, derived from the markers and the check calls
# ---------------------------------------------------------------------------

_CHECK_CALL = re.compile(r"\bcheck_\w+\(\s*([A-Za-z_]\w*)")
#: Points of each autograded check cell.
POINTS_PER_CHECK = 1


def nbgrader_metadata(notebook: dict) -> dict[str, dict]:
    """The nbgrader metadata each cell should carry, by cell id.

    * A cell with a solution region is a solution cell (``solution: true``),
      with the grade id of the function it defines (``q_update``); a markdown
      answer is also graded by hand (:data:`POINTS_PER_CHECK` points).
    * A code cell that calls a ``check_...(name)`` is an autograded test cell
      (``grade: true``, locked, :data:`POINTS_PER_CHECK` points), with the grade
      id ``test_<name>``.

    Other cells get no nbgrader metadata. Apply it with
    :func:`add_nbgrader_metadata`; the test suite checks that the committed
    notebooks carry exactly this.

    Example:
        >>> nb = {"cells": [
        ...     {"cell_type": "code", "id": "a", "metadata": {},
        ...      "source": "def f():\\n    ### BEGIN SOLUTION\\n    return 1\\n"
        ...                "    ### END SOLUTION\\n"},
        ...     {"cell_type": "code", "id": "b", "metadata": {},
        ...      "source": "checks.check_f(f)"}]}
        >>> meta = nbgrader_metadata(nb)
        >>> meta["a"]["grade_id"], meta["a"]["solution"], meta["b"]["points"]
        ('f', True, 1)
    """
    found: dict[str, dict] = {}
    used: set[str] = set()

    def unique(name: str) -> str:
        grade_id, n = name, 2
        while grade_id in used:
            grade_id, n = f"{name}_{n}", n + 1
        used.add(grade_id)
        return grade_id

    for number, cell in enumerate(notebook.get("cells", [])):
        source = _cell_source(cell)
        cell_type = cell.get("cell_type")
        key = cell.get("id", str(number))
        if cell_type in ("code", "markdown") and count_exercises(source):
            names = [m.group(2) for m in map(_DEF.match, source.split("\n")) if m]
            name = names[0] if names else f"answer_{number}"
            found[key] = {
                "grade": cell_type == "markdown",
                "grade_id": unique(name),
                "locked": False,
                "schema_version": 3,
                "solution": True,
                "task": False,
            }
            if cell_type == "markdown":
                found[key]["points"] = POINTS_PER_CHECK
        elif cell_type == "code" and (match := _CHECK_CALL.search(source)):
            found[key] = {
                "grade": True,
                "grade_id": unique(f"test_{match.group(1)}"),
                "locked": True,
                "points": POINTS_PER_CHECK,
                "schema_version": 3,
                "solution": False,
                "task": False,
            }
    return found


def add_nbgrader_metadata(notebook: dict) -> dict:
    """Return a copy of ``notebook`` whose cells carry :func:`nbgrader_metadata`.

    Cells that should carry none lose any they had; sources are unchanged.
    """
    result = copy.deepcopy(notebook)
    wanted = nbgrader_metadata(result)
    for number, cell in enumerate(result.get("cells", [])):
        meta = cell.setdefault("metadata", {})
        key = cell.get("id", str(number))
        if key in wanted:
            meta["nbgrader"] = wanted[key]
        else:
            meta.pop("nbgrader", None)
    return result


USAGE = """usage: python -m rlcourse.student [SRC_DIR] [DEST_DIR]
       (defaults: notebooks student)
       python -m rlcourse.student --nbgrader-metadata NOTEBOOK...
       (give the exercise cells their nbgrader metadata, in place)"""


def main(argv: list[str] | None = None) -> int:
    """Command line: ``python -m rlcourse.student [SRC_DIR] [DEST_DIR]``."""
    args = sys.argv[1:] if argv is None else argv
    if args and args[0] == "--nbgrader-metadata":
        for name in args[1:]:
            path = Path(name)
            notebook = json.loads(path.read_text(encoding="utf-8"))
            text = json.dumps(
                add_nbgrader_metadata(notebook), indent=1, ensure_ascii=False
            )
            _write_atomically(path, text + "\n")
            print(f"nbgrader metadata written to {path}")
        return 0
    if len(args) > 2 or any(arg.startswith("-") for arg in args):
        print(__doc__.strip().splitlines()[0])
        print(USAGE)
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
