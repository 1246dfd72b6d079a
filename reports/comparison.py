"""The method comparison report: every method on every scenario of a study, from stored results.

For each scenario (identified by the rows' scenario columns, not by group names) the
report gives a table of all cases, the cost error against node count, the cost error
against solve time with its Pareto front, and a short generated summary of which
method reaches a given accuracy fastest; :mod:`reports.engineering` adds the
recommendation, timing, reference-accuracy, plateau, trajectory and robustness
sections and writes ``NAME_cases.csv``. Nothing here solves anything: the numbers
and trajectories come from the study's store.

Cases of groups with ``multistart`` > 0 are the robustness cases: they are kept apart
(``_Scenario.robust``) and enter only the robustness table and the recommendation's
"most robust" choice, through the configuration (method, mesh and size) they share
with a timed case.

Notes
-----
The accuracy of a case is its relative cost error against the scenario's reference,

    e = |J - J_ref| / max(1, |J_ref|),

scaled as the verification's own cost error (:class:`methods.Verification`). The
reference is the verified indirect (PMP) solution where there is one, else the
verified solution of the highest-order method at the most nodes (:data:`ORDER_RANK`).
A scenario without any verified case falls back to its finest converged case and
says so, so that a small study still shows how its methods compare.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from .document import Figure, Section, table_html
from .figures import STYLE
from .recommend import TARGETS, call_time, rates

__all__ = ["sections", "ACCURACY_TARGETS", "ORDER_RANK"]

#: Relative cost errors the summary and the recommendation ask about, loosest first.
ACCURACY_TARGETS = TARGETS

#: Preference for the reference when no verified indirect solution exists: the
#: indirect solution satisfies the optimality conditions to solve_bvp's tolerance;
#: the pseudospectral methods converge spectrally for smooth solutions,
#: Hermite-Simpson at fourth order; trapezoid, python-control (trapezoidal) and
#: multiple shooting (a piecewise-constant control) at second. Unknown methods rank
#: lowest.
ORDER_RANK = {"indirect": 5, "lgl": 4, "lg": 4, "lgr": 4, "cgl": 4, "hermite-simpson": 3,
              "trapezoid": 2, "python-control": 2, "multiple-shooting": 2}

#: Methods that refine their own mesh: their node count is the final mesh's size,
#: not an option (the indirect method's ``nodes`` option sizes its warm start).
ADAPTIVE_MESH = {"indirect"}

#: Height (fraction of the axes) where failed cases are drawn, below every solved point.
_FAILED_Y = 0.03

#: Shorter names of verification figures for a narrow table column.
_SHORT_CHECKS = {"state deviation": "state dev.", "angular_momentum drift": "drift", "path violation": "path"}

_UNITS = {"T": "s", "P0": "kg m^2/s", "u_max": "rad/s", "vx0": "m/s", "x0_deg": "deg", "xT_deg": "deg",
          "T_bounds": "s"}


@dataclasses.dataclass
class _Scenario:
    """The cases of one scenario with their errors against its reference.

    Attributes
    ----------
    label : str
        Plain text, e.g. ``"T=0.5 s, P0=0.02 kg m^2/s, u_max=15 rad/s"``.
    slug : str
        For anchors and file names.
    rows : DataFrame
        The scenario's solve cases, sorted by method and nodes, with the derived
        columns of :func:`_prepare` plus ``err`` (relative cost error, NaN where the
        cost is unknown), ``is_reference`` and ``costate_err`` (max abs, rad/s).
    reference : Series or None
        The reference row; None when no case converged.
    reference_text : str
        Which reference was used and why, for captions and the summary.
    robust : DataFrame
        The scenario's robustness cases (``multistart`` > 0: one mesh solved from
        perturbed starts), with ``err`` against the same reference and the shares
        ``success_rate``, ``verified_rate`` of their perturbed starts (``n_starts``).
        ``rows`` carries the same shares, per configuration, where it has them.
    """

    label: str
    slug: str
    rows: pd.DataFrame
    reference: pd.Series | None
    reference_text: str
    robust: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)


def sections(result, figdir: Path) -> list[Section]:
    """The method comparison report's sections, with their figures written to ``figdir``.

    Parameters
    ----------
    result : studies.StudyResult
        A study of ``solve`` cases (other kinds are ignored); any methods, node
        counts and scenarios, including failed cases and cases without trajectories.
    figdir : Path
        Existing folder for the PNG files (the report's ``NAME_files`` folder).

    Returns
    -------
    list of Section
        Summary, per-scenario tables, convergence plots, accuracy against solve time.
    """
    figdir = Path(figdir)
    scenarios = _scenarios(result)
    if not scenarios:
        empty = "This study has no solved cases to compare."
        return [Section("summary", "Summary", [empty])]
    from . import engineering  # it builds on this module's scenarios

    every = pd.concat([s.rows for s in scenarios] + [s.robust for s in scenarios])
    colours, markers = _method_colours(every), _method_markers(every)
    engineering.write_cases_csv(scenarios, figdir.parent / f"{result.study.name}_cases.csv")
    return [
        _summary_section(scenarios),
        engineering.recommendation_section(scenarios),
        _tables_section(scenarios),
        _convergence_section(scenarios, colours, markers, figdir),
        _pareto_section(scenarios, colours, markers, figdir),
        engineering.timing_section(scenarios, colours, markers, figdir),
        engineering.reference_section(scenarios),
        engineering.plateau_section(scenarios, figdir),
        engineering.trajectories_section(scenarios, colours, markers, figdir),
        engineering.robustness_section(scenarios),
    ]


# ---------------------------------------------------------------- data


def _column(df: pd.DataFrame, name: str, default=np.nan) -> pd.Series:
    """A column, or ``default`` everywhere when the study never produced it (all cases failed, say)."""
    return df[name] if name in df else pd.Series(default, index=df.index)


def _flag(df: pd.DataFrame, name: str) -> pd.Series:
    return _column(df, name, False).fillna(False).astype(bool)


def _finite(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def _options(text) -> dict:
    try:
        value = json.loads(text) if isinstance(text, str) else {}
    except json.JSONDecodeError:
        return {}
    return value if isinstance(value, dict) else {}


def _option_default(method: str, name: str):
    """A method's default for an option it declares, else None (also for unknown methods)."""
    from methods import get_method

    try:
        spec = get_method(method).options.get(name)
    except ValueError:
        return None
    return None if spec is None else spec.default


def _trajectory(result, case_id: str) -> dict | None:
    try:
        return result.trajectory(case_id)
    except KeyError:
        return None


def _prepare(result) -> pd.DataFrame:
    """The solve cases with the derived columns the report reads.

    Adds ``nodes``, ``segments``, ``success``, ``verified``, ``failed`` (did not
    converge or has no finite cost), ``t_med``, ``t_min``, ``t_max`` (s) and ``traj``
    (the stored arrays or None).
    """
    df = result.table
    if df is None or df.empty or "method" not in df:
        return pd.DataFrame()
    df = df[_column(df, "kind", "solve").fillna("solve") == "solve"].copy()
    if df.empty:
        return df
    df["traj"] = [_trajectory(result, c) for c in df["case"]]
    opts = [_options(o) for o in _column(df, "options", "{}")]
    sweep = _column(df, "sweep_nodes")
    nodes, segments = [], []
    for (_, r), o, swept, traj in zip(df.iterrows(), opts, sweep, df["traj"]):
        if r["method"] in ADAPTIVE_MESH:
            nodes.append(len(traj["t"]) if traj is not None and "t" in traj else np.nan)
        else:
            n = swept if _finite(swept) else o.get("nodes", _option_default(r["method"], "nodes"))
            nodes.append(float(n) if _finite(n) else np.nan)
        s = o.get("segments", _option_default(r["method"], "segments"))
        segments.append(float(s) if _finite(s) else np.nan)
    df["nodes"], df["segments"] = nodes, segments
    _mesh_axis(df, opts)
    df["success"] = _flag(df, "success")
    df["verified"] = _flag(df, "verified")
    cost = pd.to_numeric(_column(df, "cost"), errors="coerce")
    df["cost"] = cost
    df["failed"] = ~df["success"] | ~np.isfinite(cost)
    single = pd.to_numeric(_column(df, "solve_time_s"), errors="coerce")
    for short, name in (("t_med", "solve_time_median_s"), ("t_min", "solve_time_min_s"),
                        ("t_max", "solve_time_max_s")):
        df[short] = pd.to_numeric(_column(df, name), errors="coerce").fillna(single)
    return df


def _is_pseudospectral(method: str) -> bool:
    from methods import get_method
    from methods.pseudospectral import Pseudospectral

    try:
        return issubclass(get_method(method), Pseudospectral)
    except ValueError:
        return False


def _mesh_axis(df: pd.DataFrame, opts: list[dict]) -> None:
    """Add ``mesh`` ("fixed" or "adaptive"), ``integrator`` (multiple shooting's, else
    ""), ``total_nodes``, ``multistart`` and ``label`` (method and mesh: ``lgl p`` one
    polynomial, ``lgl h4`` four equal segments, ``lgl adaptive``, ``multiple-shooting
    cvodes``); an adaptive case's ``nodes`` and ``segments`` become its final mesh's."""
    mesh, integrator, labels = [], [], []
    total = []
    final_nodes = pd.to_numeric(_column(df, "mesh_total_nodes"), errors="coerce")
    final_segments = pd.to_numeric(_column(df, "mesh_segments"), errors="coerce")
    for i, ((idx, r), o) in enumerate(zip(df.iterrows(), opts)):
        m = str(o.get("mesh") or "fixed")
        integ = o.get("integrator", _option_default(r["method"], "integrator"))
        integ = str(integ) if integ else ""
        n, k = r["nodes"], r["segments"]
        if m == "adaptive" and _finite(final_nodes.iloc[i]):
            n = float(final_nodes.iloc[i])
            k = float(final_segments.iloc[i]) if _finite(final_segments.iloc[i]) else np.nan
            df.at[idx, "nodes"], df.at[idx, "segments"] = n, k
            total.append(n)
        else:
            total.append(n * (k if _finite(k) else 1.0) if _finite(n) else np.nan)
        label = str(r["method"])
        if m == "adaptive":
            label += " adaptive"
        elif _is_pseudospectral(label):
            label += f" h{int(k)}" if _finite(k) and k > 1 else " p"
        elif _finite(k) and k > 1:
            label += f" h{int(k)}"
        if integ:
            label += f" {integ}"
        mesh.append(m)
        integrator.append(integ)
        labels.append(label)
    df["mesh"], df["integrator"], df["label"], df["total_nodes"] = mesh, integrator, labels, total
    # What the figures tell apart by colour and marker: the method, and its integrator.
    df["kind"] = [f"{m} {i}" if i else str(m) for m, i in zip(df["method"], integrator)]
    df["multistart"] = pd.to_numeric(_column(df, "multistart", 0), errors="coerce").fillna(0).astype(int)


def _scenario_columns(df: pd.DataFrame) -> list[str]:
    """The columns that identify a scenario (the :class:`hopmodel.Scenario` fields)."""
    import hopmodel

    names = [f.name for f in dataclasses.fields(hopmodel.Scenario) if f.name != "params"]
    return [c for c in df.columns if c in names or c.startswith("param_")]


def _number(v) -> str:
    return "free" if not _finite(v) else f"{float(v):g}"


def _scenario_label(first: pd.Series, varying: list[str]) -> str:
    parts = ["T free" if not _finite(first.get("T")) else f"T={_number(first.get('T'))} s",
             f"P0={_number(first.get('P0'))} kg m^2/s", f"u_max={_number(first.get('u_max'))} rad/s"]
    for c in varying:
        if c not in ("T", "P0", "u_max"):
            unit = _UNITS.get(c)
            parts.append(f"{c}={first[c]}" + (f" {unit}" if unit else ""))
    return ", ".join(parts)


def _scenarios(result) -> list[_Scenario]:
    df = _prepare(result)
    if df.empty:
        return []
    cols = _scenario_columns(df)
    # Keys as text: a free T is NaN, which would not compare equal to itself.
    keys = [tuple(str(r[c]) for c in cols) for _, r in df.iterrows()]
    df["_scenario"] = keys
    order = list(dict.fromkeys(keys))
    varying = [c for i, c in enumerate(cols) if len({k[i] for k in order}) > 1]
    out, slugs = [], set()
    for key in order:
        rows = df[df["_scenario"] == key].drop(columns="_scenario")
        first = rows.iloc[0]
        slug = re.sub(r"[^A-Za-z0-9._]+", "-", f"T{_number(first.get('T'))}-P0_{_number(first.get('P0'))}"
                                                f"-umax{_number(first.get('u_max'))}")
        if slug in slugs:
            slug = f"{slug}-{len(out) + 1}"
        slugs.add(slug)
        robust = rows["multistart"] > 0
        sc = _with_errors(_scenario_label(first, varying), slug, _sorted_rows(rows[~robust]))
        out.append(_with_robustness(sc, _sorted_rows(rows[robust])))
    return out


def _config(r: pd.Series) -> str:
    """A case's configuration: its label and mesh size (the robustness cases' key)."""
    size = "" if r["mesh"] == "adaptive" or r["method"] in ADAPTIVE_MESH or not _finite(r["nodes"]) \
        else f" {int(r['nodes'])}"
    return f"{r['label']}{size}" + (f"x{int(r['segments'])}" if size and _finite(r["segments"]) else "")


def _with_robustness(sc: _Scenario, robust: pd.DataFrame) -> _Scenario:
    """``sc`` with its robustness cases, their errors and start shares, and the shares
    copied onto the timed cases of the same configuration."""
    robust = robust.copy()
    shares = [rates(*(r.get(c) for c in ("start_labels", "start_success", "start_verified")))
              for _, r in robust.iterrows()]
    robust["success_rate"] = [s[0] for s in shares]
    robust["verified_rate"] = [s[1] for s in shares]
    robust["n_starts"] = [s[2] for s in shares]
    ref = sc.reference
    J_ref = float(ref["cost"]) if ref is not None else np.nan
    robust["err"] = np.where(robust["failed"], np.nan, np.abs(robust["cost"] - J_ref) / max(1.0, abs(J_ref))) \
        if ref is not None else np.nan
    robust["is_reference"] = False
    rows = sc.rows.copy()
    by_config = {_config(r): r for _, r in robust.iterrows()}
    configs = [_config(r) for _, r in rows.iterrows()]
    for name in ("success_rate", "verified_rate", "n_starts"):
        rows[name] = [by_config[c][name] if c in by_config else np.nan for c in configs]
    return dataclasses.replace(sc, rows=rows, robust=robust)


def _sorted_rows(rows: pd.DataFrame) -> pd.DataFrame:
    first_seen = {m: i for i, m in enumerate(dict.fromkeys(rows["method"]))}
    rank = rows["method"].map(lambda m: (-ORDER_RANK.get(m, 0), first_seen[m]))
    return rows.assign(_rank=rank).sort_values(["_rank", "nodes"], kind="stable").drop(columns="_rank")


def _finest(rows: pd.DataFrame) -> pd.Series | None:
    """The row of the highest-order method at the most nodes (ties: the smallest
    re-integration cost error, the most self-consistent solution)."""
    if rows.empty:
        return None
    resolution = rows["total_nodes"].fillna(0) if "total_nodes" in rows \
        else rows["nodes"].fillna(0) * rows["segments"].fillna(1)
    self_error = pd.to_numeric(_column(rows, "cost_error"), errors="coerce").fillna(np.inf)
    ranked = pd.DataFrame({"rank": rows["method"].map(lambda m: ORDER_RANK.get(m, 0)),
                           "resolution": resolution, "self": -self_error}, index=rows.index)
    return rows.loc[ranked.sort_values(["rank", "resolution", "self"], ascending=False).index[0]]


def _choose_reference(rows: pd.DataFrame) -> tuple[pd.Series | None, str]:
    verified = rows[rows["verified"] & ~rows["failed"]]
    indirect = verified[verified["method"] == "indirect"]
    if not indirect.empty:
        ref = _finest(indirect)
        return ref, f"the verified indirect (PMP) solution, J = {ref['cost']:.9g} rad^2/s"
    ref = _finest(verified)
    if ref is not None:
        why = "no verified indirect solution on this scenario" if (rows["method"] == "indirect").any() \
            else "no indirect case in this study"
        return ref, (f"{_case_name(ref)} (verified; {why}: the verified solution of the highest-order method "
                     f"at the most nodes), J = {ref['cost']:.9g} rad^2/s")
    ref = _finest(rows[~rows["failed"]])
    if ref is not None:
        return ref, (f"{_case_name(ref)}, NOT verified (no case of this scenario verified: a provisional "
                     f"reference, the finest converged solution), J = {ref['cost']:.9g} rad^2/s")
    return None, "none (no case of this scenario converged, so no cost errors)"


def _has_costate(traj) -> bool:
    return traj is not None and "costate" in traj


def _costate_error(traj, ref_traj) -> float:
    """Largest ``|lam(t_k) - lam_ref(t_k)|`` over the case's nodes, the reference's
    costate interpolated linearly per component; NaN where either has no costate."""
    if not (_has_costate(traj) and _has_costate(ref_traj)):
        return np.nan
    lam, t = np.asarray(traj["costate"], dtype=float), np.asarray(traj["t"], dtype=float)
    lam_ref, t_ref = np.asarray(ref_traj["costate"], dtype=float), np.asarray(ref_traj["t"], dtype=float)
    if lam.ndim != 2 or lam_ref.ndim != 2 or lam.shape[1] != lam_ref.shape[1] or len(t) != len(lam):
        return np.nan
    interp = np.column_stack([np.interp(t, t_ref, lam_ref[:, i]) for i in range(lam_ref.shape[1])])
    return float(np.max(np.abs(lam - interp)))


def _with_errors(label: str, slug: str, rows: pd.DataFrame) -> _Scenario:
    ref, text = _choose_reference(rows)
    rows = rows.copy()
    if ref is None:
        rows["err"], rows["is_reference"], rows["costate_err"] = np.nan, False, np.nan
        return _Scenario(label, slug, rows, None, text)
    J_ref = float(ref["cost"])
    rows["err"] = np.where(rows["failed"], np.nan, np.abs(rows["cost"] - J_ref) / max(1.0, abs(J_ref)))
    # Cases that are the reference's own stored problem (shared by several groups) are the reference too.
    same = rows["key"] == ref["key"] if "key" in rows else rows["case"] == ref["case"]
    rows["is_reference"] = same.to_numpy() | (rows["case"] == ref["case"]).to_numpy()
    rows["costate_err"] = [np.nan if is_ref else _costate_error(tr, ref["traj"])
                           for tr, is_ref in zip(rows["traj"], rows["is_reference"])]
    return _Scenario(label, slug, rows, ref, text)


def _case_name(r: pd.Series) -> str:
    label = str(r.get("label", r["method"]))
    if r["method"] in ADAPTIVE_MESH or not _finite(r["nodes"]):
        return label
    if r.get("mesh") == "adaptive":
        seg = f" in {int(r['segments'])} segments" if _finite(r["segments"]) else ""
        return f"{label} (final mesh {int(r['nodes'])} nodes{seg})"
    seg = f" x {int(r['segments'])} segments" if _finite(r["segments"]) and r["segments"] > 1 else ""
    return f"{label} at {int(r['nodes'])} nodes{seg}"


def _why_not_verified(r: pd.Series) -> str:
    """The solver status for a case that did not converge, else what the check found."""
    error = str(r.get("error") or "").strip()
    if r["failed"]:
        why = f"not converged: {r.get('status', 'unknown status')}"
        return why + (f" ({error.splitlines()[0]})" if error else "")
    return str(r.get("verification_message") or "verification failed")


# ---------------------------------------------------------------- summary


def _exp(v: float) -> str:
    """``1e-04`` as ``1e-4``."""
    return re.sub(r"e([-+])0*(\d)", r"e\1\2", f"{v:.0e}")


def _targets_text() -> str:
    return " and ".join(_exp(t) for t in ACCURACY_TARGETS)


def _time(v) -> str:
    return f"{v:.3g} s" if _finite(v) else "unknown time"


def _accuracy_sentence(sc: _Scenario, target: float) -> str:
    rows = sc.rows
    ok = rows[rows["verified"] & ~rows["is_reference"] & (rows["err"] <= target) & np.isfinite(rows["t_med"])]
    if ok.empty:
        return f"No verified case other than the reference reaches a relative cost error <= {_exp(target)}."
    # Ranked as the recommendation ranks: median solve plus verification.
    ok = ok.assign(_call=call_time(ok)).sort_values(["_call", "err"], kind="stable")
    best = ok.iloc[0]
    others = ok.drop_duplicates("method").iloc[1:]
    text = (f"Relative cost error <= {_exp(target)}: fastest is {_case_name(best)}, {_time(best['_call'])} median "
            f"solve plus verification (error {best['err']:.1e})")
    if not others.empty:
        text += "; then " + ", ".join(f"{_case_name(r)} ({_time(r['_call'])})" for _, r in others.iterrows())
    return text + "."


def _never_verified_sentence(sc: _Scenario) -> str:
    parts = []
    for method, g in sc.rows.groupby("method", sort=False):
        if g["verified"].any():
            continue
        statuses = "; ".join(f"{n} x {s}" for s, n in _column(g, "status", "unknown").fillna("unknown")
                             .astype(str).value_counts().items())
        converged = "all converged" if g["success"].all() else f"{int(g['success'].sum())} of {len(g)} converged"
        finest = _finest(g)
        where = "" if finest["method"] in ADAPTIVE_MESH or not _finite(finest["nodes"]) \
            else f" at {int(finest['nodes'])} nodes"
        parts.append(f"{method} ({len(g)} case{'s' if len(g) != 1 else ''}, {converged}: {statuses}; "
                     f"finest{where}: {_why_not_verified(finest)})")
    if not parts:
        return "Every method verified on at least one case."
    return "Never verified: " + "; ".join(parts) + "."


def _never_accurate_sentence(sc: _Scenario) -> str:
    """Methods that verify but whose verified cases all stay above the loosest target:
    verification checks a solution against its own discretisation, not optimality."""
    loosest = max(ACCURACY_TARGETS)
    parts = []
    for method, g in sc.rows[sc.rows["verified"] & ~sc.rows["is_reference"]].groupby("method", sort=False):
        if not (g["err"] <= loosest).any() and np.isfinite(g["err"]).any():
            best = g.loc[g["err"].idxmin()]
            parts.append(f"{method} (best {best['err']:.1e}, {_case_name(best)})")
    if not parts:
        return ""
    return (f"Verified but never within {_exp(loosest)} of the reference: " + "; ".join(parts)
            + ": a verified solution is consistent with its own discretisation, not necessarily optimal.")


def _summary_section(scenarios: list[_Scenario]) -> Section:
    paragraphs = [
        "Accuracy is the relative cost error |J - J_ref| / max(1, |J_ref|) against each scenario's reference: "
        "the verified indirect (PMP) solution where there is one, else the verified solution of the "
        "highest-order method at the most nodes. A case counts as reaching an accuracy only if it also "
        "verified (re-integrating its own control reproduces its final state, cost and momentum within the "
        "verification tolerances, 1e-6 by default). "
        "Times are the median over the timed repeats of the solver call plus the verification's time."
    ]
    for sc in scenarios:
        paragraphs.append(f"{sc.label}: the reference is {sc.reference_text}.")
        if sc.reference is not None and not sc.reference["verified"]:
            paragraphs.append(f"No case verified, so no method counts as reaching {_targets_text()}.")
        elif sc.reference is not None:
            sentences = [_accuracy_sentence(sc, target) for target in ACCURACY_TARGETS]
            paragraphs.append(" ".join(sentences + [_never_accurate_sentence(sc)]).strip())
        paragraphs.append(_never_verified_sentence(sc))
    return Section("summary", "Summary", paragraphs)


# ---------------------------------------------------------------- tables


def _fmt(v, spec: str) -> str | None:
    """A number as text, None (rendered as a dash) where it is missing."""
    return format(float(v), spec) if _finite(v) else None


def _count(v) -> str | None:
    return str(int(v)) if _finite(v) else None


def _breakable(text: str) -> str:
    """Solver statuses such as ``Maximum_Iterations_Exceeded`` with a zero-width space
    after each underscore, so a narrow table column can wrap them."""
    return text.replace("_", "_\u200b")


def _success_cell(r: pd.Series) -> str:
    return "yes" if r["success"] else "NO: " + _breakable(str(r.get("status") or "failed"))


def _verified_cell(r: pd.Series) -> str:
    """``yes``, or ``NO`` with the verification figures that failed."""
    if r["verified"]:
        return "yes"
    if r["failed"]:
        return "NO"
    message = str(r.get("verification_message") or "")
    if not message.startswith("failed:"):
        return "NO" + (f": {message}" if message not in ("", "nan", "ok") else "")
    # "failed: terminal error 1.39e-05 > 1e-06; cost error ..." -> "terminal, cost"
    names = [re.sub(r"(\s+error)?\s+[-+0-9.eE]+\s*>.*$", "", part.strip())
             for part in message.removeprefix("failed:").split(";")]
    return "NO: " + ", ".join(_SHORT_CHECKS.get(n, n.replace("_", " ")) for n in names if n)


def _mesh_cells(r: pd.Series) -> dict:
    return {"method and mesh": r["label"], "nodes": _count(r["nodes"]), "seg.": _count(r["segments"])}


def _seconds(v) -> str | None:
    return _fmt(v, ".3g")


def _tables(sc: _Scenario) -> list[str]:
    """Two tables per scenario, each narrow enough for a page: what the cases found
    (accuracy and verification), and what they cost (time and size)."""
    accuracy, cost = [], []
    for _, r in sc.rows.iterrows():
        size = (f"{int(r['n_variables'])} / {int(r['n_constraints'])}"
                if _finite(r.get("n_variables")) and _finite(r.get("n_constraints")) else None)
        accuracy.append({
            **_mesh_cells(r),
            "verified": _verified_cell(r),
            "cost J (rad^2/s)": _fmt(r["cost"], ".8g"),
            "cost error": "0 (ref.)" if r["is_reference"] else _fmt(r["err"], ".1e"),
            "x(T) error (rad)": _fmt(r.get("terminal_error"), ".1e"),
            "drift (kg m^2/s)": _fmt(r.get("drift_angular_momentum"), ".1e"),
            "costate error (rad/s)": "0 (ref.)" if r["is_reference"] and _has_costate(r["traj"])
            else _fmt(r["costate_err"], ".1e"),
        })
        build = r.get("build_time_s")
        cost.append({
            **_mesh_cells(r),
            "success": _success_cell(r),
            "build (s)": "reused" if _finite(build) and build == 0 else _seconds(build),
            "solve median (s)": _seconds(r["t_med"]),
            "solve min (s)": _seconds(r["t_min"]),
            "solve max (s)": _seconds(r["t_max"]),
            "verify (s)": _seconds(r.get("verify_time_s")),
            "rep.": _count(r.get("repeats")),
            "steal": _fmt(100 * r["cpu_steal"], ".1f") + " %" if _finite(r.get("cpu_steal")) else None,
            "iter.": _count(r.get("iterations")),
            "NLP size: var. / con.": size,
        })
    classes = ["" if v else "failed" for v in sc.rows["verified"]]
    return [table_html(pd.DataFrame(accuracy), caption=f"{sc.label}: accuracy and verification. Reference: "
                       f"{sc.reference_text}.", table_id=f"table-{sc.slug}", row_classes=classes),
            table_html(pd.DataFrame(cost), caption=f"{sc.label}: build, solve and verification times, solver "
                       "iterations and NLP size.", table_id=f"table-cost-{sc.slug}", row_classes=classes,
                       classes="data wide")]


def _tables_section(scenarios: list[_Scenario]) -> Section:
    has_indirect = any((sc.rows["method"] == "indirect").any() for sc in scenarios)
    text = ("Two tables per scenario, every timed case of it in each: what it found, then what it cost. Shaded "
            "rows did not verify; 'verified' then names the "
            "verification figures that failed (state dev.: the state deviation between nodes), and 'success' "
            "the solver status of a case that did not converge. Method and mesh: 'p' one polynomial, 'hK' K equal "
            "segments, 'adaptive' the method's own mesh refinement (nodes and seg. are then the final mesh's: "
            "all its nodes, its segments). Seg.: mesh segments. "
            "Cost error is relative to the scenario's reference (see the caption; its own row reads '0 (ref.)'). "
            "The x(T) error is the terminal re-integration error, the largest difference of the re-integrated "
            "final state from the method's own. Drift: largest deviation of the angular momentum from P0 along "
            "the re-integration. Costate error: largest absolute difference of the method's costate estimate at "
            "its nodes from the reference's costate interpolated there; a dash where the method (or the "
            "reference) gives no costate. Build: the NLP's construction, paid once per problem structure ('reused' "
            "where a built NLP served); solve: the solver call over the timed repeats (rep.); verify: the "
            "re-integration check; steal: the share of CPU time the hypervisor gave other guests during the "
            "repeats. Iter.: solver iterations. NLP size: decision variables / constraints.")
    if has_indirect:
        text += (" For the indirect method, nodes are the points of solve_bvp's final adaptive mesh and the "
                 "NLP size is the size of its final Newton system.")
    return Section("scenario-tables", "Per-scenario results", [text],
                   tables=[t for sc in scenarios for t in _tables(sc)])


# ---------------------------------------------------------------- figures


def _method_colours(rows: pd.DataFrame) -> dict:
    order = list(dict.fromkeys(_sorted_rows(rows)["kind"]))
    cmap = plt.get_cmap("tab10")
    return {m: cmap(i % 10) for i, m in enumerate(order)}


#: Marker shapes, one per method, so that methods are told apart without colour.
_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "p", "h", "*")


