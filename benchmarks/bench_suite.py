"""How long the README's test command and CI take, from a fresh clone.

A maintainer waits for two things: the README's test command (a new venv,
the pinned install, then ``pytest``, every notebook under nbval) and
``.ci/run`` (everything CI proves). This benchmark clones the repository's
committed ``HEAD`` into a temporary folder, runs the README's test command
there exactly as written (``tests/test_ci.py`` reads it from README.md the
same way), and times the install and the tests apart. nbval's time for each
notebook comes from pytest's JUnit report. With ``--ci`` it then runs
``CI=true bash .ci/run`` in a second fresh clone, timed in all, with the
time of each step as ``.ci/run`` prints it.

The tutorial's loop (``benchmarks/tutorial_loop.py``) is timed before and
after, and the mean is kept beside the figures: a machine half as fast takes
about twice as long. Take it on a quiet machine.

Usage::

    python benchmarks/bench_suite.py               # the README's test command
    python benchmarks/bench_suite.py --ci --save   # and .ci/run; keep the figures
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ElementTree
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "benchmarks")]

from speed_table import load_average, save  # noqa: E402
from tutorial_loop import train_tutorial  # noqa: E402

#: The README's marker for its test command, as tests/test_ci.py finds it.
_TEST_COMMAND = re.compile(r"^python3 -m venv \.venv && .* -m pytest$")


def readme_test_command(readme: Path) -> str:
    """The README's one-line test command (it makes ``.venv`` and runs pytest).

    Raises:
        ValueError: If the README has no such line, or more than one.

    Example:
        >>> import tempfile
        >>> p = Path(tempfile.mkdtemp()) / "README.md"
        >>> _ = p.write_text("python3 -m venv .venv && pip install . && "
        ...                  ".venv/bin/python -m pytest\\n")
        >>> readme_test_command(p)[:30]
        'python3 -m venv .venv && pip i'
    """
    lines = [
        line.strip()
        for line in readme.read_text(encoding="utf-8").splitlines()
        if _TEST_COMMAND.match(line.strip())
    ]
    if len(lines) != 1:
        raise ValueError(
            f"{readme} must hold exactly one test command line "
            f"(`python3 -m venv .venv && ... -m pytest`), found {len(lines)}"
        )
    return lines[0]


def tutorial_rate() -> float:
    """The tutorial loop's transitions/s, on 300 episodes of CartPole."""
    start = time.perf_counter()
    _, _, steps = train_tutorial(300, seed=0)
    return steps / (time.perf_counter() - start)


def clone(into: Path) -> Path:
    """A fresh clone of this repository's committed HEAD."""
    subprocess.run(
        ["git", "clone", "--quiet", str(ROOT), str(into)], check=True, timeout=600
    )
    return into


def nbval_seconds(junit: Path) -> dict[str, float]:
    """Each notebook's nbval time, summed over its cells, from a JUnit report."""
    totals: dict[str, float] = {}
    for case in ElementTree.parse(junit).getroot().iter("testcase"):
        name = case.get("classname", "")
        if name.startswith("notebooks.") and name.endswith(".ipynb"):
            notebook = name.removeprefix("notebooks.").removesuffix(".ipynb")
            totals[notebook] = totals.get(notebook, 0.0) + float(case.get("time", 0))
    return dict(sorted(totals.items()))


def readme_suite(folder: Path) -> dict:
    """Run the README's test command in ``folder``; time its install and its tests."""
    command = readme_test_command(folder / "README.md")
    install, tests = command.rsplit(" && ", 1)
    junit = folder / "junit.xml"
    # A user's shell: none of our switches, and Python writes its bytecode caches.
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("RLCOURSE_", "PYTEST_")) and k != "PYTHONDONTWRITEBYTECODE"
    }
    env["PYTEST_ADDOPTS"] = f"--junitxml={junit}"
    start = time.perf_counter()
    subprocess.run(install, shell=True, cwd=folder, env=env, check=True, timeout=3600)
    installed = time.perf_counter()
    done = subprocess.run(tests, shell=True, cwd=folder, env=env, timeout=3600)
    end = time.perf_counter()
    nbval = nbval_seconds(junit)
    return {
        "command": command,
        "install_s": installed - start,
        "tests_s": end - installed,
        "total_s": end - start,
        "passed": done.returncode == 0,
        "nbval_s": nbval,
        "nbval_total_s": sum(nbval.values()),
    }


#: How .ci/run reports a step's time: ``(README step: 212 s)``.
_TOOK = re.compile(r"^\((?P<step>[^:()]+): (?P<seconds>\d+) s\)$")


def ci_run(folder: Path) -> dict:
    """Run ``CI=true bash .ci/run`` in ``folder``; the steps' times as it reports them.

    Two lanes run side by side there, so the steps' times add up to more
    than the whole; each is the line ``.ci/run`` prints when a step ends.
    """
    env = dict(os.environ, CI="true")
    steps = []
    start = time.perf_counter()
    log = Path(tempfile.gettempdir()) / "rlcourse-ci.log"  # kept, to read a failure
    with open(log, "w", encoding="utf-8") as out:
        done = subprocess.run(
            ["bash", ".ci/run"],
            cwd=folder,
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            timeout=3600,
        )
    total = time.perf_counter() - start
    for line in log.read_text(encoding="utf-8", errors="replace").splitlines():
        took = _TOOK.match(line.strip())
        if took and took["step"] != "all of .ci/run":
            steps.append({"step": took["step"], "seconds": float(took["seconds"])})
    return {
        "total_s": total,
        "passed": done.returncode == 0,
        "log": str(log),
        "steps": steps,
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ci", action="store_true", help="also time .ci/run")
    parser.add_argument(
        "--save",
        action="store_true",
        help="write the figures to benchmarks/results/suite.json "
        "(then: python benchmarks/speed_table.py --write)",
    )
    args = parser.parse_args(argv)
    load_before = load_average()
    rates = [tutorial_rate()]
    with tempfile.TemporaryDirectory(prefix="rlcourse-suite-") as tmp:
        # Readable by all, as a clone usually is: the hub's tests copy the
        # notebooks as unprivileged students, who must reach the checkout.
        os.chmod(tmp, 0o755)
        figures: dict = {"readme": readme_suite(clone(Path(tmp) / "readme"))}
        print(
            f"README's test command: {figures['readme']['total_s']:.0f} s "
            f"(install {figures['readme']['install_s']:.0f} s, tests "
            f"{figures['readme']['tests_s']:.0f} s; nbval "
            f"{figures['readme']['nbval_total_s']:.0f} s), "
            f"passed: {figures['readme']['passed']}"
        )
        if args.ci:
            figures["ci"] = ci_run(clone(Path(tmp) / "ci"))
            print(
                f".ci/run: {figures['ci']['total_s']:.0f} s, "
                f"passed: {figures['ci']['passed']}"
            )
            for step in figures["ci"]["steps"]:
                print(f"  {step['seconds']:7.0f} s  {step['step']}")
    rates.append(tutorial_rate())
    rate = sum(rates) / len(rates)
    figures["tutorial_rates"] = rates
    print(f"tutorial loop: {rate:,.0f} transitions/s (before and after: {rates})")
    if args.save:
        where = ["--ci"] if args.ci else []
        print("saved", save("suite", figures, rate, load_before, [*where, "--save"]))
    return figures


if __name__ == "__main__":
    main()
