"""How the paper report writes values and states: numbers, bounds, meshes, flight times, a case's state.

The same value reads the same in every table, figure and sentence of the report.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pandas as pd

import hopmodel
from studies.records import flag, is_true

from .study import converged_unverified, num

__all__ = [
    "sig_digits",
    "seven_digits",
    "extreme_by",
    "switches_text",
    "umax_text",
    "state_text",
    "row_class",
    "cap_text",
    "missing_text",
    "runs_text",
    "mesh_text",
    "seed_words",
    "branch_text",
    "SEED_NAMES",
]


def mesh_text(row: pd.Series, prefix: str = "") -> str:
    """``nodes x segments`` of a row: the analyses store the mesh they used (``bound_nodes``,
    ``window_segments``, ...), a solve its options."""
    nodes, segs = num(row.get(f"{prefix}nodes")), num(row.get(f"{prefix}segments"))
    if not prefix or math.isnan(nodes):
        nodes, segs = num(row.get("nodes")), num(row.get("segments"))
    text = f"{nodes:g} nodes" if not math.isnan(nodes) else "default mesh"
    text += f" x {segs:g} segments" if not math.isnan(segs) else ""
    if row.get("mesh") == "adaptive":
        total, final = num(row.get(f"{prefix}mesh_total_nodes")), num(row.get(f"{prefix}mesh_segments"))
        text = "adaptive from " + text
        if not math.isnan(total):
            text += f" to {total:g} nodes on {final:g}"
    return text


def sig_digits(v: object, digits: int = 4) -> str:
    """A number to ``digits`` significant digits, a dash where it is missing."""
    v = num(v)
    return "–" if math.isnan(v) else f"{v:.{digits}g}"


def seven_digits(v: object) -> str:
    """A flight time to 7 significant digits (the window is reported to 1e-6 relative)."""
    v = num(v)
    return f"{v:.7g}" if math.isfinite(v) else "–"


def extreme_by(rows: pd.DataFrame, which: str = "min") -> pd.Series:
    """How each window's T_min (``which="min"``) or T_max (``"max"``) was found, as the
    tables say it: "min. time" or "max. time" (a verified time-extremal flight), "energy"
    (the confirmation inside an unverified extreme) or ""."""
    col = f"window_{which}_source"
    source = rows[col] if col in rows else pd.Series("", index=rows.index)
    return source.map({"minimum time": "min. time", "maximum time": "max. time", "energy": "energy"}).fillna("")


def switches_text(v: object) -> str:
    """A window's stored switch times (comma-separated, s) to 6 significant digits."""
    if not isinstance(v, str):
        return ""
    return ", ".join(f"{float(s):.6g}" for s in v.split(",") if s.strip())


def umax_text(u: object) -> str:
    """A control bound (rad/s) as text, ``unbounded`` for none."""
    u = num(u)
    return "unbounded" if math.isinf(u) else f"{u:g} rad/s"


def state_text(row: pd.Series | dict) -> str:
    """verified / converged, not verified / the failure, as the tables and figures show it."""
    if is_true(row.get("verified")):
        return "verified"
    if row.get("kind") == "solve" and is_true(row.get("success")):
        return "converged, NOT verified"
    return str(row.get("status") or "failed")


def row_class(row: pd.Series | dict) -> str:
    """A table row's class from the case's state: none when verified, ``warn`` when converged only, else ``failed``."""
    return "" if state_text(row) == "verified" else ("warn" if converged_unverified(row) else "failed")


def cap_text(T_max: object, capped: object, cap: object) -> str:
    """A window's longest flight: at least the cap where the search reached it, else T_max, or ``none``."""
    if is_true(capped):
        return f"≥ {sig_digits(cap if not math.isnan(num(cap)) else T_max)} s (cap)"
    return f"{sig_digits(T_max)} s" if not math.isnan(num(T_max)) else "none"


def missing_text(gid: str, what: str) -> str:
    """What a section says when the study has no group ``gid`` (showing ``what``)."""
    return f"Group {gid} ({what}) is not in this study, so nothing is shown here."


