"""Files a killed run leaves whole, for the store.

Atomic writes, temporaries named by their writer, lock descriptors, and the group
permissions of a shared store (the guarantees :mod:`studies.store` lists)."""

from __future__ import annotations

import contextlib
import os
import secrets
import socket
import stat
from pathlib import Path

__all__ = ["GROUP_RW"]

_HOST = socket.gethostname().replace(".", "_")


def _temp_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{_HOST}.{os.getpid()}.{secrets.token_hex(4)}.tmp")


def _temp_owner(p: Path):
    """``(host, pid)`` of a temporary's writer, or None for a name not made by :func:`_temp_name`."""
    parts = p.name.rsplit(".", 4)
    if len(parts) != 5 or parts[-1] != "tmp" or not parts[2].isdigit():
        return None
    return parts[1], int(parts[2])


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``path`` still names the file open as ``fd``."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return False
    own = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (own.st_dev, own.st_ino)


#: Mode bits added to every file (and, with search and setgid, folder) of a shared store.
GROUP_RW = stat.S_IRGRP | stat.S_IWGRP


def _is_shared(path: Path) -> bool:
    """Whether ``path`` (or its nearest existing parent) has the setgid bit: a group's store."""
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return bool(p.stat().st_mode & stat.S_ISGID)
    except OSError:
        return False


def _make_dirs(d: Path, shared: bool) -> None:
    """``mkdir -p``; in a shared store each folder made is also group-writable and setgid."""
    if d.is_dir():
        return
    _make_dirs(d.parent, shared)
    with contextlib.suppress(FileExistsError):
        d.mkdir()
        if shared:
            os.chmod(d, d.stat().st_mode | GROUP_RW | stat.S_IXGRP | stat.S_ISGID)


def _share(fd: int, shared: bool) -> None:
    """Make a file this process created group-readable and -writable in a shared store."""
    if shared:
        os.fchmod(fd, os.fstat(fd).st_mode & 0o777 | GROUP_RW)


def _atomic_write(path: Path, data: bytes, shared: bool = False) -> None:
    """Write ``data`` to a temporary file beside ``path``, then rename it over ``path``."""
    _make_dirs(path.parent, shared)
    tmp = _temp_name(path)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies
    try:
        _share(fd, shared)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename is None:  # a full disk: say which file
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
        raise


def _open_lock(path: Path, create: bool) -> int:
    """A descriptor to ``flock`` a lock file through: read-write, or read-only where
    the file is another user's (``flock`` needs no write access)."""
    try:
        return os.open(path, os.O_RDWR | (os.O_CREAT if create else 0), 0o666)
    except PermissionError:
        return os.open(path, os.O_RDONLY)


def _share_lock(fd: int, shared: bool) -> None:
    """A lock file made group-writable in a shared store (when this user owns it)."""
    if shared and os.fstat(fd).st_uid == os.geteuid():
        _share(fd, shared)
