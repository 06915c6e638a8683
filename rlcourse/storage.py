"""Saving and loading trained Q-tables, safely.

A result is stored as one ``.npz`` file: plain numeric arrays, plus one
JSON string with the configuration and the environment's id.

Saving never loses the previous file: everything is checked first, the
archive is written to a temporary file in the same folder, and only a
complete file replaces the old one (:func:`os.replace`), so a failure or a
Ctrl-C midway leaves the old file as it was.

Loading never unpickles and never trusts a size it has not checked. It reads
each array's header first (its dtype and shape), checks the shapes against
the stored environment's spaces and the configuration, and only then reads
the arrays, so a crafted file can at worst be refused with a ``ValueError``:
nothing in it is ever executed, and nothing larger than the environment's
table is ever allocated.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import tempfile
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np

from rlcourse.config import QLearningConfig
from rlcourse.discretization import Discretizer
from rlcourse.training import TrainingResult
from rlcourse.validation import MAX_TABLE_BYTES, check_reproducible_env

FORMAT = "rlcourse-q-table"
VERSION = 1
#: The arrays of a file and the kind of number each must hold.
_ARRAYS = {
    "q": np.floating,
    "returns": np.floating,
    "lengths": np.integer,
    "seeds": np.integer,
}
#: The arrays' ranks: q is (seeds, states, actions), the others (seeds, ...).
_RANKS = {"q": 3, "returns": 2, "lengths": 2, "seeds": 1}
#: The longest meta JSON accepted, in characters (a real one is < 2 kB).
MAX_META_CHARS = 65_536
#: The deepest nesting of lists and dicts accepted in the meta JSON.
MAX_META_DEPTH = 8
_INT64_MAX = 2**63 - 1


def save(result: TrainingResult, path: str | os.PathLike) -> None:
    """Write ``result`` to ``path`` (an ``.npz`` file), never losing the old one.

    Everything that could make the save fail is checked before the disk is
    touched; the file is then written next to ``path`` under a temporary
    name and renamed over ``path`` only once it is complete.

    Args:
        result: What :func:`~rlcourse.training.train` returned.
        path: The file to write (replaced if it exists).

    Raises:
        TypeError: If ``result`` is not a TrainingResult, or holds something
            that cannot be stored (an object array, ``env_kwargs`` that are
            not JSON values); the message names the field.
        ValueError: If a seed does not fit in a 64-bit integer, or a field
            has the wrong shape or holds NaN.

    Example:
        >>> import tempfile, pathlib
        >>> from rlcourse.training import train
        >>> from rlcourse.config import QLearningConfig
        >>> result = train("FrozenLake-v1", QLearningConfig(episodes=5))
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "lake.npz"
        >>> save(result, path)
        >>> bool((load(path).q == result.q).all())
        True
    """
    arrays, meta_json = _prepare(result)
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, temporary = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, **arrays, meta=np.array(meta_json))
            f.flush()
            os.fsync(f.fileno())
        os.chmod(temporary, _mode_for(path))
        os.replace(temporary, path)
    except BaseException:  # Ctrl-C included: the old file stays whole
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _prepare(result: TrainingResult) -> tuple[dict[str, np.ndarray], str]:
    """Check ``result`` and return its arrays and meta JSON; nothing is written."""
    if not isinstance(result, TrainingResult):
        raise TypeError(
            f"`result` must be a TrainingResult, got {type(result).__name__}"
        )
    arrays = {}
    for name, kind in _ARRAYS.items():
        value = result.seeds if name == "seeds" else getattr(result, name)
        if name == "seeds":
            seeds = tuple(value)
            bad = [s for s in seeds if not 0 <= int(s) <= _INT64_MAX]
            if bad:
                raise ValueError(
                    f"Cannot save: `seeds` must be ints in [0, 2**63 - 1] to be "
                    f"stored, got {bad[0]!r}"
                )
            value = np.array([int(s) for s in seeds], dtype=np.int64).reshape(-1)
        array = np.asarray(value)
        if array.dtype.hasobject or not np.issubdtype(array.dtype, kind):
            raise TypeError(
                f"Cannot save: `{name}` must be an array of "
                f"{'floats' if kind is np.floating else 'ints'}, got dtype "
                f"{array.dtype}"
            )
        if array.ndim != _RANKS[name]:
            raise ValueError(
                f"Cannot save: `{name}` must have {_RANKS[name]} dimensions, got "
                f"shape {array.shape}"
            )
        arrays[name] = array
    if not np.isfinite(arrays["q"]).all():
        raise ValueError("Cannot save: `q` holds NaN or infinite values")
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "env_id": result.env_id,
        "env_kwargs": result.env_kwargs,
        "config": dataclasses.asdict(result.config),
        "discretizer": None
        if result.discretizer is None
        else {
            "low": result.discretizer.low.tolist(),
            "high": result.discretizer.high.tolist(),
            "bins": list(result.discretizer.bins),
        },
        "steps": result.steps,
        "seconds": result.seconds,
        "engine": result.engine,
        "interrupted": result.interrupted,
    }
    for field, value in meta.items():
        try:
            json.dumps(value, allow_nan=False, default=_plain)
        except (TypeError, ValueError) as err:
            raise TypeError(
                f"Cannot save: `{field}`={value!r} must hold only JSON values "
                f"(finite numbers, strings, lists, dicts): {err}"
            ) from None
    return arrays, json.dumps(meta, allow_nan=False, default=_plain)


def _plain(value):
    """numpy numbers (``np.int64(3)``) are stored as the Python number."""
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")


def _mode_for(path: Path) -> int:
    """The permissions to give the new file: the old file's, else the default."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def load(
    path: str | os.PathLike, *, max_bytes: int | None = MAX_TABLE_BYTES
) -> TrainingResult:
    """Read a result written by :func:`save`, checking every field first.

    The headers of the arrays are read and checked before any array: the
    Q-tables must have one row per state and one column per action of the
    stored environment (made with ``gymnasium.make``, never from anything
    but a registered id), one table per seed, and ``returns`` and
    ``lengths`` one row per seed and one column per finished episode.

    Args:
        path: The ``.npz`` file.
        max_bytes: Refuse files whose arrays would take more memory than this
            (default :data:`rlcourse.validation.MAX_TABLE_BYTES`, 2 GiB);
            None for no limit.

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        ValueError: If the file is truncated, not an rlcourse file, holds
            pickled objects, claims sizes that do not fit its environment or
            ``max_bytes``, or its fields disagree with each other.
    """
    try:
        with open(path, "rb") as f:
            start = f.read(6)
        if start == np.lib.format.MAGIC_PREFIX:
            raise ValueError("it holds a single array, not an .npz archive")
        with zipfile.ZipFile(path) as archive:
            return _read(archive, max_bytes)
    except FileNotFoundError:
        raise
    except (
        ValueError,
        TypeError,
        KeyError,
        OSError,
        EOFError,
        RecursionError,
        zipfile.BadZipFile,
        gym.error.Error,
    ) as err:
        raise ValueError(
            f"{os.fspath(path)!r} is not a valid rlcourse file: {err}"
        ) from None