def runs_text(grid: Iterable, chosen: Iterable) -> str:
    """``chosen`` values of a sorted sweep ``grid`` as runs of neighbours: "-0.1 to -0.02, 0.16 to 0.2"."""
    grid = sorted(set(float(g) for g in grid))
    chosen = {float(c) for c in chosen}
    runs, cur = [], []
    for g in grid:
        if g in chosen:
            cur.append(g)
        elif cur:
            runs.append(cur)
            cur = []
    if cur:
        runs.append(cur)
    return ", ".join(f"{r[0]:g}" if len(r) == 1 else f"{r[0]:g} to {r[-1]:g}" for r in runs)


def _deg(x) -> str:
    return "[" + ", ".join(f"{v:g}" for v in np.round(np.degrees(x), 6)) + "]"


def seed_words(sc: hopmodel.Scenario) -> str:
    """The seed's postures (deg), flight time, P0 and bound, as the claims and the feasibility section state it."""
    return (
        f"x0 = {_deg(sc.x0)} deg, xT = {_deg(sc.xT)} deg, T = {sc.T:g} s, P0 = {sc.P0:g} kg m^2/s, "
        f"u_max = {umax_text(sc.u_max)}"
    )


def branch_text(rows: pd.DataFrame, figure: str) -> str:
    """How many of a figure's solved points changed branch (``branch_changed``: the sweep's
    continuation ended on another local optimum than a cold or multistart solve), with the
    distinct optima where a point has more than one; "" for a figure with no solved point
    (a window's or a bound's rows have no branch). A point without the flag was not solved
    (screened infeasible, or failed before its first start): it is counted as such."""
    if "branch_changed" not in rows or rows.empty:
        return ""
    known = rows["branch_changed"].notna()
    if not known.any():
        return ""
    changed = int(rows.loc[known, "branch_changed"].astype(bool).sum())
    text = f"{figure}: {changed} of {int(known.sum())} solved points changed branch"
    if (~known).any():
        text += f" ({int((~known).sum())} not solved)"
    optima = rows["distinct_optima"].dropna() if "distinct_optima" in rows else pd.Series(dtype=float)
    if len(optima) and int(optima.max()) > 1:
        text += f"; {int((optima > 1).sum())} points with more than one verified optimum (up to {int(optima.max())})"
    return text + "." + _seeding_text(rows)


#: The best-optimum pass's seeds (studies.bestopt.SEED_LABELS) as the report names them.
SEED_NAMES = {
    "seed-random": "a seeded random start",
    "seed-left": "the left neighbour's optimum",
    "seed-right": "the right neighbour's optimum",
    "seed-scaled": "the time-scaled partner's optimum",
}


def _seeding_text(rows: pd.DataFrame) -> str:
    """How many points each seed of the best-optimum pass lowered (``seed_improvements``),
    for a group the pass ran on (``seed_checked``); "" otherwise."""
    if "seed_checked" not in rows or not flag(rows["seed_checked"]).any():
        return ""
    lists = [v for v in rows.get("seed_improvements", pd.Series(dtype=object)) if isinstance(v, (list, np.ndarray))]
    counts = {k: sum(k in list(v) for v in lists) for k in SEED_NAMES}
    n = sum(1 for v in lists if len(v))
    drawn = pd.to_numeric(rows["best_optimum_starts"], errors="coerce").max() if "best_optimum_starts" in rows else 0
    drawn = drawn if drawn == drawn else 0  # NaN: no case of the group drew random starts
    # Random starts are named only where the pass drew some.
    parts = ", ".join(f"{counts[k]} by {name}" for k, name in SEED_NAMES.items() if k != "seed-random" or drawn > 0)
    randoms = f" from {int(drawn)} seeded random starts a problem of the time scaling, then" if drawn > 0 else ""
    return (
        f" After the sweep every point was re-solved{randoms} from its neighbours' optima and, with unbounded "
        f"rates, from its time-scaled partner's (J(T, P0) = J(1, T P0) / T): {n} of "
        f"{int(flag(rows['seed_checked']).sum())} "
        f"points were lowered ({parts}; a point can be lowered by more than one)."
    )
