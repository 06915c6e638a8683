"""How much memory does each notebook's kernel need, on a student's first run?

Usage::

    python benchmarks/notebook_memory.py            # every notebook, about 3 min
    python benchmarks/notebook_memory.py 04 07      # some of them

Each notebook runs top to bottom in a fresh kernel (nbclient), with an empty
numba cache (``NUMBA_CACHE_DIR`` pointing at a new folder), as on a
student's first run; one cell added at the end reads the kernel's own peak
resident memory (``VmHWM`` in ``/proc/self/status``, Linux only). The budget
is 400 MB a kernel (the reach issue). Memory, unlike time, hardly moves with
the machine's load, but it does with the library versions, which are
printed too. A JSON line at the end holds every figure.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import tempfile
import time
from importlib import metadata

import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parent.parent
BUDGET_MB = 400
PEAK_CELL = """\
with open("/proc/self/status") as status:
    print([line.split()[1] for line in status if line.startswith("VmHWM:")][0])
"""


def kernel_peak_mb(path: pathlib.Path, cache: str) -> tuple[float, float]:
    """The kernel's peak resident memory (MB) and the wall time of the run (s)."""
    notebook = nbformat.read(path, as_version=4)
    notebook.cells.append(nbformat.v4.new_code_cell(PEAK_CELL))
    client = NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )
    os.environ["NUMBA_CACHE_DIR"] = cache  # the kernel inherits it
    start = time.perf_counter()
    client.execute()
    seconds = time.perf_counter() - start
    kilobytes = int(notebook.cells[-1].outputs[0]["text"].strip())
    return kilobytes / 1024, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("which", nargs="*", help="notebook numbers, e.g. 04 07")
    args = parser.parse_args()
    paths = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
    if args.which:
        paths = [p for p in paths if p.name[:2] in set(args.which)]
    versions = {
        name: metadata.version(name)
        for name in ("numpy", "numba", "matplotlib", "gymnasium", "ipykernel")
    }
    print(f"Python {platform.python_version()}, " + ", ".join(
        f"{k} {v}" for k, v in versions.items()
    ))  # fmt: skip
    rows = []
    print(f"{'notebook':<44} {'kernel peak':>12} {'run':>8}")
    for path in paths:
        with tempfile.TemporaryDirectory() as cache:
            peak, seconds = kernel_peak_mb(path, cache)
        verdict = "ok" if peak <= BUDGET_MB else f"OVER {BUDGET_MB} MB"
        print(f"{path.name:<44} {peak:>9.0f} MB {seconds:>7.1f} s  {verdict}")
        rows.append({"notebook": path.name, "peak_mb": peak, "seconds": seconds})
    print(json.dumps({"budget_mb": BUDGET_MB, "versions": versions, "rows": rows}))


if __name__ == "__main__":
    main()
