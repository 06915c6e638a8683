r"""The speed table: the benchmarks' latest figures, as one markdown table.

A benchmark run with ``--save`` writes its figures to
``benchmarks/results/<name>.json`` (:func:`save`), with the date, the load
average before and after, and the speed of the tutorial's loop
(``benchmarks/tutorial_loop.py``) timed in that same run. This script reads
whichever of the four files exist and prints one table: what was measured,
the figure, the tutorial loop's transitions/s in that run, the ratio to the
tutorial's loop where one means something, the date and the load.

Usage::

    python benchmarks/speed_table.py           # print the table
    python benchmarks/speed_table.py --write   # and put it in environment-notes.md

``--write`` replaces what lies between the two marker comments in
environment-notes.md (:func:`replace_block`); ``tests/test_docs.py`` fails
while that block is not this script's output.

Example:
    >>> import tempfile
    >>> print(render(Path(tempfile.mkdtemp()))[:60])
    Not measured yet: run `python benchmarks/bench_explorer.py -
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import shlex
from collections.abc import Sequence
from pathlib import Path

from rlcourse._io import open_regular_file, write_atomically

ROOT = Path(__file__).resolve().parents[1]

RESULTS = ROOT / "benchmarks" / "results"
NOTES = ROOT / "environment-notes.md"
START, END = "<!-- speed-table: start -->", "<!-- speed-table: end -->"
#: Each benchmark, in the table's order, and the command that measures it.
COMMANDS = {
    "explorer": "python benchmarks/bench_explorer.py --save",
    "training": "python benchmarks/bench_training.py --save",
    "evaluation": "python benchmarks/bench_evaluation.py --save",
    "classroom": "python benchmarks/bench_classroom.py --announced --save",
    "suite": "python benchmarks/bench_suite.py --ci --save",
}
#: A results file larger than this is refused unread.
MAX_BYTES = 4 * 2**20
#: The notebook that builds each of bench_explorer's explorers.
NOTEBOOK_OF = {
    "CartPole-v1": "04",
    "MountainCar-v0 light": "05",
    "CliffWalking-v1": "02",
    "MountainCar-v0 tiles": "07",
    "CliffWalking-v1 Dyna-Q": "08",
}
HEADER = (
    "| what | figure | tutorial loop, transitions/s | vs the tutorial loop "
    "| date | load |\n|---|---|---|---|---|---|"
)

Row = tuple[str, str, str]  # what, figure, ratio to the tutorial's loop


def load_average() -> float | None:
    """The 1-minute load average, or None where the system has none (Windows)."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else None


def save(
    name: str,
    figures: dict,
    tutorial_rate: float,
    load_before: float | None,
    argv: Sequence[str],
    folder: Path = RESULTS,
) -> Path:
    """Write one benchmark's figures to ``folder/<name>.json``; return the path.

    Args:
        name: Which benchmark: a key of :data:`COMMANDS`.
        figures: Everything the benchmark measured (its JSON line).
        tutorial_rate: The tutorial loop's transitions/s in the same run.
        load_before: :func:`load_average` when the run started.
        argv: The benchmark's command-line arguments, kept with the figures.
        folder: Where the file goes.

    Raises:
        ValueError: If ``name`` is unknown or ``tutorial_rate`` is not a
            positive finite number; nothing is written.

    Example:
        >>> import tempfile
        >>> path = save("evaluation", {"cases": []}, 9000.0, 1.0, ["--quick"],
        ...             Path(tempfile.mkdtemp()))
        >>> read(path)["command"]
        'python benchmarks/bench_evaluation.py --quick'
    """
    if name not in COMMANDS:
        raise ValueError(f"`name` must be one of {list(COMMANDS)}, got {name!r}")
    if not is_number(tutorial_rate) or tutorial_rate <= 0:
        raise ValueError(
            f"`tutorial_rate` must be a positive number, got {tutorial_rate!r}"
        )
    record = {
        "benchmark": name,
        "command": shlex.join(["python", f"benchmarks/bench_{name}.py", *argv]),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime(
            "%Y-%m-%d %H:%M UTC"
        ),
        "load_average": [load_before, load_average()],
        "cpu_count": os.cpu_count(),
        "tutorial_transitions_per_s": tutorial_rate,
        "figures": figures,
    }
    path = folder / f"{name}.json"
    text = json.dumps(record, indent=1, allow_nan=False) + "\n"
    write_atomically(path, text.encode("utf-8"), mode=0o644)
    return path


