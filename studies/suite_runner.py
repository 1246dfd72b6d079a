"""Running a suite study: each case solved in a worker and stored, and their typed table.

The study is declared in :mod:`studies.suite`; :func:`run_suite` runs it."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .capture import captured, summary_lines
from .store import Store
from .suite import SuiteCase, SuiteStudy, load_suite

__all__ = ["SuiteResult", "run_suite", "OUTCOMES", "COLUMNS"]

#: A case's outcome, in the report's order.
OUTCOMES = ("solved", "verified, not optimal", "not verified", "failed", "timeout", "error", "not expressible")

#: The columns of suite_cases.csv and their dtypes.
COLUMNS = {
    "case": "string",
    "problem": "string",
    "features": "string",
    "method": "string",
    "mesh": "string",
    "guess": "int64",
    "outcome": "string",
    "reason": "string",
    "success": "boolean",
    "verified": "boolean",
    "status": "string",
    "cost": "float64",
    "optimum": "float64",
    "tolerance": "float64",
    "gap": "float64",
    "t_final": "float64",
    "iterations": "Int64",
    "total_nodes": "Int64",
    "build_time_s": "float64",
    "solve_time_s": "float64",
    "verify_time_s": "float64",
    "call_time_s": "float64",
    "cpu_time_s": "float64",
    "solver_messages": "string",
    "hopstudy": "string",
    "casadi": "string",
}

# ------------------------------------------------------------------ one case, in a worker

_PROBLEMS: dict = {}


def _problem(name):
    # One Problem per worker process: its OCP's callables stay the same objects, so the
    # methods' build cache (keyed by OCP.structure_key) serves every guess of a case.
    if name not in _PROBLEMS:
        import problems

        _PROBLEMS[name] = problems.get(name)
    return _PROBLEMS[name]


def _guess(p, case: SuiteCase):
    from .starts import perturbed_guess

    if case.guess == 0:
        return p.guess
    rng = np.random.default_rng([case.seed, case.guess])
    phases = getattr(p.ocp, "phases", None)
    if phases is not None:  # a MultiPhaseOCP: one perturbed guess per phase, on its own duration
        return [perturbed_guess(ph, rng, amplitude=case.amplitude) for ph in phases]
    tf = p.guess.get("t_final") if p.guess else None
    return perturbed_guess(p.ocp, rng, t_final=tf, amplitude=case.amplitude)


def _row_head(case: SuiteCase, p) -> dict:
    from .record_fields import versions

    v = versions()
    return {
        "case": case.case_id,
        "problem": case.problem,
        "features": ",".join(p.features) if p else "",
        "method": case.method,
        "mesh": case.mesh,
        "guess": case.guess,
        "optimum": p.optimum if p and p.optimum is not None else math.nan,
        "tolerance": p.tolerance if p else math.nan,
        "hopstudy": v["hopstudy"],
        "casadi": v["casadi"],
        "traj_sha256": None,
    }


def outcome(success: bool, verified: bool, gap: float, threshold: float) -> str:
    """A solved case's outcome: ``solved`` (verified, within ``threshold`` of J*),
    ``verified, not optimal`` (a local optimum, or a mesh too coarse for the threshold),
    ``not verified`` or ``failed`` (the solver did not converge)."""
    if not success:
        return "failed"
    if not verified:
        return "not verified"
    return "solved" if gap <= threshold else "verified, not optimal"


def run_case(case: SuiteCase, timeout_s: float) -> dict:
    """Solve one case and return its row (never raises for a solver failure or a
    problem the method cannot express: those are outcomes)."""
    from methods import solve

    from .case import CaseTimeout, _time_limit

    p = None
    try:
        p = _problem(case.problem)
        guess = _guess(p, case)
        t0, c0 = time.perf_counter(), time.process_time()
        with _time_limit(timeout_s, cpu=True):
            sol = solve(p.ocp, method=case.method, guess=guess, **case.options)
        call, cpu = time.perf_counter() - t0, time.process_time() - c0
    except CaseTimeout as exc:
        return {
            **_row_head(case, p),
            "outcome": "timeout",
            "reason": str(exc),
            "success": False,
            "verified": False,
            "status": "timeout",
            "cost": math.nan,
        }
    except ValueError as exc:  # the method's own refusal, before any work
        return {
            **_row_head(case, p),
            "outcome": "not expressible",
            "reason": str(exc).splitlines()[0],
            "success": False,
            "verified": False,
            "status": "not expressible",
            "cost": math.nan,
        }
    except Exception as exc:  # noqa: BLE001  (a bug, recorded as one, not hidden)
        return {
            **_row_head(case, p),
            "outcome": "error",
            "reason": f"{type(exc).__name__}: {exc}",
            "success": False,
            "verified": False,
            "status": "error",
            "cost": math.nan,
        }
    if cpu >= timeout_s:
        # The alarm fired inside compiled code, which turned it into a solver failure
        # (IPOPT's NonIpopt_Exception_Thrown): still a timeout.
        return {
            **_row_head(case, p),
            "outcome": "timeout",
            "reason": f"timed out after {timeout_s:g} s (case_timeout_s; solver status {sol.status})",
            "success": False,
            "verified": False,
            "status": "timeout",
            "cost": math.nan,
            "call_time_s": call,
            "cpu_time_s": cpu,
        }
    try:
        return _solved_row(case, p, sol, call, cpu)
    except Exception as exc:  # noqa: BLE001  (a bug in reading the solution: one row, not the whole run)
        return {
            **_row_head(case, p),
            "outcome": "error",
            "reason": f"{type(exc).__name__}: {exc}",
            "success": bool(sol.success),
            "verified": False,
            "status": "error",
            "cost": math.nan,
            "call_time_s": call,
            "cpu_time_s": cpu,
        }


def _solved_row(case: SuiteCase, p, sol, call: float, cpu: float) -> dict:
    """The row of a case whose solve returned: its outcome, figures and reason."""
    s = sol.stats
    history = s.get("mesh_history")
    # A multi-phase history has no per-row total; the solution's nodes are every phase's, joined.
    nodes = history[-1].get("total_nodes", len(sol.t)) if history else len(sol.t)
    gap = p.gap(sol.cost)
    threshold = max(case.solved_gap, p.tolerance)
    out = outcome(sol.success, sol.verified, gap, threshold)
    reason = ""
    if out == "failed":
        reason = f"solver: {sol.status}"
    elif out == "not verified":
        reason = sol.verification.message if sol.verification is not None else "no verification"
    elif out == "verified, not optimal":
        reason = f"gap {gap:.1e} > {threshold:.0e}"
    if history and s.get("mesh_status") and out != "solved":
        reason += f"; mesh: {s['mesh_status']}"
    return {
        **_row_head(case, p),
        "outcome": out,
        "reason": reason,
        "success": bool(sol.success),
        "verified": bool(sol.verified),
        "status": str(sol.status),
        "cost": float(sol.cost),
        "gap": gap,
        "t_final": float(sol.t_final),
        "iterations": s.get("iterations"),
        "total_nodes": int(nodes),
        "build_time_s": s.get("build_time_s"),
        "solve_time_s": s.get("solve_time_s"),
        "verify_time_s": s.get("verify_time_s"),
        "call_time_s": call,
        "cpu_time_s": cpu,
    }


def _worker_init() -> None:
    """Import python-control (and with it scipy.signal) before any case runs: a case's time
    limit firing inside a first import would leave a half-initialised module behind for
    every later case of the worker (seen: ``NameError: _signal_api``)."""
    import contextlib

    with contextlib.suppress(ImportError):
        import control  # noqa: F401


def _run_chain(cases, timeout_s, store_root, name, version):
    """A worker's job: one problem x method's cases, in order, each written to the store.
    The solvers' own printing and Python's warnings are counted by kind in the row's
    ``solver_messages``, as in a study (:mod:`studies.capture`), not printed."""
    st = Store(store_root, name)
    for case in cases:
        with captured() as output:
            row = run_case(case, timeout_s)
        row["solver_messages"] = output.messages
        st.write_case(case.key(version), {**row, "key": case.key(version)}, None)
    return len(cases)


# ------------------------------------------------------------------ the run


@dataclasses.dataclass
class SuiteResult:
    """What :func:`run_suite` returns: the study, its table (one row a case, typed as
    :data:`COLUMNS`), the store, and how many cases ran now."""

    study: SuiteStudy
    table: pd.DataFrame
    store: Store
    ran: int
    skipped: int
    wall_s: float


def typed_table(rows: list[dict]) -> pd.DataFrame:
    """Rows as a DataFrame with the columns and dtypes of :data:`COLUMNS`."""
    df = pd.DataFrame(rows)
    for col, dtype in COLUMNS.items():
        if col not in df:
            df[col] = pd.NA
        if dtype in ("float64",):
            df[col] = pd.to_numeric(df[col], errors="coerce").astype(dtype)
        elif dtype in ("Int64",):
            df[col] = pd.to_numeric(df[col], errors="coerce").round().astype(dtype)
        else:
            df[col] = df[col].astype(dtype)
    return df[list(COLUMNS)].sort_values(["problem", "method", "mesh", "guess"], kind="stable").reset_index(drop=True)


def run_suite(
    name_or_path: str | Path = "suite",
    *,
    store: str | Path | None = None,
    workers: int | None = None,
    quick: bool = False,
    force: bool = False,
    quiet: bool = False,
) -> SuiteResult:
    """Run a suite study's missing cases and return every case's row.

    Parameters
    ----------
    name_or_path : str or Path
        ``"suite"`` (studies/suite.toml) or a suite study file.
    store : str or Path, optional
        Results folder; default ``results/`` beside the study file.
    workers : int, optional
        Worker processes (default: cores). Each takes one problem x method at a time.
    quick : bool
        Only the ``[suite] quick`` subset (CI).
    force : bool
        Solve again the cases already stored.
    quiet : bool
        No progress lines.
    """
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    import methods

    t0 = time.perf_counter()
    study = load_suite(name_or_path)
    root = Path(store) if store is not None else study.path.parent / "results"
    st = Store(root, study.name)
    st.check(write=True)
    version = methods.__version__
    cases = study.cases(quick=quick)
    todo = [c for c in cases if force or st.load(c.key(version)) is None]
    chains: dict = {}
    for c in todo:
        chains.setdefault((c.problem, c.method), []).append(c)
    # The slow problems first, so the pool's tail is short.
    order = sorted(chains.values(), key=lambda cs: cs[0].problem.startswith("seed-"), reverse=True)
    n_workers = max(1, min(workers or os.cpu_count() or 1, len(order) or 1))
    done = 0
    if order:
        ctx = mp.get_context("spawn")  # as studies.pool: no OpenMP threads inherited
        with ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx, initializer=_worker_init) as pool:
            futures = [pool.submit(_run_chain, cs, study.case_timeout_s, root, study.name, version) for cs in order]
            for f in as_completed(futures):
                done += f.result()
                if not quiet:
                    print(f"suite {study.name}: {done}/{len(todo)} cases", flush=True)
    rows = [st.load(c.key(version)) for c in cases]
    if todo and not quiet:
        ran_now = {c.key(version) for c in todo}
        for line in summary_lines(r for r in rows if r is not None and r.get("key") in ran_now):
            print(f"suite {study.name}: solver messages: {line}", flush=True)
    table = typed_table([r for r in rows if r is not None])
    st.write_study_file(study.text)
    return SuiteResult(study, table, st, ran=len(todo), skipped=len(cases) - len(todo), wall_s=time.perf_counter() - t0)
