"""The one place that imports numba, so the rest of ``rlcourse.fast`` always imports.

Without numba, :func:`jit` leaves functions as plain Python (same numbers, far
slower). Numba's cache misses edits to a kernel called from another file:
after editing one, delete ``rlcourse/fast/__pycache__`` before testing.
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
    """Compile ``function`` with numba: cached where it can, GIL released (threads).

    Inlined into each compiled caller (``inline="always"``): the engine's small
    kernels (a step, a state index, an update) call each other on every step,
    and the calls cost a large share of a step (``benchmarks/bench_training.py``
    times the engine). Inlining keeps the arithmetic and its order, so the
    numbers are the same: the engines' bit-for-bit tests check it.
    """
    if numba is None:
        return function
    try:
        return cast(F, numba.njit(cache=True, nogil=True, inline="always")(function))
    except RuntimeError:  # "no locator available": no writable cache folder
        return cast(F, numba.njit(cache=False, nogil=True, inline="always")(function))
