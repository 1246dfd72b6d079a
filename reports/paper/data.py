"""The paper report's data: the study's rows (each group from its kind's view,
:mod:`studies.records`) and trajectories, read without failing on a missing group or
trajectory, and the analyses the claims and figures share (bounds, windows, variants,
joint ranges, series)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

import hopmodel
from studies.records import VIEWS, flag, is_true


REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NOT_COMPARABLE = "not comparable"
NOT_EVALUATED = "not evaluated"

#: The paper's Fig. 3 numbers (deg), in its own, unstated, angle convention.
PAPER_ANKLE_DEG = (48.0, 205.0)
PAPER_BODY_DEG = (-16.0, 5.0)
#: Tolerances of the verdicts (each stated in the claims table).
BODY_TOL_DEG = 3.0
WIDTH_TOL = 0.10
SATURATION_TOL = 1e-3
SATURATION_NODES = 2
STRIKE_WINDOW_S = 0.02
STRIKE_DEPTH_M = 1e-6
LINEAR_R2 = 0.9
SHARP_RATIO = 3.0
T_SPLIT_S = 0.5
SHORTEST_PAPER_T_S = 0.1
#: A sweep's P0 = 0 arrives as a rounding residue of linspace (1e-17).
P0_ZERO = 1e-9

#: Groups of the nearest feasible variants under the model reading; a reading's stand-ins
#: replace them (:class:`.readings.Reading`).
VARIANT_GROUPS = ("variants", "variants-T1")
#: Turns of a curve smaller than this (deg) are not counted as turning points.
TURN_TOL_DEG = 1.0


class _Study:
    """The study's rows by group and its trajectories, never failing on a missing group
    or trajectory."""

    def __init__(self, result):
        self.result = result
        self.table = result.table
        self.views = {kind: getattr(result, attr) for kind, attr in VIEWS.items()}
        self.cases = {c.case_id: c for g in result.study.groups for c in g.cases}

    def group(self, gid: str) -> pd.DataFrame:
        """The group's rows in its kind's view (a group has one kind); no rows when the
        study has no such group."""
        kinds = self.table.loc[self.table["group"] == gid, "kind"]
        view = self.views[kinds.iloc[0]] if len(kinds) else self.views["solve"]
        return view[view["group"] == gid].reset_index(drop=True)

    def trajectory(self, case_id: str):
        try:
            return self.result.arrays(case_id)
        except KeyError:
            return None

    def scenario(self, case_id: str) -> hopmodel.Scenario:
        return hopmodel.Scenario.from_dict(self.cases[case_id].scenario)

    @property
    def readings(self) -> dict:
        """The study's declared readings (``[readings.NAME]``; empty: the model reading only)."""
        return getattr(self.result.study, "readings", {}) or {}

    def stated(self) -> hopmodel.Scenario:
        """The paper's seed as this study states it: the scenario of group ``seed``, else the
        model's paper seed."""
        g = next((g for g in self.result.study.groups if g.id == "seed" and g.cases), None)
        return hopmodel.Scenario.from_dict(g.cases[0].scenario) if g else hopmodel.paper_scenario("seed")

    def reading_group(self, gid: str, rd) -> pd.DataFrame:
        """Rows of ``gid`` under reading ``rd``: its stand-in's, kept only where the paper's P0
        read from the row is the stated seed's (so a model-P0 group is not used under the
        printed sign, and a stand-in not under the model)."""
        rows = self.group(rd.group(gid))
        if rows.empty:
            return rows
        want = self.stated().P0
        keep = [abs(rd.paper_P0(_num(p)) - want) <= P0_ZERO for p in rows["P0"]]
        return rows[keep].reset_index(drop=True)

    def variant_groups(self, rd=None) -> list[str]:
        """The variant groups under reading ``rd`` (all that the study has, stand-ins too, when None)."""
        gids = list(VARIANT_GROUPS)
        if rd is None:
            for table in self.readings.values():
                gids += [b for a, b in table.get("stand_in", {}).items() if a in VARIANT_GROUPS]
            return [g for g in dict.fromkeys(gids) if not self.group(g).empty]
        return [g for g in dict.fromkeys(rd.group(g) for g in gids) if not self.reading_group(g, rd).empty]

    def variant_name(self, gid: str) -> str:
        """A variant's name from how its scenario differs from the stated seed: "seed-umax15",
        "seed-T1", "seed-P0-0.02-umax30"."""
        rows = self.group(gid)
        if rows.empty:
            return gid
        sc, base = self.scenario(rows["case"].iloc[0]), self.stated()
        name = "seed"
        if abs(sc.P0 - base.P0) > P0_ZERO:
            name += f"-P0{sc.P0:g}"
        if sc.u_max != base.u_max:
            name += "-unbounded" if math.isinf(sc.u_max) else f"-umax{sc.u_max:g}"
        if sc.T != base.T:
            name += f"-T{sc.T:g}"
        return name


