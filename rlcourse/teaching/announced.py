"""Announced settings: trained once by the instructor, shown by every explorer.

"Now everyone try α = 0.3": rather than thirty kernels training the same seeded
result, the instructor runs ``python -m rlcourse.teaching.announced precompute
lesson04.zip CartPole-v1 '{"alpha": 0.3}'`` once and points the kernels at the
zip (``RLCOURSE_ANNOUNCED``, or an explorer's ``announced``). :func:`load_announced`
refuses a file this user could have planted (under Zero to JupyterHub every
student is user 1000), then checks every field within one budget of bytes and
re-plays each evaluation, training prefix and picture.

Example:
    >>> import pathlib, tempfile
    >>> from rlcourse.core.config import QLearningConfig
    >>> cliff = QLearningConfig(episodes=30, alpha=0.5, gamma=1.0,
    ...                         epsilon_start=0.1, epsilon_decay=1.0)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "lesson.zip"
    >>> _ = precompute(path, "CliffWalking-v1", [{"alpha": 0.3}], cliff,
    ...                seeds=(0, 1), eval_episodes=1)
    >>> found = load_announced(path, trust_own=True)  # my file, in my folder
    >>> [(key[2].alpha, shown.png[1:4]) for key, shown in found.items()]
    [(0.3, b'PNG')]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import stat
import tempfile
import zipfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np

from rlcourse import engines
from rlcourse._io import current_umask, open_regular_file, write_atomically
from rlcourse.core.config import QLearningConfig
from rlcourse.core.environments import config_for, config_or_preset
from rlcourse.core.evaluation import Evaluation
from rlcourse.core.training import TrainingResult
from rlcourse.core.validation import (
    INT64_MAX,
    MAX_EPISODES,
    MAX_TABLE_BYTES,
    check_int,
    check_range,
)
from rlcourse.engines import ENGINES, CrossCheckError, evaluate, train
from rlcourse.experiment import (
    DEFAULT_EVAL_EPISODES,
    DEFAULT_SEEDS,
    Experiment,
    result_key,
    run_experiment,
)
from rlcourse.pictures.experiment_figure import DPI, FIGSIZE, ExperimentFigure
from rlcourse.storage import load, save

FORMAT, VERSION = "rlcourse-announced", 2
#: The first bytes of every PNG file.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: At most this many settings, and this many bytes of index.
MAX_SETTINGS, MAX_INDEX_CHARS = 256, 4 * 2**20
#: At most this many evaluation episodes per seed, and pixels per picture.
MAX_EVAL_EPISODES, MAX_PIXELS = 10_000, 10_000_000
#: The environment variable that names the file for every explorer.
ENVIRONMENT_VARIABLE = "RLCOURSE_ANNOUNCED"
#: Set to 1, it lets :func:`load_announced` read a file this user may write.
TRUST_VARIABLE = "RLCOURSE_ANNOUNCED_TRUST_OWN"
#: The steps of training re-played per setting at most, by engine.
PREFIX_STEPS = {"fast": 100_000, "gymnasium": 10_000}
#: The evaluation's arrays in the index: dtype, and what each value must be.
_EVALUATION: dict[str, tuple[type, str, Callable[[object], bool]]] = {
    "returns": (
        np.float64,
        "finite numbers",
        lambda x: type(x) in (int, float) and math.isfinite(x),  # type: ignore
    ),
    "lengths": (
        np.int64,
        "ints >= 0",
        lambda x: type(x) is int and 0 <= x <= INT64_MAX,
    ),
    "terminated": (np.bool_, "true or false", lambda x: type(x) is bool),
}
#: What reading a file that is not a valid one raises.
_INVALID = (RecursionError, zipfile.BadZipFile, KeyError, TypeError, ValueError)
_INDEX_KEYS = ("format", "version", "settings", "drawn_as")
_ENTRY_KEYS = ("member", "png", "eval_episodes", "engine", "threshold",
               "evaluation_engine", "referee_episodes", *_EVALUATION)  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Announced:
    """One announced setting, as :func:`load_announced` reads it.

    Attributes:
        png: Its explorer figure, checked at load; empty if this kernel could not.
        drawn_as: What else the picture depends on (``ExperimentFigure.drawn_as``):
            an explorer shows ``png`` only where its own is equal; empty with no png.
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

    ``path`` is replaced whole, writable by its owner only; each of
    ``settings`` maps config fields to change in ``base`` (None: the preset).
    The zip holds ``index.json`` (the evaluations) and, per setting ``k``,
    ``k.npz`` (:func:`rlcourse.storage.save`) and ``k.png``. Returns the
    experiments; an interrupted training writes nothing.
    """
    env_id, base = config_or_preset(env_id, base)
    if not 1 <= len(settings) <= MAX_SETTINGS:
        raise ValueError(f"`settings` must hold 1 to {MAX_SETTINGS}, got {settings!r}")
    check_int("eval_episodes", eval_episodes, minimum=1, maximum=MAX_EVAL_EPISODES)
    entries: list[dict] = []
    experiments, members = [], {}
    drawn_as = ExperimentFigure(figsize=figsize, dpi=DPI).drawn_as(window)
    index = dict(format=FORMAT, version=VERSION, settings=entries, drawn_as=drawn_as)
    with tempfile.TemporaryDirectory() as folder:
        for k, setting in enumerate(settings):
            config = dataclasses.replace(base, **setting)
            experiment = run_experiment(
                env_id, config, seeds, engine, eval_episodes, env_kwargs=env_kwargs
            )
            if experiment.result.interrupted:  # a part of a training is not announced
                raise KeyboardInterrupt
            experiments.append(experiment)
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

        write_atomically(path, write, mode=0o644 & ~current_umask())
    return experiments


def check_out_of_reach(path: str | os.PathLike) -> None:
    """Refuse ``path`` (PermissionError) if this user may write it or a folder on
    its resolved path (:func:`os.access`; a sticky ``/tmp`` counts)."""
    real = Path(os.path.realpath(path))
    if os.access(real, os.W_OK):
        raise PermissionError(_within_reach(path, "this user may write it"))
    for folder in real.parents:
        if os.access(folder, os.W_OK):
            why = f"this user may write the folder {str(folder)!r}"
            raise PermissionError(_within_reach(path, why))


def _within_reach(path: str | os.PathLike, why: str) -> str:
    as_root = hasattr(os, "geteuid") and os.geteuid() == 0
    root = (
        " This kernel runs as root, who may write any file on a writable disk: "
        "mount the folder read-only for it."
    ) * as_root
    return (
        f"{os.fspath(path)!r} is not used: {why}, so any kernel of this user "
        f"could have planted it for the others. An announced file belongs in a "
        f"folder that only the instructor may write, or on a read-only mount."
        f"{root} For your own file, pass trust_own=True or set {TRUST_VARIABLE}=1."
    )


def load_announced(
    path: str | os.PathLike,
    *,
    max_bytes: int = MAX_TABLE_BYTES,
    trust_own: bool | None = None,
) -> dict[tuple, Announced]:
    """The settings in an announced-settings file, by :func:`result_key`.

    Args:
        path: The file :func:`precompute` wrote.
        max_bytes: The most bytes read, members decompressed and arrays together.
        trust_own: Read a file this user may write; None reads
            ``$RLCOURSE_ANNOUNCED_TRUST_OWN`` (``1`` for yes).

    Raises:
        PermissionError: If this user could have planted it, or others may write it.
        ValueError: If it is not such a file, breaks a bound, or its re-play differs.
    """
    max_bytes = check_int("max_bytes", max_bytes, minimum=1)
    if trust_own is None:
        trust_own = os.environ.get(TRUST_VARIABLE, "") == "1"
    if not isinstance(trust_own, bool):
        raise TypeError(f"`trust_own` must be True, False or None, got {trust_own!r}")
    real = os.path.realpath(path)
    with open_regular_file(real) as f:
        if not trust_own:
            check_out_of_reach(real)
        mode = os.fstat(f.fileno()).st_mode
        if mode & (stat.S_IWGRP | stat.S_IWOTH):  # g+w, o+w
            raise PermissionError(
                f"{os.fspath(path)!r} may be written by others than its owner (mode "
                f"{stat.filemode(mode)}): run `chmod go-w` on it"
            )
        try:
            with zipfile.ZipFile(f) as archive:
                return _read(_Budget(archive, max_bytes))
        except _INVALID as error:
            deep = isinstance(error, RecursionError)
            why = "its JSON nests too deeply" if deep else error
            raise ValueError(
                f"{os.fspath(path)!r} is not a valid announced-settings file: {why}"
            ) from None


class _Budget:
    """The bytes still to be read from an archive: one budget for every member."""

    def __init__(self, archive: zipfile.ZipFile, max_bytes: int) -> None:
        self.archive, self.left, self.max_bytes = archive, max_bytes, max_bytes

    def read(self, name: str, most: int | None = None) -> bytes:
        """Member ``name``, reading no more than is left whatever it claims."""
        limit = self.left if most is None else min(most, self.left)
        try:
            info = self.archive.getinfo(name)
        except KeyError:
            raise ValueError(f"it has no member {name!r}") from None
        if info.file_size > limit:
            raise ValueError(f"member {name!r} holds {self._more(limit)}")
        with self.archive.open(info) as member:
            data = member.read(limit + 1)
        self.spend(len(data), f"member {name!r}")
        return data

    def spend(self, n_bytes: int, what: str) -> None:
        if n_bytes > self.left:
            raise ValueError(f"{what} holds {self._more(self.left)}")
        self.left -= n_bytes

    def _more(self, limit: int) -> str:
        return f"more than the {limit} bytes left of max_bytes={self.max_bytes}"


def _read(budget: _Budget) -> dict[tuple, Announced]:
    """Every setting: read within the budget first, then checked by re-playing it."""
    text = budget.read("index.json", MAX_INDEX_CHARS)
    entries, drawn_as = _check_index(json.loads(text, parse_constant=_refuse_constant))
    with tempfile.TemporaryDirectory() as folder:
        shown = [
            _setting(budget, k, entry, Path(folder)) for k, entry in enumerate(entries)
        ]
    keys = [key for key, *_ in shown]
    for key, label, _, experiment, _ in shown:
        if keys.count(key) > 1:
            raise ValueError(f"{label} is announced twice")
        check_evaluation(experiment, label)
        check_training(experiment.result, label)
    if not _check_pictures([row[1:] for row in shown], drawn_as):
        return {key: Announced(e, b"", ()) for key, _, _, e, _ in shown}
    return {key: Announced(e, png, drawn_as) for key, _, _, e, png in shown}


def _setting(budget: _Budget, k: int, entry: dict, folder: Path) -> tuple:
    """Setting ``k``'s (key, label, picture's name, experiment, picture), as stored."""
    copy, left = folder / "result.npz", budget.left
    copy.write_bytes(budget.read(entry["member"]))
    try:
        result = load(copy, max_bytes=budget.left)
    except ValueError as error:  # named as the member, not as the copy
        said = str(error).removeprefix(f"{str(copy)!r} ")
        within = f"{left} bytes were left of max_bytes={budget.max_bytes}"
        raise ValueError(f"member {entry['member']!r} {said} ({within})") from None
    arrays = (result.q, result.returns, result.lengths)
    budget.spend(sum(a.nbytes for a in arrays), f"{entry['member']}'s arrays")
    label = _label(k, entry["member"], result)
    experiment = Experiment(result, _evaluation(entry, result, label))
    png = budget.read(entry["png"])
    if not png.startswith(PNG_SIGNATURE):
        raise ValueError(f"member {entry['png']!r} is not a PNG image")
    episodes, engine = entry["eval_episodes"], entry["engine"]
    key = result_key(
        result.env_id, result.config, result.seeds, episodes, engine, result.env_kwargs
    )
    return key, label, entry["png"], experiment, png


def _refuse_constant(name: str) -> None:
    raise ValueError(f"index.json holds {name}, which no evaluation gives")


def _check_index(index: object) -> tuple[list[dict], tuple]:
    """The index's settings and its ``drawn_as``, every field checked."""
    if not isinstance(index, dict) or index.get("format") != FORMAT:
        raise ValueError("it was not written by rlcourse.teaching.announced")
    if index.get("version") != VERSION or type(index.get("version")) is not int:
        raise ValueError(f"format version {index.get('version')!r} is not {VERSION}")
    _check_keys("index.json", index, _INDEX_KEYS)
    settings = index["settings"]
    if not isinstance(settings, list) or not 1 <= len(settings) <= MAX_SETTINGS:
        raise ValueError(f"`settings` must be a list of 1 to {MAX_SETTINGS} settings")
    entries = [_check_entry(k, entry) for k, entry in enumerate(settings)]
    named = ["index.json", *(e[m] for e in entries for m in ("member", "png"))]
    for name in named:
        if named.count(name) > 1:
            raise ValueError(
                f"member {name!r} is named more than once: each setting reads "
                f"members of its own"
            )
    return entries, _check_drawn_as(index["drawn_as"])