def _read(archive: zipfile.ZipFile, max_bytes: int | None) -> TrainingResult:
    members = {name.removesuffix(".npy"): name for name in archive.namelist()}
    missing = {"meta", *_ARRAYS} - set(members)
    if missing:
        raise ValueError(f"it lacks the fields {sorted(missing)}")
    extra = set(members) - {"meta", *_ARRAYS}
    if extra:
        raise ValueError(f"it has unexpected fields {sorted(extra)}")
    headers = {name: _header(archive, members[name]) for name in members}

    meta = _read_meta(archive, members["meta"], *headers["meta"])
    config = _config(meta)
    env_id, env_kwargs = _environment(meta)
    shapes = {}
    for name, kind in _ARRAYS.items():
        shape, dtype = headers[name]
        if dtype.hasobject or not np.issubdtype(dtype, kind):
            raise ValueError(f"field {name!r} has dtype {dtype}")
        if len(shape) != _RANKS[name]:
            raise ValueError(
                f"field {name!r} must have {_RANKS[name]} dimensions, got shape {shape}"
            )
        shapes[name] = shape
    total = sum(math.prod(headers[n][0]) * headers[n][1].itemsize for n in _ARRAYS)
    if max_bytes is not None and total > max_bytes:
        raise ValueError(
            f"its arrays would take {_size(total)}, more than max_bytes="
            f"{max_bytes} ({_size(max_bytes)}); pass load(path, max_bytes=None) "
            f"to read it anyway"
        )
    (n_seeds,) = shapes["seeds"]
    if n_seeds < 1:
        raise ValueError("it holds no seeds")
    discretizer = _check_table(env_id, env_kwargs, config, meta, shapes["q"], n_seeds)
    if shapes["returns"] != shapes["lengths"] or shapes["returns"][0] != n_seeds:
        raise ValueError(
            f"returns {shapes['returns']} and lengths {shapes['lengths']} do not "
            f"match {n_seeds} seeds"
        )
    episodes = shapes["returns"][1]
    interrupted = meta.get("interrupted")
    if not isinstance(interrupted, bool):
        raise ValueError(f"`interrupted` must be true or false, got {interrupted!r}")
    if episodes > config.episodes or (episodes < config.episodes) != interrupted:
        raise ValueError(
            f"returns hold {episodes} episodes per seed, but config.episodes is "
            f"{config.episodes} and interrupted is {interrupted}"
        )
    arrays = {name: _array(archive, members[name]) for name in _ARRAYS}
    if not np.isfinite(arrays["q"]).all():
        raise ValueError("the Q-tables hold NaN or infinite values")
    seeds = tuple(int(s) for s in arrays["seeds"])
    if min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise ValueError(f"the seeds must be distinct ints >= 0, got {seeds}")
    return TrainingResult(
        returns=arrays["returns"],
        lengths=arrays["lengths"],
        q=arrays["q"],
        config=config,
        seeds=seeds,
        env_id=env_id,
        env_kwargs=env_kwargs,
        discretizer=discretizer,
        steps=_number(meta, "steps", int),
        seconds=_number(meta, "seconds", float),
        engine=str(meta.get("engine")),
        interrupted=interrupted,
    )


