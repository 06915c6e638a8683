"""Saving and loading trained Q-tables, safely.

A result is stored as one ``.npz`` file: plain numeric arrays, plus one
JSON string with the configuration and the environment's id. Loading uses
``allow_pickle=False`` and checks every field, so a file from elsewhere can
at worst be refused: nothing in it is ever executed.
"""

from __future__ import annotations

import dataclasses
import json
import os
import zipfile

import numpy as np

from rlcourse.config import QLearningConfig
from rlcourse.discretization import Discretizer
from rlcourse.training import TrainingResult

FORMAT = "rlcourse-q-table"
VERSION = 1
_ARRAYS = {
    "q": np.floating,
    "returns": np.floating,
    "lengths": np.integer,
    "seeds": np.integer,
}


def save(result: TrainingResult, path: str | os.PathLike) -> None:
    """Write ``result`` to ``path`` (an ``.npz`` file).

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
    if not isinstance(result, TrainingResult):
        raise TypeError(
            f"`result` must be a TrainingResult, got {type(result).__name__}"
        )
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
    try:
        meta_json = json.dumps(meta)
    except TypeError as err:
        raise TypeError(
            f"Cannot save: `env_kwargs`={result.env_kwargs!r} must hold only "
            f"JSON values (numbers, strings, lists, dicts): {err}"
        ) from None
    with open(path, "wb") as f:
        np.savez_compressed(
            f,
            q=result.q,
            returns=result.returns,
            lengths=result.lengths,
            seeds=np.asarray(result.seeds, dtype=np.int64),
            meta=np.array(meta_json),
        )


def load(path: str | os.PathLike) -> TrainingResult:
    """Read a result written by :func:`save`.

    Raises:
        ValueError: If the file is truncated, not an rlcourse file, holds
            pickled objects, or its fields disagree with each other.
    """
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError("it holds a single array, not an .npz archive")
        with data:
            missing = {"meta", *_ARRAYS} - set(data.files)
            if missing:
                raise ValueError(f"it lacks the fields {sorted(missing)}")
            arrays = {name: data[name] for name in _ARRAYS}
            meta_array = data["meta"]
    except FileNotFoundError:
        raise
    except (ValueError, OSError, zipfile.BadZipFile, EOFError, KeyError) as err:
        raise ValueError(
            f"{os.fspath(path)!r} is not a valid rlcourse file: {err}"
        ) from None
    try:
        return _rebuild(arrays, meta_array)
    except (ValueError, TypeError, KeyError) as err:
        raise ValueError(
            f"{os.fspath(path)!r} is not a valid rlcourse file: {err}"
        ) from None


def _rebuild(arrays: dict, meta_array: np.ndarray) -> TrainingResult:
    for name, kind in _ARRAYS.items():
        if not np.issubdtype(arrays[name].dtype, kind):
            raise ValueError(f"field {name!r} has dtype {arrays[name].dtype}")
    if meta_array.dtype.kind != "U" or meta_array.shape != ():
        raise ValueError("field 'meta' is not a JSON string")
    meta = json.loads(str(meta_array))
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ValueError("it was not written by rlcourse.save")
    if meta.get("version") != VERSION:
        raise ValueError(f"format version {meta.get('version')!r} is not {VERSION}")
    config_fields = dict(meta["config"])
    for name in ("bins", "low", "high"):
        if isinstance(config_fields.get(name), list):
            config_fields[name] = tuple(config_fields[name])
    config = QLearningConfig(**config_fields)
    disc_meta = meta["discretizer"]
    discretizer = (
        None
        if disc_meta is None
        else Discretizer(disc_meta["low"], disc_meta["high"], tuple(disc_meta["bins"]))
    )
    q, returns, lengths = arrays["q"], arrays["returns"], arrays["lengths"]
    seeds = tuple(int(s) for s in arrays["seeds"])
    if q.ndim != 3 or q.shape[0] != len(seeds):
        raise ValueError(f"Q-tables of shape {q.shape} do not match {len(seeds)} seeds")
    if discretizer is not None and q.shape[1] != discretizer.n_states:
        raise ValueError(
            f"Q-tables have {q.shape[1]} states but the bins give "
            f"{discretizer.n_states}"
        )
    if returns.shape != lengths.shape or returns.shape[:1] != (len(seeds),):
        raise ValueError(
            f"returns {returns.shape} and lengths {lengths.shape} do not match "
            f"{len(seeds)} seeds"
        )
    if not np.isfinite(q).all():
        raise ValueError("the Q-tables hold NaN or infinite values")
    env_kwargs = meta["env_kwargs"]
    if not isinstance(env_kwargs, dict):
        raise ValueError("env_kwargs is not a dict")
    return TrainingResult(
        returns=returns,
        lengths=lengths,
        q=q,
        config=config,
        seeds=seeds,
        env_id=str(meta["env_id"]),
        env_kwargs=env_kwargs,
        discretizer=discretizer,
        steps=int(meta["steps"]),
        seconds=float(meta["seconds"]),
        engine=str(meta["engine"]),
        interrupted=bool(meta["interrupted"]),
    )
