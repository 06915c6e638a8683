"""Announced settings: trained once by the instructor, shown by every explorer.

"Now everyone try α = 0.3": thirty kernels would train the same seeded
result thirty times. Instead the instructor runs, once::

    python -m rlcourse.announced precompute lesson04.zip CartPole-v1 \\
        '{"alpha": 0.3}' '{"alpha": 0.3, "gamma": 0.9}'

and points the students' kernels at the file (``RLCOURSE_ANNOUNCED``, or an
explorer's ``announced`` argument). An explorer shows a setting found there
without training it; any other setting trains as before.

The file is a zip archive: ``index.json`` holds each setting's evaluation
(what :func:`~rlcourse.evaluation.evaluate` returned, refereed by the real
environment), ``0.npz``, ``1.npz``, ... its training result, written by
:func:`rlcourse.storage.save` and read back by :func:`rlcourse.storage.load`
with all its checks (no pickle, sizes bounded, every field validated), and
``0.png``, ... its explorer figure as a new explorer would draw it, so that a
kernel shows it without rendering when its figure is drawn alike (the window,
size, dpi and projector scale in ``index.json``): with a room of students
moving together, the render was what they waited for. A
student could plant a file for the others, so :func:`load_announced` refuses
one that anybody but its owner may write, or whose owner is neither the
current user nor root, and says why. (Over 300 lines: writing the file,
reading every member back within a byte budget, and the command line.)

Example:
    >>> import pathlib, tempfile
    >>> from rlcourse.config import QLearningConfig
    >>> cliff = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0,
    ...                         epsilon_start=0.1, epsilon_decay=1.0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "lesson.zip"
    >>> _ = precompute(path, "CliffWalking-v1", [{"alpha": 0.3}], cliff,
    ...                seeds=(0, 1), eval_episodes=1)
    >>> found = load_announced(path)
    >>> [(key[2].alpha, shown.png[1:4]) for key, shown in found.items()]
    [(0.3, b'PNG')]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import stat
import tempfile
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from rlcourse._io import open_regular_file, write_atomically
from rlcourse.config import QLearningConfig, config_or_preset
from rlcourse.evaluation import Evaluation
from rlcourse.experiment import (
    DEFAULT_EVAL_EPISODES,
    DEFAULT_SEEDS,
    Experiment,
    run_experiment,
)
from rlcourse.experiment_figure import DPI, FIGSIZE, ExperimentFigure
from rlcourse.result_cache import result_key
from rlcourse.storage import load, save
from rlcourse.validation import MAX_TABLE_BYTES, check_int

FORMAT, VERSION = "rlcourse-announced", 2
#: The first bytes of every PNG file.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: At most this many settings, and this many characters of index.
MAX_SETTINGS, MAX_INDEX_CHARS = 256, 4 * 2**20
#: The environment variable that names the file for every explorer.
ENVIRONMENT_VARIABLE = "RLCOURSE_ANNOUNCED"
#: The evaluation's arrays in the index, with their dtypes.
_EVALUATION: dict[str, type] = {
    "returns": np.float64,
    "lengths": np.int64,
    "terminated": np.bool_,
}


@dataclasses.dataclass(frozen=True)
class Announced:
    """One announced setting, as :func:`load_announced` reads it.

    Attributes:
        experiment: Its training result and evaluation.
        png: Its explorer figure, drawn by :func:`precompute` on a new figure.
        drawn_as: What, besides the experiment, the picture depends on
            (:meth:`~rlcourse.experiment_figure.ExperimentFigure.drawn_as`):
            an explorer shows ``png`` only where its own figure's is equal.
    """

    experiment: Experiment
    png: bytes
    drawn_as: tuple


def precompute(
    path: str | os.PathLike,
    env_id: str,
    settings: Sequence[Mapping],
    base: QLearningConfig | None = None,
    *,
    seeds: int | Sequence[int] = DEFAULT_SEEDS,
    eval_episodes: int = DEFAULT_EVAL_EPISODES,
    engine: str = "auto",
    env_kwargs: dict | None = None,
    window: int = 100,
    figsize: tuple[float, float] = FIGSIZE,
) -> list[Experiment]:
    """Train, evaluate and draw each setting, and write them all to ``path``.

    Args:
        path: The results file to write (replaced whole, or left as it was;
            writable by its owner only).
        env_id: The Gymnasium environment.
        settings: Each a mapping of config fields to change in ``base``.
        base: The explorer's starting config; None takes the preset.
        seeds, eval_episodes, engine, env_kwargs, window, figsize: As the
            explorer passes them (an explorer drawn otherwise draws itself).

    Returns:
        The experiments, in the order of ``settings``.
    """
    env_id, base = config_or_preset(env_id, base)
    if not 1 <= len(settings) <= MAX_SETTINGS:
        raise ValueError(f"`settings` must hold 1 to {MAX_SETTINGS}, got {settings!r}")
    experiments = [
        run_experiment(
            env_id,
            dataclasses.replace(base, **setting),
            seeds,
            engine,
            eval_episodes,
            env_kwargs=env_kwargs,
        )
        for setting in settings
    ]
    entries: list[dict] = []
    drawn_as = ExperimentFigure(figsize=figsize, dpi=DPI).drawn_as(window)
    index = {
        "format": FORMAT,
        "version": VERSION,
        "settings": entries,
        "drawn_as": drawn_as,
    }
    with tempfile.TemporaryDirectory() as folder:
        members = {}
        for k, experiment in enumerate(experiments):
            picture = ExperimentFigure(figsize=figsize, dpi=DPI)
            picture.draw(experiment, window=window)
            members[f"{k}.png"] = picture.png()
            save(experiment.result, Path(folder) / f"{k}.npz")
            members[f"{k}.npz"] = (Path(folder) / f"{k}.npz").read_bytes()
            e = experiment.evaluation
            arrays = {n: getattr(e, n).tolist() for n in _EVALUATION}
            entries.append(
                {"member": f"{k}.npz", "png": f"{k}.png",
                 "eval_episodes": eval_episodes,
                 "engine": engine, "threshold": e.threshold,
                 "evaluation_engine": e.engine,
                 "referee_episodes": e.referee_episodes, **arrays}
            )  # fmt: skip
        members["index.json"] = json.dumps(index, allow_nan=False).encode()

        def write(f) -> None:
            with zipfile.ZipFile(f, "w", zipfile.ZIP_STORED) as archive:
                for name, data in members.items():
                    archive.writestr(name, data)

        write_atomically(path, write)
    os.chmod(path, os.stat(path).st_mode & 0o755)  # only its owner may write it
    return experiments


def check_owner(info: os.stat_result, path: str | os.PathLike) -> None:
    """Refuse a file that others may write, or that the instructor does not own.

    The instructor is the current user, or root (who installed the course).

    Raises:
        PermissionError: Saying which rule ``path`` breaks.
    """
    if info.st_uid not in (os.getuid(), 0):
        raise PermissionError(
            f"{os.fspath(path)!r} belongs to user id {info.st_uid}, neither this "
            f"user ({os.getuid()}) nor root: anyone could have planted it"
        )
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise PermissionError(
            f"{os.fspath(path)!r} may be written by others than its owner (mode "
            f"{stat.filemode(info.st_mode)}): run `chmod go-w` on it"
        )


def load_announced(
    path: str | os.PathLike, *, max_bytes: int = MAX_TABLE_BYTES
) -> dict[tuple, Announced]:
    """The settings in an announced-settings file, by :func:`result_key`.

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        PermissionError: If :func:`check_owner` refuses it.
        ValueError: If it is not such a file, holds more than ``max_bytes``
            or :data:`MAX_SETTINGS`, a picture that is not a PNG, or any
            result that :func:`rlcourse.storage.load` refuses.
    """
    with open_regular_file(path) as f:
        check_owner(os.fstat(f.fileno()), path)
        try:
            with zipfile.ZipFile(f) as archive:
                return _read(archive, check_int("max_bytes", max_bytes, minimum=1))
        except (zipfile.BadZipFile, KeyError, TypeError, ValueError) as err:
            raise ValueError(
                f"{os.fspath(path)!r} is not a valid announced-settings file: {err}"
            ) from None


def _bounded(archive: zipfile.ZipFile, name: str, limit: int) -> bytes:
    """A member's bytes, reading no more than ``limit`` whatever it claims."""
    with archive.open(name) as member:
        data = member.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"member {name!r} holds more than {limit} bytes")
    return data


