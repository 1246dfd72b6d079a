"""The suite report: every method on a suite of problems with known optima.

Built from a suite study's rows (:func:`studies.suite_runner.run_suite`), which it also writes
as ``NAME_cases.csv`` beside the report. Nothing here solves anything.

Notes
-----
A case is *solved* when it verified (the methods' own verification, the same as
everywhere) and its cost is within the study's ``solved_gap`` (1e-6) of the known
optimum, relative (``|J - J*| / max(1, |J*|)``), or within the problem's own
``tolerance`` where J* is known less exactly. A *solver* is a method with one mesh mode.

- Performance profile (Dolan & More, Math. Programming 91, 2002): for problem ``p`` and
  solver ``s`` let ``t_ps`` be the whole ``solve()`` call's time (build, solve,
  verification; its CPU time, :func:`time_column`) from the problem's own start,
  infinite when not solved; the ratio
  ``r_ps = t_ps / min_s t_ps``; ``rho_s(tau)`` is the share of all problems with
  ``r_ps <= tau``. ``rho_s(1)`` is how often ``s`` is fastest, ``rho_s`` at large tau how
  often it solves at all.
- Quality profile: the share of problems on which ``s`` returns a verified answer within
  a relative gap ``eps`` of J*, against eps.
- Robustness: the share of a solver's starts (own start and perturbed) that solve.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .document import Figure, Section, table_html
from .figures import STYLE

__all__ = ["sections", "performance_ratios", "profile", "solver_label", "time_column"]

#: The mesh modes' line styles.
_MESH_STYLE = {"coarse": ":", "fine": "--", "adaptive": "-"}


def solver_label(method: str, mesh: str) -> str:
    """``"lgr adaptive"``: a solver's name in tables and legends."""
    return f"{method} {mesh}"


def _solved(rows: pd.DataFrame) -> pd.Series:
    return rows["outcome"].eq("solved")


def time_column(table: pd.DataFrame) -> str:
    """The time the profiles rank by: ``cpu_time_s`` (the call's process CPU time, which a
    shared machine's load does not inflate) where the rows have it, else ``call_time_s``."""
    return "cpu_time_s" if "cpu_time_s" in table and table["cpu_time_s"].notna().any() else "call_time_s"


def performance_ratios(table: pd.DataFrame) -> pd.DataFrame:
    """``r_ps``: problems x solvers, from the own-start rows (guess 0); ``inf`` where the
    solver did not solve the problem, NaN where no solver did."""
    own = table[table["guess"] == 0]
    t = own.assign(
        solver=[solver_label(m, k) for m, k in zip(own["method"], own["mesh"])],
        time=np.where(_solved(own), own[time_column(table)], np.inf),
    )
    T = t.pivot_table(index="problem", columns="solver", values="time", aggfunc="min")
    best = T.min(axis=1)
    return T.div(best.where(np.isfinite(best)), axis=0)


def profile(ratios: pd.Series, taus: np.ndarray, n_problems: int) -> np.ndarray:
    """``rho(tau)``: the share of ``n_problems`` whose ratio is at most tau."""
    r = ratios.to_numpy(dtype=float)
    return np.array([(r <= tau).sum() / n_problems for tau in taus])


def _solver_styles(solvers):
    methods = sorted({s.rsplit(" ", 1)[0] for s in solvers})
    cmap = plt.get_cmap("tab10")
    colour = {m: cmap(i % 10) for i, m in enumerate(methods)}
    return {
        s: dict(color=colour[s.rsplit(" ", 1)[0]], linestyle=_MESH_STYLE.get(s.rsplit(" ", 1)[1], "-")) for s in solvers
    }


def _outside_legend(fig, ax) -> None:
    # Beside the axes: with one curve per method and mesh mode, a legend inside hides them.
    ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.subplots_adjust(left=0.08, right=0.74, bottom=0.12, top=0.96)


