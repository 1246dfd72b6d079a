"""The one NLP of a multi-phase problem: its phases' transcriptions joined by the links, solved and verified.

Each phase of a :class:`~methods.phases.MultiPhaseOCP` is transcribed by the method on
its own mesh into an :class:`~methods.nlp.NLPBuilder` whose start time ``t0`` is the
sum of the earlier durations; the builders' variables, constraints and objectives are
concatenated into one NLP, with the links as extra constraints on the phase
endpoints. As for one phase, the NLP is built once per structure and re-solved with
new numbers (boundary values, bounds, fixed durations, parameters). A solve returns
a :class:`~methods.phases.MultiPhaseSolution`, whose phases are verified one by one
and whose links are checked at the phase boundaries.
"""

from __future__ import annotations

import math
import time

import casadi as ca
import numpy as np

from .direct import AUTO_MX_SOLVES, DirectMethod, _solver_times
from .interpolation import interpolation_matrix
from .nlp import NLPBuilder, _Built
from .phases import Endpoint, MultiPhaseOCP, MultiPhaseSolution
from .pseudospectral import Pseudospectral
from .solution import Solution
from .solution_file import ProblemInfo
from .verification import Verification, verify

__all__: list[str] = []


class _Across:
    """A function of absolute time over all phases: each time goes to its phase's
    ``state_at`` or ``control_at`` (the later phase at a boundary)."""

    def __init__(self, phases, times, which):
        self._fns = [getattr(ph, which) for ph in phases]
        self._inner = np.asarray(times[1:-1], dtype=float)

    def point(self, t: float) -> np.ndarray:
        return self._fns[int(np.searchsorted(self._inner, t, side="right"))](float(t))

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.searchsorted(self._inner, t, side="right")
        out = None
        for j in np.unique(k):
            m = k == j
            v = self._fns[j](t[m])
            out = np.empty((t.size, v.shape[1])) if out is None else out
            out[m] = v
        return out


class _Composite(NLPBuilder):
    """The phases' builders concatenated into one NLP (variables, constraints,
    objective), plus the links as constraints. The NLP parameters are each phase's
    parameter vector and, for a fixed duration, the duration, in phase order."""

    def __init__(self, builders: list[NLPBuilder], sym):
        self.sym = sym
        self.t0 = None
        self.blocks = [blk for b in builders for blk in b.blocks]
        self.g = [e for b in builders for e in b.g]
        self.g_linear = [e for b in builders for e in b.g_linear]
        self.g_bounds = [gb for b in builders for gb in b.g_bounds]
        self.g_names, start = [], 0
        for i, b in enumerate(builders):
            for name, a, c in b.g_names:
                self.g_names.append((f"{name}@{i}", start + a, start + c))
            start += sum(len(lb) for lb, _ in b.g_bounds)
        self.objective = sum((b.objective for b in builders), sym(0))
        self.pvec = ca.vertcat(
            *[ca.vertcat(b.pvec, b._tf_param if b._tf_param is not None else sym(0, 1)) for b in builders]
        )
        self._tf_param = None
        self._n_w = sum(b._n_w for b in builders)


def _at(segment, tau: float) -> ca.DM:
    """The row that evaluates a segment's control polynomial (through its collocation
    points) at ``tau`` in [-1, 1]."""
    return ca.DM(interpolation_matrix(segment["pts"][segment["colloc"]], np.array([tau])))


def _endpoints(method: DirectMethod, b: NLPBuilder, layout) -> tuple[Endpoint, Endpoint]:
    """The start and end of one transcribed phase as symbols. The state is the first
    and last row of ``X``; the control ``U``'s first and last row, except where a
    pseudospectral scheme does not collocate an end (LG both, LGR the end), where it
    is the end segment's control polynomial evaluated there."""
    X = next(blk.sym for blk in b.blocks if blk.name == "X")
    U = next(blk.sym for blk in b.blocks if blk.name == "U")
    u0, u1 = U[0, :].T, U[-1, :].T
    if isinstance(method, Pseudospectral) and b.ocp.n_u:
        segs = layout["segs"]
        first, last = segs[0], segs[-1]
        n0, n1 = len(first["colloc"]), len(last["colloc"])
        u0 = (_at(first, -1.0) @ U[:n0, :]).T
        u1 = (_at(last, 1.0) @ U[U.shape[0] - n1 :, :]).T
    t_start = 0 if b.t0 is None else b.t0
    return Endpoint(t_start, X[0, :].T, u0), Endpoint(b.times(1), X[-1, :].T, u1)


def _key(mp: MultiPhaseOCP, methods) -> tuple:
    return ("multi-phase", type(methods[0]), tuple(m.structure_options for m in methods), mp.structure_key)


