"""The results store: one folder per study, one pair of files per finished case.

Layout of ``STORE/NAME/``::

    cases/KEY.json    the case's row (scalars), written last: its presence means "done"
    traj/KEY.npz      its trajectories (nodes, and a dense sample of the interpolants)
    table.parquet     every row, rebuilt from cases/ after each run
    study.toml        the study file of the last run

Every file is written to a temporary name in the same folder and moved into place
with :func:`os.replace` (atomic on POSIX), so a run killed at any moment leaves
only complete files, and the next run resumes with the cases that are missing.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["Store"]


def _atomic_write(path: Path, write) -> None:
    """Write via ``write(file_object)`` to a temporary file, then rename over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


class Store:
    """Finished cases of one study, keyed by :meth:`studies.spec.Case.key`.

    Parameters
    ----------
    root : str or Path
        The store folder (``results/`` by default); the study's files go in
        ``root/study_name``.
    study_name : str
    """

    def __init__(self, root, study_name: str):
        self.root = Path(root)
        self.path = self.root / study_name
        self.cases_dir = self.path / "cases"
        self.traj_dir = self.path / "traj"

    def clean_temporaries(self) -> int:
        """Remove temporary files a killed run left behind; returns how many."""
        n = 0
        for d in (self.cases_dir, self.traj_dir):
            if d.is_dir():
                for p in d.glob(".*.tmp"):
                    p.unlink(missing_ok=True)
                    n += 1
        return n

    def has(self, key: str) -> bool:
        return (self.cases_dir / f"{key}.json").is_file()

    def keys(self) -> set[str]:
        if not self.cases_dir.is_dir():
            return set()
        return {p.stem for p in self.cases_dir.glob("*.json")}

    def write_case(self, key: str, row: dict, trajectories: dict | None) -> None:
        """Store one finished case: trajectories first, the row last."""
        if trajectories:
            arrays = {k: np.asarray(v) for k, v in trajectories.items() if v is not None}
            _atomic_write(self.traj_dir / f"{key}.npz", lambda fh: np.savez_compressed(fh, **arrays))
        data = json.dumps(row, default=_json_default, sort_keys=True).encode()
        _atomic_write(self.cases_dir / f"{key}.json", lambda fh: fh.write(data))

    def row(self, key: str) -> dict:
        return json.loads((self.cases_dir / f"{key}.json").read_text())

    def trajectory(self, key: str) -> dict | None:
        """The stored arrays of a case, or None when it has none (a failed analysis)."""
        p = self.traj_dir / f"{key}.npz"
        if not p.is_file():
            return None
        with np.load(p) as z:
            return {k: z[k] for k in z.files}

    def write_table(self, df: pd.DataFrame) -> Path:
        """Write the table as parquet (atomically) and return its path."""
        p = self.path / "table.parquet"
        _atomic_write(p, lambda fh: df.to_parquet(fh, index=False))
        return p

    def write_study_file(self, text: str) -> None:
        _atomic_write(self.path / "study.toml", lambda fh: fh.write(text.encode()))


def _json_default(o):
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, float):
        return o
    return str(o)
