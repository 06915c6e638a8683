"""Saving and loading trained Q-tables, safely.

A result is one ``.npz`` file: the arrays ``q``, ``returns``, ``lengths`` and
``seeds``, and a JSON string ``meta``. Saving checks everything, then replaces
the old file whole or not at all. Loading never unpickles, opens only a
regular file, and checks each member's size and ``.npy`` header against
``max_bytes``, the bytes it holds and the environment before reading an array.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import zipfile
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

from rlcourse._io import open_regular_file, write_atomically
from rlcourse.core.config import QLearningConfig
from rlcourse.core.discretization import Discretizer
from rlcourse.core.environments import Resolved, check_reproducible_env, resolve
from rlcourse.core.evaluation import check_tables
from rlcourse.core.tiles import TileCoder
from rlcourse.core.training import TrainingResult
from rlcourse.core.validation import (
    INT64_MAX,
    MAX_TABLE_BYTES,
    check_int,
    check_range,
    check_seeds,
    coder_bytes,
    format_bytes,
)

FORMAT = "rlcourse-q-table"
VERSION = 1
#: Each array: its dtype (in the machine's byte order) and its rank.
_ARRAYS = {
    "q": (np.dtype(np.float64), 3),  # (seeds, states, actions)
    "returns": (np.dtype(np.float64), 2),  # (seeds, episodes)
    "lengths": (np.dtype(np.int64), 2),
    "seeds": (np.dtype(np.int64), 1),
}
_MEMBERS = sorted(f"{name}.npy" for name in (*_ARRAYS, "meta"))
#: The run's figures kept in the meta JSON, named as in TrainingResult.
_RUN_FIELDS = ("steps", "seconds", "engine", "interrupted")
_ENGINES = ("gymnasium", "fast")
#: The longest meta JSON accepted, in characters (a real one is < 2 kB).
MAX_META_CHARS = 65_536
#: The most bytes a member unpacks to per byte stored, by compression (deflate
#: makes at most 1032 of one): no honest member states more.
_MOST_PER_BYTE = {zipfile.ZIP_STORED: 1, zipfile.ZIP_DEFLATED: 1032}
#: What reading a damaged file raises (RecursionError: JSON nested too deep).
_INVALID = (ValueError, TypeError, KeyError, OSError, EOFError, RecursionError,
            zipfile.BadZipFile, gym.error.Error)  # fmt: skip


def save(result: TrainingResult, path: str | os.PathLike) -> None:
    """Write ``result`` to ``path`` (an ``.npz`` file), never losing the old one.

    An old file keeps its permissions. A wrong dtype, shape or value (NaN in
    ``q``), or ``env_kwargs`` that are not JSON values, write nothing.

    Example:
        >>> import tempfile, pathlib
        >>> from rlcourse.engines import train
        >>> result = train("FrozenLake-v1", QLearningConfig(episodes=5))
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "lake.npz"
        >>> save(result, path)
        >>> bool((load(path).q == result.q).all())
        True
    """
    if not isinstance(result, TrainingResult):
        raise TypeError(f"`result` must be a TrainingResult, got {result!r}")
    check_seeds(result.seeds)  # as train checks them: each fits an int64
    arrays: dict[str, Any] = {
        n: np.asarray(getattr(result, n)) for n in ("q", "returns", "lengths")
    }
    arrays["seeds"] = np.array([int(s) for s in result.seeds], dtype=np.int64)
    run = {name: getattr(result, name) for name in _RUN_FIELDS}
    _check_form(arrays, result.config, run)
    check_tables(arrays["q"])  # finite
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "env_id": result.env_id,
        "env_kwargs": result.env_kwargs,
        "config": dataclasses.asdict(result.config),
        "discretizer": _discretizer_json(result.discretizer),
        **run,
    }
    try:
        text = np.array(json.dumps(meta, allow_nan=False, default=_plain))
    except (TypeError, ValueError) as err:
        raise TypeError(
            f"Cannot save: `env_kwargs`={result.env_kwargs!r} and `env_id`="
            f"{result.env_id!r} must hold only JSON values (finite numbers, "
            f"strings, lists, dicts): {err}"
        ) from None
    write_atomically(path, lambda f: np.savez_compressed(f, **arrays, meta=text))


def _check_form(arrays: dict, config, run: dict) -> None:
    """The checks of :func:`save` and :func:`load`, on arrays or ``.npy`` headers."""
    for name, (dtype, rank) in _ARRAYS.items():
        if arrays[name].dtype != dtype:
            kind = "floats" if dtype.kind == "f" else "ints"
            raise TypeError(
                f"`{name}` must be an array of {kind}, got dtype {arrays[name].dtype}:"
                f" rlcourse stores {dtype} in the machine's byte order"
            )
        if len(arrays[name].shape) != rank:
            raise ValueError(
                f"`{name}` must have {rank} dimensions, got shape {arrays[name].shape}"
            )
    if not isinstance(config, QLearningConfig):
        raise TypeError(f"`config` must be a QLearningConfig, got {config!r}")
    check_int("steps", run["steps"], minimum=0, maximum=INT64_MAX)
    check_range("seconds", run["seconds"], 0, math.inf, high_open=True)
    if run["engine"] not in _ENGINES:
        raise ValueError(f"`engine` must be one of {_ENGINES}, got {run['engine']!r}")
    interrupted = run["interrupted"]
    if not isinstance(interrupted, bool):
        raise ValueError(f"`interrupted` must be true or false, got {interrupted!r}")
    (n_seeds,) = arrays["seeds"].shape
    q, returns, lengths = (arrays[name].shape for name in ("q", "returns", "lengths"))
    if n_seeds < 1 or q[0] != n_seeds:
        raise ValueError(f"`q` {q} must hold one table for each of {n_seeds} seeds")
    if returns != lengths or returns[0] != n_seeds:
        raise ValueError(
            f"returns {returns} and lengths {lengths} do not match {n_seeds} seeds"
        )
    if returns[1] > config.episodes or (returns[1] < config.episodes) != interrupted:
        raise ValueError(
            f"returns hold {returns[1]} episodes per seed, but config.episodes is "
            f"{config.episodes} and interrupted is {interrupted}"
        )


def _plain(value):
    """numpy numbers (``np.int64(3)``) are stored as the Python number."""
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")


def load(
    path: str | os.PathLike, *, max_bytes: int | None = MAX_TABLE_BYTES
) -> TrainingResult:
    """Read a result written by :func:`save`, checking every field first.

    A file whose arrays and discretizer would take more than ``max_bytes``
    (None: no limit) is refused before they are read. Anything wrong but a
    missing file (truncated, pickled, sizes that do not fit, ...) is a ValueError.
    """
    try:
        with open_regular_file(path) as f:
            if f.read(4) != b"PK\x03\x04":
                raise ValueError("it is not an .npz archive (a zip file)")
            f.seek(0)
            with np.load(f, allow_pickle=False) as npz:
                return _read(npz, os.fstat(f.fileno()).st_size, max_bytes)
    except FileNotFoundError:
        raise
    except _INVALID as err:
        raise ValueError(
            f"{os.fspath(path)!r} is not a valid rlcourse file: {err}"
        ) from None


class _Header(NamedTuple):
    """What a member's ``.npy`` header says, read before its data."""

    shape: tuple[int, ...]
    dtype: np.dtype
    offset: int  # where the data starts
    n_bytes: int  # how much data it claims