def read(path: Path) -> dict:
    """One results file, its envelope checked (the figures are read by the rows).

    Raises:
        ValueError: If the file is larger than :data:`MAX_BYTES`, is not
            JSON, or its envelope lacks a field or has a wrong one, naming
            the file and the field.
    """
    with open_regular_file(path) as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise ValueError(f"{path}: larger than {MAX_BYTES:,} bytes, not read")
    try:
        record = json.loads(data)
    except (ValueError, RecursionError) as error:
        raise ValueError(f"{path}: not JSON ({error})") from None
    expected = {
        "benchmark": lambda x: x == path.stem,
        "command": lambda x: isinstance(x, str),
        "date": is_date,
        "load_average": lambda x: (
            type(x) is list
            and len(x) == 2
            and all(v is None or is_number(v) for v in x)
        ),
        "cpu_count": lambda x: x is None or type(x) is int,
        "tutorial_transitions_per_s": lambda x: is_number(x) and x > 0,
        "figures": lambda x: isinstance(x, dict),
    }
    if not isinstance(record, dict):
        raise ValueError(
            f"{path}: must hold a JSON object, not {type(record).__name__}"
        )
    for key, good in expected.items():
        if key not in record:
            raise ValueError(
                f"{path}: has no `{key}`; `--save` writes {list(expected)}"
            )
        if not good(record[key]):
            raise ValueError(
                f"{path}: `{key}` is {record[key]!r}, which --save never writes"
            )
    return record


def is_date(x: object) -> bool:
    """Whether ``x`` is a date as :func:`save` writes it.

    >>> is_date("2026-12-18 03:34 UTC"), is_date("yesterday")
    (True, False)
    """
    try:
        datetime.datetime.strptime(x, "%Y-%m-%d %H:%M UTC")  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False
    return True


def is_number(x: object) -> bool:
    """Whether ``x`` is a finite int or float (not a bool, not NaN)."""
    return type(x) in (int, float) and math.isfinite(x)  # type: ignore[arg-type]


def number(x: object) -> float:
    """``x`` as a float, if it is a finite number; else ValueError."""
    if not is_number(x):
        raise ValueError(f"expected a finite number, got {x!r}")
    return float(x)  # type: ignore[arg-type]


def seconds(x: object) -> str:
    """A duration, to about three digits.

    >>> seconds(0.2114), seconds(5.53), seconds(36.14)
    ('0.211 s', '5.53 s', '36.1 s')
    """
    x = number(x)
    return f"{x:.{3 if x < 1 else 2 if x < 10 else 1}f} s"


def minutes(x: object) -> str:
    """A long duration, in minutes and seconds from 100 s up.

    >>> minutes(36.14), minutes(245.4), minutes(179.94)
    ('36.1 s', '4 min 05 s', '3 min 00 s')
    """
    x = number(x)
    if x < 100:
        return seconds(x)
    whole = round(x)  # rounded first: 179.94 s is 3 min 00 s, not 2 min 60 s
    return f"{whole // 60} min {whole % 60:02d} s"


def per_second(x: object) -> str:
    """A rate: whole below a million, else in millions.

    >>> per_second(9276.4), per_second(13_100_000)
    ('9,276', '13.1 M')
    """
    x = number(x)
    return f"{x / 1e6:.1f} M" if x >= 1e6 else f"{x:,.0f}"


def times(x: object) -> str:
    """A ratio.

    >>> times(3.61), times(1416.2)
    ('3.6×', '1,416×')
    """
    x = number(x)
    return f"{x:,.0f}×" if x >= 10 else f"{x:.1f}×"


def explorer_rows(figures: dict) -> list[Row]:
    """Slider release to new figure, per explorer.

    The ratio: the tutorial loop's time for the transitions one release
    trains and plays, over the release's wait.
    """
    rows = []
    for name, e in figures.items():
        if not (isinstance(e, dict) and "median_s" in e):
            continue  # the run's settings, not an explorer
        notebook = f" ({NOTEBOOK_OF[name]})" if name in NOTEBOOK_OF else ""
        figure = (
            f"{seconds(e['median_s'])} median ({number(e['min_s']):.3f}–"
            f"{seconds(e['max_s'])}), target ≤ {seconds(e['target_s'])}; "
            f"revisit {seconds(e['revisit_median_s'])}; "
            f"CPU {seconds(e['cpu_median_s'])} a release"
        )
        ratio = number(e["tutorial_s_for_these_steps"]) / number(e["median_s"])
        rows.append(
            (f"slider release, {name} explorer{notebook}", figure, times(ratio))
        )
    return rows