def _num(v) -> float:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return math.nan
    return v


def _mesh(row, prefix: str = "") -> str:
    """``nodes x segments`` of a row: the analyses store the mesh they used (``bound_nodes``,
    ``window_segments``, ...), a solve its options."""
    nodes, segs = _num(row.get(f"{prefix}nodes")), _num(row.get(f"{prefix}segments"))
    if not prefix or math.isnan(nodes):
        nodes, segs = _num(row.get("nodes")), _num(row.get("segments"))
    text = f"{nodes:g} nodes" if not math.isnan(nodes) else "default mesh"
    text += f" x {segs:g} segments" if not math.isnan(segs) else ""
    if row.get("mesh") == "adaptive":
        total, final = _num(row.get(f"{prefix}mesh_total_nodes")), _num(row.get(f"{prefix}mesh_segments"))
        text = "adaptive from " + text
        if not math.isnan(total):
            text += f" to {total:g} nodes on {final:g}"
    return text


def _p0(v) -> float:
    v = _num(v)
    return 0.0 if abs(v) < P0_ZERO else v


def _g(v, digits: int = 4) -> str:
    v = _num(v)
    return "–" if math.isnan(v) else f"{v:.{digits}g}"


def _seven(v) -> str:
    """A flight time to 7 significant digits (the window is reported to 1e-6 relative)."""
    v = _num(v)
    return f"{v:.7g}" if math.isfinite(v) else "–"


def _min_by(rows: pd.DataFrame) -> pd.Series:
    """How each window's T_min was found, as the tables say it: "min. time" (a verified
    minimum-time flight), "energy" (the confirmation above an unverified one) or ""."""
    source = rows["window_min_source"] if "window_min_source" in rows else pd.Series("", index=rows.index)
    return source.map({"minimum time": "min. time", "energy": "energy"}).fillna("")


def _switches_text(v) -> str:
    """A window's stored switch times (comma-separated, s) to 6 significant digits."""
    if not isinstance(v, str):
        return ""
    return ", ".join(f"{float(s):.6g}" for s in v.split(",") if s.strip())


def _umax_text(u) -> str:
    u = _num(u)
    return "unbounded" if math.isinf(u) else f"{u:g} rad/s"


def _state(row) -> str:
    """verified / converged, not verified / the failure, as the tables and figures show it."""
    if is_true(row.get("verified")):
        return "verified"
    if row.get("kind") == "solve" and is_true(row.get("success")):
        return "converged, NOT verified"
    return str(row.get("status") or "failed")


def _row_class(row) -> str:
    return "" if _state(row) == "verified" else ("warn" if _state(row).startswith("converged") else "failed")


def _cap_text(T_max, capped, cap) -> str:
    if is_true(capped):
        return f"≥ {_g(cap if not math.isnan(_num(cap)) else T_max)} s (cap)"
    return f"{_g(T_max)} s" if not math.isnan(_num(T_max)) else "none"


def _missing(gid: str, what: str) -> str:
    return f"Group {gid} ({what}) is not in this study, so nothing is shown here."


def _runs(grid, chosen) -> str:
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