def _method_markers(rows: pd.DataFrame) -> dict:
    order = list(dict.fromkeys(_sorted_rows(rows)["kind"]))
    return {m: _MARKERS[i % len(_MARKERS)] for i, m in enumerate(order)}


def _mesh_style(label: str) -> str:
    """Line style of a configuration's mesh: solid one polynomial (or a uniform local
    mesh), dashed 2, dash-dot 4, dotted 8 or more segments; adaptive cases as points."""
    last = label.split()[-1]
    if last == "adaptive":
        return "none"
    if last.startswith("h") and last[1:].isdigit():
        k = int(last[1:])
        return "--" if k <= 2 else "-." if k <= 4 else ":"
    return "-"


def _targets(ax) -> None:
    for target in ACCURACY_TARGETS:
        ax.axhline(target, color="0.5", ls=":", lw=0.9)
        ax.annotate(_exp(target), (1.0, target), xycoords=("axes fraction", "data"), xytext=(2, 0),
                    textcoords="offset points", va="center", fontsize=7, color="0.4")


def _marker_legend(ax, colours: dict, methods, markers: dict | None = None, meshes: bool = False) -> None:
    markers = markers or {}
    handles = [Line2D([], [], color=colours[m], marker=markers.get(m, "o"), ls="", label=m) for m in methods]
    if meshes:
        handles += [Line2D([], [], color="0.3", ls=ls, label=name) for ls, name in
                    (("-", "p / uniform"), ("--", "h2"), ("-.", "h4"), (":", "h8"))]
        handles.append(Line2D([], [], color="0.3", marker="o", ms=8, ls="", label="adaptive (large)"))
    handles += [Line2D([], [], color="k", marker="o", ls="", label="verified"),
                Line2D([], [], color="k", marker="o", mfc="none", ls="", label="not verified"),
                Line2D([], [], color="k", marker="x", ls="", label="did not converge")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.06, 1.0))