def _performance_figure(table, path: Path) -> tuple[pd.DataFrame, int]:
    R = performance_ratios(table)
    n = len(R)
    finite = R.to_numpy(dtype=float)
    finite = finite[np.isfinite(finite)]
    hi = max(2.0, float(finite.max()) * 1.5) if finite.size else 2.0
    taus = np.logspace(0, math.log10(hi), 300)
    styles = _solver_styles(R.columns)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(9.0, 4.8))
        for s in sorted(R.columns, key=lambda c: -profile(R[c], [hi], n)[0]):
            ax.step(taus, profile(R[s], taus, n), where="post", label=s, lw=1.3, **styles[s])
        ax.set_xscale("log", base=2)
        ax.set_xlabel(r"$\tau$ (time / best solver's time on the problem)")
        ax.set_ylabel(r"share of problems solved within $\tau$")
        ax.set_ylim(-0.02, 1.02)
        _outside_legend(fig, ax)
        fig.savefig(path)
        plt.close(fig)
    summary = pd.DataFrame(
        {
            "solver": R.columns,
            "fastest on": [int((R[c] == 1.0).sum()) for c in R.columns],
            "solved": [int(np.isfinite(R[c]).sum()) for c in R.columns],
        }
    )
    return summary.sort_values(["solved", "fastest on"], ascending=False).reset_index(drop=True), n


def _quality_figure(table, path: Path, solved_gap: float) -> None:
    own = table[table["guess"] == 0]
    problems = sorted(own["problem"].unique())
    solvers = sorted({solver_label(m, k) for m, k in zip(own["method"], own["mesh"])})
    gaps = {}
    for s in solvers:
        m, k = s.rsplit(" ", 1)
        rows = own[(own["method"] == m) & (own["mesh"] == k) & own["verified"].fillna(False)]
        best = rows.groupby("problem")["gap"].min()
        gaps[s] = np.array([best.get(p, np.inf) for p in problems], dtype=float)
    eps = np.logspace(-14, 0, 300)
    styles = _solver_styles(solvers)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(9.0, 4.8))
        for s in solvers:
            g = np.maximum(gaps[s], 1e-16)
            ax.step(eps, [(g <= e).sum() / len(problems) for e in eps], where="post", label=s, lw=1.3, **styles[s])
        ax.set_xscale("log")
        ax.invert_xaxis()
        ax.set_xlabel(r"relative gap to the known optimum $\varepsilon$")
        ax.set_ylabel(r"share of problems verified within $\varepsilon$")
        ax.set_ylim(-0.02, 1.02)
        ax.axvline(solved_gap, color="0.5", lw=0.8)  # what counts as solved
        _outside_legend(fig, ax)
        fig.savefig(path)
        plt.close(fig)


def _problem_tables(table) -> list[str]:
    out = []
    for p, rows in table.groupby("problem", sort=False):
        own = rows[rows["guess"] == 0]
        tcol = time_column(table)
        ok = own[_solved(own)].sort_values(tcol)
        head = f"{p} ({rows['features'].iloc[0]}), J* = {rows['optimum'].iloc[0]:.10g}"
        if len(ok):
            b = ok.iloc[0]
            head += (
                f": fastest solved by {solver_label(b['method'], b['mesh'])} in {b[tcol]:.3g} s "
                f"(gap {b['gap']:.1e}, {int(b['total_nodes'])} nodes)"
            )
        else:
            head += ": no solver solved it from its own start"
        bad = rows[~_solved(rows)]
        if len(bad):
            df = pd.DataFrame(
                {
                    "method": bad["method"],
                    "mesh": bad["mesh"],
                    "guess": bad["guess"],
                    "outcome": bad["outcome"],
                    "gap": bad["gap"],
                    "reason": [str(r)[:160] for r in bad["reason"]],
                }
            )
            out.append(table_html(df, caption=head + "; every case that did not solve:", float_format="{:.1e}".format))
        else:
            out.append(table_html(pd.DataFrame({"": ["every case solved"]}), caption=head))
    return out