def _fit_line(x, y):
    """Least-squares line ``y = a + b x``: (b, a, R²)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    b, a = np.polyfit(x, y, 1)
    ss = ((y - y.mean()) ** 2).sum()
    r2 = 1.0 - ((y - (a + b * x)) ** 2).sum() / ss if ss > 0 else 1.0
    return b, a, r2


def _rows(st: _Study, gid: str, rd=None) -> pd.DataFrame:
    """A group's rows, under reading ``rd`` when given (:meth:`_Study.reading_group`)."""
    return st.group(gid) if rd is None else st.reading_group(gid, rd)


def _bound_summary(st: _Study, rd=None) -> dict | None:
    """The minimum control bound of the seed over its confirming (verified) rows."""
    rows = _rows(st, "seed-bound", rd)
    if rows.empty:
        return None
    ok = rows[flag(rows["verified"]) & rows["u_max_min"].notna()]
    s = ok["u_max_min"].astype(float) if not ok.empty else pd.Series(dtype=float)
    return {
        "rows": rows,
        "n": len(ok),
        "n_rows": len(rows),
        "min": s.min() if len(s) else math.nan,
        "max": s.max() if len(s) else math.nan,
        "spread_rel": (s.max() - s.min()) / s.min() if len(s) else math.nan,
        "bracketed": int(flag(ok["bound_bracketed"]).sum()),
        "methods": sorted(set(ok["method"])) if len(ok) else [],
    }


def _window_summary(rows: pd.DataFrame) -> dict | None:
    """Flight-time window over the feasible rows of a window group (times in s)."""
    if rows.empty:
        return None
    ok = rows[flag(rows["feasible"]) & flag(rows["verified"])]
    tmin = ok["T_min"].dropna()
    tmax = ok["T_max"].dropna()
    capped = flag(ok["T_max_capped"])
    cap = ok["window_T_cap"].max() if len(ok) else math.nan
    return {
        "rows": rows,
        "n": len(ok),
        "n_rows": len(rows),
        "T_min_lo": tmin.min() if len(tmin) else math.nan,
        "T_min_hi": tmin.max() if len(tmin) else math.nan,
        "T_min_spread_rel": (tmin.max() - tmin.min()) / tmin.min() if len(tmin) else math.nan,
        "all_capped": bool(len(ok)) and bool(capped.all()),
        "cap": cap,
        "T_max_lo": tmax.min() if len(tmax) else math.nan,
        "methods": sorted(set(ok["method"])) if len(ok) else [],
    }


def _window_text(w: dict) -> str:
    """One line on a :func:`_window_summary`."""
    u = _umax_text(w["rows"]["u_max"].iloc[0])
    if w["n"] == 0:
        return f"no feasible flight time found at {u}"
    tmax = f"≥ {_g(w['cap'])} s (cap)" if w["all_capped"] else f"{_g(w['T_max_lo'])} s"
    return (
        f"window at {u}: T from {_g(w['T_min_lo'])} s (spread {_g(100 * w['T_min_spread_rel'], 2)} % "
        f"over {w['n']} rows) to {tmax}"
    )


def _variant(st: _Study, gid: str, rd=None):
    """The finest verified lgl row of a variant group (else the finest verified row of any
    method), under reading ``rd`` when given (:meth:`_Study.reading_group`): (row,
    trajectory, scenario) or None."""
    rows = st.group(gid) if rd is None else st.reading_group(gid, rd)
    if rows.empty:
        return None
    ok = rows[flag(rows["verified"])].copy()
    if ok.empty:
        return None
    ok["_nodes"] = ok["nodes"].fillna(0) if "nodes" in ok else 0
    ok["_lgl"] = ok["method"] == "lgl"
    row = ok.sort_values(["_lgl", "_nodes"], ascending=False).iloc[0]
    traj = st.trajectory(row["case"])
    if traj is None:
        return None
    return row, traj, st.scenario(row["case"])


ANGLE_NAMES = {False: ("body th1", "hip th12", "ankle th23"), True: ("body th1", "leg th2", "foot th3")}


def _angles_deg(traj, absolute: bool = False) -> np.ndarray:
    """The dense path's three curves in degrees: th1, th12, th23 (model.md), or with
    ``absolute`` the link angles th1, th2 = th1 - th12, th3 = th2 - th23."""
    x = np.degrees(np.asarray(traj["x_dense"], dtype=float))
    if absolute:
        th2 = x[:, 0] - x[:, 1]
        x = np.column_stack([x[:, 0], th2, th2 - x[:, 2]])
    return x