def _points(ax, x, y, colour, verified, marker="o", ms=5) -> None:
    """Verified points filled, unverified ones hollow."""
    v = np.asarray(verified, dtype=bool)
    ax.plot(np.asarray(x)[v], np.asarray(y)[v], marker, color=colour, ms=ms, ls="none")
    ax.plot(np.asarray(x)[~v], np.asarray(y)[~v], marker, mfc="white", mec=colour, ms=ms, ls="none")


def _failed_points(ax, x, colour) -> None:
    # y in axes coordinates: below every solved point whatever the error range.
    ax.plot(x, np.full(len(x), _FAILED_Y), "x", color=colour, ms=6, mew=1.5, transform=ax.get_xaxis_transform(),
            clip_on=False)


def _drawable(rows: pd.DataFrame):
    """Converged non-reference points with a positive error, and failed cases."""
    solved = rows[~rows["failed"] & ~rows["is_reference"] & (rows["err"] > 0)]
    return solved, rows[rows["failed"]]


def _no_data(ax, text) -> None:
    ax.set_yscale("log")
    ax.set_ylim(1e-10, 1.0)
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def _node_ticks(ax, nodes) -> None:
    ticks = sorted({int(n) for n in nodes if _finite(n) and n > 0})
    if ticks:
        ax.set_xscale("log", base=2)
        ax.set_xticks(ticks)
        ax.set_xticklabels([str(t) for t in ticks])
        ax.minorticks_off()