def _build(mp: MultiPhaseOCP, methods) -> _Built:
    """The one NLP of all phases, cached as :meth:`DirectMethod.build` caches one
    phase's (``symbolic="auto"``: MX for the first solves, then SX)."""
    m0, key = methods[0], _key(mp, methods)
    built, graph = DirectMethod._cache.get(key), m0.opts["symbolic"]
    if built is not None and (graph != "auto" or built.graph == "sx" or built.solves < AUTO_MX_SOLVES):
        return built
    if graph == "auto":
        graph = "sx" if m0.opts["compile"] or built is not None else "mx"
    t_start = time.perf_counter()
    sym = ca.MX if graph == "mx" else ca.SX
    builders, layouts, t0 = [], [], None
    for m, ph in zip(methods, mp.phases):
        b = NLPBuilder(ph, sym, t0=t0)
        layouts.append(m._transcribe(b))
        builders.append(b)
        t0 = b.tf if t0 is None else t0 + b.tf
    nlp = _Composite(builders, sym)
    ends = [_endpoints(m, b, lay) for m, b, lay in zip(methods, builders, layouts)]
    pvec = builders[0].pvec  # every phase's parameter vector holds the same values
    for j, ((i, _), F) in enumerate(zip(mp.links, mp._link_functions)):
        e, s = ends[i][1], ends[i + 1][0]
        nlp.constrain(F(e.t, e.x, e.u, s.t, s.x, s.u, pvec), name=f"link_{j}")
    w, p = nlp.nlp()["x"], nlp.nlp()["p"]
    costs = ca.Function("phase_costs", [w, p], [ca.vertcat(*[b.objective for b in builders])])
    solver = ca.nlpsol(
        f"{m0.name.replace('-', '_')}_phases_nlp",
        "ipopt",
        nlp.nlp(),
        {**m0._solver_options(graph), **nlp.derivatives(m0._jit())},
    )
    built = _Built(
        nlp,
        solver,
        {"builders": builders, "layouts": layouts, "costs": costs},
        time.perf_counter() - t_start,
        mp,
        graph,
    )
    DirectMethod._cache.put(key, built)
    return built


def _solve_once(mp: MultiPhaseOCP, methods, guesses, prior=None) -> MultiPhaseSolution:
    """One solve of the NLP of these phase meshes."""
    m0, key = methods[0], _key(mp, methods)
    before = DirectMethod._cache.get(key)
    built = _build(mp, methods)
    fresh = built is not before
    built.solves += 1
    builders, layouts = built.layout["builders"], built.layout["layouts"]
    parts = [b.numeric(ph, g) for b, ph, g in zip(builders, mp.phases, guesses)]
    n_link = sum(len(lb) for lb, _ in built.builder.g_bounds) - sum(len(a["lbg"]) for a in parts)
    args = {k: np.concatenate([a[k] for a in parts]) for k in ("lbx", "ubx", "x0", "p", "lbg", "ubg")}
    args["lbg"] = np.concatenate([args["lbg"], np.zeros(n_link)])
    args["ubg"] = np.concatenate([args["ubg"], np.zeros(n_link)])
    point = prior.extras.get("nlp_point") if isinstance(prior, MultiPhaseSolution) else None
    warm = bool(m0.opts["dual_warm_start"] and point is not None and point["key"] == key and prior.success)
    solver, warm_build = built.solver, 0.0
    if warm:
        t0 = time.perf_counter()
        first = built.warm_solver is None
        solver = m0._warm_solver(built)
        warm_build = time.perf_counter() - t0 if first else 0.0
        args.update(x0=np.clip(point["w"], args["lbx"], args["ubx"]), lam_x0=point["lam_x"], lam_g0=point["lam_g"])
    t0 = time.perf_counter()
    res = solver(**args)
    solve_time = time.perf_counter() - t0
    st = solver.stats()
    w, lam_g = np.asarray(res["x"]).ravel(), np.asarray(res["lam_g"]).ravel()
    costs = np.asarray(built.layout["costs"](w, args["p"])).ravel()
    success, status = bool(st.get("success", False)), str(st.get("return_status", "unknown"))
    phases, times = [], [0.0]
    ow = og = 0
    for i, (m, b, lay, ph) in enumerate(zip(methods, builders, layouts, mp.phases)):
        n_w, n_g = b._n_w, sum(len(lb) for lb, _ in b.g_bounds)
        wi, gi = w[ow : ow + n_w], lam_g[og : og + n_g]
        ow, og = ow + n_w, og + n_g
        dur = float(b.value("tf", wi)[0, 0]) if ph.free_final_time else ph.t_final
        pp = m._unpack(b, lay, wi, gi, dur, ph.parameter_vector, t0=times[-1])
        times.append(times[-1] + dur)
        phases.append(
            Solution(
                success=success,
                status=status,
                cost=float(costs[i]),
                t=pp["t"],
                x=pp["x"],
                u=pp["u"],
                t_final=times[-1],
                costate=pp.get("costate"),
                stats={"method": m.name, "phase": i},
                method=m.name,
                ocp=ph,
                state_interpolant=pp["state_interpolant"],
                control_interpolant=pp["control_interpolant"],
                breakpoints=pp.get("breakpoints"),
                extras=pp.get("extras", {}),
                t_initial=times[-2],
            )
        )
    times = np.array(times)
    lams = [ph.costate for ph in phases]
    stats = {
        "method": m0.name,
        "phases": mp.n_phases,
        "build_time_s": built.build_time_s if fresh else 0.0,
        "graph": built.graph,
        "dual_warm_start": warm,
        "dual_warm_start_build_time_s": warm_build,
        "solve_time_s": solve_time,
        **_solver_times(st),
        "iterations": it if 0 <= (it := int(st.get("iter_count", -1))) <= m0.opts["max_iter"] else -1,
        "n_variables": w.size,
        "n_constraints": lam_g.size,
    }
    return MultiPhaseSolution(
        success=success,
        status=status,
        cost=float(res["f"]),
        t=np.concatenate([ph.t for ph in phases]),
        x=np.vstack([ph.x for ph in phases]),
        u=np.vstack([np.asarray(ph.u).reshape(len(ph.t), -1) for ph in phases]),
        t_final=float(times[-1]),
        costate=None if any(lam is None for lam in lams) else np.vstack(lams),
        stats=stats,
        method=m0.name,
        ocp=mp,
        state_interpolant=_Across(phases, times, "state_at"),
        control_interpolant=_Across(phases, times, "control_at"),
        breakpoints=np.unique(
            np.concatenate([ph.breakpoints for ph in phases if ph.breakpoints is not None] + [times])
        ),
        extras={"nlp_point": {"key": key, "w": w, "lam_x": np.asarray(res["lam_x"]).ravel(), "lam_g": lam_g}},
        problem=ProblemInfo.of(mp.phases[0]),
        phases=phases,
        phase_times=times,
    )