def _header(archive: zipfile.ZipFile, member: str) -> tuple[tuple, np.dtype]:
    """Read one member's ``.npy`` header: its shape and dtype, not its data."""
    with archive.open(member) as f:
        shape, _, dtype = _read_header(f, member)
    return shape, dtype


def _read_header(f, member: str) -> tuple[tuple, bool, np.dtype]:
    version = np.lib.format.read_magic(f)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
    else:
        raise ValueError(f"field {member!r} has .npy format version {version}")
    return tuple(int(n) for n in shape), bool(fortran), dtype


def _array(archive: zipfile.ZipFile, member: str) -> np.ndarray:
    """Read one member's array, in chunks: memory grows only with the data found."""
    with archive.open(member) as f:
        shape, fortran, dtype = _read_header(f, member)
        if dtype.hasobject:
            raise ValueError(f"field {member!r} holds Python objects")
        n_bytes = math.prod(shape) * dtype.itemsize
        data = bytearray()
        while len(data) < n_bytes:
            chunk = f.read(min(1 << 20, n_bytes - len(data)))
            if not chunk:
                raise ValueError(
                    f"field {member!r} is truncated: {len(data)} of {n_bytes} bytes"
                )
            data += chunk
    array = np.frombuffer(data, dtype=dtype, count=math.prod(shape))
    return array.reshape(shape, order="F" if fortran else "C")


def _read_meta(archive, member: str, shape: tuple, dtype: np.dtype) -> dict:
    if dtype.kind != "U" or shape != ():
        raise ValueError("field 'meta' is not a JSON string")
    if dtype.itemsize // 4 > MAX_META_CHARS:
        raise ValueError(
            f"field 'meta' holds {dtype.itemsize // 4} characters, more than "
            f"{MAX_META_CHARS}"
        )
    meta = json.loads(str(_array(archive, member)))
    _check_depth(meta)
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError("it was not written by rlcourse.save")
    if meta.get("version") != VERSION:
        raise ValueError(f"format version {meta.get('version')!r} is not {VERSION}")
    return meta