def _convergence_figure(sc: _Scenario, colours: dict, markers: dict, path: Path) -> int:
    """Cost error against all nodes of the mesh, one line per method and mesh; returns
    how many cases could not be drawn."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.6, 4.4))
        for label, g in solved.groupby("label", sort=False):
            g = g[np.isfinite(g["total_nodes"])].sort_values("total_nodes")
            method, style = g["kind"].iloc[0] if len(g) else "", _mesh_style(label)
            if g.empty:
                continue
            if style != "none":
                ax.plot(g["total_nodes"], g["err"], ls=style, color=colours[method], lw=1)
            _points(ax, g["total_nodes"], g["err"], colours[method], g["verified"], markers[method],
                    ms=8 if style == "none" else 5)
        if solved.empty:
            _no_data(ax, "no cost errors to draw" if sc.reference is not None else "no reference: no cost errors")
        else:
            ax.set_yscale("log")
            _targets(ax)
        for method, g in failed.groupby("kind", sort=False):
            _failed_points(ax, g["total_nodes"][np.isfinite(g["total_nodes"])], colours[method])
        # Ticks at the fixed meshes' sizes: the adaptive ones fall anywhere.
        _node_ticks(ax, pd.concat([solved["total_nodes"][solved["mesh"] != "adaptive"], failed["total_nodes"]]))
        ax.set_xlabel("nodes of the whole mesh (collocation points, mesh intervals or shooting intervals)")
        _finish_error_figure(fig, ax, sc, colours, [solved, failed], path, markers, meshes=True)
    return int((~np.isfinite(solved["total_nodes"])).sum() + (~np.isfinite(failed["total_nodes"])).sum())


def _finish_error_figure(fig, ax, sc: _Scenario, colours: dict, frames: list, path: Path, markers=None,
                         meshes: bool = False) -> None:
    """The cost-error axis label, the scenario's title, the legend of the methods drawn
    in ``frames``; then write the figure to ``path`` and free it."""
    ax.set_ylabel("relative cost error |J - J_ref| / max(1, |J_ref|)")
    ax.set_title(f"{sc.label}\nreference: {_short_reference(sc)}", fontsize=9)
    _marker_legend(ax, colours, list(dict.fromkeys(pd.concat(frames)["kind"])), markers, meshes)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _short_reference(sc: _Scenario) -> str:
    if sc.reference is None:
        return "none"
    verified = "" if sc.reference["verified"] else ", NOT verified"
    return f"{_case_name(sc.reference)}{verified}, J = {sc.reference['cost']:.9g} rad^2/s"


def _pareto_front(points: pd.DataFrame) -> pd.DataFrame:
    """The verified points no other verified point beats in both time and error."""
    ok = points[points["verified"] & np.isfinite(points["t_med"])].sort_values(["t_med", "err"])
    best, keep = np.inf, []
    for idx, r in ok.iterrows():
        if r["err"] < best:
            best = r["err"]
            keep.append(idx)
    return ok.loc[keep]


def _pareto_figure(sc: _Scenario, colours: dict, markers: dict, path: Path) -> tuple[int, pd.DataFrame]:
    """Cost error against median solve time; returns the undrawable count and the front."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    timed = solved[np.isfinite(solved["t_med"])]
    front = _pareto_front(timed)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.2, 3.8))
        for method, g in timed.groupby("kind", sort=False):
            _points(ax, g["t_med"], g["err"], colours[method], g["verified"], markers[method])
        if timed.empty:
            _no_data(ax, "no cost errors to draw" if sc.reference is not None else "no reference: no cost errors")
        else:
            ax.set_yscale("log")
            _targets(ax)
        if not front.empty:
            ax.step(front["t_med"], front["err"], where="post", color="k", lw=1.2, zorder=1)
            ax.plot(front["t_med"], front["err"], "o", ms=9, mfc="none", mec="k", mew=1.2)
            for k, (_, r) in enumerate(front.iterrows()):
                # Alternately above and below: neighbours on the front are often close in time.
                ax.annotate(_point_label(r), (r["t_med"], r["err"]), xytext=(7, 5 if k % 2 == 0 else -5),
                            textcoords="offset points", va="center", fontsize=7)
        for method, g in failed.groupby("kind", sort=False):
            _failed_points(ax, g["t_med"][np.isfinite(g["t_med"])], colours[method])
        ref = sc.reference
        if ref is not None and _finite(ref["t_med"]):
            ax.axvline(ref["t_med"], color="0.3", ls="--", lw=0.9)
            ax.annotate(f"reference ({ref['method']})", (ref["t_med"], 0.97), xycoords=("data", "axes fraction"),
                        xytext=(-3, 0), textcoords="offset points", rotation=90, ha="right", va="top", fontsize=7)
        ax.set_xscale("log")
        ax.set_xlabel("median solve time (s)")
        _finish_error_figure(fig, ax, sc, colours, [timed, failed], path, markers)
    undrawn = int(len(solved) - len(timed) + (~np.isfinite(failed["t_med"])).sum())
    return undrawn, front