def _verify(sol: MultiPhaseSolution, methods, mp: MultiPhaseOCP) -> Verification:
    """Verify every phase (:func:`methods.verification.verify` on its own horizon) and
    every link; combine them into ``sol.verification``."""
    t_start = time.perf_counter()
    checks = []
    for m, ph in zip(methods, sol.phases):
        o = m.opts
        ph.verification = verify(
            ph, tol=o["verify_tol"], deviation_tol=o["deviation_tol"], integrator=o["verify_integrator"]
        )
        checks.append(ph.verification)

    def applied(ph, t):
        lo, hi = (np.asarray(v, dtype=float) for v in ph.ocp.u_bounds)
        return np.clip(ph.control_at(t), lo, hi)

    sol.link_errors, failed = [], []
    for j, ((i, _), F) in enumerate(zip(mp.links, mp._link_functions)):
        a, b, tb = sol.phases[i], sol.phases[i + 1], sol.phase_times[i + 1]
        r = np.asarray(F(tb, a.x[-1], applied(a, tb), tb, b.x[0], applied(b, tb), mp.parameter_vector)).ravel()
        err = float(np.max(np.abs(r)))
        sol.link_errors.append(err)
        tol = methods[i].opts["verify_tol"]
        if not err <= tol:
            failed.append(f"link {j} (phase {i} to {i + 1}) residual {err:.2e} > {tol:.0e}")
    failed = [f"phase {i}: {c.message}" for i, c in enumerate(checks) if not c.passed] + failed

    def worst(field):
        return float(max((getattr(c, field) for c in checks), key=lambda e: math.inf if math.isnan(e) else e))

    drift = {}
    for c in checks:
        for k, d in c.invariant_drift.items():
            drift[k] = max(drift.get(k, 0.0), d, key=lambda e: math.inf if math.isnan(e) else e)
    cost_re = float(sum(c.cost_reintegrated for c in checks))
    sol.verification = Verification(
        terminal_error=worst("terminal_error"),
        boundary_error=worst("boundary_error"),
        max_state_deviation=worst("max_state_deviation"),
        cost_reintegrated=cost_re,
        cost_error=abs(cost_re - sol.cost) / max(1.0, abs(sol.cost)) if math.isfinite(sol.cost) else math.inf,
        invariant_drift=drift,
        path_violation=worst("path_violation"),
        state_bound_violation=worst("state_bound_violation"),
        control_overshoot=worst("control_overshoot"),
        tol=checks[0].tol,
        deviation_tol=checks[0].deviation_tol,
        passed=not failed,
        message="ok" if not failed else "failed: " + "; ".join(failed),
        reintegration="+".join(sorted({c.reintegration for c in checks})),
    )
    sol.stats["verify_time_s"] = time.perf_counter() - t_start
    return sol.verification
