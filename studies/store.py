"""The results store: one folder per study, one pair of files per finished case.

Layout of ``STORE/NAME/``::

    cases/KEY.json    the case's row (scalars), written last: its presence means "done"
    traj/KEY.npz      its trajectories (nodes, and a dense sample of the interpolants)
    locks/KEY.lock    held (flock) by the process computing or writing that case, then removed
    corrupt/          records that failed their checks, moved aside for inspection
    table.parquet     every case's common columns, rebuilt from cases/ after each run
    solves.parquet    the same for each kind's view (bounds.parquet, windows.parquet):
                      :class:`studies.tables.Tables`
    tables.json       the digest of the records the tables were built from and each
                      table file's SHA-256, written after them: a run rebuilds the tables
                      whenever either disagrees (:meth:`Store.tables_current`)
    study.toml        the study file of the last run

Guarantees
----------
- Every file is written to a temporary name in the same folder and moved into place
  with :func:`os.replace` (atomic on POSIX), so a run killed at any moment leaves only
  complete files. A temporary's name carries its writer's host and pid; it is removed
  only once that process is dead, so a second run never deletes a first run's file.
- A record counts as done only if it parses, has the fields and types of
  :data:`RECORD_FIELDS`, is the content it was written with (``record_sha256``, the
  SHA-256 of its canonical JSON without that field: an edited ``cost`` or
  ``verified`` fails), names its own key, describes the case it is loaded for (its
  ``kind``, ``method``, ``options`` and scenario fields, ``param_*`` included, equal
  to that case's: :meth:`Store.load`'s ``expect``), and its trajectory file (when it
  has one) is the very file it was written with (``traj_sha256``). Anything else is
  moved to ``corrupt/``, reported in one line that names the file, and treated as
  missing, so the case is computed again.
- A case is computed and its files written under its lock (``fcntl.flock``, released
  by the kernel when the holder dies), so two runs on one store never interleave a
  case's files. The holder removes the lock file as it releases it; the files of
  holders that died are removed by :meth:`Store.clean_stale_locks`.
- Files are created with mode ``0666`` less the umask (``0644`` usually). In a
  shared store, one whose folder (or its nearest existing parent) has the setgid bit
  (``chmod g+s``), every file and folder the store makes is group-readable and
  -writable whatever the umask, so that the group's members resume each other's runs
  (README, "Sharing a store").
- A lock file left by a dead process never blocks another user: it is locked through
  a read-only descriptor when it cannot be opened for writing, and one that cannot be
  removed stays, free, for the next holder.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import os
import secrets
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from methods.jit import alive as _alive
from methods.solution_file import json_default

from .store_files import _HOST, _atomic_write, _is_shared, _make_dirs, _open_lock, _same_file, _share_lock, _temp_owner

__all__ = ["Store", "StoreError", "RECORD_FIELDS", "record_digest"]

#: Fields every stored row has, with their types: what "matches the schema" means.
RECORD_FIELDS = {
    "key": (str,),
    "case": (str,),
    "status": (str,),
    "verified": (bool,),
    "success": (bool,),
    "cost": (int, float),
    "traj_sha256": (str, type(None)),
    "record_sha256": (str,),
}


def _canonical(row: dict) -> bytes:
    """A record's JSON text with sorted keys (the bytes its digest is taken of)."""
    return json.dumps(row, default=json_default, sort_keys=True).encode()


def record_digest(row: dict) -> str:
    """SHA-256 (hex) of a record's content: its canonical JSON without ``record_sha256``,
    as read back (so the digest of what was written equals the digest of what is read)."""
    content = json.loads(_canonical({k: v for k, v in row.items() if k != "record_sha256"}))
    return hashlib.sha256(_canonical(content)).hexdigest()


class StoreError(ValueError):
    """The store cannot be used: a file where a folder should be, or not writable."""


def _default_report(message: str) -> None:
    print(f"hopstudy: {message}", file=sys.stderr, flush=True)