def _robustness(table) -> tuple[pd.DataFrame, pd.DataFrame]:
    exp = table[table["outcome"] != "not expressible"]
    grp = exp.groupby(["method", "mesh"])
    rob = pd.DataFrame({"starts": grp.size(), "solved": grp["outcome"].apply(lambda o: int((o == "solved").sum()))})
    rob["share"] = rob["solved"] / rob["starts"]
    rob = rob.reset_index().sort_values("share", ascending=False).reset_index(drop=True)
    # A verified answer far from J* (more than 1e-3 relative) is a different local optimum,
    # not a discretisation error.
    local = exp[exp["verified"].fillna(False) & (exp["gap"] > 1e-3)]
    local = local[["problem", "method", "mesh", "guess", "cost", "optimum", "gap"]].reset_index(drop=True)
    return rob, local


def _needs(own: pd.DataFrame, probs: list, solved_gap: float) -> str:
    """What each method needs on these problems: the fewest total nodes that solved each
    problem from its own start (and on which mesh mode), the most of those over the
    problems; the largest mesh tried where it never solved; "not expressible" where it
    cannot state them."""
    rows = own[own["problem"].isin(probs)]
    parts = []
    for m, mr in rows.groupby("method", sort=True):
        expressible = mr[mr["outcome"] != "not expressible"]
        if expressible.empty:
            parts.append(f"{m} cannot express them")
            continue
        n = expressible["problem"].nunique()
        ok = expressible[_solved(expressible)]
        if ok.empty:
            tried = expressible["total_nodes"].max()
            parts.append(f"{m} solves none" + ("" if pd.isna(tried) else f" (up to {int(tried)} nodes tried)"))
            continue
        fewest = ok.sort_values("total_nodes").groupby("problem").head(1)
        worst = fewest.sort_values("total_nodes").iloc[-1]
        text = f"{m} needs {int(worst['total_nodes'])} total nodes ({worst['mesh']}"
        text += f", on {worst['problem']})" if len(fewest) > 1 else ")"
        if len(fewest) < n:
            text += f" and solves {len(fewest)} of {n}"
        if n < mr["problem"].nunique():
            text += f" (expresses {n} of {mr['problem'].nunique()})"
        parts.append(text)
    return (
        f"What each method needs for {solved_gap:g} (the fewest total nodes that solved a problem from its "
        "own start, the most of those over the problems): " + "; ".join(parts) + "."
    )


def _recommendations(table, features, solved_gap: float) -> list[str]:
    own = table[table["guess"] == 0]
    R = performance_ratios(table)
    lines = []
    for tag in features:
        probs = sorted({p for p, f in zip(own["problem"], own["features"]) if tag in str(f).split(",")})
        if not probs:
            continue
        sub = R.loc[[p for p in probs if p in R.index]]
        solved = np.isfinite(sub).sum()
        # Among the solvers that solve the most of these problems, the one with the least
        # geometric-mean ratio (unsolved problems left out of the mean).
        most = solved.max()
        if most == 0:
            lines.append(f"{tag} ({', '.join(probs)}): no solver solved any of them from its own start.")
            continue
        cands = [s for s in sub.columns if solved[s] == most]
        geo = {s: float(np.exp(np.log(sub[s][np.isfinite(sub[s])]).mean())) for s in cands}
        best = min(cands, key=geo.get)
        never = [
            s
            for s in sub.columns
            if solved[s] == 0
            and not own[
                (own["problem"].isin(probs))
                & (own["method"] == s.rsplit(" ", 1)[0])
                & (own["mesh"] == s.rsplit(" ", 1)[1])
            ]["outcome"]
            .eq("not expressible")
            .all()
        ]
        noun = "problem" if len(probs) == 1 else "problems"
        text = (
            f"{tag} ({len(probs)} {noun}: {', '.join(probs)}): {best} solves {most} of {len(probs)}, "
            f"at {geo[best]:.2f} times the fastest solver's time (geometric mean over those it solves)."
        )
        if never:
            text += f" Never solved (though expressible): {', '.join(sorted(never))}."
        lines.append(text + " " + _needs(own, probs, solved_gap))
    return lines