def _point_label(r: pd.Series) -> str:
    label = str(r.get("label", r["method"]))
    if r["method"] in ADAPTIVE_MESH or r.get("mesh") == "adaptive" or not _finite(r["nodes"]):
        return label
    return f"{label} {int(r['nodes'])}"


def _undrawn_note(n: int) -> str:
    return f" {n} case{'s' if n != 1 else ''} without a node count or solve time could not be placed." if n else ""


def _convergence_section(scenarios, colours, markers, figdir: Path) -> Section:
    figures = []
    for sc in scenarios:
        fig_id = f"fig-convergence-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        undrawn = _convergence_figure(sc, colours, markers, path)
        figures.append(Figure(path, (
            f"Cost error against nodes, {sc.label}. Filled: verified; hollow: converged but not verified; "
            f"x at the bottom: did not converge (no cost). Dotted lines: the accuracies {_targets_text()}. The "
            f"reference ({_short_reference(sc)}) has no error by definition and is not drawn."
            + _undrawn_note(undrawn)), fig_id))
    text = ("Relative cost error against the number of nodes of the whole mesh for each method and mesh (log "
            "scales), one figure per scenario: colour and marker shape name the method, the line style its mesh. "
            "The node counts of different families are not the same unit: a pseudospectral node is a "
            "collocation point, a trapezoid or Hermite-Simpson node a mesh interval, a multiple-shooting node "
            "a shooting interval.")
    return Section("convergence", "Convergence with the number of nodes", [text], figures=figures)