def _check_keys(where: str, fields: dict, expected: Sequence[str]) -> None:
    missing = [k for k in expected if k not in fields]
    unknown = sorted(map(repr, set(fields) - set(expected)))
    wrong = ["lacks " + ", ".join(missing)] * bool(missing)
    wrong += ["has unknown " + ", ".join(unknown)] * bool(unknown)
    if wrong:
        must = f"{where} must hold exactly {', '.join(expected)}"
        raise ValueError(f"{must}: it {'; it '.join(wrong)}")


def _check_entry(k: int, entry: object) -> dict:
    """One setting of the index, every field checked; its arrays as numpy."""
    where = f"settings[{k}]"
    if not isinstance(entry, dict):
        raise ValueError(f"{where} must be a JSON object, got {entry!r:.80}")
    _check_keys(where, entry, _ENTRY_KEYS)
    for name in ("member", "png"):
        if not isinstance(entry[name], str):
            raise ValueError(
                f"{where}.{name} must be a member's name, got {entry[name]!r:.80}"
            )
    most = MAX_EVAL_EPISODES
    episodes = check_int(f"{where}.eval_episodes", entry["eval_episodes"], 1, most)
    check_int(f"{where}.referee_episodes", entry["referee_episodes"], 0, episodes)
    evaluated_on = ("fast", "gymnasium")  # never "auto"
    for name, allowed in (("engine", ENGINES), ("evaluation_engine", evaluated_on)):
        if not isinstance(entry[name], str) or entry[name] not in allowed:
            raise ValueError(
                f"{where}.{name} must be one of {allowed}, got {entry[name]!r:.80}"
            )
    threshold = entry["threshold"]
    if threshold is not None:  # ±inf, from 1e400, differs from the re-play's
        check_range(f"{where}.threshold", threshold, -math.inf, math.inf)
    arrays = {
        name: _matrix(f"{where}.{name}", entry[name], episodes, name)
        for name in _EVALUATION
    }
    return {**entry, **arrays}


