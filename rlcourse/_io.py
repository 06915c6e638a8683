"""Atomic writes that go only where they should, and reads that cannot hang.

:func:`write_atomically` renames a temporary file over the target, so that a
failure leaves the old file whole. In a shared ``/tmp``, another user's link
could aim a write at any file this user may write: hence its rules for links
(on Windows, links are followed unchecked).
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import stat
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["current_umask", "open_regular_file", "write_atomically"]

#: At most this many symbolic links are followed on one path (as Linux does).
MAX_LINKS = 40
#: Folders are walked through descriptors, so none can be swapped mid-walk.
_BY_DESCRIPTOR = {os.open, os.stat, os.readlink, os.rename, os.unlink} <= (
    os.supports_dir_fd
)
_FOLDER = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)
_NEW_FILE = (
    os.O_WRONLY
    | os.O_CREAT
    | os.O_EXCL  # a new file: never an existing one, nor through a link
    | getattr(os, "O_NOFOLLOW", 0)
    | getattr(os, "O_CLOEXEC", 0)
    | getattr(os, "O_BINARY", 0)
)


def write_atomically(
    path: str | os.PathLike,
    contents: bytes | Callable[[BinaryIO], object],
    *,
    mode: int | None = None,
) -> None:
    """Replace ``path`` with ``contents``, keeping the old file on any failure.

    ``contents`` are bytes, or a function writing them to a binary file;
    ``mode`` the new file's permission bits (None: the old file's, or ``0o666``
    less the umask). A symbolic link on the way is followed only if this user
    or root owns it (else PermissionError); a ``path`` that is not a regular
    file is refused (ValueError). A refusal writes nothing.

    Example:
        >>> import pathlib, tempfile
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "notes.txt"
        >>> write_atomically(path, b"first")
        >>> write_atomically(path, lambda f: f.write(b"second, by a function"))
        >>> path.read_bytes()
        b'second, by a function'
    """
    if mode is not None and (type(mode) is not int or not 0 <= mode <= 0o777):
        raise ValueError(f"`mode` must be permission bits 0 to 0o777, got {mode!r}")
    folder, name = _open_folder(path)
    try:
        mode = _mode_for(folder, name, path) if mode is None else mode
        fd, temporary = _new_file(folder, name)
        try:
            with os.fdopen(fd, "wb") as f:
                if hasattr(os, "fchmod"):
                    os.fchmod(fd, mode)  # before any data, whatever the umask
                else:  # Windows: only the read-only bit
                    os.chmod(temporary, mode)
                if isinstance(contents, bytes | bytearray):
                    f.write(contents)
                else:
                    contents(f)
                f.flush()
                os.fsync(f.fileno())
            os.replace(temporary, name, src_dir_fd=folder, dst_dir_fd=folder)
        except BaseException:  # Ctrl-C included: the old file stays whole
            with contextlib.suppress(OSError):
                os.unlink(temporary, dir_fd=folder)
            raise
    finally:
        if folder is not None:
            os.close(folder)


def _open_folder(path: str | os.PathLike) -> tuple[int | None, str]:
    """``path``'s folder, opened part by part (each link checked), and the name."""
    if not _BY_DESCRIPTOR:
        return None, os.path.realpath(path)
    pending = list(reversed(Path(path).parts))
    if not pending:
        raise ValueError(f"`path` must name a file, got {os.fspath(path)!r}")
    folder, links = os.open(".", _FOLDER), 0
    try:
        while True:
            part = pending.pop()
            if part.startswith(os.sep):  # an absolute path, or link, starts anew
                folder = _enter(folder, os.sep)
                continue
            try:
                info = os.stat(part, dir_fd=folder, follow_symlinks=False)
            except FileNotFoundError:
                if pending:
                    raise
                return folder, part  # a new file
            if stat.S_ISLNK(info.st_mode):
                links += 1
                if links > MAX_LINKS:
                    message = f"more than {MAX_LINKS} symbolic links on the way"
                    raise OSError(errno.ELOOP, message, os.fspath(path))
                _check_link(info, part, path)
                target = os.readlink(part, dir_fd=folder)
                pending.extend(reversed(Path(target).parts))
            elif pending:
                folder = _enter(folder, part)
            else:
                return folder, part
    except BaseException:
        os.close(folder)
        raise


def _enter(folder: int, name: str) -> int:
    """Open the folder ``name`` (not a link) in ``folder``, and close ``folder``."""
    try:
        return os.open(name, _FOLDER, dir_fd=folder)
    finally:
        os.close(folder)


def _check_link(info: os.stat_result, link: str, path: str | os.PathLike) -> None:
    """Refuse to follow a link that neither this user nor root owns."""
    if info.st_uid not in (os.geteuid(), 0):
        raise PermissionError(
            f"not writing {os.fspath(path)!r}: the symbolic link {link!r} on the "
            f"way belongs to user id {info.st_uid}, neither this user "
            f"({os.geteuid()}) nor root; another user's link could aim the write "
            f"at any file you may write. Write to the file it names yourself if "
            f"you trust it."
        )


def _mode_for(folder: int | None, name: str, path: str | os.PathLike) -> int:
    """The old (regular) file's permission bits, else ``0o666`` less the umask."""
    try:
        info = os.stat(name, dir_fd=folder, follow_symlinks=False)
    except FileNotFoundError:
        return 0o666 & ~current_umask()
    try:
        _refuse_unless_regular(info.st_mode)
    except ValueError as error:
        raise ValueError(
            f"not writing {os.fspath(path)!r}: {error}, and only a regular file "
            f"is replaced"
        ) from None
    return stat.S_IMODE(info.st_mode) & 0o777


def _new_file(folder: int | None, name: str) -> tuple[int, str]:
    """A new temporary file beside ``name``, this user's alone: (fd, its name)."""
    head, tail = os.path.split(name)
    for _ in range(100):  # a clash of 64 random bits is all but impossible
        temporary = os.path.join(head, f".{tail}.{secrets.token_hex(8)}.tmp")
        try:
            return os.open(temporary, _NEW_FILE, 0o600, dir_fd=folder), temporary
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name beside {name!r}")


def current_umask() -> int:
    """The process's umask: from ``/proc``, else set for a moment to ``0o077``.

    Example:
        >>> old = os.umask(0o027)
        >>> oct(current_umask())
        '0o27'
        >>> _ = os.umask(old)
    """
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    umask = os.umask(0o077)
    os.umask(umask)
    return umask


def open_regular_file(path: str | os.PathLike) -> BinaryIO:
    """Open ``path`` for binary reading, only if it is a regular file.

    A FIFO would block forever and ``/dev/zero`` never ends; the open does not
    block, and the open file is checked again.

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
        kinds.update(p="FIFO (named pipe)", s="socket", l="symbolic link")
        kind = kinds.get(stat.filemode(mode)[0], "special file")
        raise ValueError(f"it is not a regular file but a {kind}")
