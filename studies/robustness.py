"""The ``robustness`` analysis: a plan flown by robots that differ from the planned one.

A group of kind ``robustness`` solves the scenario's energy-optimal plan with each of its
methods, then flies it on sampled robots: the take-off angular momentum P0, the link
masses and inertias, and the take-off posture each off by a random error. Every
controller of the group flies the same samples: ``open-loop`` replays the planned joint
rates, ``tvlqr`` tracks the plan with time-varying LQR feedback
(:func:`methods.tvlqr`); both clip the rates to ``u_max``. The flight lasts the planned
``T`` (the centre of mass flies the planned ballistic arc, from the sampled posture's
height). Group keys (beside ``id``, ``scenario``, ``set``, ``methods``, ``sweep``)::

    kind = "robustness"
    samples = 1000        # int >= 1: sampled robots, all controllers fly each
    seed = 1              # int >= 0: the draws; a rerun (or another split) draws the same
    blocks = 2            # int >= 1, default 1: cases the samples are split into, which
                          # run in parallel on the pool or on Dask
    errors = { P0_rel = 0.05, mass_rel = 0.0, inertia_rel = 0.0, posture_deg = 0.0 }
                          # standard deviations of normal errors: P0_rel (fraction of P0) or
                          # P0_abs (kg m^2/s), mass_rel and inertia_rel (fraction, each link
                          # apart), posture_deg (deg, each take-off angle apart); default 0
    controllers = [{ controller = "open-loop" }, { controller = "tvlqr", Q = 1.0, R = 1.0, Qf = 1e3 }]
                          # Q, R, Qf: weights of methods.tvlqr (a number or a diagonal);
                          # Qf optional (default control.lqr's); steps: Runge-Kutta steps

The draws are one matrix of standard normals from ``numpy.random.default_rng(seed)``, a
row per sample; a block takes its rows, so the samples do not depend on ``blocks``, on
the order cases run in, nor on where. The flights run compiled
(:meth:`methods.Tracker.rollout`: a Runge-Kutta step as a CasADi function, accumulated
over the flight and mapped over the samples).

One row per sample and controller (:func:`samples`): ``landing_error_deg`` (the largest
of the three landing angles' errors, deg), ``extra_cost`` (the run's energy minus the
plan's, rad^2/s), ``peak_u_ratio`` (the largest joint rate over u_max), ``toe_strike``
(the toe below the ground at a grid time inside the flight) and ``strike_time_s``.
"""

from __future__ import annotations

import functools
import json
import math
import time

import numpy as np
import pandas as pd

__all__ = ["CONTROLLERS", "ERRORS", "LANDING_TOL_DEG", "parse", "run_block", "samples", "draws"]

CONTROLLERS = ("open-loop", "tvlqr")
#: Error keys and their meaning (standard deviations).
ERRORS = {
    "P0_rel": "fraction of P0",
    "P0_abs": "kg m^2/s",
    "mass_rel": "fraction of each link's mass",
    "inertia_rel": "fraction of each link's inertia",
    "posture_deg": "deg, each take-off angle",
}
#: Group keys of the kind.
KEYS = {"samples", "seed", "blocks", "errors", "controllers"}
#: A landing within this many degrees (each angle) counts as on target in the report.
LANDING_TOL_DEG = 1.0
#: Toe heights below this (m) inside the flight are a strike (the plan's own toe is at
#: zero at both ends, to the solver's tolerance).
STRIKE_TOL_M = 1e-6
#: Columns of :func:`draws`: P0, three masses, three inertias, three take-off angles.
_DRAW_COLUMNS = 10
_TVLQR_KEYS = {"controller", "Q", "R", "Qf", "steps"}


def _fail(path, key, expected, got=None):
    from .spec_checks import _err

    return _err(path, key, expected, got)