def _matrix(where: str, rows: object, episodes: int, name: str) -> np.ndarray:
    """Rows of ``episodes`` values, each as :data:`_EVALUATION` says, as an array."""
    if not isinstance(rows, list) or not all(
        isinstance(row, list) and len(row) == episodes for row in rows
    ):
        raise ValueError(f"{where} must be a list of rows of {episodes} values each")
    dtype, kind, fits = _EVALUATION[name]
    bad = [x for row in rows for x in row if not fits(x)]
    if bad:
        raise ValueError(f"{where} must hold {kind}, got {bad[0]!r:.80}")
    return np.array(rows, dtype=dtype).reshape(len(rows), episodes)


def _check_drawn_as(drawn_as: object) -> tuple:
    """The figure's (window, width, height, dpi, projector scale), in range."""
    if not isinstance(drawn_as, list) or len(drawn_as) != 5:
        raise ValueError(f"`drawn_as` {drawn_as!r:.80} is not a figure's 5 numbers")
    window = check_int("drawn_as[0] (the window)", drawn_as[0], 1, MAX_EPISODES)
    width = check_range("drawn_as[1] (the width)", drawn_as[1], 0.1, 100)
    height = check_range("drawn_as[2] (the height)", drawn_as[2], 0.1, 100)
    dpi = check_range("drawn_as[3] (the dpi)", drawn_as[3], 1, 1000)
    scale = check_range("drawn_as[4] (the projector scale)", drawn_as[4], 0.1, 10)
    if width * height * dpi**2 > MAX_PIXELS:
        raise ValueError(f"`drawn_as` {drawn_as} draws over {MAX_PIXELS} pixels")
    return (window, width, height, dpi, scale)


