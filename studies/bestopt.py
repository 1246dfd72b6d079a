"""The best verified optimum of a sweep, after its chains ran.

Each case is re-seeded from its neighbours and its scaled partners.

A chain's continuation (:func:`studies.chain.run_chain`) follows one branch of local
optima; where another branch is lower, a case's left or right neighbour or a case of
another series can hold it. With unbounded joint rates and no toe clearance the time
scaling ``J(T, P0) = J(1, T P0) / T`` (``docs/symmetries.md``) makes two cases of a
group with the same ``T P0`` (and postures, parameters) the same problem: the lower
optimum, scaled, is a start for the other (``x(t) = x'(t T'/T)``, ``u = u' T'/T``).

:func:`improve` first gives each problem of the time scaling (one class of cases)
``best_optimum_starts`` seeded random starts (``seed-random``), then re-solves every
case of a ``best_optimum`` group from each verified source (``seed-left``,
``seed-right``: the chain's neighbours; ``seed-scaled``: a partner), keeps a start
that verifies lower than the stored optimum by more than
:func:`studies.optima.lower_optimum`, and repeats until a round improves nothing (a new
optimum is a new source for its own neighbours). Each stored record gains the starts
it was given (``start_labels`` ...), ``seed_improvements`` (the labels that lowered it,
in order), ``seed_checked`` and, on a case that drew random starts,
``best_optimum_starts`` and ``best_optimum_seed``.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from . import record_fields
from .optima import lower_optimum

__all__ = ["improve", "scaling_class", "scaled_guess", "random_hosts", "SEED_LABELS", "MAX_ROUNDS"]

#: Labels of the starts the pass adds, one a kind of source (``seed-random``: a seeded
#: random start, ``best_optimum_starts``).
SEED_LABELS = ("seed-random", "seed-left", "seed-right", "seed-scaled")
#: Rounds of the pass at most (each re-solves only from sources that changed); a round
#: that improves nothing ends it first. The rounds run along the sweep alternately
#: forward and backward, so an improvement travels the whole chain in either direction
#: within one round.
MAX_ROUNDS = 8


def scaling_class(scenario: dict):
    """The problem a case is under the time scaling, or None where the scaling does not apply.

    Parameters
    ----------
    scenario : dict
        :meth:`hopmodel.Scenario.as_dict` of the case.

    Returns
    -------
    tuple or None
        Postures (deg), parameters and ``T P0`` (kg m^2, rounded to 1e-12) for a fixed
        flight time with unbounded rates and no toe clearance; None otherwise (a bound
        scales with T, and the ballistics of the toe height do not scale).
    """
    T = scenario.get("T")
    if T is None or not math.isinf(scenario["u_max"]) or scenario.get("toe_clearance"):
        return None
    params = tuple(sorted(scenario["params"].items()))
    return (tuple(scenario["x0_deg"]), tuple(scenario["xT_deg"]), params, round(T * scenario["P0"], 12))


def scaled_guess(traj: dict, T_to: float) -> dict:
    """A start on ``[0, T_to]`` from a stored solution on ``[0, T_from]`` (its dense arrays).

    The time scaling maps ``x(t) -> x(t T_from / T_to)`` and ``u -> u T_from / T_to``; for
    ``T_to = T_from`` this is the neighbour's own solution.
    """
    t = np.asarray(traj["t_dense"], dtype=float)
    r = float(t[-1]) / float(T_to)

    def make(values, factor):
        return lambda tq: (
            factor
            * np.column_stack(
                [np.interp(np.asarray(tq, dtype=float) * r, t, values[:, i]) for i in range(values.shape[1])]
            )
        )

    return {"x": make(np.asarray(traj["x_dense"]), 1.0), "u": make(np.asarray(traj["u_dense"]), r)}


def _sources(cases):
    """Per case id: its seed sources as ``[(label, case)]`` (neighbours along its chain,
    then the scaling partners in the group)."""
    out = {c.case_id: [] for c in cases}
    chains: dict[str, list] = {}
    for c in cases:
        chains.setdefault(c.chain, []).append(c)
    for chain in chains.values():
        chain.sort(key=lambda c: c.position)
        for i, c in enumerate(chain):
            if i > 0:
                out[c.case_id].append(("seed-left", chain[i - 1]))
            if i + 1 < len(chain):
                out[c.case_id].append(("seed-right", chain[i + 1]))
    classes: dict = {}
    for c in cases:
        cls = scaling_class(c.scenario)
        if cls is not None:
            classes.setdefault((c.method, repr(sorted(c.options.items())), cls), []).append(c)
    for same in classes.values():
        for c in same:
            out[c.case_id] += [("seed-scaled", o) for o in same if o.case_id != c.case_id]
    return out


def random_hosts(cases) -> dict:
    """Per problem of the time scaling among ``cases``: the case that draws its random starts
    (the first in chain order; its partners are the same problem and get the optimum as
    ``seed-scaled``). Cases outside the scaling (bounded rates, toe clearance) draw none:
    near a feasibility limit a random start is slow and rarely verifies."""
    hosts: dict = {}
    for c in sorted(cases, key=lambda c: (c.chain, c.position)):
        cls = scaling_class(c.scenario)
        if cls is not None:
            hosts.setdefault((c.method, repr(sorted(c.options.items())), cls), c)
    return {c.case_id: c for c in hosts.values()}


def improve(cases, store, version: str, timeout_s: float, log=None, random_starts: int = 0, workers: int = 1) -> dict:
    """Re-seed the stored cases of one ``best_optimum`` group until no start lowers any.

    Parameters
    ----------
    cases : list of studies.study.Case
        All cases of the group (the stored ones take part; a missing one is skipped).
    store : studies.store.Store
    version : str
        The package version of the store keys.
    timeout_s : float
        IPOPT's wall-time limit of each solve, s (``case_timeout_s``).
    log : callable, optional
        Receives one line of text a round.
    random_starts : int
        Seeded random starts (:func:`studies.starts.perturbed_guess`, label ``seed-random``)
        each problem of the time scaling gets first, at one of its cases
        (:func:`random_hosts`), from the generator seeded with that case's ``seed``
        (recorded as ``best_optimum_seed``, with ``best_optimum_starts``); the neighbours
        and partners then carry a lower optimum along the sweep.
    workers : int
        Processes the random starts run on (default 1: this one). The hosts are
        independent problems, each with its own generator, so the pass keeps the same
        optima on any number; the rounds that follow run here, in order.

    Returns
    -------
    dict
        ``solves`` (re-solves run), ``random_solves`` (of them, from random starts),
        ``rounds``, and per label of :data:`SEED_LABELS` the number of cases it lowered at
        least once (``improved_<label>``).
    """
    from .case import distinct_optima

    by_id = {c.case_id: c for c in cases}
    rows = {cid: store.load(c.key(version)) for cid, c in by_id.items()}
    sources = _sources(cases)
    tried: set = set()  # (case, source, source cost): a source that did not change is not tried again
    improved = {label: set() for label in SEED_LABELS}
    dirty: set = set()
    counts = {"solves": 0, "random": 0}

    def record(cid, label, attempt: dict) -> bool:
        """Record one start's :func:`_attempt` on case ``cid``; keep it if lower."""
        case, row = by_id[cid], rows[cid]
        counts["solves"] += 1
        row = {
            **row,
            "start_labels": [*(row.get("start_labels") or []), label],
            "start_costs": [*(row.get("start_costs") or []), attempt["cost"]],
            "start_verified": [*(row.get("start_verified") or []), attempt["verified"]],
            "start_success": [*(row.get("start_success") or []), attempt["success"]],
        }
        better = attempt["verified"] and (not row.get("verified") or lower_optimum(attempt["cost"], row["cost"]))
        if better:
            keep = {k: row[k] for k in ("start_labels", "start_costs", "start_verified", "start_success")}
            row = {
                **row,
                **attempt["fields"],
                **keep,
                "kept_start": label,
                "branch_changed": True,
                "error": "",
                "seed_improvements": [*(row.get("seed_improvements") or []), label],
            }
            store.write_case(case.key(version), {**row, "seed_checked": False}, attempt["trajectory"])
            improved[label].add(cid)
        costs = [c for c, v in zip(row["start_costs"], row["start_verified"]) if v]
        row["distinct_optima"] = distinct_optima(costs) if costs else row.get("distinct_optima")
        rows[cid] = row
        dirty.add(cid)
        return better

    if random_starts:
        hosts = []
        for cid, case in random_hosts(cases).items():
            row = rows[cid]
            if row is None or row.get("status") == "error":
                continue
            done = (
                row.get("best_optimum_seed") == case.seed
                and (row.get("start_labels") or []).count("seed-random") >= random_starts
            )
            if not done:  # a rerun of the pass draws the same starts: they are recorded already
                hosts.append(case)
        with contextlib.closing(_random_attempts(hosts, timeout_s, random_starts, workers)) as results:
            for case, attempts in zip(hosts, results):
                for attempt in attempts:
                    record(case.case_id, "seed-random", attempt)
                    counts["random"] += 1
                rows[case.case_id] = {
                    **rows[case.case_id],
                    "best_optimum_seed": case.seed,
                    "best_optimum_starts": random_starts,
                }
        if log is not None:
            log(
                f"best optimum, random starts: {len(improved['seed-random'])} case(s) lowered, "
                f"{counts['random']} solve(s)"
            )
    rounds = 0
    order = sorted(by_id, key=lambda cid: (by_id[cid].chain, by_id[cid].position))
    for rounds in range(1, MAX_ROUNDS + 1):
        changed = 0
        for cid in order if rounds % 2 else order[::-1]:
            case = by_id[cid]
            row = rows[cid]
            if row is None or row.get("status") == "error":
                continue
            for label, src in sources[cid]:
                srow = rows[src.case_id]
                if srow is None or not srow.get("verified"):
                    continue
                tag = (cid, src.case_id, float(srow["cost"]))
                if tag in tried:
                    continue
                tried.add(tag)
                row = rows[cid]
                if row.get("verified") and label == "seed-scaled":
                    # A partner that is not lower once scaled cannot lower this one.
                    T, Ts = float(case.scenario["T"]), float(src.scenario["T"])
                    if not lower_optimum(srow["cost"] * Ts / T, row["cost"]):
                        continue
                traj = store.trajectory(src.key(version))
                if traj is None or "t_dense" not in traj:
                    continue
                T = float(case.scenario["T"])
                scaled = _attempt(case, timeout_s, lambda ocp, traj=traj, T=T: scaled_guess(traj, T))
                changed += record(cid, label, scaled)
        if log is not None:
            log(f"best optimum, round {rounds}: {changed} case(s) lowered, {counts['solves']} re-solve(s) so far")
        if not changed:
            break
    for cid in dirty:  # the starts tried, recorded with the kept optimum's own arrays
        key = by_id[cid].key(version)
        store.write_case(key, {**rows[cid], "seed_checked": True}, store.trajectory(key))
    for cid, row in rows.items():
        if row is not None and cid not in dirty and not row.get("seed_checked"):
            key = by_id[cid].key(version)
            store.write_case(key, {**row, "seed_checked": True}, store.trajectory(key))
    return {
        "solves": counts["solves"],
        "random_solves": counts["random"],
        "rounds": rounds,
        **{f"improved_{lb}": len(v) for lb, v in improved.items()},
    }


