"""The method comparison report: every method on every scenario of a study, from stored results.

For each scenario (identified by the rows' scenario columns, not by group names) the
report gives a table of all cases, the cost error against node count, the cost error
against solve time with its Pareto front, and a short generated summary of which
method reaches a given accuracy fastest. Nothing here solves anything: the numbers
and trajectories come from the study's store.

Notes
-----
The accuracy of a case is its relative cost error against the scenario's reference,

    e = |J - J_ref| / max(1, |J_ref|),

scaled as the verification's own cost error (:class:`methods.Verification`). The
reference is the verified indirect (PMP) solution where there is one, else the
verified solution of the highest-order method at the most nodes (``Method.order``).
A scenario without any verified case falls back to its finest converged case and
says so, so that a small study still shows how its methods compare.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from studies.records import SCENARIO, STATE_NAMES, flag

from .document import Figure, Section, table_html
from .figures import STYLE

__all__ = ["sections", "ACCURACY_TARGETS"]

#: Relative cost errors the summary asks about, loosest first.
ACCURACY_TARGETS = (1e-4, 1e-6)

#: Height (fraction of the axes) where failed cases are drawn, below every solved point.
_FAILED_Y = 0.03

#: Shorter names of verification figures for a narrow table column.
_SHORT_CHECKS = {"state deviation": "state dev.", "angular_momentum drift": "drift", "path violation": "path"}

_UNITS = {"T": "s", "P0": "kg m^2/s", "u_max": "rad/s", "vx0": "m/s", "T_bounds_lo": "s", "T_bounds_hi": "s"}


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
    """

    label: str
    slug: str
    rows: pd.DataFrame
    reference: pd.Series | None
    reference_text: str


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
    colours = _method_colours(pd.concat([s.rows for s in scenarios]))
    return [
        _summary_section(scenarios),
        _tables_section(scenarios),
        _convergence_section(scenarios, colours, figdir),
        _pareto_section(scenarios, colours, figdir),
    ]


# ---------------------------------------------------------------- data