def _label(k: int, member: str, result: TrainingResult) -> str:
    """``setting 0 (0.npz: CartPole-v1, alpha=0.3)``: the fields not the preset's."""
    config = result.config
    try:
        preset = config_for(result.env_id)
    except ValueError:  # no preset: the defaults
        preset = QLearningConfig()
    changed = [
        f"{f.name}={getattr(config, f.name)!r}"
        for f in dataclasses.fields(config)
        if getattr(config, f.name) != getattr(preset, f.name)
    ]
    return f"setting {k} ({member}: {result.env_id}, {', '.join(changed) or 'preset'})"


def _evaluation(entry: dict, result: TrainingResult, label: str) -> Evaluation:
    if entry["returns"].shape[0] != len(result.seeds):
        raise ValueError(
            f"{label}: its evaluation has {entry['returns'].shape[0]} rows, not one "
            f"for each of its {len(result.seeds)} seeds"
        )
    return Evaluation(
        **{name: entry[name] for name in _EVALUATION},
        seeds=result.seeds,
        env_id=result.env_id,
        threshold=entry["threshold"],
        engine=entry["evaluation_engine"],
        referee_episodes=entry["referee_episodes"],
    )


def check_evaluation(experiment: Experiment, label: str = "the setting") -> None:
    """Play the stored Q-tables again; refuse (naming ``label`` and the first
    difference) an evaluation that differs by a bit: greedy play is deterministic.
    Without numba, every episode is played on ``gym.make``."""
    stored, result = experiment.evaluation, experiment.result
    engine = stored.engine
    if engine == "fast":  # or "gymnasium", where the fast engine cannot run
        engine = engines.choose_engine("auto", result.env_id, result.env_kwargs)
    try:
        again = evaluate(result, stored.returns.shape[1], engine=engine,
                         referee_episodes=max(1, stored.referee_episodes),
                         progress=False)  # fmt: skip
    except CrossCheckError as error:
        raise ValueError(f"{label}: its re-play failed: {error}") from None
    for name in _EVALUATION:
        mine, theirs = getattr(stored, name), getattr(again, name)
        if not np.array_equal(mine, theirs):
            i, e = np.argwhere(mine != theirs)[0]
            raise ValueError(
                f"{label}: its stored evaluation is not its Q-tables': seed "
                f"{stored.seeds[i]}, episode {e} has {name} {mine[i, e].item()!r} "
                f"in the file, {theirs[i, e].item()!r} re-played"
            )
    claims = ["threshold"]
    if engine == stored.engine:  # else more was replayed than the file claims
        claims += ["engine", "referee_episodes"]
    for name in claims:
        if getattr(stored, name) != getattr(again, name):
            raise ValueError(
                f"{label}: its evaluation says {name} {getattr(stored, name)!r}; "
                f"re-played, it is {getattr(again, name)!r} ({again.referee})"
            )