class Store:
    """Finished cases of one study, keyed by :meth:`studies.study.Case.key`.

    Parameters
    ----------
    root : str or Path
        The store folder (``results/`` by default); the study's files go in
        ``root/study_name``.
    study_name : str
    report : callable, optional
        Receives one line for each record moved aside (default: printed to stderr).
    """

    def __init__(self, root: str | Path, study_name: str, report: Callable[[str], None] | None = None) -> None:
        self.root = Path(root)
        self.path = self.root / study_name
        self.cases_dir = self.path / "cases"
        self.traj_dir = self.path / "traj"
        self.locks_dir = self.path / "locks"
        self.corrupt_dir = self.path / "corrupt"
        self.report = report or _default_report
        self._held: dict[str, int] = {}  # key -> the locked file's descriptor
        self.shared = _is_shared(self.path)

    def make_folder(self) -> None:
        """Create the study's folder (group-writable in a shared store)."""
        _make_dirs(self.path, self.shared)

    # -- checks before any work ------------------------------------------------

    def check(self, write: bool) -> None:
        """Raise :class:`StoreError` when the store cannot be read (or written, if ``write``).

        A folder that does not exist yet is fine when its nearest existing parent is writable.
        """
        for p in (self.root, self.path, self.cases_dir, self.traj_dir):
            if p.exists() and not p.is_dir():
                raise StoreError(f"store {p} is a file, not a folder")
        if not write:
            return
        p = self.path
        while not p.exists():
            p = p.parent
        for q in (p, *(d for d in (self.cases_dir, self.traj_dir, self.locks_dir) if d.exists())):
            if not os.access(q, os.W_OK | os.X_OK):
                raise StoreError(f"store {q} is not writable")

    # -- temporaries and locks -------------------------------------------------

    def clean_temporaries(self) -> int:
        """Remove temporaries whose writer (a process of this host) is dead; returns how many.

        A temporary without an owner in its name (written before names carried one)
        is removed once it is a day old: a write takes milliseconds.
        """
        n = 0
        for d in (self.cases_dir, self.traj_dir, self.path):
            if not d.is_dir():
                continue
            for p in d.glob(".*.tmp"):
                owner = _temp_owner(p)
                if owner is None:
                    try:
                        stale = time.time() - p.stat().st_mtime > 86400
                    except FileNotFoundError:  # renamed into place meanwhile
                        continue
                else:
                    stale = owner[0] == _HOST and not _alive(owner[1])
                if stale:
                    with contextlib.suppress(FileNotFoundError):
                        p.unlink()
                    n += 1
        return n

    def claim(self, key: str) -> None:
        """Take the case's lock (blocking) and keep it until :meth:`release`.

        The holder removes the lock file as it releases it, so a waiter may be
        granted the lock of a file that is gone: it checks that the path still
        names the inode it locked, and tries again if not. The kernel releases a
        lock when its holder exits, however it exits; the file it leaves is removed
        by :meth:`clean_stale_locks`. A key this process holds already is not
        claimed twice (a claim around a write).
        """
        if key in self._held:
            return
        _make_dirs(self.locks_dir, self.shared)
        path = self.locks_dir / f"{key}.lock"
        while True:
            fd = _open_lock(path, create=True)
            _share_lock(fd, self.shared)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
                if _same_file(fd, path):
                    self._held[key] = fd
                    return
            except BaseException:
                os.close(fd)
                raise
            os.close(fd)  # its holder removed it meanwhile: lock the new one

    def release(self, key: str) -> None:
        """Remove the case's lock file and release the lock (a key not held: nothing)."""
        fd = self._held.pop(key, None)
        if fd is None:
            return
        try:
            # Before unlocking: no one holds it then. (A file the folder does not let this
            # user remove stays, free, for the next holder.)
            with contextlib.suppress(FileNotFoundError, PermissionError):
                os.unlink(self.locks_dir / f"{key}.lock")
            fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)

    @contextlib.contextmanager
    def lock(self, key: str) -> Iterator[None]:
        """Hold the case's lock for the duration of the block (:meth:`claim`);
        released at its end unless it was held before it."""
        if key in self._held:
            yield
            return
        self.claim(key)
        try:
            yield
        finally:
            self.release(key)

    def clean_stale_locks(self) -> int:
        """Remove the lock files nobody holds (left by killed holders); returns how many.

        A live holder removes its file before it unlocks, so a file whose lock is
        free was left by a process that died holding it (or is about to be locked by
        one that opened it just now: that one then finds the file gone and retries).
        """
        if not self.locks_dir.is_dir():
            return 0
        n = 0
        for path in self.locks_dir.glob("*.lock"):
            try:
                fd = _open_lock(path, create=False)
            except (FileNotFoundError, PermissionError):  # gone, or unreadable: not ours to judge
                continue
            try:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:  # a live holder
                    continue
                if _same_file(fd, path):
                    try:
                        path.unlink()
                    except PermissionError:  # another user's, in a folder this one cannot change
                        continue
                    n += 1
            finally:
                os.close(fd)
        return n

    # -- reading, with checks ----------------------------------------------------

    def _problem(self, key: str, expect: dict | None = None):
        """``(row, None)`` for a good record, ``(None, None)`` for none, ``(None, reason)`` for a bad one."""
        p = self.cases_dir / f"{key}.json"
        try:
            data = p.read_bytes()
        except FileNotFoundError:
            return None, None
        try:
            row = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            return None, f"not valid JSON ({exc})"
        if not isinstance(row, dict):
            return None, f"a JSON {type(row).__name__}, not a record"
        for field, types in RECORD_FIELDS.items():
            if field not in row:
                return None, f"no field `{field}`"
            v = row[field]
            if not isinstance(v, types) or (bool not in types and isinstance(v, bool)):
                return None, f"field `{field}` is {repr(v)[:60]}"
        if record_digest(row) != row["record_sha256"]:
            return None, "its content is not what was written (record_sha256 differs): it was edited"
        if row["key"] != key:
            return None, f"its key is {row['key']!r}, not {key!r}"
        for field, want in (expect or {}).items():
            if not _same_value(row.get(field), json.loads(_canonical({"v": want}))["v"]):
                return None, (
                    f"it is the record of another case: its `{field}` is {repr(row.get(field))[:60]}, "
                    f"not {repr(want)[:60]}"
                )
        if row["traj_sha256"] is not None:
            t = self.traj_dir / f"{key}.npz"
            try:
                digest = hashlib.sha256(t.read_bytes()).hexdigest()
            except FileNotFoundError:
                return None, f"its trajectory {t.relative_to(self.path)} is missing"
            if digest != row["traj_sha256"]:
                return None, f"its trajectory {t.relative_to(self.path)} is not the one it was written with"
        return row, None

    def load(self, key: str, expect: dict | None = None) -> dict | None:
        """The case's row if its record passes every check, else None.

        Parameters
        ----------
        key : str
        expect : dict, optional
            Fields the record must have, with these values (the identity of the case
            it is loaded for: :func:`studies.record_fields.identity`).

        A record that fails is moved to ``corrupt/`` (after re-checking under the
        case's lock, so a record being written is not mistaken for a bad one) and
        reported in one line; the case then counts as missing.
        """
        row, reason = self._problem(key, expect)
        if reason is None:
            return row
        try:
            with self.lock(key):
                row, reason = self._problem(key, expect)
                if reason is None:
                    return row
                self._quarantine(key, reason)
        except OSError as exc:  # a read-only store: report, and count the case as missing
            self.report(
                f"store record {self.cases_dir / (key + '.json')} is corrupt ({reason}) "
                f"and cannot be moved aside: {exc.strerror or exc}"
            )
        return None

    def _quarantine(self, key: str, reason: str) -> None:
        _make_dirs(self.corrupt_dir, self.shared)
        stamp = time.strftime("%Y%m%dT%H%M%S")
        for p in (self.cases_dir / f"{key}.json", self.traj_dir / f"{key}.npz"):
            if p.exists():
                dest = self.corrupt_dir / f"{p.stem}.{stamp}.{secrets.token_hex(2)}{p.suffix}"
                os.replace(p, dest)
        self.report(
            f"store record {self.cases_dir / (key + '.json')} is corrupt ({reason}); "
            f"moved to {self.corrupt_dir}, the case will be recomputed"
        )

    def has(self, key: str) -> bool:
        return self.load(key) is not None

    def keys(self) -> set[str]:
        """Keys of every record in ``cases/`` that passes the checks."""
        if not self.cases_dir.is_dir():
            return set()
        return {p.stem for p in self.cases_dir.glob("*.json") if self.load(p.stem) is not None}

    def row(self, key: str, expect: dict | None = None) -> dict:
        """The case's row (:meth:`load`); KeyError when there is none that passes the checks."""
        row = self.load(key, expect)
        if row is None:
            raise KeyError(f"no finished case {key!r} in {self.path}")
        return row

    def trajectory(self, key: str) -> dict | None:
        """The stored arrays of a case, or None when it has none (a failed analysis)
        or its file cannot be read (then the record is moved aside)."""
        p = self.traj_dir / f"{key}.npz"
        if not p.is_file():
            return None
        try:
            with np.load(p) as z:
                return {k: z[k] for k in z.files}
        except Exception as exc:  # zipfile.BadZipFile, a truncated member, ...: the record is bad
            with contextlib.suppress(OSError), self.lock(key):
                self._quarantine(key, f"its trajectory does not load: {type(exc).__name__}: {exc}")
            return None

    # -- writing -----------------------------------------------------------------

    def write_case(self, key: str, row: dict, trajectories: dict | None) -> None:
        """Store one finished case under its lock: trajectories first, the row last."""
        with self.lock(key):
            digest = None
            if trajectories:
                arrays = {k: np.asarray(v) for k, v in trajectories.items() if v is not None}
                buf = io.BytesIO()
                np.savez_compressed(buf, **arrays)
                data = buf.getvalue()
                digest = hashlib.sha256(data).hexdigest()
                _atomic_write(self.traj_dir / f"{key}.npz", data, self.shared)
            else:
                with contextlib.suppress(FileNotFoundError):
                    (self.traj_dir / f"{key}.npz").unlink()  # no stale arrays beside a new row
            record = {**row, "key": key, "traj_sha256": digest}
            record["record_sha256"] = record_digest(record)
            _atomic_write(self.cases_dir / f"{key}.json", _canonical(record), self.shared)

    def tables_current(self, records_sha256: str) -> bool:
        """Whether the derived tables were built from the records of digest
        ``records_sha256`` and every table file is the one written then."""
        try:
            meta = json.loads((self.path / "tables.json").read_text())
            if meta["records_sha256"] != records_sha256:
                return False
            return all(
                hashlib.sha256((self.path / name).read_bytes()).hexdigest() == digest
                for name, digest in meta["files"].items()
            )
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return False

    def write_tables(self, frames: dict[str, pd.DataFrame], records_sha256: str) -> None:
        """Write each frame as ``NAME.parquet``, then ``tables.json`` (their digests and
        ``records_sha256``), each atomically."""
        files = {}
        for name, df in frames.items():
            p = self.write_table(df, name)
            files[p.name] = hashlib.sha256(p.read_bytes()).hexdigest()
        _atomic_write(
            self.path / "tables.json",
            json.dumps({"records_sha256": records_sha256, "files": files}, sort_keys=True).encode(),
            self.shared,
        )

    def write_table(self, df: pd.DataFrame, name: str = "table") -> Path:
        """Write ``df`` as ``NAME.parquet`` (atomically) and return its path."""
        p = self.path / f"{name}.parquet"
        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        _atomic_write(p, buf.getvalue(), self.shared)
        return p

    def write_study_file(self, text: str) -> None:
        p = self.path / "study.toml"
        if p.is_file() and p.read_text(errors="replace") == text:
            return  # unchanged: a complete store may be read-only
        _atomic_write(p, text.encode(), self.shared)


def _same_value(a, b) -> bool:
    """Equality of two JSON values, NaN equal to NaN (a free flight time, say)."""
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True
    return type(a) is type(b) and a == b
