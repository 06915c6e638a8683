"""The one place that imports numba, so the rest of ``rlcourse.fast`` always imports.

If numba is missing or broken, :func:`jit` leaves functions as plain Python:
the kernels still import (and still give the same numbers, only about a
thousand times slower), and :func:`rlcourse.fast.available` says ``False`` so
that training uses the Gymnasium engine instead.

A caveat for whoever edits the kernels: numba's cache notices when a
function's own file changes, but not when a function it calls, defined in
another file, changes. After editing ``cartpole.py``, ``mountaincar.py``,
``toytext.py`` or ``agent.py``, delete ``rlcourse/fast/__pycache__`` (or set
``NUMBA_CACHE_DIR`` to an empty folder) before trusting a test run.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

try:
    import numba as _numba

    numba: Any = _numba

    IMPORT_ERROR: Exception | None = None
except Exception as error:  # ImportError, or a numba/numpy version clash
    numba = None
    IMPORT_ERROR = error


def jit(function: F) -> F:
    """Compile ``function`` with numba in nopython mode, cached, GIL released.

    ``cache=True`` stores the machine code next to the source, so a new
    process loads it in a fraction of a second instead of recompiling;
    ``nogil=True`` lets several seeds train at once on a thread pool.
    Where no cache folder is writable, it compiles without caching. Without
    numba the function is returned unchanged.
    """
    if numba is None:
        return function
    try:
        return cast(F, numba.njit(cache=True, nogil=True)(function))
    except RuntimeError:
        # "cannot cache function ...: no locator available": neither the
        # package folder nor a user cache folder is writable (a read-only
        # install with a read-only home). Compile afresh in each process.
        return cast(F, numba.njit(cache=False, nogil=True)(function))
