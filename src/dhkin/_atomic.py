"""Atomic file writes: the target is either the old file or the complete new one, never half.

A regular file (or a new one) is written through a temporary file in the same folder and a rename,
and the temporary file is removed whatever stops the write (an error, a full disk, Ctrl-C). A
target that exists and is not a regular file (``/dev/stdout``, a pipe, ``/dev/full``) is written
directly: renaming onto it would replace the device node instead of writing to it.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import threading
from pathlib import Path

from dhkin.errors import InvalidInputError

__all__ = ["INTERRUPTED", "atomic_write_bytes", "atomic_write_text"]

INTERRUPTED = threading.Event()  # set by the command on SIGINT: no file is started after it


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        written = os.write(fd, view[: 1 << 24])
        view = view[written:]


def _naming(exc: OSError, path: Path) -> OSError:
    """``exc`` as the same kind of error about ``path`` (not about a temporary file)."""
    if exc.errno is None or exc.filename == str(path):
        return exc
    return type(exc)(exc.errno, exc.strerror, str(path))


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    A symbolic link is followed (the file it names is replaced, the link kept).

    Raises:
        InvalidInputError: the folder does not exist (or is a file), or ``path`` is a folder.
        OSError: the system refused the write (permissions, a full disk, ...); nothing is left
            behind.
        KeyboardInterrupt: the command was interrupted (:data:`INTERRUPTED`).
    """
    if INTERRUPTED.is_set():  # an interrupt that some library swallowed: stop here
        raise KeyboardInterrupt
    path = Path(path)
    try:
        target = Path(os.path.realpath(path)) if path.is_symlink() else path
        folder = target.parent if str(target.parent) else Path(".")
        if not folder.is_dir():
            raise InvalidInputError("path", str(path), "a file in an existing folder")
        mode: int | None = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except NotADirectoryError as exc:
        raise InvalidInputError("path", str(path), "a file in an existing folder") from exc
    except OSError as exc:
        if exc.errno != errno.ENAMETOOLONG:
            raise
        expected = "a path the system accepts"
        raise InvalidInputError("path", str(path), expected, exc.strerror or "") from exc
    if mode is not None and stat.S_ISDIR(mode):
        raise InvalidInputError("path", str(path), "a file path, not a folder")
    if mode is not None and not stat.S_ISREG(mode):  # a device or a pipe: write to it
        try:
            fd = os.open(target, os.O_WRONLY | os.O_TRUNC)
            try:
                _write_all(fd, data)
            finally:
                os.close(fd)
        except OSError as exc:
            raise _naming(exc, path) from exc
        return path
    # the name is chosen before the file exists, so that cleanup knows it whenever we stop
    tmp = folder / f".{target.name[:200]}.{os.urandom(6).hex()}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        try:
            _write_all(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)
        if mode is not None:
            os.chmod(tmp, mode & 0o777)
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):  # the original error is the one to report
            tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise _naming(exc, path) from exc
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    return atomic_write_bytes(path, text.encode("utf-8"))
