"""An independent re-check of the paper study's energy optima, from its store.

Each sampled verified point of the chosen ``solve`` groups (default fig6 and fig7) is
solved again with a second method (default LGR on the study's own mesh options) from
``--starts`` seeded random starts (:func:`studies.starts.perturbed_guess`), from its
neighbours' stored optima along the sweep and from its time-scaling partners' optima
(``docs/symmetries.md``; unbounded rates only). Every point where a start verifies
lower than the stored optimum by more than ``AUDIT_REL`` (relative; above the
1e-6-level difference between two methods' adaptive meshes) is listed.

Writes ``STORE/paper/audit.json``, which the paper report's reproducibility section
summarises::

    python benchmarks/paper_audit.py --store results            # every verified point
    python benchmarks/paper_audit.py --store results --sample 20 --workers 2
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

#: A start counts as a lower optimum when below the stored one by more than this (relative).
AUDIT_REL = 1e-5
#: Name of the file the audit writes into the study's store folder.
AUDIT_FILE = "audit.json"


def _audit_one(args):
    """Solve one point from every start; returns its record."""
    case, traj_sources, method, starts, timeout_s = args
    import hopmodel
    from methods import get_method
    from studies.bestopt import scaled_guess
    from studies.starts import perturbed_guess

    sc = hopmodel.Scenario.from_dict(case["scenario"])
    ocp = hopmodel.flight_ocp(sc, name="audit")
    opts = {**case["options"], "ipopt": {**(case["options"].get("ipopt") or {}), "max_wall_time": timeout_s}}
    solver = get_method(method)(**opts)
    rng = np.random.default_rng(case["seed"])
    guesses = [(f"random-{k + 1}", perturbed_guess(ocp, rng)) for k in range(starts)]
    guesses += [(label, scaled_guess(traj, float(sc.T))) for label, traj in traj_sources]
    best, best_label, n_ok = math.inf, "", 0
    for label, guess in guesses:
        try:
            sol = solver.solve(ocp, guess=guess)
        except Exception:  # a start that raises is a failed start
            continue
        if sol.verified:
            n_ok += 1
            if sol.cost < best:
                best, best_label = float(sol.cost), label
    stored = case["cost"]
    lower = math.isfinite(best) and best < stored * (1 - AUDIT_REL)
    return {
        "case": case["case"],
        "stored": stored,
        "audit": best if math.isfinite(best) else None,
        "start": best_label,
        "verified_starts": n_ok,
        "starts": len(guesses),
        "lower": bool(lower),
        "rel": (stored - best) / stored if math.isfinite(best) else None,
    }


def audit(
    store: Path,
    groups=("fig6", "fig7"),
    method: str = "lgr",
    starts: int = 10,
    sample: int = 0,
    workers: int = 1,
    timeout_s: float = 120.0,
) -> dict:
    """Re-check the stored optima of ``groups``; returns (and writes) the summary.

    Parameters
    ----------
    store : Path
        The results folder the paper study ran into (holding ``paper/``).
    groups : sequence of str
        ``solve`` groups of the paper study to audit.
    method : str
        The second method (a registered direct method taking the study's options).
    starts : int
        Seeded random starts a point.
    sample : int
        Points audited, evenly spaced over the verified ones; 0: all.
    workers : int
        Processes.
    timeout_s : float
        IPOPT's wall-time limit of each solve, s.
    """
    from studies.bestopt import _sources
    from studies.record_fields import versions
    from studies.spec import load_study
    from studies.store import Store

    t0 = time.perf_counter()
    study = load_study("paper")
    st = Store(store, study.name)
    version = versions()["hopstudy"]
    jobs = []
    n_verified = 0
    for gid in groups:
        cases = [c for c in study.cases if c.group == gid]
        sources = _sources(cases)
        by_id = {c.case_id: c for c in cases}
        for c in cases:
            row = st.load(c.key(version))
            if row is None or not row.get("verified"):
                continue
            n_verified += 1
            trajs = []
            for label, src in sources[c.case_id]:
                srow = st.load(src.key(version))
                if srow is not None and srow.get("verified"):
                    traj = st.trajectory(src.key(version))
                    if traj is not None and "t_dense" in traj:
                        trajs.append((label, {k: traj[k] for k in ("t_dense", "x_dense", "u_dense")}))
            jobs.append(
                (
                    {
                        "case": c.case_id,
                        "scenario": by_id[c.case_id].scenario,
                        "options": c.options,
                        "seed": c.seed,
                        "cost": float(row["cost"]),
                    },
                    trajs,
                    method,
                    starts,
                    timeout_s,
                )
            )
    if sample and sample < len(jobs):
        jobs = [jobs[i] for i in np.unique(np.linspace(0, len(jobs) - 1, sample).round().astype(int))]
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            points = list(pool.map(_audit_one, jobs))
    else:
        points = [_audit_one(j) for j in jobs]
    lower = [p for p in points if p["lower"]]
    summary = {
        "groups": list(groups),
        "method": method,
        "random_starts": starts,
        "rel": AUDIT_REL,
        "verified_points": n_verified,
        "audited": len(points),
        "with_lower_optimum": len(lower),
        "lower": lower,
        "max_rel_above_audit": max((p["rel"] for p in points if p["rel"] is not None), default=None),
        "hopstudy": version,
        "time_s": time.perf_counter() - t0,
        "points": points,
    }
    (st.path / AUDIT_FILE).write_text(json.dumps(summary, indent=1))
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", required=True, help="results folder of the paper study")
    ap.add_argument("--groups", default="fig6,fig7", help="comma-separated solve groups (default fig6,fig7)")
    ap.add_argument("--method", default="lgr", help="the second method (default lgr)")
    ap.add_argument("--starts", type=int, default=10, help="random starts a point (default 10)")
    ap.add_argument("--sample", type=int, default=0, help="points audited (default 0: all verified)")
    ap.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    a = ap.parse_args(argv)
    if a.starts < 0 or a.sample < 0 or a.workers < 1:
        ap.error("--starts and --sample must be >= 0, --workers >= 1")
    s = audit(Path(a.store), tuple(g for g in a.groups.split(",") if g), a.method, a.starts, a.sample, a.workers)
    print(
        f"audited {s['audited']} of {s['verified_points']} verified points ({s['method']}, {s['random_starts']} "
        f"random starts, neighbours, scaled partners): {s['with_lower_optimum']} with a lower verified optimum"
    )
    for p in s["lower"]:
        print(f"  {p['case']}: stored {p['stored']:.6g}, audit {p['audit']:.6g} ({p['start']}, {100 * p['rel']:.3g} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
