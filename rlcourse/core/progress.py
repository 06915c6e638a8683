"""Feedback on long work: a progress bar, and a line before a first compile.

A ``tqdm.auto`` bar appears once work has run :data:`DELAY_SECONDS`, so the
explorers' quick retrains stay silent; numba's first compile after an install
takes seconds, so :func:`say_if_compiling` explains the pause.
"""

from __future__ import annotations

import glob
import os
from typing import Any

from rlcourse.core.validation import check_int

DELAY_SECONDS = 2.0
"""A bar appears only once a call has run this long (``progress=None``)."""

COMPILE_SECONDS = 10
"""The compile time the notice announces, in seconds: the slowest kernel's
(CartPole's training: 4.5 s to 6.4 s on the course's 2-core machine,
``benchmarks/bench_training.py``), with room for a slower one."""

_announced: set[str] = set()  # kernels this process has already named


def progress_bar(progress: bool | None, total: int, desc: str):
    """A ``tqdm.auto`` bar for ``total`` episodes of work (an int >= 0) labelled
    ``desc``, or None: ``progress`` True shows it at once, None after
    :data:`DELAY_SECONDS`, False never."""
    if progress is not None and not isinstance(progress, bool):
        raise TypeError(
            f"`progress` must be True, False or None (show after 2 s), got {progress!r}"
        )
    total = check_int("total", total, minimum=0)
    if progress is False:
        return None
    from tqdm.auto import tqdm

    delay = 0.0 if progress else DELAY_SECONDS
    return tqdm(total=total, desc=desc, unit="episode", delay=delay)


def is_compiled_or_cached(kernel: Any) -> bool:
    """Whether calling the numba ``kernel`` will not compile it from scratch.

    True if compiled in this process, indexed in numba's cache folder
    (``<module>.<function>-<line>.py<version>.nbi``), or plain Python.
    """
    stats = getattr(kernel, "stats", None)
    if stats is None or getattr(kernel, "signatures", None):
        return True
    if stats.cache_path is None:  # no cache folder is writable: always compiles
        return False
    module = kernel.py_func.__module__.rsplit(".", 1)[-1]
    name = kernel.py_func.__qualname__
    pattern = os.path.join(glob.escape(stats.cache_path), f"{module}.{name}-*.nbi")
    return bool(glob.glob(pattern))


def say_if_compiling(kernel: Any, what: str) -> None:
    """Print one line if ``kernel`` is about to compile, naming ``what`` it runs."""
    key = f"{kernel.__module__}.{getattr(kernel, '__qualname__', kernel)}"
    if key in _announced or is_compiled_or_cached(kernel):
        return
    _announced.add(key)
    cached = getattr(kernel.stats, "cache_path", None) is not None
    when = (
        "first use after an install: up to about {s} s; later runs load it "
        "from the cache"
        if cached
        else "no cache folder is writable, so each new process compiles it: "
        "up to about {s} s"
    ).format(s=COMPILE_SECONDS)
    print(f"Compiling the fast engine for {what} (numba, {when}).", flush=True)
