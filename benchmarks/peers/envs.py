"""Side environments for the peers that cannot share hopstudy's interpreter.

Usage::

    python -m benchmarks.peers.envs yapss     # prints the interpreter, making its env once
    python -m benchmarks.peers --yapss-python "$(python -m benchmarks.peers.envs yapss)"

YAPSS 0.2.3 pins ``casadi <= 3.7.2``; installed beside hopstudy it would move every
tool, hopstudy included, to that CasADi. Its environment is a virtualenv over this
interpreter's site-packages (``--system-site-packages``: numpy and scipy come from
there; if this interpreter is itself a venv, from its base, or pip installs them)
with its own ``yapss==0.2.3`` and ``casadi==3.7.2``, which shadow the system's CasADi
inside it only. ``python -m benchmarks.peers`` runs :mod:`.yapss_script` in it and
verifies the answer in hopstudy's interpreter.

The environment is made once, at ``~/.cache/hopstudy/peer-envs/yapss-0.2.3-py3.11``
(``$XDG_CACHE_HOME`` if set; the Python version is this interpreter's), and reused
while its interpreter imports the pinned versions. It is built under a temporary name
beside it and renamed when complete, so a build that dies leaves no half-made env at
that path (its temporary folder is removed by the next build after an hour); a broken
env there is removed and rebuilt. Use its ``bin/python``: the venv has no pip of its
own (``python -m pip --python ENV/bin/python`` installs into it), and its activate
scripts name the temporary folder.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
import venv
from pathlib import Path

#: Per package, the requirements of its side environment (exact pins: the folder
#: name says the package's version, and a valid env has exactly these).
REQUIREMENTS = {"yapss": ("yapss==0.2.3", "casadi==3.7.2")}
#: pip's words when it cannot reach an index: the failure is the network's.
NETWORK_ERRORS = (
    "NewConnectionError",
    "Failed to establish a new connection",
    "Temporary failure in name resolution",
    "Name or service not known",
    "Network is unreachable",
    "ConnectTimeoutError",
    "ProxyError",
    "Connection refused",
    "Read timed out",
)
#: pip's patience per index request (s) and its retries: without a network, the
#: build fails in about a minute at most instead of pip's default quarter-hour.
PIP_TIMEOUT_S, PIP_RETRIES = 20, 2
#: A temporary build folder older than this (s) belongs to a build that died.
STALE_BUILD_S = 3600


class ProvisionError(RuntimeError):
    """A side environment could not be made (pip's or venv's last words)."""


class NoNetwork(ProvisionError):
    """A side environment could not be made because pip could not reach an index."""


def cache_root() -> Path:
    """The folder that holds the side environments."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "hopstudy" / "peer-envs"


def env_dir(package: str) -> Path:
    """The side environment of ``package`` for this interpreter's Python version."""
    if package not in REQUIREMENTS:
        raise ValueError(f"package: no side environment for {package!r}; known: {sorted(REQUIREMENTS)}")
    version = REQUIREMENTS[package][0].partition("==")[2]
    return cache_root() / f"{package}-{version}-py{sys.version_info.major}.{sys.version_info.minor}"


def _python(folder: Path) -> Path:
    return folder / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _problem(folder: Path, package: str) -> str | None:
    """Why the env at ``folder`` is not usable (None: its interpreter runs and
    imports exactly the pinned versions)."""
    python = _python(folder)
    if not python.exists():
        return f"no interpreter {python}"
    names = [r.partition("==")[0] for r in REQUIREMENTS[package]]
    code = (
        "import importlib, importlib.metadata as m\n"
        f"for n in {names!r}:\n    importlib.import_module(n); print(n + '==' + m.version(n))"
    )
    proc = subprocess.run([str(python), "-c", code], capture_output=True, text=True)
    found = tuple(proc.stdout.split())
    if proc.returncode != 0 or found != REQUIREMENTS[package]:
        return f"{python} has {found or (proc.stderr.strip().splitlines() or ['nothing'])[-1]}"
    return None


def _build(folder: Path, package: str) -> None:
    """Make the env at ``folder`` (a fresh, empty folder)."""
    folder.chmod(0o755)  # mkdtemp's folder is private; a venv is not
    venv.EnvBuilder(system_site_packages=True, symlinks=os.name != "nt", with_pip=False).create(folder)
    # This interpreter's pip installs into the env (the env has none of its own).
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "--python",
            str(_python(folder)),
            "install",
            "--quiet",
            "--retries",
            str(PIP_RETRIES),
            "--timeout",
            str(PIP_TIMEOUT_S),
            *REQUIREMENTS[package],
        ],
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        lines = (proc.stdout + proc.stderr).strip().splitlines()
        errors = [line for line in lines if line.startswith("ERROR")] or lines[-1:]
        offline = [line.strip() for line in lines if any(e in line for e in NETWORK_ERRORS)][:1]
        why = f"pip install {' '.join(REQUIREMENTS[package])} failed: {' / '.join(offline + errors)[:500]}"
        raise (NoNetwork if offline else ProvisionError)(why)
    problem = _problem(folder, package)
    if problem:
        raise ProvisionError(f"the new env does not work: {problem}")


def peer_python(package: str) -> Path:
    """The interpreter of ``package``'s side environment, made first if missing or
    broken. Raises :class:`NoNetwork` when pip cannot reach an index,
    :class:`ProvisionError` when the env cannot be made otherwise."""
    final = env_dir(package)
    if final.exists():
        if _problem(final, package) is None:
            return _python(final)
        shutil.rmtree(final)  # broken (its base interpreter moved, say): rebuilt below
    final.parent.mkdir(parents=True, exist_ok=True)
    for old in final.parent.glob(f".{final.name}.*"):
        if time.time() - old.stat().st_mtime > STALE_BUILD_S:
            shutil.rmtree(old, ignore_errors=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
    try:
        _build(scratch, package)
        try:
            scratch.rename(final)
        except OSError:
            if _problem(final, package) is not None:  # not another process's complete env
                raise
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return _python(final)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.peers.envs", description=__doc__.split("\n\n")[0])
    ap.add_argument("package", choices=sorted(REQUIREMENTS))
    args = ap.parse_args(argv)
    try:
        print(peer_python(args.package))
    except ProvisionError as exc:
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
