"""Feedback on long work: a progress bar, and a line before a first compile.

A call to :func:`~rlcourse.training.train` or
:func:`~rlcourse.evaluation.evaluate` that runs for more than
:data:`DELAY_SECONDS` shows a ``tqdm.auto`` bar (a widget in Jupyter, text in
a terminal); a quicker one shows nothing, so the explorers' retrains stay
silent. ``progress=True`` shows the bar at once, ``progress=False`` never.

The fast engine is compiled by numba the first time it runs after an
install (a few seconds), then loaded from numba's cache (a fraction of a
second). :func:`say_if_compiling` prints one line before such a compile, so
that the pause is explained.

Example:
    >>> bar = progress_bar(False, total=10, desc="Training")
    >>> bar is None
    True
    >>> progress_bar("yes", total=10, desc="Training")
    Traceback (most recent call last):
    ...
    TypeError: `progress` must be True, False or None (show after 2 s), got 'yes'
"""

from __future__ import annotations

import glob
import os
from typing import Any

DELAY_SECONDS = 2.0
"""A bar appears only once a call has run this long (``progress=None``)."""

COMPILE_SECONDS = 5
"""About how long the first compile took on our 2-core test machine: 4.6 s
to train CartPole and 0.75 s to evaluate, on a quiet machine where the
tutorial's loop ran 7,145 transitions/s (``benchmarks/bench_training.py``);
the toy-text and tile kernels took less."""

_announced: set[str] = set()  # kernels this process has already named


def progress_bar(progress: bool | None, total: int, desc: str, unit: str = "episode"):
    """A ``tqdm.auto`` bar for ``total`` steps of work, or None for no bar.

    Args:
        progress: True to show the bar at once; None to show it only if the
            work is still running after :data:`DELAY_SECONDS`; False for none.
        total: How many units the work has.
        desc: The label, e.g. ``"Training CartPole-v1"``.
        unit: What one unit is.

    Returns:
        The bar (call ``update(n)`` and ``close()``), or None when
        ``progress`` is False.
    """
    if progress is not None and not isinstance(progress, bool):
        raise TypeError(
            f"`progress` must be True, False or None (show after 2 s), got {progress!r}"
        )
    if progress is False:
        return None
    from tqdm.auto import tqdm

    delay = 0.0 if progress else DELAY_SECONDS
    return tqdm(total=total, desc=desc, unit=unit, delay=delay)


def is_compiled_or_cached(kernel: Any) -> bool:
    """Whether calling the numba ``kernel`` will not compile it from scratch.

    True if this process has compiled it already, or numba's cache folder
    holds an index for it (``<module>.<function>-<line>.py<version>.nbi``,
    the cache layout numba documents). True as well for a plain Python
    function (numba missing), which never compiles.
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
    """Print one line if ``kernel`` is about to be compiled, once per process.

    Args:
        kernel: A numba dispatcher (or a plain function: nothing printed).
        what: What it runs, e.g. ``"training on CartPole-v1"``.
    """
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
    )
    print(
        f"Compiling the fast engine for {what} (numba, "
        f"{when.format(s=COMPILE_SECONDS)}).",
        flush=True,
    )