def _ranges(traj, absolute: bool = False) -> dict:
    """Per curve (``ANGLE_NAMES``; model.md's joints, or the absolute link angles): min, max
    and width in degrees over the dense path, in the order body, second, third."""
    x = _angles_deg(traj, absolute)
    return {n: (x[:, i].min(), x[:, i].max(), np.ptp(x[:, i])) for i, n in enumerate(ANGLE_NAMES[absolute])}


def _turns(y, tol: float = TURN_TOL_DEG) -> list[tuple[int, str]]:
    """Interior turning points of a curve, ignoring reversals smaller than ``tol`` (a zigzag
    filter): (index, "max" or "min") each, in order."""
    y = np.asarray(y, dtype=float)
    out, lo, hi, ext, direction = [], 0, 0, 0, 0
    for i in range(1, len(y)):
        if direction == 0:
            lo, hi = (i if y[i] < y[lo] else lo), (i if y[i] > y[hi] else hi)
            if y[i] - y[lo] > tol:
                out += [(lo, "min")] if lo > 0 else []
                direction, ext = 1, i
            elif y[hi] - y[i] > tol:
                out += [(hi, "max")] if hi > 0 else []
                direction, ext = -1, i
        elif direction * (y[i] - y[ext]) > 0:
            ext = i
        elif direction * (y[ext] - y[i]) > tol:
            out.append((ext, "max" if direction > 0 else "min"))
            direction, ext = -direction, i
    return out


def _saturation(traj, u_max: float) -> list[int]:
    """Nodes at which each control is at its bound (within SATURATION_TOL, relative)."""
    u = np.abs(np.asarray(traj["u"], dtype=float))
    return [int((u[:, i] >= (1 - SATURATION_TOL) * u_max).sum()) for i in range(u.shape[1])]


def _winding(st: _Study) -> str:
    """Evidence of joint winding: the hip turns of the seed's longest verified flight, as
    a clause to append ("" when the store shows no full turn)."""
    for _, r in st.group("seed-window").iterrows():
        if is_true(r.get("max_verified")) or is_true(r.get("window_cap_verified")):
            traj = st.trajectory(r["case"])
            if traj is not None and "max_x_dense" in traj:
                turns = float(np.ptp(np.asarray(traj["max_x_dense"])[:, 1]) / (2 * np.pi))
                if turns >= 1:
                    return (
                        f"; the seed's longest verified flight (T = {float(traj['max_t_dense'][-1]):g} s) "
                        f"turns the hip {turns:.1f} times"
                    )
    return ""


def _straight_path_balance(sc: hopmodel.Scenario) -> tuple[float, float]:
    """Body rotation (deg) of the straight joint path from x0 to xT at P0 = 0, and the
    ``P0 T`` (kg m^2) whose drift cancels it along that path (closed form, from D(x)).

    On ``th12, th23`` linear in time, ``d th1 = (P0 dt - D2 d th12 - D3 d th23) / D1``,
    so the drift over the flight is ``P0 T mean(1/D1)``.
    """
    s = np.linspace(0.0, 1.0, 2001)
    x = sc.x0 + np.outer(s, sc.xT - sc.x0)
    D1, D2, D3 = hopmodel.Delta(x, sc.params)
    step = sc.xT - sc.x0
    reaction = float(np.trapezoid(-(D2 * step[1] + D3 * step[2]) / D1, s))
    return math.degrees(reaction), -reaction / float(np.trapezoid(1.0 / D1, s))


def _series(rows: pd.DataFrame, key: str, by: list[str]):
    """Rows split by ``by`` values, each sorted along ``key``, with the states."""
    out = []
    if rows.empty:
        return out
    for vals, g in rows.groupby(by, sort=True):
        g = g.copy()
        g["_x"] = g[key].map(_p0 if key == "P0" else _num)
        g = g.sort_values("_x")
        g["_state"] = [_state(r) for _, r in g.iterrows()]
        out.append((vals if isinstance(vals, tuple) else (vals,), g))
    return out