def _read(npz, file_size: int, max_bytes: int | None) -> TrainingResult:
    infos = _members(npz.zip, file_size)
    headers = {name[:-4]: _header(npz.zip, info) for name, info in infos.items()}
    meta = _read_meta(npz, headers["meta"])
    config = _config(meta)
    env_id, env_kwargs = _environment(meta)
    _check_form(headers, config, meta)
    total = sum(headers[name].n_bytes for name in _ARRAYS)
    _check_max_bytes("its arrays", total, max_bytes)
    env = resolve(env_id, env_kwargs).fit(config)
    states, actions = env.table_shape(config)
    expected = (headers["q"].shape[0], states, actions)
    if headers["q"].shape != expected:
        raise ValueError(
            f"Q-tables of shape {headers['q'].shape} do not fit {expected[0]} seeds "
            f"of {env_id}: expected {expected} ({states} states, {actions} actions)"
        )
    coder = coder_bytes(env.observation_space, config.bins, config.tilings)
    both = f"its arrays ({format_bytes(total)}) and their discretizer"
    _check_max_bytes(f"{both} ({format_bytes(coder)})", total + coder, max_bytes)
    for name, header in headers.items():
        held = infos[f"{name}.npy"].file_size - header.offset
        if header.n_bytes > held:
            raise ValueError(
                f"field {name!r} is truncated: its header claims {header.n_bytes} "
                f"bytes of data, the member holds {held}"
            )
    discretizer = _discretizer(env, config, meta.get("discretizer"))
    arrays = {name: npz[name] for name in _ARRAYS}
    seeds = check_seeds(tuple(int(s) for s in arrays["seeds"]))
    check_tables(arrays["q"])  # finite
    run = {name: meta[name] for name in _RUN_FIELDS}
    result = TrainingResult(
        **{name: arrays[name] for name in ("returns", "lengths", "q")},
        config=config,
        seeds=seeds,
        env_id=env.env_id,
        env_kwargs=env.env_kwargs,
        discretizer=discretizer,
        **{**run, "seconds": float(run["seconds"])},
    )
    object.__setattr__(result, "resolved", env)  # for evaluate to reuse
    return result