def training_rows(figures: dict) -> list[Row]:
    """Training CartPole on the tutorial's settings, each way; the presets; numba."""
    rows = []
    for row in figures["table"][1:]:  # row 0 is the tutorial's loop itself
        what = row["what"].split(") ", 1)[-1]  # "(b) train(...)" -> "train(...)"
        rows.append(
            (
                f"training CartPole-v1 on the tutorial's settings: {what}",
                f"{per_second(row['transitions_per_s'])} transitions/s",
                times(row["ratio_to_tutorial"]),
            )
        )
    preset, tutorial_s = figures["cartpole_preset"], figures["tutorial_5000_seconds"]
    how = "measured" if figures["tutorial_5000_measured"] else "estimated"
    rows.append(
        (
            "the CartPole-v1 preset on 8 seeds, against the tutorial's "
            "5,000-episode run",
            f"{seconds(preset['train_seconds_8_seeds'])} (the tutorial's: "
            f"{seconds(tutorial_s)}, {how}); {preset['solved']} of 8 solved "
            "on gym.make",
            times(number(tutorial_s) / number(preset["train_seconds_8_seeds"])),
        )
    )
    if "mountaincar_preset" in figures:  # not measured with --quick
        mc = figures["mountaincar_preset"]
        mean = f"{number(mc['mean']):.1f}".replace("-", "−")
        rows.append(
            (
                "the MountainCar-v0 preset on 8 seeds",
                f"{seconds(mc['train_seconds_8_seeds'])}; greedy mean {mean}, "
                f"{mc['at_least_minus_110']} of 8 at −110 or better on gym.make",
                "—",
            )
        )
    cold, cached = figures["first_call_cold"], figures["first_call_cached"]
    rows.append(
        (
            "numba's first train + evaluate in a new process",
            f"compiling {seconds(cold['train_s'])} + {seconds(cold['evaluate_s'])}; "
            f"cached {seconds(cached['train_s'])} + {seconds(cached['evaluate_s'])}",
            "—",
        )
    )
    return rows


def evaluation_rows(figures: dict) -> list[Row]:
    """Greedy evaluation on the real environment, and on the fast engine refereed."""
    rows = []
    for case in figures["cases"]:
        real = case["rows"]["(c) evaluate(engine='gymnasium')"]
        fast = case["rows"]["(d) evaluate(), fast + referee"]
        rows.append(
            (
                f"greedy evaluation, {case['case']}",
                f"on gym.make {per_second(real['steps_per_s'])} steps/s "
                f"({seconds(real['seconds'])}); fast engine, refereed, "
                f"{per_second(fast['steps_per_s'])} ({seconds(fast['seconds'])})",
                "; ".join(times(r["ratio_to_tutorial"]) for r in (real, fast)),
            )
        )
    return rows


def classroom_rows(figures: dict) -> list[Row]:
    """Students on one hub releasing a slider together: waits through the proxy."""
    rows = []
    for n, case in sorted(figures["groups"].items(), key=lambda item: int(item[0])):
        new, old = case["new"], case["revisited"]
        rows.append(
            (
                f"one hub, {n} students releasing a slider together"
                if int(n) > 1
                else "one hub, 1 student releasing a slider",
                f"new: {seconds(new['median_s'])} median, {seconds(new['p95_s'])} "
                f"p95, CPU {seconds(new['cpu_median_s'])} a release; revisited: "
                f"{seconds(old['median_s'])}, {seconds(old['p95_s'])} p95",
                "—",
            )
        )
    if "announced" in figures:
        a = figures["announced"]
        rows.append(
            (
                f"one hub, {a['students']} students releasing to announced settings",
                f"{seconds(a['median_s'])} median, {seconds(a['p95_s'])} p95",
                "—",
            )
        )
    return rows


