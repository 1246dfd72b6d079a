"""The method comparison's data: the solve cases of a study, grouped by scenario, with their errors.

Each case carries the derived columns the report reads and its error against the
scenario's reference (:mod:`reports.comparison` explains the reference and the error);
the helpers here read a case's method, mesh, name and trajectory for every section of
the comparison.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from studies.records import SCENARIO, STATE_NAMES, flag, is_missing

from .recommend import rates

if TYPE_CHECKING:  # a type only
    from studies import StudyResult

__all__ = [
    "ScenarioCases",
    "scenarios_of",
    "finite",
    "column",
    "option_default",
    "own_mesh",
    "is_pseudospectral",
    "sorted_rows",
    "finest_row",
    "has_costate",
    "dense_samples",
    "case_name",
    "point_label",
    "why_not_verified",
]

_UNITS = {"T": "s", "P0": "kg m^2/s", "u_max": "rad/s", "vx0": "m/s", "T_bounds_lo": "s", "T_bounds_hi": "s"}


@dataclasses.dataclass
class ScenarioCases:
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


# ---------------------------------------------------------------- data


def finite(v: object) -> bool:
    """A real number (not a bool) that is finite; False for None, NaN, NA and text."""
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


def column(df: pd.DataFrame, name: str, default: object = np.nan) -> pd.Series:
    """``df[name]``, or ``default`` on every row where the study never wrote it."""
    return df[name] if name in df else pd.Series(default, index=df.index)


def _method_class(method: str):
    """The registered class of a stored method name; None for one no longer registered."""
    from methods import get_method

    try:
        return get_method(method)
    except ValueError:
        return None


def option_default(method: str, name: str) -> object:
    """A method's default for an option it declares, else None (also for unknown methods)."""
    cls = _method_class(method)
    spec = None if cls is None else cls.options.get(name)
    return None if spec is None else spec.default


def _order(method: str) -> int:
    """``Method.rank``, the reference preference when no verified indirect solution
    exists; an unknown method ranks lowest."""
    cls = _method_class(method)
    return 0 if cls is None else cls.rank


def own_mesh(method: str) -> bool:
    """``Method.own_mesh``: its node count is the final mesh's size, not an option."""
    cls = _method_class(method)
    return cls is not None and cls.own_mesh


def _trajectory(result, case_id: str) -> dict | None:
    try:
        return result.arrays(case_id)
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
        if own_mesh(r["method"]):
            nodes.append(len(traj["t"]) if traj is not None and "t" in traj else np.nan)
        else:
            n = r.get("nodes")
            n = n if finite(n) else option_default(r["method"], "nodes")
            nodes.append(float(n) if finite(n) else np.nan)
        s = r.get("segments")
        s = s if finite(s) else option_default(r["method"], "segments")
        segments.append(float(s) if finite(s) else np.nan)
    df["nodes"], df["segments"] = nodes, segments
    given = [k for k in ("mesh", "integrator") if k in df]  # the typed option columns some case sets
    _mesh_axis(df, [{k: r[k] for k in given if not is_missing(r[k])} for _, r in df.iterrows()])
    df["success"] = flag(df["success"])
    df["verified"] = flag(df["verified"])
    df["failed"] = ~df["success"] | ~np.isfinite(df["cost"])
    for short, name in (("t_med", "solve_time_median_s"), ("t_min", "solve_time_min_s"), ("t_max", "solve_time_max_s")):
        df[short] = df[name].fillna(df["solve_time_s"])
    return df


def is_pseudospectral(method: str) -> bool:
    """Whether a stored method name is a registered pseudospectral method (False for an unknown one)."""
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
    final_nodes = pd.to_numeric(column(df, "mesh_total_nodes"), errors="coerce")
    final_segments = pd.to_numeric(column(df, "mesh_segments"), errors="coerce")
    for i, ((idx, r), o) in enumerate(zip(df.iterrows(), opts)):
        m = str(o.get("mesh") or "fixed")
        integ = o.get("integrator", option_default(r["method"], "integrator"))
        integ = str(integ) if integ else ""
        n, k = r["nodes"], r["segments"]
        if m == "adaptive" and finite(final_nodes.iloc[i]):
            n = float(final_nodes.iloc[i])
            k = float(final_segments.iloc[i]) if finite(final_segments.iloc[i]) else np.nan
            df.at[idx, "nodes"], df.at[idx, "segments"] = n, k
            total.append(n)
        else:
            total.append(n * (k if finite(k) else 1.0) if finite(n) else np.nan)
        label = str(r["method"])
        if m == "adaptive":
            label += " adaptive"
        elif is_pseudospectral(label):
            label += f" h{int(k)}" if finite(k) and k > 1 else " p"
        elif finite(k) and k > 1:
            label += f" h{int(k)}"
        if integ:
            label += f" {integ}"
        mesh.append(m)
        integrator.append(integ)
        labels.append(label)
    df["mesh"], df["integrator"], df["label"], df["total_nodes"] = mesh, integrator, labels, total
    # What the figures tell apart by colour and marker: the method, and its integrator.
    df["kind"] = [f"{m} {i}" if i else str(m) for m, i in zip(df["method"], integrator)]
    df["multistart"] = pd.to_numeric(column(df, "multistart", 0), errors="coerce").fillna(0).astype(int)