def _attempt(case, timeout_s: float, make_guess) -> dict:
    """Solve ``case`` from ``make_guess(ocp)``: its ``cost``, ``verified`` and ``success``,
    and for a verified solution the record's fields and trajectory (plain data, so that
    a worker process can send it)."""
    import hopmodel
    from methods import get_method

    from .arrays import _trajectory
    from .case import _runtime_options, _toe_metrics

    sc = hopmodel.Scenario.from_dict(case.scenario)
    ocp = hopmodel.flight_ocp(sc, name=case.group)
    try:
        sol = get_method(case.method)(**_runtime_options(case, timeout_s)).solve(ocp, guess=make_guess(ocp))
    except Exception:  # a failed start is no optimum; the stored one stands
        sol = None
    out = {
        "cost": float(sol.cost) if sol is not None else math.nan,
        "verified": bool(sol is not None and sol.verified),
        "success": bool(sol is not None and sol.success),
    }
    if out["verified"]:
        out["fields"] = {**record_fields.solution_fields(sol), **_toe_metrics(sc, sol)}
        out["trajectory"] = _trajectory(sc, sol)
    return out


def _host_attempts(case, timeout_s: float, n: int) -> list:
    """The ``n`` seeded random starts of one host, in the order its generator draws them."""
    from .starts import perturbed_guess

    rng = np.random.default_rng(case.seed)
    return [_attempt(case, timeout_s, lambda ocp: perturbed_guess(ocp, rng)) for _ in range(n)]


def _random_attempts(hosts, timeout_s: float, n: int, workers: int):
    """Per host, in order: its :func:`_host_attempts`, on ``workers`` processes when there
    are several hosts (spawned, as the runner's: a parent that has solved holds MUMPS's
    OpenMP threads), else here, one host at a time."""
    if workers <= 1 or len(hosts) <= 1:
        yield from (_host_attempts(c, timeout_s, n) for c in hosts)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(max_workers=min(workers, len(hosts)), mp_context=mp.get_context("spawn"))
    try:
        yield from ex.map(_host_attempts, hosts, [timeout_s] * len(hosts), [n] * len(hosts))
    except BaseException:
        # Ctrl-C, SIGTERM or an error: stop the workers now (the pool's shutdown would let
        # every running host finish first).
        for proc in list((getattr(ex, "_processes", None) or {}).values()):
            with contextlib.suppress(Exception):
                proc.kill()
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    ex.shutdown(wait=True)