def sections(result, figdir: Path) -> list[Section]:
    """The suite report's sections, figures written to ``figdir``, the table to
    ``figdir.parent / NAME_cases.csv``."""
    from problems import FEATURES

    figdir = Path(figdir)
    table = result.table
    table.to_csv(figdir.parent / f"{result.study.name}_cases.csv", index=False)
    if table.empty:
        return [Section("summary", "Summary", ["This suite study has no cases."])]
    counts = table["outcome"].value_counts()
    n_problems = table["problem"].nunique()
    summary = Section(
        "summary",
        "Summary",
        [
            f"{n_problems} problems with known optima, {table['method'].nunique()} methods, "
            f"{len(table)} cases: " + ", ".join(f"{int(v)} {k}" for k, v in counts.items()) + ".",
            f"Solved means verified (the methods' own re-integration check) and within "
            f"{result.study.solved_gap:g} of J*, relative, or the problem's tolerance where J* is known "
            "less exactly. Times are whole solve() calls (build, solve, verification) from the problem's own "
            f"start, measured as {time_column(table)} (cpu_time_s: the worker process's CPU time for the call, "
            "which the load of a shared machine does not inflate as it does the wall time, call_time_s); every "
            "case runs once.",
            f"Every case's row is in {result.study.name}_cases.csv beside this report.",
            "The hopper's own method comparison is the methods report (`hopstudy report methods`), linked "
            "here when it is built beside this one.",
        ],
    )
    # The stage folder is built inside the output folder: a methods report already there is linked.
    if (figdir.parent.parent / "methods.html").is_file():
        summary.links.append(("The hopper's method comparison (methods report)", "methods.html"))
    perf_path = figdir / "performance_profile.png"
    perf, n = _performance_figure(table, perf_path)
    qual_path = figdir / "quality_profile.png"
    _quality_figure(table, qual_path, result.study.solved_gap)
    profiles = Section(
        "profiles",
        "Performance and quality profiles",
        [
            f"Dolan-More performance profile over the {n} problems: time to a verified answer within "
            f"{result.study.solved_gap:g} of the known optimum, relative to the fastest solver on each problem. "
            "One curve per method (colour) and mesh mode (dotted coarse, dashed fine, solid adaptive).",
            "The quality profile: the share of problems each solver answers, verified, within a relative gap "
            "epsilon of J*, from the problem's own start.",
        ],
        tables=[
            table_html(
                perf, caption="Problems each solver solves from the own start, and on how many it is the fastest"
            )
        ],
        figures=[
            Figure(
                perf_path,
                "Performance profile: share of problems solved within tau times the best time",
                "fig-performance",
            ),
            Figure(
                qual_path, "Quality profile: share of problems verified within a relative gap epsilon", "fig-quality"
            ),
        ],
    )
    rob, local = _robustness(table)
    far_caption = "Verified answers more than 1e-3 from the optimum"
    robust = Section(
        "robustness",
        "Robustness over guesses",
        [
            "The share of each solver's starts (the problem's own start and the perturbed ones, where the method "
            "can express the problem) that solve. Verified answers more than 1e-3 from J* are other local optima "
            "(or a mesh far too coarse), listed below.",
        ],
        tables=[
            table_html(rob, caption="Starts that solve, per solver", float_format="{:.2f}".format),
            table_html(local, caption=far_caption, float_format="{:.6g}".format)
            if len(local)
            else table_html(pd.DataFrame({"": ["none"]}), caption=far_caption),
        ],
    )
    rec = Section(
        "recommendations",
        "Recommendation per feature",
        _recommendations(table, [f for f in FEATURES if f != "hopper"] + ["hopper"], result.study.solved_gap),
    )
    per = Section(
        "problems",
        "Per problem: the fastest solver and every failure",
        [
            "For each problem: the fastest solver from its own start and every case that did not solve, with the "
            "reason (the solver's status, the failed verification figures, or the method's own refusal)."
        ],
        tables=_problem_tables(table),
    )
    return [summary, rec, profiles, robust, per]
