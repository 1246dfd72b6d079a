"""Which source the running hopstudy comes from: its git commit.

Run from a git checkout, the commit is asked of git. An installed copy has no
checkout beside it, so ``setup.py``'s build step records the commit it was built
from in a generated module, ``methods/_commit.py`` (not in the repository; written
into the build only). This module has no dependencies, so ``setup.py`` loads it by
path at build time without importing the package.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

__all__ = ["git_head", "source_commit", "COMMIT_MODULE"]

#: The generated module, relative to the folder above the package.
COMMIT_MODULE = Path("methods") / "_commit.py"
#: Said of a tree whose files differ from its commit.
DIRTY = " (with uncommitted changes)"


def git_head(root: Path) -> tuple[str, bool] | None:
    """``(HEAD commit, whether tracked files differ from it)`` of the git checkout
    whose top folder is ``root``; None when ``root`` is not one (or git is missing).

    A folder inside some other repository (a copy of the sources unpacked in one,
    say) is not taken for a checkout of its own."""

    def git(*args):
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10)

    try:
        top = git("rev-parse", "--show-toplevel")
        if top.returncode != 0 or Path(top.stdout.strip()).resolve() != Path(root).resolve():
            return None
        head = git("rev-parse", "HEAD")
        if head.returncode != 0:
            return None
        dirty = git("status", "--porcelain", "--untracked-files=no").stdout.strip() != ""
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip(), dirty


def source_commit() -> str:
    """The commit of the running code, for reproducibility records.

    From a checkout: its HEAD. From an install: the commit recorded when it was
    built (:data:`COMMIT_MODULE`). Either is followed by a note when the files
    differed from the commit. Otherwise a text beginning with ``"unknown"``.
    """
    head = git_head(Path(__file__).resolve().parent.parent)
    if head is not None:
        return head[0] + (DIRTY if head[1] else "")
    try:
        from . import _commit
    except ImportError:
        return "unknown (not a git checkout, and not built from one)"
    if _commit.COMMIT is None:
        return "unknown (built from a folder that is not a git checkout)"
    return _commit.COMMIT + (DIRTY if _commit.DIRTY else "")