def check_training(result: TrainingResult, label: str = "the setting") -> None:
    """Re-train the first seed's first episodes, at most :data:`PREFIX_STEPS`
    steps; refuse (naming ``label`` and the first episode) returns or lengths
    that differ by a bit: training is deterministic (α 0.5 labelled 0.3 parts at
    episode 0 on CliffWalking-v1). Later episodes and other seeds are not proved.
    """
    setup = result.resolved
    limit = setup.time_limit if setup is not None else None
    engine = engines.choose_engine("auto", result.env_id, result.env_kwargs)
    steps = PREFIX_STEPS[engine]
    episodes = min(result.returns.shape[1], max(1, steps // (limit or steps)))
    if episodes == 0:
        raise ValueError(f"{label}: it holds no training episodes")
    config = dataclasses.replace(result.config, episodes=episodes)
    again = train(result.env_id, config, result.seeds[:1], engine=engine,
                  env_kwargs=result.env_kwargs, progress=False)  # fmt: skip
    if again.interrupted:
        raise KeyboardInterrupt
    for name in ("returns", "lengths"):
        mine, theirs = getattr(result, name)[0, :episodes], getattr(again, name)[0]
        if not np.array_equal(mine, theirs):
            e = int(np.flatnonzero(mine != theirs)[0])
            raise ValueError(
                f"{label}: its training is not its config's: seed "
                f"{result.seeds[0]}'s episode {e} has {name[:-1]} {mine[e].item()!r} "
                f"in the file, {theirs[e].item()!r} re-trained (first "
                f"{episodes} episodes re-trained)"
            )


def _check_pictures(shown: list[tuple], drawn_as: tuple) -> bool:
    """Refuse a picture that differs, drawn again; False if drawn_as differs here."""
    window, width, height, dpi, _ = drawn_as
    for label, name, experiment, png in shown:
        picture = ExperimentFigure(figsize=(width, height), dpi=dpi)
        if picture.drawn_as(window) != drawn_as:
            return False
        picture.draw(experiment, window=window)
        if picture.png() != png:
            raise ValueError(
                f"{label}: its picture {name!r} is not the explorer's drawing of "
                f"its results (drawn here again, it differs; if Matplotlib or "
                f"Pillow changed since, run precompute again)"
            )
    return True


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m rlcourse.teaching.announced precompute FILE ENV SETTING...``."""
    parser = argparse.ArgumentParser(prog="python -m rlcourse.teaching.announced")
    commands = parser.add_subparsers(dest="command", required=True)
    command = commands.add_parser("precompute", help="train settings, write FILE")
    command.add_argument("file", help="the results file to write (a zip archive)")
    command.add_argument("env_id", help="the Gymnasium environment, e.g. CartPole-v1")
    command.add_argument("settings", nargs="+", help='JSON objects: {"alpha": 0.3}')
    command.add_argument("--base", default="{}", help="JSON: the explorer's changes")
    command.add_argument("--seeds", type=int, nargs="+", default=list(DEFAULT_SEEDS))
    command.add_argument("--eval-episodes", type=int, default=DEFAULT_EVAL_EPISODES)
    command.add_argument("--engine", default="auto")
    command.add_argument("--env-kwargs", default="{}", help="JSON: for gymnasium.make")
    command.add_argument("--window", type=int, default=100, help="its rolling mean")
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
        print(f"{json.dumps(setting)}: {experiment.summary()} ({experiment.engines()})")
    print(f"wrote {len(experiments)} settings to {args.file}")


def _fields(text: str) -> dict:
    """A JSON object of config fields, lists made tuples (``"bins": [6, 6]``)."""
    fields = json.loads(text)
    if not isinstance(fields, dict):
        raise ValueError(f"a setting must be a JSON object, got {text!r}")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}


if __name__ == "__main__":
    main()