def suite_rows(figures: dict) -> list[Row]:
    """The README's test command and .ci/run, each from a fresh clone."""
    readme = figures["readme"]
    nbval = ", ".join(f"{seconds(s)}" for s in readme["nbval_s"].values())
    rows = [
        (
            "the README's test command, fresh clone and new venv",
            f"{minutes(readme['total_s'])} (install {minutes(readme['install_s'])}, "
            f"pytest {minutes(readme['tests_s'])}); nbval "
            f"{seconds(readme['nbval_total_s'])} over the notebooks in order "
            f"({nbval}); {'passed' if readme['passed'] else 'FAILED'}",
            "—",
        )
    ]
    if "ci" in figures:  # not measured without --ci
        ci = figures["ci"]
        longest = sorted(ci["steps"], key=lambda s: -number(s["seconds"]))[:3]
        rows.append(
            (
                "`CI=true bash .ci/run`, fresh clone",
                f"{minutes(ci['total_s'])}; longest steps: "
                + "; ".join(f"{s['step']} {minutes(s['seconds'])}" for s in longest)
                + f"; {'passed' if ci['passed'] else 'FAILED'}",
                "—",
            )
        )
    return rows


ROWS = {
    "explorer": explorer_rows,
    "training": training_rows,
    "evaluation": evaluation_rows,
    "classroom": classroom_rows,
    "suite": suite_rows,
}


def rows_of(path: Path) -> list[str]:
    """The table's lines for one results file.

    Raises:
        ValueError: If the file is not what its benchmark's ``--save`` writes,
            naming the file and the field.
    """
    record = read(path)
    try:
        rows = ROWS[path.stem](record["figures"])
    except KeyError as error:
        raise ValueError(f"{path}: its figures have no {error}") from None
    except (TypeError, ValueError, AttributeError) as error:
        raise ValueError(
            f"{path}: its figures are not what --save writes ({error})"
        ) from None
    tutorial = per_second(record["tutorial_transitions_per_s"])
    load = " → ".join("?" if x is None else f"{x:.1f}" for x in record["load_average"])
    if record["cpu_count"]:
        load += f" ({record['cpu_count']} CPUs)"
    return [
        "| "
        + " | ".join(map(cell, (what, figure, tutorial, ratio)))
        + " | "
        + f"{record['date']} | {load} |"
        for what, figure, ratio in rows
    ]


def cell(text: object) -> str:
    r"""``text`` as one table cell: no line breaks, its bars escaped.

    >>> print(cell("a | b\nc"))
    a \| b c
    """
    return " ".join(str(text).split()).replace("|", "\\|")


def render(folder: Path = RESULTS) -> str:
    """The speed table of the results in ``folder``, and what is not measured yet."""
    lines, missing = [], []
    for name in COMMANDS:
        path = folder / f"{name}.json"
        if path.exists() or path.is_symlink():
            lines += rows_of(path)
        else:
            missing.append(name)
    parts = [HEADER + "\n" + "\n".join(lines)] if lines else []
    if missing:
        commands = [f"`{COMMANDS[name]}`" for name in missing]
        parts.append(
            f"Not measured yet: run {', '.join(commands[:-1])}"
            f"{' and ' if len(commands) > 1 else ''}{commands[-1]}, "
            "then `python benchmarks/speed_table.py --write`."
        )
    return "\n\n".join(parts)


def replace_block(text: str, block: str, where: str = "the text") -> str:
    r"""``text`` with what lies between :data:`START` and :data:`END` made ``block``.

    Raises:
        ValueError: Unless ``text`` holds :data:`START` once and then
            :data:`END` once.

    Example:
        >>> replace_block(f"a\n{START}\nold\n{END}\nb", "new") == (
        ...     f"a\n{START}\nnew\n{END}\nb")
        True
    """
    starts, ends = text.count(START), text.count(END)
    if starts != 1 or ends != 1 or text.index(START) > text.index(END):
        raise ValueError(
            f"{where} must hold {START!r} once, then {END!r} once; it holds the "
            f"first {starts} and the second {ends} time(s)"
        )
    before, rest = text.split(START)
    return f"{before}{START}\n{block}\n{END}{rest.split(END)[1]}"


def block_of(text: str, where: str = "the text") -> str:
    """What lies between the markers (the inverse of :func:`replace_block`)."""
    replace_block(text, "", where)  # the same checks
    return text.split(START)[1].split(END)[0].removeprefix("\n").removesuffix("\n")


def main(argv: Sequence[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--write", action="store_true", help=f"replace the table in {NOTES.name}"
    )
    args = parser.parse_args(argv)
    table = render(RESULTS)
    print(table)
    if args.write:
        text = NOTES.read_text(encoding="utf-8")
        new = replace_block(text, table, NOTES.name)
        if new != text:
            write_atomically(NOTES, new.encode("utf-8"))
        print(f"\n{NOTES.name}: {'rewritten' if new != text else 'already so'}")
    return table


if __name__ == "__main__":
    main()
