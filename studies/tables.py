"""The tidy tables of a study, read from its stored rows.

One typed frame of the columns every case has and one view per kind (:class:`Tables`), in
the schema of :mod:`studies.records`."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from numbers import Integral, Real

import numpy as np
import pandas as pd

from .records import BOOL, COMMON, FLOAT, INT, KIND_COLUMNS, LIST, STATE_NAMES, TEXT, is_missing, outcome

__all__ = ["Tables"]

#: Families of columns with a name per member: prefix -> dtype.
_FAMILIES = {"param_": FLOAT, "drift_": FLOAT, "min_drift_": FLOAT, "max_drift_": FLOAT}

#: Encoded fields of the stored row, decoded into the common columns and the typed option columns.
_ENCODED = ("options", "x0_deg", "xT_deg", "T_bounds")


def _infer(values) -> str:
    """The dtype of a column outside the schema, from its values."""
    present = [v for v in values if not is_missing(v)]
    if present and all(isinstance(v, (bool, np.bool_)) for v in present):
        return BOOL
    if present and all(isinstance(v, (Integral, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in present):
        return INT
    if all(isinstance(v, (Real, np.floating, np.integer)) and not isinstance(v, (bool, np.bool_)) for v in present):
        return FLOAT
    if all(isinstance(v, str) for v in present):
        return TEXT
    return LIST


def _column(values, dtype: str, index) -> pd.Series:
    values = list(values)
    if dtype == FLOAT:
        return pd.Series([math.nan if is_missing(v) else _float(v) for v in values], index=index, dtype=FLOAT)
    if dtype == INT:
        return pd.Series(
            pd.array([None if is_missing(v) or not _integral(v) else int(v) for v in values], dtype=INT), index=index
        )
    if dtype == BOOL:
        return pd.Series(pd.array([None if is_missing(v) else bool(v) for v in values], dtype=BOOL), index=index)
    if dtype == TEXT:
        return pd.Series([None if is_missing(v) else str(v) for v in values], index=index, dtype=TEXT)
    return pd.Series([None if is_missing(v) else v for v in values], index=index, dtype=LIST)


def _float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _integral(v) -> bool:
    return isinstance(v, (Integral, np.integer)) or (isinstance(v, (float, np.floating)) and float(v).is_integer())


def _split(text, n: int) -> list[float]:
    """``"a,b,c"`` (or a list) as ``n`` floats; NaN for a missing or malformed value."""
    if isinstance(text, str):
        parts = text.split(",")
    elif isinstance(text, (list, tuple)):
        parts = list(text)
    else:
        parts = []
    out = [_float(p) for p in parts]
    return out if len(out) == n else [math.nan] * n


def _decoded(row: dict) -> dict:
    """The stored row with its encoded fields as the common columns
    (:data:`~studies.records.COMMON`) and its outcome."""
    d = {**row, "outcome": outcome(row)}
    for p in ("x0", "xT"):
        d.update(zip((f"{p}_{s}_deg" for s in STATE_NAMES), _split(row.get(f"{p}_deg"), 3)))
    d["T_bounds_lo"], d["T_bounds_hi"] = _split(row.get("T_bounds"), 2)
    return d


def parse_options(text: object) -> dict:
    try:
        value = json.loads(text) if isinstance(text, str) else {}
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def _option_dtype(name: str, methods_used, values) -> str:
    """An option column's dtype: from its values, a float where a method declares a float
    (``mesh_tol = 1`` in a study file is still a tolerance)."""
    dtype = _infer(values)
    if dtype == INT:
        import methods

        for m in methods_used:
            try:
                spec = methods.get_method(m).options.get(name)
            except ValueError:  # an unknown method: its values decide
                continue
            if spec is None:
                continue
            kinds = spec.kind if isinstance(spec.kind, tuple) else (spec.kind,)
            if float in kinds and int not in kinds:
                return FLOAT
    return dtype


def _scalar(v) -> bool:
    return isinstance(v, (str, bool, Integral, Real))


class Tables:
    """The tidy tables of a list of stored rows (one a case, in study order).

    Parameters
    ----------
    rows : list of dict
        Stored rows (:mod:`studies.store`), as the runner wrote them.

    Attributes
    ----------
    rows : list of dict
        The stored rows, as given.
    table : pandas.DataFrame
        One row a case, the columns every case has: :data:`~studies.records.COMMON`, ``param_*``,
        ``sweep_*``, and a typed column for each method option some case sets (``nodes``
        ``Int64``, ``segments`` ``Int64``, ``mesh`` ``str``, ``mesh_tol`` ``float64``, ...:
        the value the case gives, ``<NA>`` where it gives none, so the method's default,
        or gives a list: the stored row's ``options``, in :attr:`rows`, keeps the exact value).
        No column holds JSON text of options.
    solves, bounds, windows, robustness : pandas.DataFrame
        The cases of each kind: the columns of :attr:`table` followed by the kind's own
        (:data:`~studies.records.SOLVE`, :data:`~studies.records.BOUND`, :data:`~studies.records.WINDOW`,
        :data:`~studies.records.ROBUST`).
    """

    def __init__(self, rows: Iterable[Mapping]) -> None:
        self.rows = [dict(r) for r in rows]
        self.table = self._common()
        self.solves = self.view("solve")
        self.bounds = self.view("min_control_bound")
        self.windows = self.view("flight_time_window")
        self.robustness = self.view("robustness")

    def _common(self) -> pd.DataFrame:
        rows = self.rows
        index = pd.RangeIndex(len(rows))
        decoded = [_decoded(r) for r in rows]
        cols = {name: _column([d.get(name) for d in decoded], dtype, index) for name, dtype in COMMON.items()}
        for name in self._names(lambda n: n.startswith(("param_", "sweep_"))):
            values = [r.get(name) for r in rows]
            cols[name] = _column(values, FLOAT if name.startswith("param_") else _infer(values), index)
        options = self._option_columns(index)
        cols.update(options)
        # The typed options after the identity, the parameters and sweep values after the scenario.
        order = list(COMMON)
        at = order.index("key") + 1
        order[at:at] = list(options)
        at = order.index("T_bounds_hi") + 1
        order[at:at] = [n for n in cols if n.startswith(("param_", "sweep_"))]
        return pd.DataFrame({name: cols[name] for name in order}, index=index)

    def _names(self, keep) -> list[str]:
        """The row fields that pass ``keep``, in order of first appearance."""
        return [n for n in dict.fromkeys(k for r in self.rows for k in r) if keep(n)]

    def _option_columns(self, index) -> dict:
        opts = [parse_options(r.get("options")) for r in self.rows]
        names = [n for n in dict.fromkeys(k for o in opts for k, v in o.items() if _scalar(v)) if n not in COMMON]
        used = list(dict.fromkeys(str(r.get("method")) for r in self.rows))
        out = {}
        for name in names:
            values = [o.get(name) if _scalar(o.get(name)) else None for o in opts]
            out[name] = _column(values, _option_dtype(name, used, values), index)
        return out

    def view(self, kind: str) -> pd.DataFrame:
        """The cases of ``kind``: :attr:`table`'s columns, then the kind's own (its
        schema's, then any others its rows carry, dtype from their values)."""
        if kind not in KIND_COLUMNS:
            raise ValueError(f"`kind` must be one of {sorted(KIND_COLUMNS)}, got {kind!r}")
        schema = KIND_COLUMNS[kind]
        mine = [i for i, r in enumerate(self.rows) if r.get("kind", "solve") == kind]
        common = self.table.iloc[mine].reset_index(drop=True)
        rows = [self.rows[i] for i in mine]
        index = common.index
        own = {name: _column([r.get(name) for r in rows], dtype, index) for name, dtype in schema.items()}
        taken = set(common.columns) | set(schema) | set(_ENCODED) | {"traj_sha256", "record_sha256"}
        for name in dict.fromkeys(k for r in rows for k in r):
            if name not in taken and not name.startswith(("param_", "sweep_")):
                values = [r.get(name) for r in rows]
                own[name] = _column(values, self._family(name) or _infer(values), index)
        return pd.concat([common, pd.DataFrame(own, index=index)], axis=1)

    @staticmethod
    def _family(name: str) -> str | None:
        return next((t for p, t in _FAMILIES.items() if name.startswith(p)), None)