def _scenario_columns(df: pd.DataFrame) -> list[str]:
    """The columns that identify a scenario (:data:`studies.records.SCENARIO`, ``param_*``)."""
    return [c for c in df.columns if c in SCENARIO or c.startswith("param_")]


def _number(v) -> str:
    return "free" if not finite(v) else f"{float(v):g}"


def _scenario_label(first: pd.Series, varying: list[str]) -> str:
    parts = [
        "T free" if not finite(first.get("T")) else f"T={_number(first.get('T'))} s",
        f"P0={_number(first.get('P0'))} kg m^2/s",
        f"u_max={_number(first.get('u_max'))} rad/s",
    ]
    postures = set()
    for c in varying:
        posture = re.fullmatch(r"(x0|xT)_\w+_deg", c)
        if posture and posture.group(1) not in postures:  # a posture as one value, as a study file gives it
            p = posture.group(1)
            postures.add(p)
            parts.append(f"{p}_deg=" + ",".join(f"{first[f'{p}_{s}_deg']:g}" for s in STATE_NAMES) + " deg")
        elif not posture and c not in ("T", "P0", "u_max"):
            unit = _UNITS.get(c)
            value = f"{first[c]:g}" if finite(first[c]) else first[c]
            parts.append(f"{c}={value}" + (f" {unit}" if unit else ""))
    return ", ".join(parts)


def scenarios_of(result: StudyResult) -> list[ScenarioCases]:
    """The study's solve cases by scenario (in the study's order), each with its reference and
    errors and its robustness cases; empty when the study has no solve case."""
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
        slug = re.sub(
            r"[^A-Za-z0-9._]+",
            "-",
            f"T{_number(first.get('T'))}-P0_{_number(first.get('P0'))}-umax{_number(first.get('u_max'))}",
        )
        if slug in slugs:
            slug = f"{slug}-{len(out) + 1}"
        slugs.add(slug)
        robust = rows["multistart"] > 0
        sc = _with_errors(_scenario_label(first, varying), slug, sorted_rows(rows[~robust]))
        out.append(_with_robustness(sc, sorted_rows(rows[robust])))
    return out


def _config(r: pd.Series) -> str:
    """A case's configuration: its label and mesh size (the robustness cases' key)."""
    size = "" if r["mesh"] == "adaptive" or own_mesh(r["method"]) or not finite(r["nodes"]) else f" {int(r['nodes'])}"
    return f"{r['label']}{size}" + (f"x{int(r['segments'])}" if size and finite(r["segments"]) else "")


def _with_robustness(sc: ScenarioCases, robust: pd.DataFrame) -> ScenarioCases:
    """``sc`` with its robustness cases, their errors and start shares, and the shares
    copied onto the timed cases of the same configuration."""
    robust = robust.copy()
    shares = [
        rates(*(r.get(c) for c in ("start_labels", "start_success", "start_verified"))) for _, r in robust.iterrows()
    ]
    robust["success_rate"] = [s[0] for s in shares]
    robust["verified_rate"] = [s[1] for s in shares]
    robust["n_starts"] = [s[2] for s in shares]
    ref = sc.reference
    J_ref = float(ref["cost"]) if ref is not None else np.nan
    robust["err"] = (
        np.where(robust["failed"], np.nan, np.abs(robust["cost"] - J_ref) / max(1.0, abs(J_ref)))
        if ref is not None
        else np.nan
    )
    robust["is_reference"] = False
    rows = sc.rows.copy()
    by_config = {_config(r): r for _, r in robust.iterrows()}
    configs = [_config(r) for _, r in rows.iterrows()]
    for name in ("success_rate", "verified_rate", "n_starts"):
        rows[name] = [by_config[c][name] if c in by_config else np.nan for c in configs]
    return dataclasses.replace(sc, rows=rows, robust=robust)


def sorted_rows(rows: pd.DataFrame) -> pd.DataFrame:
    """Cases by method, the highest order first (ties: the study's order), then by nodes."""
    first_seen = {m: i for i, m in enumerate(dict.fromkeys(rows["method"]))}
    rank = rows["method"].map(lambda m: (-_order(m), first_seen[m]))
    return rows.assign(_rank=rank).sort_values(["_rank", "nodes"], kind="stable").drop(columns="_rank")


def finest_row(rows: pd.DataFrame) -> pd.Series | None:
    """The row of the highest-order method at the most nodes (ties: the smallest
    re-integration cost error, the most self-consistent solution)."""
    if rows.empty:
        return None
    resolution = (
        rows["total_nodes"].fillna(0) if "total_nodes" in rows else rows["nodes"].fillna(0) * rows["segments"].fillna(1)
    )
    self_error = rows["cost_error"].fillna(np.inf)
    ranked = pd.DataFrame(
        {"rank": rows["method"].map(_order), "resolution": resolution, "self": -self_error}, index=rows.index
    )
    return rows.loc[ranked.sort_values(["rank", "resolution", "self"], ascending=False).index[0]]


