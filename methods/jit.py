"""The folder of CasADi's JIT files (``compile=True``): one a process, cleaned after it.

CasADi removes a function's generated source and library when the function is freed;
a process killed first (a case past its hard time limit, a Ctrl-C'd run) leaves them,
about 1.5 MB a case. So each process compiles into its own folder,
``TMP/hopstudy-jit-HOST-PID/``, and the folders of this host's dead processes are
removed when a process makes its own.
"""

from __future__ import annotations

import os
import shutil
import socket
import tempfile
from pathlib import Path

__all__ = ["directory", "PREFIX"]

#: Start of every JIT folder's name.
PREFIX = "hopstudy-jit-"
_HOST = socket.gethostname().replace("-", "_")
_MADE: dict[int, Path] = {}  # pid -> its folder (a forked child makes its own)


def alive(pid: int) -> bool:
    """Whether a process of this id exists (one of another user's counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def clean_dead(root: Path | None = None) -> int:
    """Remove the JIT folders of this host's dead processes; returns how many."""
    root = Path(root or tempfile.gettempdir())
    n = 0
    for d in root.glob(f"{PREFIX}{_HOST}-*"):
        pid = d.name.rsplit("-", 1)[-1]
        if pid.isdigit() and int(pid) != os.getpid() and not alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)
            n += 1
    return n


def directory() -> str:
    """This process's JIT folder, with a trailing separator (CasADi's ``directory``)."""
    pid = os.getpid()
    if pid not in _MADE or not _MADE[pid].is_dir():
        clean_dead()
        d = Path(tempfile.gettempdir()) / f"{PREFIX}{_HOST}-{pid}"
        d.mkdir(exist_ok=True)
        _MADE[pid] = d
    return str(_MADE[pid]) + os.sep
