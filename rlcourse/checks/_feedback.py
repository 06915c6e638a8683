"""How a failed check looks in IPython and Jupyter: its message, not the framework.

IPython asks an exception for its lines (``_render_traceback_``): an
:class:`ExerciseError` gives its message, after the student's own frames of
the traceback when the student's code raised, without the checks' frames.
"""

from __future__ import annotations

import contextlib
import linecache
import os
import sys
import sysconfig
import traceback
import types
from typing import Any

#: The folder of the checks, and of the package: their frames are not shown.
_CHECKS_DIR = os.path.dirname(os.path.abspath(__file__))
_PACKAGE_DIR = os.path.dirname(_CHECKS_DIR)

#: Where the standard library and installed packages live: not a student's code.
_PATHS = [sysconfig.get_path(k) for k in ("stdlib", "platstdlib", "purelib", "platlib")]
_LIBRARIES = tuple({os.path.abspath(path) + os.sep for path in _PATHS if path})

_RED, _PLAIN = "\x1b[31m", "\x1b[39m"


class ExerciseError(AssertionError):
    """A student's function gave a wrong answer on one of a check's cases.

    In IPython and Jupyter it shows as its message, with no frames of the
    checks (:meth:`_render_traceback_`); elsewhere as any exception.

    Example:
        >>> error = ExerciseError("f, case 'one':\\n  expected: 1\\n  got:      2")
        >>> error._render_traceback_()[1:]  # after the red first line
        ['  expected: 1', '  got:      2']
    """

    __module__ = "rlcourse.checks"

    def _render_traceback_(self) -> list[str]:
        """The lines IPython shows; never raises (IPython would show its own)."""
        try:
            return _feedback(self)
        except Exception:
            return [f"ExerciseError: {self}"]


def _feedback(error: BaseException) -> list[str]:
    """The cause's trimmed traceback, the message, and the student's line."""
    lines: list[str] = []
    cause = error.__cause__
    if cause is not None:
        lines += _traceback_lines(cause, _without_checks(cause.__traceback__))
        lines.append("")
    first, *rest = str(error).splitlines() or [""]
    red, plain = (_RED, _PLAIN) if _in_colour() else ("", "")
    lines += [f"{red}{type(error).__name__}{plain}: {first}", *rest]
    if cause is None:
        stopped = _student_line(error.__traceback__)
        context = error.__context__
        if stopped is None and type(context).__name__ == "_TimedOut":
            stopped = _student_line(context.__traceback__ if context else None)
        if stopped is not None:
            lines.append(f"  in your code, {stopped}")
    return lines


def _is_checks_frame(frame: types.FrameType) -> bool:
    """A frame of the checks, or of ``contextlib`` (their ``with`` blocks)."""
    filename = os.path.abspath(frame.f_code.co_filename)
    return filename.startswith(_CHECKS_DIR + os.sep) or (
        filename == os.path.abspath(contextlib.__file__)
    )


def _is_students_frame(frame: types.FrameType) -> bool:
    """Neither the package's nor a library's: a notebook cell, a test, a script."""
    filename = os.path.abspath(frame.f_code.co_filename)
    return not filename.startswith((_PACKAGE_DIR + os.sep, *_LIBRARIES))


def _without_checks(tb: types.TracebackType | None) -> types.TracebackType | None:
    """The traceback ``tb`` with the checks' frames left out."""
    kept = []
    while tb is not None:
        if not _is_checks_frame(tb.tb_frame):
            kept.append(tb)
        tb = tb.tb_next
    trimmed = None
    for t in reversed(kept):
        trimmed = types.TracebackType(trimmed, t.tb_frame, t.tb_lasti, t.tb_lineno)
    return trimmed


def _ipython_shell() -> object | None:
    """The running IPython shell, if any (IPython is not imported for it)."""
    ipython = sys.modules.get("IPython")
    return ipython.get_ipython() if ipython is not None else None


def _in_colour() -> bool:
    """False in an IPython started with ``--colors=nocolor``, else True."""
    colours = getattr(_ipython_shell(), "colors", "")
    return not (isinstance(colours, str) and colours.lower() == "nocolor")


def _traceback_lines(error: BaseException, tb: types.TracebackType | None) -> list[str]:
    """``error`` with the traceback ``tb``, as IPython draws it (if running)."""
    shell: Any = _ipython_shell()
    if shell is not None:
        drawn = shell.InteractiveTB  # IPython's traceback formatter
        return list(drawn.structured_traceback(type(error), error, tb, tb_offset=0))
    return "".join(traceback.format_exception(type(error), error, tb)).splitlines()


def _student_line(tb: types.TracebackType | None) -> str | None:
    """``"line 12: <its source>"``: the innermost student frame inside the checks."""
    inside, found = False, None
    while tb is not None:
        frame = tb.tb_frame
        if _is_checks_frame(frame):
            inside = True
        elif inside and _is_students_frame(frame):
            found = (frame.f_code.co_filename, tb.tb_lineno)
        tb = tb.tb_next
    if found is None:
        return None
    source = linecache.getline(*found).strip()
    return f"line {found[1]}: {source}" if source else f"line {found[1]}"
