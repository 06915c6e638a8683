"""Atomic writes, and reads that cannot hang.

:func:`write_atomically` writes a temporary file in the same folder, flushes
it, and renames it over the target (:func:`os.replace`, atomic), so a failure,
Ctrl-C included, leaves the old file whole. The old file's permission bits and
a symbolic link are kept.

Example:
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "notes.txt"
    >>> write_atomically(path, b"first")
    >>> write_atomically(path, lambda f: f.write(b"second, by a function"))
    >>> path.read_bytes()
    b'second, by a function'
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["open_regular_file", "write_atomically"]


def write_atomically(
    path: str | os.PathLike, contents: bytes | Callable[[BinaryIO], object]
) -> None:
    """Replace ``path`` with ``contents``, keeping the old file on any failure.

    Args:
        path: The file to write (a symbolic link stays; its target is replaced).
        contents: The bytes, or a function writing them to a binary file.
    """
    target = Path(os.path.realpath(path))
    mode = _mode_for(target)
    fd, temporary = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"
    )
    try:
        with os.fdopen(fd, "wb") as f:
            if isinstance(contents, bytes | bytearray):
                f.write(contents)
            else:
                contents(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(temporary, mode)
        os.replace(temporary, target)
    except BaseException:  # Ctrl-C included: the old file stays whole
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def _mode_for(path: Path) -> int:
    """The permissions to give the new file: the old file's, else the default."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def open_regular_file(path: str | os.PathLike) -> BinaryIO:
    """Open ``path`` for binary reading, only if it is a regular file.

    A FIFO would block forever and ``/dev/zero`` never ends. The open does not
    block, and the open file is checked again (a FIFO swapped in is refused).

    Raises:
        FileNotFoundError: If ``path`` does not exist.
        ValueError: If it is a folder, a device, a FIFO or a socket, naming which.

    Example:
        >>> import tempfile
        >>> open_regular_file(tempfile.mkdtemp())
        Traceback (most recent call last):
        ...
        ValueError: it is not a regular file but a directory
    """
    _refuse_unless_regular(os.stat(path).st_mode)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        _refuse_unless_regular(os.fstat(fd).st_mode)
    except BaseException:
        os.close(fd)
        raise
    return os.fdopen(fd, "rb")


def _refuse_unless_regular(mode: int) -> None:
    if not stat.S_ISREG(mode):
        kinds = {"d": "directory", "c": "character device", "b": "block device"}
        kinds.update(p="FIFO (named pipe)", s="socket")
        kind = kinds.get(stat.filemode(mode)[0], "special file")
        raise ValueError(f"it is not a regular file but a {kind}")
