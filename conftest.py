"""pytest's settings for the whole tree: notebooks are marked; doctests run quietly.

Every cell of a notebook under nbval is marked ``notebook``, wherever pytest
was pointed (``pytest``, ``pytest notebooks``), so that the developer's quick
loop is ``pytest -m "not slow and not notebook"``. The README's command
(``pytest``) runs the notebooks and leaves out the tests marked ``slow``
(pyproject.toml's addopts); ``pytest -m slow`` runs those.

The tests run on pytest-xdist's workers (``-n auto``), a file at a time: a
notebook's cells share one kernel, in order, so a file never splits; and
tests/browser/ goes whole to one worker, so that its one JupyterLab serves the
run and the axe scan. ``-n 0`` runs everything in one process.

A doctest that is the first in its process to compile a fast-engine kernel
would print the notebooks' "Compiling the fast engine ..." line, which its
expected output cannot show (``pytest rlcourse`` on an empty numba cache).
"""

import signal
from pathlib import Path

import pytest

from rlcourse.core import progress

PACKAGE = Path(__file__).resolve().parent / "rlcourse"


def pytest_collection_modifyitems(config, items):
    """Mark every nbval cell ``notebook``; the longest scopes first.

    The browser pass, then the notebooks, then the rest, each in its own
    order (the sort is stable): pytest-xdist's workers start on the long
    files, and the many short ones even out the end.
    """
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.notebook)
    items.sort(key=_rank)


def _rank(item) -> int:
    """0 for tests/browser/, 1 for a notebook's cell, 2 for the rest."""
    if scope_of(item.nodeid) == "tests/browser/":
        return 0
    return 1 if item.path.suffix == ".ipynb" else 2


def scope_of(nodeid: str) -> str:
    """What pytest-xdist hands one worker whole: a file, or all of tests/browser/."""
    path = nodeid.split("::", 1)[0]
    return "tests/browser/" if path.startswith("tests/browser/") else path


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    """pytest-xdist's workers take a scope (:func:`scope_of`) at a time."""
    from xdist.scheduler import LoadScopeScheduling

    class WholeFiles(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return scope_of(nodeid)

    return WholeFiles(config, log)


class _EveryKernel(set):
    """A set of announced kernels that holds every kernel."""

    def __contains__(self, kernel: object) -> bool:
        return True


@pytest.fixture
def ctrl_c_raises():
    """A SIGINT raises KeyboardInterrupt, as in a terminal or a Jupyter kernel.

    A process started in the background by a shell without job control
    (``cmd &`` in a script) inherits SIGINT ignored; the tests that press
    Ctrl-C for real would then see nothing happen.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture
def no_compile_notice(monkeypatch):
    """numba's one-time "Compiling the fast engine ..." line is never printed."""
    monkeypatch.setattr(progress, "_announced", _EveryKernel())


@pytest.fixture(autouse=True)
def _no_compile_notice_in_doctests(request):
    if PACKAGE in Path(request.node.path).resolve().parents:  # a doctest
        request.getfixturevalue("no_compile_notice")
