"""Output files written safely: checked before any work, replaced atomically, devices left alone.

A command checks each of its outputs with :func:`check_writable` before it reads, computes or
commits anything, so a path that cannot be written fails the command while nothing has changed.
:func:`write_text_safely` then writes a regular file (or a new one) through a temporary file
in the same folder renamed over it, so a failed write never leaves it half-written. Anything
else the path names (``/dev/null``, ``/dev/stdout``, a named pipe) is written in place: a
rename would replace the device node itself with a regular file. ``-`` means stdout.
"""

from __future__ import annotations

import errno
import os
import secrets
import stat
import sys
from pathlib import Path

from wba_rules.errors import OutputError

__all__ = ["STDOUT", "check_writable", "write_text_safely", "write_bytes_safely"]

STDOUT = "-"


def _target(path: str | Path) -> Path:
    # A symlink is written through, as the shell's ``>`` would: the link stays a link.
    return Path(os.path.realpath(path)) if os.path.islink(path) else Path(path)


def _temporary_name(target: Path) -> Path:
    return target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")


def _create_exclusive(path: Path, mode: int = 0o666) -> int:
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)  # mode under the umask, as open() does


def _folder_problem(folder: Path) -> str | None:
    try:
        info = os.stat(folder)
    except FileNotFoundError:
        return f"no such folder {str(folder)!r}"
    except NotADirectoryError:
        return f"{str(folder)!r} is under a file, not a folder"
    except OSError as exc:
        return f"cannot reach the folder {str(folder)!r}: {exc.strerror}"
    if not stat.S_ISDIR(info.st_mode):
        return f"{str(folder)!r} is a file, not a folder"
    return None


def check_writable(path: str | Path) -> None:
    """Raise OutputError (naming ``path`` and the problem) unless ``path`` can be written.

    Nothing is left behind: for a regular file, the check creates and removes a temporary
    file beside it, which is what :func:`write_text_safely` will need.
    """
    if str(path) == STDOUT:
        return
    source, target = str(path), _target(path)
    if not source:
        raise OutputError("an empty output path", source="output")
    if target.is_dir():
        raise OutputError("is a directory", source=source)
    problem = _folder_problem(target.parent)
    if problem:
        raise OutputError(problem, source=source)
    info = _stat_or_none(target, source)
    if info is not None and not os.access(target, os.W_OK):
        raise OutputError("not writable: Permission denied", source=source)
    if info is not None and not stat.S_ISREG(info.st_mode):
        return  # written in place: nothing to create beside it
    probe = _temporary_name(target)
    try:
        os.close(_create_exclusive(probe))
    except OSError as exc:
        raise OutputError(f"not writable: {exc.strerror}", source=source) from None
    os.unlink(probe)


def write_text_safely(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` (see the module doc), or to stdout for ``-``.

    OutputError names the path and the problem (``No space left on device``); an existing
    regular file is then as it was.
    """
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    write_bytes_safely(path, text.encode("utf-8"))


def write_bytes_safely(path: str | Path, data: bytes) -> None:
    """:func:`write_text_safely` for bytes (a binary PLY, a NumPy array); ``-`` is stdout's buffer."""
    if str(path) == STDOUT:
        sys.stdout.flush()
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    check_writable(path)
    source, target = str(path), _target(path)
    info = _stat_or_none(target, source)
    if info is not None and not stat.S_ISREG(info.st_mode):
        _write_in_place(target, data, source)
    else:
        _replace(target, data, info, source)


def _stat_or_none(target: Path, source: str) -> os.stat_result | None:
    """What ``target`` is now, or None for a new path; OutputError when it cannot be looked at."""
    try:
        return os.stat(target)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise OutputError(f"not writable: {exc.strerror}", source=source) from None


def _write_in_place(target: Path, data: bytes, source: str) -> None:
    try:
        with open(target, "wb") as stream:
            stream.write(data)
    except OSError as exc:
        raise OutputError(_reason(exc), source=source) from None


def _replace(target: Path, data: bytes, info: os.stat_result | None, source: str) -> None:
    temporary = _temporary_name(target)
    try:
        descriptor = _create_exclusive(temporary)
    except OSError as exc:
        raise OutputError(_reason(exc), source=source) from None
    try:
        with os.fdopen(descriptor, "wb") as stream:
            if info is not None:
                os.fchmod(stream.fileno(), stat.S_IMODE(info.st_mode))  # a replaced file keeps its permissions
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())  # the rename must not publish data still in the page cache
        os.replace(temporary, target)
    except BaseException as exc:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise OutputError(_reason(exc), source=source) from None
        raise


def _reason(exc: OSError) -> str:
    if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        return f"not writable: {exc.strerror}"
    return exc.strerror or str(exc)