def _finite(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def _method_class(method: str):
    """The registered class of a stored method name; None for one no longer registered."""
    from methods import get_method

    try:
        return get_method(method)
    except ValueError:
        return None


def _option_default(method: str, name: str):
    """A method's default for an option it declares, else None (also for unknown methods)."""
    cls = _method_class(method)
    spec = None if cls is None else cls.options.get(name)
    return None if spec is None else spec.default


def _order(method: str) -> int:
    """``Method.order``, the reference preference when no verified indirect solution
    exists; an unknown method ranks lowest."""
    cls = _method_class(method)
    return 0 if cls is None else cls.order


def _own_mesh(method: str) -> bool:
    """``Method.own_mesh``: its node count is the final mesh's size, not an option."""
    cls = _method_class(method)
    return cls is not None and cls.own_mesh


def _trajectory(result, case_id: str) -> dict | None:
    try:
        return result.trajectory(case_id)
    except KeyError:
        return None


def _prepare(result) -> pd.DataFrame:
    """The solve cases (:attr:`studies.StudyResult.solves`) with the derived columns the report reads.

    Sets ``nodes`` and ``segments`` (float: the case's own, else its method's default;
    for an adaptive method the final mesh's node count), ``success``, ``verified``
    (missing as False), ``failed`` (did not converge or has no finite cost), ``t_med``,
    ``t_min``, ``t_max`` (s) and ``traj`` (the stored arrays or None).
    """
    df = result.solves.copy()
    if df.empty:
        return df
    df["traj"] = [_trajectory(result, c) for c in df["case"]]
    nodes, segments = [], []
    for (_, r), traj in zip(df.iterrows(), df["traj"]):
        if _own_mesh(r["method"]):
            nodes.append(len(traj["t"]) if traj is not None and "t" in traj else np.nan)
        else:
            n = r.get("nodes")
            n = n if _finite(n) else _option_default(r["method"], "nodes")
            nodes.append(float(n) if _finite(n) else np.nan)
        s = r.get("segments")
        s = s if _finite(s) else _option_default(r["method"], "segments")
        segments.append(float(s) if _finite(s) else np.nan)
    df["nodes"], df["segments"] = nodes, segments
    df["success"] = flag(df["success"])
    df["verified"] = flag(df["verified"])
    df["failed"] = ~df["success"] | ~np.isfinite(df["cost"])
    for short, name in (("t_med", "solve_time_median_s"), ("t_min", "solve_time_min_s"),
                        ("t_max", "solve_time_max_s")):
        df[short] = df[name].fillna(df["solve_time_s"])
    return df


def _scenario_columns(df: pd.DataFrame) -> list[str]:
    """The columns that identify a scenario (:data:`studies.records.SCENARIO`, ``param_*``)."""
    return [c for c in df.columns if c in SCENARIO or c.startswith("param_")]


def _number(v) -> str:
    return "free" if not _finite(v) else f"{float(v):g}"


def _scenario_label(first: pd.Series, varying: list[str]) -> str:
    parts = ["T free" if not _finite(first.get("T")) else f"T={_number(first.get('T'))} s",
             f"P0={_number(first.get('P0'))} kg m^2/s", f"u_max={_number(first.get('u_max'))} rad/s"]
    postures = set()
    for c in varying:
        posture = re.fullmatch(r"(x0|xT)_\w+_deg", c)
        if posture and posture.group(1) not in postures:  # a posture as one value, as a study file gives it
            p = posture.group(1)
            postures.add(p)
            parts.append(f"{p}_deg=" + ",".join(f"{first[f'{p}_{s}_deg']:g}" for s in STATE_NAMES) + " deg")
        elif not posture and c not in ("T", "P0", "u_max"):
            unit = _UNITS.get(c)
            value = f"{first[c]:g}" if _finite(first[c]) else first[c]
            parts.append(f"{c}={value}" + (f" {unit}" if unit else ""))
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
        out.append(_with_errors(_scenario_label(first, varying), slug, _sorted_rows(rows)))
    return out


def _sorted_rows(rows: pd.DataFrame) -> pd.DataFrame:
    first_seen = {m: i for i, m in enumerate(dict.fromkeys(rows["method"]))}
    rank = rows["method"].map(lambda m: (-_order(m), first_seen[m]))
    return rows.assign(_rank=rank).sort_values(["_rank", "nodes"], kind="stable").drop(columns="_rank")


def _finest(rows: pd.DataFrame) -> pd.Series | None:
    """The row of the highest-order method at the most nodes (ties: the smallest
    re-integration cost error, the most self-consistent solution)."""
    if rows.empty:
        return None
    resolution = rows["nodes"].fillna(0) * rows["segments"].fillna(1)
    self_error = rows["cost_error"].fillna(np.inf)
    ranked = pd.DataFrame({"rank": rows["method"].map(_order),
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
    if _own_mesh(r["method"]) or not _finite(r["nodes"]):
        return str(r["method"])
    seg = f" x {int(r['segments'])} segments" if _finite(r["segments"]) and r["segments"] > 1 else ""
    return f"{r['method']} at {int(r['nodes'])} nodes{seg}"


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
    ok = ok.sort_values("t_med")
    best = ok.iloc[0]
    others = ok.drop_duplicates("method").iloc[1:]
    text = (f"Relative cost error <= {_exp(target)}: fastest is {_case_name(best)}, {_time(best['t_med'])} median "
            f"(error {best['err']:.1e})")
    if not others.empty:
        text += "; then " + ", ".join(f"{_case_name(r)} ({_time(r['t_med'])})" for _, r in others.iterrows())
    return text + "."


def _never_verified_sentence(sc: _Scenario) -> str:
    parts = []
    for method, g in sc.rows.groupby("method", sort=False):
        if g["verified"].any():
            continue
        statuses = "; ".join(f"{n} x {s}" for s, n in g["status"].fillna("unknown")
                             .astype(str).value_counts().items())
        converged = "all converged" if g["success"].all() else f"{int(g['success'].sum())} of {len(g)} converged"
        finest = _finest(g)
        where = "" if _own_mesh(finest["method"]) or not _finite(finest["nodes"]) \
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
        "Times are medians over the timed repeats of the solver call."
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


def _table(sc: _Scenario) -> str:
    records = []
    for _, r in sc.rows.iterrows():
        spread = (f" ({r['t_min']:.3g} - {r['t_max']:.3g})" if _finite(r["t_min"]) and _finite(r["t_max"])
                  and r["t_max"] > r["t_min"] else "")
        size = (f"{int(r['n_variables'])} / {int(r['n_constraints'])}"
                if _finite(r.get("n_variables")) and _finite(r.get("n_constraints")) else None)
        records.append({
            "method": r["method"],
            "nodes": _count(r["nodes"]),
            "seg.": _count(r["segments"]),
            "success": _success_cell(r),
            "verified": _verified_cell(r),
            "cost J (rad^2/s)": _fmt(r["cost"], ".8g"),
            "cost error": "0 (ref.)" if r["is_reference"] else _fmt(r["err"], ".1e"),
            "x(T) error (rad)": _fmt(r.get("terminal_error"), ".1e"),
            "drift (kg m^2/s)": _fmt(r.get("drift_angular_momentum"), ".1e"),
            "costate error (rad/s)": "0 (ref.)" if r["is_reference"] and _has_costate(r["traj"])
            else _fmt(r["costate_err"], ".1e"),
            "solve time (s): median (min - max)": None if not _finite(r["t_med"]) else f"{r['t_med']:.3g}{spread}",
            "iter.": _count(r.get("iterations")),
            "NLP size: var. / con.": size,
        })
    return table_html(pd.DataFrame(records), caption=f"{sc.label}. Reference: {sc.reference_text}.",
                      table_id=f"table-{sc.slug}",
                      row_classes=["" if v else "failed" for v in sc.rows["verified"]])


def _tables_section(scenarios: list[_Scenario]) -> Section:
    has_indirect = any((sc.rows["method"] == "indirect").any() for sc in scenarios)
    text = ("One table per scenario, every case of it. Shaded rows did not verify; 'verified' then names the "
            "verification figures that failed (state dev.: the state deviation between nodes), and 'success' "
            "the solver status of a case that did not converge. Seg.: mesh segments of a pseudospectral method. "
            "Cost error is relative to the scenario's reference (see the caption; its own row reads '0 (ref.)'). "
            "The x(T) error is the terminal re-integration error, the largest difference of the re-integrated "
            "final state from the method's own. Drift: largest deviation of the angular momentum from P0 along "
            "the re-integration. Costate error: largest absolute difference of the method's costate estimate at "
            "its nodes from the reference's costate interpolated there; a dash where the method (or the "
            "reference) gives no costate. Iter.: solver iterations. NLP size: decision variables / constraints.")
    if has_indirect:
        text += (" For the indirect method, nodes are the points of solve_bvp's final adaptive mesh and the "
                 "NLP size is the size of its final Newton system.")
    return Section("scenario-tables", "Per-scenario results", [text], tables=[_table(sc) for sc in scenarios])


# ---------------------------------------------------------------- figures


def _method_colours(rows: pd.DataFrame) -> dict:
    order = list(dict.fromkeys(_sorted_rows(rows)["method"]))
    cmap = plt.get_cmap("tab10")
    return {m: cmap(i % 10) for i, m in enumerate(order)}


def _targets(ax) -> None:
    for target in ACCURACY_TARGETS:
        ax.axhline(target, color="0.5", ls=":", lw=0.9)
        ax.annotate(_exp(target), (1.0, target), xycoords=("axes fraction", "data"), xytext=(2, 0),
                    textcoords="offset points", va="center", fontsize=7, color="0.4")


def _marker_legend(ax, colours: dict, methods) -> None:
    handles = [Line2D([], [], color=colours[m], marker="o", ls="-", label=m) for m in methods]
    handles += [Line2D([], [], color="k", marker="o", ls="", label="verified"),
                Line2D([], [], color="k", marker="o", mfc="none", ls="", label="not verified"),
                Line2D([], [], color="k", marker="x", ls="", label="did not converge")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.06, 1.0))


def _points(ax, x, y, colour, verified) -> None:
    """Verified points filled, unverified ones hollow."""
    v = np.asarray(verified, dtype=bool)
    ax.plot(np.asarray(x)[v], np.asarray(y)[v], "o", color=colour, ms=5)
    ax.plot(np.asarray(x)[~v], np.asarray(y)[~v], "o", mfc="white", mec=colour, ms=5)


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


def _convergence_figure(sc: _Scenario, colours: dict, path: Path) -> int:
    """Cost error against nodes per method; returns how many cases could not be drawn."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.2, 3.8))
        for method, g in solved.groupby("method", sort=False):
            g = g[np.isfinite(g["nodes"])].sort_values("nodes")
            ax.plot(g["nodes"], g["err"], "-", color=colours[method], lw=1)
            _points(ax, g["nodes"], g["err"], colours[method], g["verified"])
        if solved.empty:
            _no_data(ax, "no cost errors to draw" if sc.reference is not None else "no reference: no cost errors")
        else:
            ax.set_yscale("log")
            _targets(ax)
        for method, g in failed.groupby("method", sort=False):
            _failed_points(ax, g["nodes"][np.isfinite(g["nodes"])], colours[method])
        _node_ticks(ax, pd.concat([solved["nodes"], failed["nodes"]]))
        ax.set_xlabel("nodes (collocation points, mesh intervals or shooting intervals)")
        _finish_error_figure(fig, ax, sc, colours, [solved, failed], path)
    return int((~np.isfinite(solved["nodes"])).sum() + (~np.isfinite(failed["nodes"])).sum())


def _finish_error_figure(fig, ax, sc: _Scenario, colours: dict, frames: list, path: Path) -> None:
    """The cost-error axis label, the scenario's title, the legend of the methods drawn
    in ``frames``; then write the figure to ``path`` and free it."""
    ax.set_ylabel("relative cost error |J - J_ref| / max(1, |J_ref|)")
    ax.set_title(f"{sc.label}\nreference: {_short_reference(sc)}", fontsize=9)
    _marker_legend(ax, colours, list(dict.fromkeys(pd.concat(frames)["method"])))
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


def _pareto_figure(sc: _Scenario, colours: dict, path: Path) -> tuple[int, pd.DataFrame]:
    """Cost error against median solve time; returns the undrawable count and the front."""
    rows = sc.rows
    solved, failed = _drawable(rows)
    timed = solved[np.isfinite(solved["t_med"])]
    front = _pareto_front(timed)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.2, 3.8))
        for method, g in timed.groupby("method", sort=False):
            _points(ax, g["t_med"], g["err"], colours[method], g["verified"])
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
        for method, g in failed.groupby("method", sort=False):
            _failed_points(ax, g["t_med"][np.isfinite(g["t_med"])], colours[method])
        ref = sc.reference
        if ref is not None and _finite(ref["t_med"]):
            ax.axvline(ref["t_med"], color="0.3", ls="--", lw=0.9)
            ax.annotate(f"reference ({ref['method']})", (ref["t_med"], 0.97), xycoords=("data", "axes fraction"),
                        xytext=(-3, 0), textcoords="offset points", rotation=90, ha="right", va="top", fontsize=7)
        ax.set_xscale("log")
        ax.set_xlabel("median solve time (s)")
        _finish_error_figure(fig, ax, sc, colours, [timed, failed], path)
    undrawn = int(len(solved) - len(timed) + (~np.isfinite(failed["t_med"])).sum())
    return undrawn, front


def _point_label(r: pd.Series) -> str:
    return str(r["method"]) if _own_mesh(r["method"]) or not _finite(r["nodes"]) \
        else f"{r['method']} {int(r['nodes'])}"


def _undrawn_note(n: int) -> str:
    return f" {n} case{'s' if n != 1 else ''} without a node count or solve time could not be placed." if n else ""


def _convergence_section(scenarios, colours, figdir: Path) -> Section:
    figures = []
    for sc in scenarios:
        fig_id = f"fig-convergence-{sc.slug}"
        path = figdir / f"{fig_id}.png"
        undrawn = _convergence_figure(sc, colours, path)
        figures.append(Figure(path, (
            f"Cost error against nodes, {sc.label}. Filled: verified; hollow: converged but not verified; "
            f"x at the bottom: did not converge (no cost). Dotted lines: the accuracies {_targets_text()}. The "
            f"reference ({_short_reference(sc)}) has no error by definition and is not drawn."
            + _undrawn_note(undrawn)), fig_id))
    text = ("Relative cost error against the number of nodes for each method (log scales), one figure per "
            "scenario. The node counts of different families are not the same unit: a pseudospectral node is a "
            "collocation point, a trapezoid or Hermite-Simpson node a mesh interval, a multiple-shooting node "
            "a shooting interval.")
    return Section("convergence", "Convergence with the number of nodes", [text], figures=figures)


def _pareto_section(scenarios, colours, figdir: Path) -> Section:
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
        undrawn, front = _pareto_figure(sc, colours, path)
        listed = ", ".join(f"{_point_label(r)} ({r['t_med']:.3g} s, {r['err']:.1e})" for _, r in front.iterrows())
        paragraphs.append(f"{sc.label}: Pareto front " + (listed if listed else "empty (no verified case with an "
                                                                               "error and a time)") + ".")
        figures.append(Figure(path, (
            f"Accuracy against solve time, {sc.label}. Filled: verified; hollow: not verified; x at the bottom: "
            f"did not converge; rings and step line: the Pareto front; dashed: the reference's solve time."
            + _undrawn_note(undrawn)), fig_id))
    return Section("pareto", "Accuracy against solve time", paragraphs, figures=figures)