def _check_max_bytes(what: str, n_bytes: int, max_bytes: int | None) -> None:
    if max_bytes is not None and n_bytes > max_bytes:
        raise ValueError(
            f"{what} would take {format_bytes(n_bytes)}, more than max_bytes="
            f"{max_bytes} ({format_bytes(max_bytes)}); pass load(path, max_bytes=None) "
            f"to read it anyway"
        )


def _members(archive: zipfile.ZipFile, file_size: int) -> dict[str, zipfile.ZipInfo]:
    """The archive's members by name, each once, with sizes it can really hold."""
    names = archive.namelist()
    if len(set(names)) != len(names):
        twice = sorted({name for name in names if names.count(name) > 1})
        raise ValueError(f"it holds the members {twice} more than once")
    if sorted(names) != _MEMBERS:
        missing, extra = set(_MEMBERS) - set(names), set(names) - set(_MEMBERS)
        if missing:
            raise ValueError(f"it lacks the fields {sorted(missing)}")
        raise ValueError(f"it has unexpected fields {sorted(extra)}")
    infos = {info.filename: info for info in archive.infolist()}
    for name, info in infos.items():
        packed = info.compress_size
        most = _MOST_PER_BYTE.get(info.compress_type, 0) * packed + 64  # some slack
        if packed > file_size or info.file_size > most:
            raise ValueError(
                f"member {name!r} claims {info.file_size} bytes from {packed} "
                f"stored bytes (compression {info.compress_type}): more than "
                f"deflate can give"
            )
    return infos


def _header(archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> _Header:
    with archive.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version not in ((1, 0), (2, 0)):
            raise ValueError(f"{info.filename!r} has .npy format version {version}")
        read = getattr(np.lib.format, f"read_array_header_{version[0]}_0")
        shape, _, dtype = read(f)
        shape = tuple(int(n) for n in shape)
        if any(n < 0 for n in shape):
            raise ValueError(f"{info.filename!r} claims the shape {shape}")
        return _Header(shape, dtype, f.tell(), math.prod(shape) * dtype.itemsize)


def _read_meta(npz, header: _Header) -> dict:
    if header.dtype.kind != "U" or header.shape != ():
        raise ValueError("field 'meta' is not a JSON string")
    if header.dtype.itemsize // 4 > MAX_META_CHARS:
        raise ValueError(
            f"field 'meta' holds {header.dtype.itemsize // 4} characters, more "
            f"than {MAX_META_CHARS}"
        )
    meta = json.loads(str(npz["meta"]))
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError("it was not written by rlcourse.save")
    if meta.get("version") != VERSION:
        raise ValueError(f"format version {meta.get('version')!r} is not {VERSION}")
    missing = sorted(set(_RUN_FIELDS) - set(meta))
    if missing:
        raise ValueError(f"its meta lacks the fields {missing}")
    return meta


def _config(meta: dict) -> QLearningConfig:
    fields = meta.get("config")
    if not isinstance(fields, dict):
        raise ValueError("`config` is not a JSON object")
    unknown = set(fields) - {f.name for f in dataclasses.fields(QLearningConfig)}
    if unknown:
        raise ValueError(f"`config` has unknown fields {sorted(unknown)}")
    lists = {k: tuple(v) for k, v in fields.items() if isinstance(v, list)}
    return QLearningConfig(**{**fields, **lists})  # bins, low, high: tuples


def _environment(meta: dict) -> tuple[str, dict]:
    env_id, env_kwargs = meta.get("env_id"), meta.get("env_kwargs")
    # Only registered ids: "module:Env" would import a module named in the file.
    if not isinstance(env_id, str) or env_id not in gym.registry:
        raise ValueError(f"`env_id` {env_id!r} is not a registered Gymnasium id")
    if not isinstance(env_kwargs, dict):
        raise ValueError("env_kwargs is not a dict")
    check_reproducible_env(env_id, env_kwargs)
    return env_id, env_kwargs


def _discretizer_json(disc: Discretizer | TileCoder | None) -> dict | None:
    if disc is None:
        return None
    box = {"low": disc.low.tolist(), "high": disc.high.tolist(), "bins": disc.bins}
    if isinstance(disc, TileCoder):
        return {**box, "bins": list(disc.bins), "tilings": disc.tilings}
    return box


def _discretizer(
    env: Resolved, config: QLearningConfig, stored: object
) -> Discretizer | TileCoder | None:
    """The discretizer (or tile coder) of ``config`` on ``env``, if stored."""
    expected = env.coder(config)
    if json.loads(json.dumps(_discretizer_json(expected))) != stored:
        raise ValueError(
            f"the stored discretizer {stored} is not the one the config and the "
            f"environment give: {_discretizer_json(expected)}"
        )
    return expected