def _read(archive: zipfile.ZipFile, max_bytes: int) -> dict[tuple, Announced]:
    index = json.loads(_bounded(archive, "index.json", MAX_INDEX_CHARS))
    if not isinstance(index, dict) or index.get("format") != FORMAT:
        raise ValueError("it was not written by rlcourse.announced")
    if index.get("version") != VERSION:
        raise ValueError(f"format version {index.get('version')!r} is not {VERSION}")
    settings = index["settings"]
    if not isinstance(settings, list) or len(settings) > MAX_SETTINGS:
        raise ValueError(f"`settings` must be a list of at most {MAX_SETTINGS}")
    drawn_as = index["drawn_as"]
    if not (isinstance(drawn_as, list) and len(drawn_as) == 5) or not all(
        isinstance(x, int | float) for x in drawn_as
    ):
        raise ValueError(f"`drawn_as` {drawn_as!r} is not a figure's 5 numbers")
    found, budget = {}, max_bytes
    with tempfile.TemporaryDirectory() as folder:
        for entry in settings:
            copy = Path(folder) / "result.npz"
            copy.write_bytes(data := _bounded(archive, entry["member"], budget))
            budget -= len(data)
            result = load(copy, max_bytes=max_bytes)
            arrays: dict[str, np.ndarray] = {
                n: np.array(entry[n], t) for n, t in _EVALUATION.items()
            }
            episodes = check_int("eval_episodes", entry["eval_episodes"], minimum=1)
            shape = (len(result.seeds), episodes)
            if any(a.shape != shape for a in arrays.values()):
                raise ValueError(f"an evaluation's arrays are not of shape {shape}")
            if not np.isfinite(arrays["returns"]).all():
                raise ValueError("an evaluation holds NaN or infinite returns")
            if not isinstance(entry["threshold"], int | float | None):
                raise ValueError(f"threshold {entry['threshold']!r} is not a number")
            evaluation = Evaluation(
                **arrays,
                seeds=result.seeds,
                env_id=result.env_id,
                threshold=entry["threshold"],
                engine=entry["evaluation_engine"],
                referee_episodes=entry["referee_episodes"],
            )
            key = result_key(
                result.env_id,
                result.config,
                result.seeds,
                episodes,
                entry["engine"],
                result.env_kwargs,
            )
            png = _bounded(archive, entry["png"], budget)
            budget -= len(png)
            if not png.startswith(PNG_SIGNATURE):
                raise ValueError(f"member {entry['png']!r} is not a PNG image")
            experiment = Experiment(result, evaluation)
            found[key] = Announced(experiment, png, tuple(drawn_as))
    return found


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m rlcourse.announced precompute FILE ENV SETTING...``."""
    parser = argparse.ArgumentParser(prog="python -m rlcourse.announced")
    commands = parser.add_subparsers(dest="command", required=True)
    command = commands.add_parser("precompute", help="train settings, write FILE")
    command.add_argument("file", help="the results file to write (a zip archive)")
    command.add_argument("env_id", help="the Gymnasium environment, e.g. CartPole-v1")
    command.add_argument(
        "settings",
        nargs="+",
        help='each a JSON object of config fields: {"alpha": 0.3}',
    )
    command.add_argument(
        "--base", default="{}", help="JSON: the explorer's changes to the preset"
    )
    command.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    command.add_argument("--eval-episodes", type=int, default=DEFAULT_EVAL_EPISODES)
    command.add_argument("--engine", default="auto")
    command.add_argument("--env-kwargs", default="{}", help="JSON: for gymnasium.make")
    command.add_argument(
        "--window", type=int, default=100, help="the explorer's rolling mean"
    )
    args = parser.parse_args(argv)
    try:
        base, *settings = (_fields(text) for text in (args.base, *args.settings))
        env_kwargs = json.loads(args.env_kwargs)
    except ValueError as err:
        parser.error(str(err))
    env_id, preset = config_or_preset(args.env_id, None)
    experiments = precompute(
        args.file,
        env_id,
        settings,
        dataclasses.replace(preset, **base),
        seeds=args.seeds,
        eval_episodes=args.eval_episodes,
        engine=args.engine,
        env_kwargs=env_kwargs,
        window=args.window,
    )
    for setting, experiment in zip(settings, experiments, strict=True):
        print(f"{json.dumps(setting)}: {experiment.summary()}")
    print(f"wrote {len(experiments)} settings to {args.file}")


def _fields(text: str) -> dict:
    """A JSON object of config fields, lists made tuples (``"bins": [6, 6]``)."""
    fields = json.loads(text)
    if not isinstance(fields, dict):
        raise ValueError(f"a setting must be a JSON object, got {text!r}")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}


if __name__ == "__main__":
    main()
