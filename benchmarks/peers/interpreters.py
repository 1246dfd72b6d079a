"""Peer scripts in their own interpreters: which one, the problem out and the raw answer back as JSON."""

from __future__ import annotations

import importlib
import json
import os
import subprocess

from .._common import ROOT
from . import protocol


class PeerError(RuntimeError):
    """A peer script that failed, in its own interpreter or in this one: its own message."""


class PeerSkipped(RuntimeError):
    """A peer this interpreter cannot run (the reason is the message)."""


#: Per package, the interpreter its peer script ``<package>_script.py`` runs in
#: (``--python`` for MPOPT, ``--yapss-python`` for YAPSS); a package not here runs
#: its script in this interpreter.
PEER_PYTHON: dict[str, str] = {}
#: The command-line option that names each package's interpreter.
PEER_PYTHON_OPTIONS = {"mpopt": "--python", "yapss": "--yapss-python"}
#: A run's --timeout, for a peer's own interpreter too (s).
PEER_TIMEOUT_S = 1800.0


def peer_answer(package, pr) -> dict:
    """The raw answer of ``<package>_script.py`` to the problem ``pr``: in the
    package's interpreter (:data:`PEER_PYTHON`) as a subprocess (``python -m``, the
    repository root on its ``PYTHONPATH``), JSON both ways, else in this one. Its
    failure raises :class:`PeerError` with its message (``ImportError`` when the
    package is not installed there)."""
    python = PEER_PYTHON.get(package)
    if python:
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
        proc = subprocess.run(
            [python, "-m", f"{__package__}.{package}_script"],
            input=json.dumps(pr),
            env=env,
            capture_output=True,
            text=True,
            timeout=PEER_TIMEOUT_S,
        )
        if proc.returncode != 0 or not proc.stdout.strip():
            raise PeerError(
                f"{python} exited with {proc.returncode}: {(proc.stderr.strip().splitlines() or [''])[-1][:200]}"
            )
        ans = json.loads(proc.stdout)
    else:
        ans = protocol.answer(importlib.import_module(f".{package}_script", __package__).solve, pr)
    if "error" in ans:
        if ans["error"].startswith("ModuleNotFoundError"):
            raise ImportError(ans["error"] + (f" in {python}" if python else ""))
        raise PeerError(ans["error"])
    return ans