def _check_depth(value) -> None:
    """Refuse JSON nested deeper than :data:`MAX_META_DEPTH` (no recursion)."""
    stack = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (dict, list)):
            if depth >= MAX_META_DEPTH:
                raise ValueError(
                    f"field 'meta' is nested more than {MAX_META_DEPTH} levels deep"
                )
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)


def _config(meta: dict) -> QLearningConfig:
    fields = meta.get("config")
    if not isinstance(fields, dict):
        raise ValueError("`config` is not a JSON object")
    names = {f.name for f in dataclasses.fields(QLearningConfig)}
    unknown = set(fields) - names
    if unknown:
        raise ValueError(f"`config` has unknown fields {sorted(unknown)}")
    fields = dict(fields)
    for name in ("bins", "low", "high"):
        if isinstance(fields.get(name), list):
            fields[name] = tuple(fields[name])
    return QLearningConfig(**fields)


def _environment(meta: dict) -> tuple[str, dict]:
    env_id, env_kwargs = meta.get("env_id"), meta.get("env_kwargs")
    # Only registered ids: "module:Env" would import a module named in the file.
    if not isinstance(env_id, str) or env_id not in gym.registry:
        raise ValueError(f"`env_id` {env_id!r} is not a registered Gymnasium id")
    if not isinstance(env_kwargs, dict):
        raise ValueError("env_kwargs is not a dict")
    check_reproducible_env(env_id, env_kwargs)
    return env_id, env_kwargs


def _check_table(env_id, env_kwargs, config, meta, q_shape, n_seeds):
    """Check ``q_shape`` against the stored environment; return the discretizer.

    The Q-tables must be ``(n_seeds, n_states, n_actions)`` for the stored
    environment's action space and its observation space (discrete), or the
    bins of the config (a box). The discretizer is built only once its size
    is known to be the table's.
    """
    from rlcourse.environments import make_env, n_actions
    from rlcourse.validation import check_bins

    env = make_env(env_id, env_kwargs)
    try:
        actions = n_actions(env)
        space = env.observation_space
        disc_meta = meta.get("discretizer")
        if isinstance(space, gym.spaces.Discrete):
            if config.bins is not None or disc_meta is not None:
                raise ValueError(
                    f"{env_id} has a discrete observation space, but the file "
                    f"has bins {config.bins!r}"
                )
            states, bins = int(space.n), None
        elif isinstance(space, gym.spaces.Box) and config.bins is not None:
            bins = check_bins(config.bins, n_dims=math.prod(space.shape))
            states = math.prod(bins)
        else:
            raise ValueError(f"config.bins={config.bins!r} does not fit {space}")
        if q_shape != (n_seeds, states, actions):
            raise ValueError(
                f"Q-tables of shape {q_shape} do not fit {n_seeds} seeds of "
                f"{env_id}: expected ({n_seeds}, {states}, {actions}) "
                f"({states} states, {actions} actions)"
            )
        if bins is None:
            return None
        if not isinstance(disc_meta, dict) or list(bins) != disc_meta.get("bins"):
            raise ValueError(
                f"the stored discretizer does not match config.bins={config.bins!r}"
            )
        stored = Discretizer(disc_meta["low"], disc_meta["high"], bins)
        expected = Discretizer.from_space(space, bins, config.low, config.high)
        if stored != expected:
            raise ValueError(
                f"the stored discretizer {stored} is not the one config and "
                f"{env_id} give: {expected}"
            )
        return stored
    finally:
        env.close()


def _number(meta: dict, name: str, kind: type):
    value = meta.get(name)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"`{name}` must be a number, got {value!r}")
    return kind(value)


def _size(n_bytes: float) -> str:
    """``2**47`` -> ``'128.0 TiB'``."""
    if n_bytes < 1024:
        return f"{n_bytes:.0f} bytes"
    for unit in ("KiB", "MiB", "GiB", "TiB"):
        n_bytes /= 1024
        if n_bytes < 1024 or unit == "TiB":
            break
    return f"{n_bytes:.1f} {unit}"