def _pareto_section(scenarios, colours, markers, figdir: Path) -> Section:
    figures, paragraphs = [], [
        "Relative cost error against median solve time (log-log), one figure per scenario. The black step "
        "line joins the Pareto-optimal verified cases: no other verified case is both faster and more "
        "accurate. Unverified cases are drawn hollow and never join the front."]
    if any((sc.rows["method"] == "indirect").any() for sc in scenarios):
        paragraphs.append("The indirect method's time is that of solve_bvp alone; its direct warm start is not "
                          "included.")
    for sc in scenarios:
        fig_id = f"fig-pareto-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        undrawn, front = _pareto_figure(sc, colours, markers, path)
        listed = ", ".join(f"{_point_label(r)} ({r['t_med']:.3g} s, {r['err']:.1e})" for _, r in front.iterrows())
        paragraphs.append(f"{sc.label}: Pareto front " + (listed if listed else "empty (no verified case with an "
                                                                               "error and a time)") + ".")
        figures.append(Figure(path, (
            f"Accuracy against solve time, {sc.label}. Filled: verified; hollow: not verified; x at the bottom: "
            f"did not converge; rings and step line: the Pareto front; dashed: the reference's solve time."
            + _undrawn_note(undrawn)), fig_id))
    return Section("pareto", "Accuracy against solve time", paragraphs, figures=figures)