def _choose_reference(rows: pd.DataFrame) -> tuple[pd.Series | None, str]:
    verified = rows[rows["verified"] & ~rows["failed"]]
    indirect = verified[verified["method"] == "indirect"]
    if not indirect.empty:
        ref = finest_row(indirect)
        return ref, f"the verified indirect (PMP) solution, J = {ref['cost']:.9g} rad^2/s"
    ref = finest_row(verified)
    if ref is not None:
        why = (
            "no verified indirect solution on this scenario"
            if (rows["method"] == "indirect").any()
            else "no indirect case in this study"
        )
        return ref, (
            f"{case_name(ref)} (verified; {why}: the verified solution of the highest-order method "
            f"at the most nodes), J = {ref['cost']:.9g} rad^2/s"
        )
    ref = finest_row(rows[~rows["failed"]])
    if ref is not None:
        return ref, (
            f"{case_name(ref)}, NOT verified (no case of this scenario verified: a provisional "
            f"reference, the finest converged solution), J = {ref['cost']:.9g} rad^2/s"
        )
    return None, "none (no case of this scenario converged, so no cost errors)"


def has_costate(traj: dict | None) -> bool:
    """Whether a case's stored arrays hold a costate estimate."""
    return traj is not None and "costate" in traj


def _costate_error(traj, ref_traj) -> float:
    """Largest ``|lam(t_k) - lam_ref(t_k)|`` over the case's nodes, the reference's
    costate interpolated linearly per component; NaN where either has no costate."""
    if not (has_costate(traj) and has_costate(ref_traj)):
        return np.nan
    lam, t = np.asarray(traj["costate"], dtype=float), np.asarray(traj["t"], dtype=float)
    lam_ref, t_ref = np.asarray(ref_traj["costate"], dtype=float), np.asarray(ref_traj["t"], dtype=float)
    if lam.ndim != 2 or lam_ref.ndim != 2 or lam.shape[1] != lam_ref.shape[1] or len(t) != len(lam):
        return np.nan
    interp = np.column_stack([np.interp(t, t_ref, lam_ref[:, i]) for i in range(lam_ref.shape[1])])
    return float(np.max(np.abs(lam - interp)))


def dense_samples(traj: dict | None, key: str) -> tuple[np.ndarray | None, np.ndarray | None]:
    """A case's dense sample of ``key`` (``x``, ``u``) and its times, (None, None) where it has none."""
    if traj is None or f"{key}_dense" not in traj or "t_dense" not in traj:
        return None, None
    return np.asarray(traj["t_dense"], dtype=float), np.asarray(traj[f"{key}_dense"], dtype=float)


def _with_errors(label: str, slug: str, rows: pd.DataFrame) -> ScenarioCases:
    ref, text = _choose_reference(rows)
    rows = rows.copy()
    if ref is None:
        rows["err"], rows["is_reference"], rows["costate_err"] = np.nan, False, np.nan
        return ScenarioCases(label, slug, rows, None, text)
    J_ref = float(ref["cost"])
    rows["err"] = np.where(rows["failed"], np.nan, np.abs(rows["cost"] - J_ref) / max(1.0, abs(J_ref)))
    # Cases that are the reference's own stored problem (shared by several groups) are the reference too.
    same = rows["key"] == ref["key"] if "key" in rows else rows["case"] == ref["case"]
    rows["is_reference"] = same.to_numpy() | (rows["case"] == ref["case"]).to_numpy()
    rows["costate_err"] = [
        np.nan if is_ref else _costate_error(tr, ref["traj"]) for tr, is_ref in zip(rows["traj"], rows["is_reference"])
    ]
    return ScenarioCases(label, slug, rows, ref, text)


def case_name(r: pd.Series) -> str:
    """A case as the text names it: its method and mesh label, and its mesh size where it has one."""
    label = str(r.get("label", r["method"]))
    if own_mesh(r["method"]) or not finite(r["nodes"]):
        return label
    if r.get("mesh") == "adaptive":
        seg = f" in {int(r['segments'])} segments" if finite(r["segments"]) else ""
        return f"{label} (final mesh {int(r['nodes'])} nodes{seg})"
    seg = f" x {int(r['segments'])} segments" if finite(r["segments"]) and r["segments"] > 1 else ""
    return f"{label} at {int(r['nodes'])} nodes{seg}"


def point_label(r: pd.Series) -> str:
    """A case's label beside its point in a figure: its method and mesh, and its node count where it sets one."""
    label = str(r.get("label", r["method"]))
    if own_mesh(r["method"]) or r.get("mesh") == "adaptive" or not finite(r["nodes"]):
        return label
    return f"{label} {int(r['nodes'])}"


def why_not_verified(r: pd.Series) -> str:
    """The solver status for a case that did not converge, else what the check found."""
    error = str(r.get("error") or "").strip()
    if r["failed"]:
        why = f"not converged: {r.get('status', 'unknown status')}"
        return why + (f" ({error.splitlines()[0]})" if error else "")
    return str(r.get("verification_message") or "verification failed")