def _seed_infeasibility(st: _Study, rd=None) -> list[str]:
    """Evidence that the seed as stated is infeasible (under reading ``rd`` when given): the
    minimum bound above its u_max, the shortest feasible flight at its u_max longer than its
    T (empty when neither)."""
    bound, window = _bound_summary(st, rd), _window_summary(_rows(st, "seed-window", rd))
    evidence = []
    if bound is not None and bound["n"]:
        u, T = _num(bound["rows"]["u_max"].iloc[0]), _num(bound["rows"]["T"].iloc[0])
        if bound["min"] > u:
            evidence.append(
                f"the smallest common bound on the joint rates that reaches xT in {T:g} s is "
                f"{_g(bound['min'], 5)} rad/s, above the stated {u:g} rad/s"
            )
    if window is not None and window["n"]:
        u, T = _num(window["rows"]["u_max"].iloc[0]), _num(window["rows"]["T"].iloc[0])
        if window["T_min_lo"] > T:
            evidence.append(
                f"at {u:g} rad/s the shortest feasible flight is {_g(window['T_min_lo'])} s, longer than {T:g} s"
            )
    return evidence


def _fig6_series(st: _Study):
    rows = st.group("fig6")
    return _series(rows, "P0", ["T", "u_max"]) if not rows.empty else []


def _p0_window(st: _Study):
    """The fig5 row at P0 = 0 (at the fig5 group's bound), or None."""
    rows = st.group("fig5")
    if rows.empty:
        return None
    z = rows[rows["P0"].map(_p0) == 0.0]
    return z.iloc[0] if len(z) else None


def _fig8_rows(st: _Study) -> pd.DataFrame:
    rows = st.group("fig8")
    if rows.empty:
        return rows
    rows = rows.copy()
    rows["_T"] = rows["T"].map(_num)
    rows["_clear"] = flag(rows["toe_clearance"])
    return rows.sort_values(["_clear", "_T"]).reset_index(drop=True)


def _fig5_points(st, rd=None):
    """The fig5 rows sorted by ``_P0``, the paper's P0 under reading ``rd`` (the model's without)."""
    rows = st.group("fig5")
    if rows.empty:
        return None
    rows = rows.copy()
    sign = rd.P0_sign if rd is not None else 1.0
    rows["_P0"] = rows["P0"].map(lambda p: _p0(sign * _num(p)))
    rows["_ok"] = flag(rows["feasible"]) & flag(rows["verified"])
    rows["_capped"] = flag(rows["T_max_capped"])
    return rows.sort_values("_P0")


def _branch_text(rows: pd.DataFrame, figure: str) -> str:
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


#: The file ``benchmarks/paper_audit.py`` writes into the study's store folder.
AUDIT_FILE = "audit.json"


def audit_summary(result) -> dict:
    """The reproducibility rows of the independent audit (``benchmarks/paper_audit.py``):
    what it re-solved and every point where it found a lower verified optimum, read from
    its file in the store; one row saying it was not run when the file is missing."""
    import json

    store = getattr(result, "store", None)
    path = getattr(store, "path", None)
    f = path / AUDIT_FILE if path is not None else None
    if f is None or not f.is_file():
        return {"independent audit": "not run (benchmarks/paper_audit.py writes it into the store)"}
    try:
        a = json.loads(f.read_text())
        head = (
            f"{a['audited']} of {a['verified_points']} verified points of {', '.join(a['groups'])} re-solved with "
            f"{a['method']} from {a['random_starts']} random starts, the neighbours' and the scaled partners' "
            f"optima (hopstudy {a['hopstudy']}): {a['with_lower_optimum']} with a verified optimum lower by more "
            f"than {a['rel']:g} (relative)"
        )
        lower = (
            "; ".join(
                f"{p['case']}: {p['stored']:.6g} in the study, {p['audit']:.6g} ({p['start']})" for p in a["lower"]
            )
            or "none"
        )
    except (ValueError, KeyError, TypeError) as exc:
        return {"independent audit": f"unreadable {f.name}: {type(exc).__name__}: {exc}"}
    return {"independent audit": head, "audit: points with a lower optimum": lower}