def _nonneg(path, key, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise _fail(path, key, "a finite number >= 0", v)
    return float(v)


def _weight(path, key, v):
    vals = v if isinstance(v, list) else [v]
    if not vals or any(
        isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0 for x in vals
    ):
        raise _fail(path, key, "a number >= 0 or a list of them (a diagonal)", v)
    return [float(x) for x in vals] if isinstance(v, list) else float(v)


def parse(path, gkey: str, g: dict) -> dict:
    """The kind's arguments from a group table, checked; raises StudyFileError naming the key."""
    out = {}
    for k, lo in (("samples", 1), ("seed", 0), ("blocks", 1)):
        v = g.get(k, 1 if k == "blocks" else None)
        if v is None:
            raise _fail(path, f"{gkey}.{k}", f"an integer >= {lo} (required for kind 'robustness')")
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise _fail(path, f"{gkey}.{k}", f"an integer >= {lo}", v)
        out[k] = v
    if out["blocks"] > out["samples"]:
        raise _fail(path, f"{gkey}.blocks", f"at most `samples` ({out['samples']})", out["blocks"])
    errors = g.get("errors", {})
    if not isinstance(errors, dict):
        raise _fail(path, f"{gkey}.errors", "a table of error = standard deviation", errors)
    for k in errors:
        if k not in ERRORS:
            raise _fail(path, f"{gkey}.errors.{k}", f"one of {sorted(ERRORS)}")
    if "P0_rel" in errors and "P0_abs" in errors:
        raise _fail(path, f"{gkey}.errors", "P0_rel or P0_abs, not both")
    out["errors"] = {k: _nonneg(path, f"{gkey}.errors.{k}", v) for k, v in sorted(errors.items())}
    ctrl = g.get("controllers")
    if not isinstance(ctrl, list) or not ctrl:
        raise _fail(path, f"{gkey}.controllers", "a non-empty list of { controller = ... }", ctrl)
    entries = []
    for i, c in enumerate(ctrl):
        ckey = f"{gkey}.controllers[{i}]"
        if not isinstance(c, dict) or c.get("controller") not in CONTROLLERS:
            raise _fail(
                path,
                f"{ckey}.controller",
                f"one of {list(CONTROLLERS)}",
                c.get("controller") if isinstance(c, dict) else c,
            )
        allowed = _TVLQR_KEYS if c["controller"] == "tvlqr" else {"controller", "steps"}
        for k in c:
            if k not in allowed:
                raise _fail(path, f"{ckey}.{k}", f"one of {sorted(allowed)} for controller {c['controller']!r}")
        e = {"controller": c["controller"]}
        if c["controller"] == "tvlqr":
            for k in ("Q", "R"):
                if k not in c:
                    raise _fail(path, f"{ckey}.{k}", "a weight (required for tvlqr)")
            e.update({k: _weight(path, f"{ckey}.{k}", c[k]) for k in ("Q", "R", "Qf") if k in c})
        if "steps" in c:
            if isinstance(c["steps"], bool) or not isinstance(c["steps"], int) or c["steps"] < 1:
                raise _fail(path, f"{ckey}.steps", "an integer >= 1", c["steps"])
            e["steps"] = c["steps"]
        entries.append(e)
    labels = [label(e) for e in entries]
    if len(set(labels)) != len(labels):
        raise _fail(path, f"{gkey}.controllers", "different controllers", labels)
    out["controllers"] = entries
    return out


def label(entry: dict) -> str:
    """A controller's name in tables: ``open-loop`` or ``tvlqr[Q=..,R=..,Qf=..]``."""
    extra = [f"{k}={json.dumps(entry[k])}" for k in ("Q", "R", "Qf", "steps") if k in entry]
    return entry["controller"] + (f"[{','.join(extra)}]" if extra else "")


def draws(seed: int, n: int) -> np.ndarray:
    """The standard normal draws of all ``n`` samples, shape (n, 10): P0, m1..m3, I1..I3,
    the three take-off angles. Every error is drawn whether or not the group uses it, so
    switching one on leaves the others' samples alone."""
    return np.random.default_rng(seed).standard_normal((n, _DRAW_COLUMNS))


def _block_rows(n: int, blocks: int, block: int) -> range:
    """The samples of ``block`` when ``n`` are split into ``blocks`` near-equal parts."""
    edges = np.linspace(0, n, blocks + 1).round().astype(int)
    return range(int(edges[block]), int(edges[block + 1]))


def _perturbed(sc, errors: dict, z: np.ndarray):
    """``theta`` (7, n) and the take-off postures (3, n) in rad of the sampled robots."""
    from hopmodel.uncertain import nominal_theta

    nominal = np.array(nominal_theta(sc.P0, sc.params))
    theta = np.tile(nominal[:, None], (1, z.shape[0]))
    if "P0_rel" in errors:
        theta[0] = sc.P0 * (1 + errors["P0_rel"] * z[:, 0])
    elif "P0_abs" in errors:
        theta[0] = sc.P0 + errors["P0_abs"] * z[:, 0]
    theta[1:4] *= 1 + errors.get("mass_rel", 0.0) * z[:, 1:4].T
    theta[4:7] *= 1 + errors.get("inertia_rel", 0.0) * z[:, 4:7].T
    if np.any(theta[1:] <= 0):
        raise ValueError(
            "a sampled mass or inertia is not positive: the relative error is too large for a normal "
            "draw (keep mass_rel, inertia_rel below about 0.25)"
        )
    x0 = sc.x0[:, None] + np.radians(errors.get("posture_deg", 0.0) * z[:, 7:10].T)
    return theta, x0


@functools.lru_cache(maxsize=8)
def _plan(scenario_json: str, method: str, options_json: str):
    """The plan of a scenario, once per worker process for all its blocks."""
    import hopmodel
    from methods import solve

    sc = hopmodel.Scenario.from_dict(json.loads(scenario_json))
    ocp = hopmodel.flight_ocp(sc)
    return ocp, solve(ocp, method, **json.loads(options_json))


def run_block(case, sc, runtime) -> tuple[dict, dict | None]:
    """Solve the plan, fly one block of samples with every controller; the case's row and arrays."""

    import hopmodel
    from hopmodel.uncertain import uncertain_functions
    from methods import tvlqr
    from methods.tracking import ROLLOUT_STEPS

    from . import record_fields

    args = case.kind_args
    t0 = time.perf_counter()
    ocp, plan = _plan(
        json.dumps(case.scenario, sort_keys=True), case.method, json.dumps(runtime, sort_keys=True, default=str)
    )
    plan_time = time.perf_counter() - t0
    rows = _block_rows(args["samples"], args["blocks"], args["block"])
    row = {
        **record_fields.solution_fields(plan),
        "samples": len(rows),
        "sample_start": rows.start,
        "block": args["block"],
        "plan_solve_time_s": plan_time,
        "controllers": [label(e) for e in args["controllers"]],
    }
    if not plan.success:
        row.update(status=f"plan not solved: {plan.status}", success=False, verified=False)
        return row, None
    z = draws(args["seed"], args["samples"])[rows.start : rows.stop]
    theta, x0 = _perturbed(sc, args["errors"], z)
    theta_nominal = _perturbed(sc, {}, z[:1])[0][:, 0]
    fns = uncertain_functions(sc.params)
    n, T = len(rows), float(plan.t_final)
    # The centre of mass flies the planned take-off velocity from the sampled posture's height.
    vy0 = hopmodel.vy0(sc, T)
    toe_y = fns["toe_y"].map(n)
    yG0 = -np.asarray(toe_y(x0, theta)).ravel()
    arrays = {"sample": np.arange(rows.start, rows.stop), "theta": theta.T, "x0": x0.T}
    t_tracker = t_roll = cpu_roll = 0.0
    qf = []
    for i, entry in enumerate(args["controllers"]):
        steps = entry.get("steps", ROLLOUT_STEPS)
        t1 = time.perf_counter()
        if entry["controller"] == "tvlqr":
            tracker = tvlqr(
                plan, ocp, Q=_diag(entry["Q"]), R=_diag(entry["R"]), Qf=_diag(entry["Qf"]) if "Qf" in entry else None
            )
            qf.append(tracker.qf_source)
        else:  # the open loop needs only the plan's references: no gains
            tracker = tvlqr(plan, ocp, Q=0.0, R=1.0, Qf=0.0)
            qf.append("")
        t2, c2 = time.perf_counter(), time.process_time()
        run = tracker.rollout(fns["f"], steps=steps, feedback=entry["controller"] == "tvlqr", samples=n)
        X, U, cost = (np.asarray(v) for v in run(x0, theta))
        # The planned robot flown on the same grid: the extra energy is against this, so
        # that the grid's quadrature error does not show as a cost of the errors.
        nominal = float(
            np.asarray(tracker.rollout(fns["f"], steps=steps, feedback=False)(sc.x0, theta_nominal)[2]).ravel()[0]
        )
        t_roll += time.perf_counter() - t2
        cpu_roll += time.process_time() - c2
        t_tracker += t2 - t1
        X = X.reshape(3, n, steps + 1)
        U = U.reshape(2, n, 3 * steps)
        t = np.linspace(0.0, T, steps + 1)
        h = (
            yG0[:, None]
            + vy0 * t[None, :]
            - 0.5 * sc.params.g * t[None, :] ** 2
            + np.asarray(
                fns["toe_y"].map(n * (steps + 1))(X.reshape(3, -1), np.repeat(theta, steps + 1, axis=1))
            ).reshape(n, steps + 1)
        )
        # Inside the flight only: at T a landing posture off by any amount puts the toe a
        # little above or below the ground, which the landing error already measures.
        inner = h[:, 1:-1]
        below = inner < -STRIKE_TOL_M
        first = np.where(below.any(axis=1), t[1:-1][np.argmax(below, axis=1)], np.nan)
        arrays.update(
            {
                f"c{i}_landing_error_deg": np.degrees(X[:, :, -1].T - sc.xT[None, :]),
                f"c{i}_cost": cost.ravel(),
                f"c{i}_nominal_cost": np.full(n, nominal),
                f"c{i}_peak_u": np.abs(U).max(axis=(0, 2)),
                f"c{i}_toe_min_m": inner.min(axis=1),
                f"c{i}_toe_final_m": h[:, -1],
                f"c{i}_strike_time_s": first,
            }
        )
    row.update(qf_sources=qf, tracker_time_s=t_tracker, rollout_time_s=t_roll, rollout_cpu_s=cpu_roll)
    return row, arrays


def _diag(w):
    return np.asarray(w, dtype=float) if isinstance(w, list) else float(w)


def samples(result, group: str | None = None) -> pd.DataFrame:
    """One row per sample and controller of a study's ``robustness`` cases.

    Parameters
    ----------
    result : studies.StudyResult
    group : str, optional
        Only this group.

    Returns
    -------
    DataFrame
        ``group``, ``case`` (the block's case id), ``method``, the scenario's ``T``,
        ``P0``, ``u_max``, ``controller``, ``sample``, the sampled ``P0_sample`` and
        ``m1`` ... ``I3`` (SI) and take-off angles ``x0_th1_deg`` ...,
        ``landing_th1_deg`` ... (landing angle errors, deg), ``landing_error_deg`` (the
        largest of them in magnitude), ``cost`` and ``extra_cost`` (rad^2/s, against
        ``plan_cost``: the planned robot flown open loop on the same grid), ``peak_u_ratio``
        (largest |u| over u_max; NaN when unbounded), ``toe_min_m`` (lowest toe height
        strictly inside the flight), ``toe_final_m`` (at T), ``toe_strike`` (below the
        ground before the last grid interval) and ``strike_time_s`` (NaN without one).
    """
    from hopmodel.uncertain import THETA_NAMES

    from .records import STATE_NAMES

    tab = result.table
    rob = tab[tab["kind"] == "robustness"]
    if group is not None:
        rob = rob[rob["group"] == group]
    frames = []
    for _, r in rob.iterrows():
        traj = result.arrays(r["case"])
        if traj is None or "sample" not in traj:
            continue
        stored = result.store.row(result.keys[r["case"]])
        n = traj["sample"].size
        base = {
            "group": r["group"],
            "case": r["case"],
            "method": r["method"],
            "T": r["T"],
            "P0": r["P0"],
            "u_max": r["u_max"],
            "sample": traj["sample"],
            **{("P0_sample" if k == "P0" else k): traj["theta"][:, j] for j, k in enumerate(THETA_NAMES)},
            **{f"x0_{s}_deg": np.degrees(traj["x0"][:, j]) for j, s in enumerate(STATE_NAMES)},
        }
        for i, name in enumerate(stored.get("controllers") or []):
            err = traj[f"c{i}_landing_error_deg"]
            peak = traj[f"c{i}_peak_u"]
            frames.append(
                pd.DataFrame(
                    {
                        **base,
                        "controller": name,
                        **{f"landing_{s}_deg": err[:, j] for j, s in enumerate(STATE_NAMES)},
                        "landing_error_deg": np.abs(err).max(axis=1),
                        "cost": traj[f"c{i}_cost"],
                        "plan_cost": traj[f"c{i}_nominal_cost"],
                        "extra_cost": traj[f"c{i}_cost"] - traj[f"c{i}_nominal_cost"],
                        "peak_u_ratio": peak / r["u_max"] if math.isfinite(r["u_max"]) else np.full(n, np.nan),
                        "toe_min_m": traj[f"c{i}_toe_min_m"],
                        "toe_final_m": traj[f"c{i}_toe_final_m"],
                        "strike_time_s": traj[f"c{i}_strike_time_s"],
                        "toe_strike": np.isfinite(traj[f"c{i}_strike_time_s"]),
                    }
                )
            )
    if not frames:
        return pd.DataFrame()
    return pd.concat(frames, ignore_index=True).sort_values(
        ["group", "method", "controller", "sample"], ignore_index=True
    )
