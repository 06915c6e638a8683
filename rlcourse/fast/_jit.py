"""The one place that imports numba, so the rest of ``rlcourse.fast`` always imports.

It also holds :func:`integer_below`, ``rng.integers(0, n)`` as compiled code
draws it.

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

next_uint32: Any = None  # a bit generator's next 32-bit output, in compiled code
if numba is not None:
    try:
        from numba.np.random.generator_core import next_uint32
    except ImportError:  # kept elsewhere by this numba: rng.integers, slower
        pass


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


def _integer_below(rng: Any, n: int) -> int:
    """``rng.integers(0, n)`` for ``1 <= n < 2**32``: the same draw, compiled.

    numba's own ``rng.integers(0, n)`` makes a one-element array on every call,
    which costs more than the rest of an action choice. This is numpy's own
    algorithm (``random_bounded_uint64``, then ``buffered_bounded_lemire_uint32``)
    on the generator's next 32-bit output: no draw for ``n == 1``; else that
    output times ``n``, whose high 32 bits are the answer, drawn again only
    while its low 32 bits fall below ``(2**32 - n) % n``. The engines'
    bit-for-bit tests check that it draws what numpy draws.
    """
    if n == 1:
        return 0
    bound, low_bits = numba.uint64(n), numba.uint64(0xFFFFFFFF)
    m = numba.uint64(next_uint32(rng.bit_generator)) * bound
    if (m & low_bits) < bound:
        threshold = (low_bits - (bound - numba.uint64(1))) % bound  # (2**32 - n) % n
        while (m & low_bits) < threshold:
            m = numba.uint64(next_uint32(rng.bit_generator)) * bound
    return numba.int64(m >> numba.uint64(32))


def _integers_call(rng: Any, n: int) -> int:
    """``rng.integers(0, n)`` itself, where numba keeps no ``next_uint32`` there."""
    return int(rng.integers(0, n))


#: An index below ``n``, drawn as ``rng.integers(0, n)`` draws it.
integer_below = jit(_integer_below if next_uint32 is not None else _integers_call)
