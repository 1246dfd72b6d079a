"""Problems made of phases: :class:`MultiPhaseOCP`, solved as one NLP by any direct method.

A phase is an :class:`~methods.ocp.OCP` whose ``t_final`` is its *duration* (fixed,
or free within ``t_final_bounds``). The phases follow one another: phase ``i``
starts when phase ``i - 1`` ends, and its dynamics, costs and path constraints see
absolute time. Links tie the end of one phase to the start of the next (by
default, the state is continuous). Each phase is transcribed by the method on its
own mesh into an :class:`~methods.nlp.NLPBuilder` whose start time ``t0`` is the
sum of the earlier durations; the builders' variables, constraints and objectives
are concatenated into one NLP, with the links as extra constraints on the phase
endpoints. As for one phase, the NLP is built once per structure and re-solved
with new numbers (boundary values, bounds, fixed durations, parameters).

This is what GPOPS-II calls phases with linkage constraints, dymos trajectories
of phases with linkages, rockit stages.

References
----------
.. [1] M. A. Patterson, A. V. Rao, "GPOPS-II: A MATLAB software for solving
   multiple-phase optimal control problems using hp-adaptive Gaussian quadrature
   collocation methods and sparse nonlinear programming", ACM Trans. Math.
   Software 41(1), 2014.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from .direct import AUTO_MX_SOLVES, DirectMethod, _solver_times
from .guess import Guess
from .interpolation import interpolation_matrix
from .nlp import NLPBuilder, _Built
from .mesh import REFINE_MARGIN, Mesh, place_switches, refine, segment_errors, switch_residual
from .ocp import OCP
from .pseudospectral import Pseudospectral
from .solution import Solution
from .verification import Verification, verify
from .solution_file import ProblemInfo
from .switches import switch_times

__all__ = ["MultiPhaseOCP", "MultiPhaseSolution", "Endpoint", "solve_phases"]


@dataclasses.dataclass(frozen=True)
class Endpoint:
    """One end of a phase, as a link function sees it.

    Attributes
    ----------
    t : casadi symbol
        Absolute time in s.
    x : casadi symbol, (n_x, 1)
        The state there.
    u : casadi symbol, (n_u, 1)
        The control there (where a scheme does not collocate the end, its control
        polynomial's value there).
    """

    t: object
    x: object
    u: object


def continuity(end: Endpoint, start: Endpoint, p) -> object:
    """The default link: the state is continuous, ``x(start) - x(end) = 0``."""
    return start.x - end.x


@dataclasses.dataclass(frozen=True, eq=False)
class MultiPhaseOCP:
    """An optimal control problem made of consecutive phases.

    Minimise the sum over the phases of their objectives subject to each phase's
    dynamics, bounds and path constraints, and to the links between consecutive
    phases. Phase ``i`` spans ``[t_i, t_i + T_i]`` in absolute time, where
    ``t_0 = 0``, ``t_{i+1} = t_i + T_i`` and ``T_i`` is phase ``i``'s ``t_final``
    (its duration). Time is continuous across every boundary.

    Parameters
    ----------
    phases : sequence of OCP
        At least one. All have the same ``n_x`` and ``n_u`` (so the trajectory is
        one array). Each phase's callables see absolute time; its
        ``terminal_cost(tf, xf)`` gets the absolute time of the phase's end (so the
        last phase's ``lambda tf, xf: tf`` is the total time). Its ``x_initial`` and
        ``x_final`` pin its own ends; leave the linked ends free (None).
    links : sequence of (int, callable), optional
        Replaces the default links (the state continuous at every boundary). Entry
        ``(i, fn)`` adds the constraint ``fn(end, start, p) = 0`` between the end
        of phase ``i`` and the start of phase ``i + 1``: ``end`` and ``start`` are
        :class:`Endpoint` (``.t``, ``.x``, ``.u`` as CasADi symbols), ``p`` a dict
        from parameter name to symbol (empty without parameters); it returns a
        scalar or column vector of residuals. A boundary may carry several entries,
        or none (then only time is continuous there).
    parameters : dict of str to float, optional
        Parameters shared by every phase: when given, every phase's callables take
        them as their ``p`` argument (a phase declares no parameters of its own, or
        exactly these names; the values given here win). They stay symbolic in the
        NLP, so :meth:`replace` with new values re-solves without rebuilding.
    name : str, optional
        A label for reports.

    Raises
    ------
    ValueError
        Naming the field: no phases, a phase that is not an OCP, phases of
        different sizes, a phase with other parameters, a link whose index is not a
        boundary or whose function is not callable or does not return a CasADi
        column vector, a parameter that is not a finite number.

    Notes
    -----
    A minimum-time problem with a bang-bang control is one phase per arc, each of
    free duration, with the control fixed on each arc by its ``u_bounds``: the NLP
    then places the switches itself, to solver precision (what free knots give a
    pseudospectral method, phases give the local schemes as well).
    """

    phases: Sequence[OCP]
    links: Sequence | None = None
    parameters: Mapping[str, float] | None = None
    name: str | None = None

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731  (frozen dataclass)
        phases = self.phases
        if isinstance(phases, OCP) or not isinstance(phases, (list, tuple)) or not phases:
            raise ValueError("`phases` must be a non-empty list of methods.OCP")
        for i, ph in enumerate(phases):
            if not isinstance(ph, OCP):
                raise ValueError(f"`phases[{i}]` must be a methods.OCP, got {type(ph).__name__}")
            if (ph.n_x, ph.n_u) != (phases[0].n_x, phases[0].n_u):
                raise ValueError(
                    f"`phases[{i}]` has n_x={ph.n_x}, n_u={ph.n_u}; `phases[0]` has "
                    f"n_x={phases[0].n_x}, n_u={phases[0].n_u}: all phases must have the same sizes"
                )
        params = {}
        for k, v in dict(self.parameters or {}).items():
            if not isinstance(k, str) or not k:
                raise ValueError(f"`parameters` keys must be non-empty strings, got {k!r}")
            try:
                params[k] = float(v)
            except (TypeError, ValueError):
                raise ValueError(f"`parameters[{k!r}]` must be a number, got {v!r}") from None
            if not math.isfinite(params[k]):
                raise ValueError(f"`parameters[{k!r}]` must be finite, got {v!r}")
        set_("parameters", params)
        shared = []
        for i, ph in enumerate(phases):
            if ph.parameters and set(ph.parameters) != set(params):
                raise ValueError(
                    f"`phases[{i}].parameters` {sorted(ph.parameters)} must be empty or the shared "
                    f"`parameters` {sorted(params)}"
                )
            # The same callables, so the same structure: only the values change.
            shared.append(dataclasses.replace(ph, parameters=dict(params)) if params or ph.parameters else ph)
        set_("phases", tuple(shared))
        n = len(phases)
        if self.links is None:
            links = tuple((i, continuity) for i in range(n - 1))
        else:
            if not isinstance(self.links, (list, tuple)):
                raise ValueError("`links` must be a list of (i, fn) pairs or None")
            links = []
            for j, item in enumerate(self.links):
                if not isinstance(item, (list, tuple)) or len(item) != 2:
                    raise ValueError(f"`links[{j}]` must be a pair (i, fn)")
                i, fn = item
                if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n - 1:
                    raise ValueError(
                        f"`links[{j}]`: the phase index must be an integer in [0, {n - 2}] "
                        f"(the end of phase i meets the start of phase i + 1), got {i!r}"
                    )
                if not callable(fn):
                    raise ValueError(f"`links[{j}]`: the link function must be callable: fn(end, start, p)")
                links.append((int(i), fn))
            links = tuple(links)
        set_("links", links)
        if self.name is not None and not isinstance(self.name, str):
            raise ValueError(f"`name` must be a string or None, got {self.name!r}")
        set_("_link_functions", tuple(self._trace(j, fn) for j, (_, fn) in enumerate(links)))

    def _trace(self, j: int, fn: Callable) -> ca.Function:
        """Link ``j`` as ``F(t_e, x_e, u_e, t_s, x_s, u_s, p) -> residual`` (SX, traced once)."""
        ph = self.phases[0]
        args = [
            ca.SX.sym(n, k)
            for n, k in (
                ("t_end", 1),
                ("x_end", ph.n_x),
                ("u_end", ph.n_u),
                ("t_start", 1),
                ("x_start", ph.n_x),
                ("u_start", ph.n_u),
            )
        ]
        p = ca.SX.sym("p", len(self.parameters))
        try:
            r = fn(Endpoint(*args[:3]), Endpoint(*args[3:]), {k: p[i] for i, k in enumerate(self.parameters)})
            r = ca.SX(r) if not isinstance(r, ca.SX) else r
        except Exception as exc:
            raise ValueError(
                f"`links[{j}]` failed on CasADi symbols ({type(exc).__name__}: {exc}); it must "
                "return a scalar or column vector written with casadi operations"
            ) from exc
        if r.is_row() and not r.is_column():
            r = r.T
        if not r.is_column() or r.numel() == 0:
            raise ValueError(f"`links[{j}]` must return a non-empty column vector, got shape {r.shape}")
        return ca.Function(f"link_{j}", [*args, p], [r])

    @property
    def n_phases(self) -> int:
        return len(self.phases)

    @property
    def structure_key(self) -> tuple:
        """What a built NLP depends on: each phase's structure and the links' callables."""
        return (tuple(ph.structure_key for ph in self.phases), tuple((i, id(fn)) for i, fn in self.links))

    @property
    def parameter_vector(self) -> np.ndarray:
        return np.array(list(self.parameters.values()), dtype=float)

    def replace(self, **changes) -> "MultiPhaseOCP":
        """A validated copy with some fields changed; ``parameters`` may name a subset
        (the others keep their values). New numbers keep :attr:`structure_key`, so
        the built NLP is re-solved.

        Raises
        ------
        ValueError
            An unknown field or parameter name, or invalid values.
        """
        valid = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - valid)
        if unknown:
            raise ValueError(f"unknown MultiPhaseOCP field(s) {unknown}; valid fields: {sorted(valid)}")
        if "parameters" in changes:
            new = dict(changes["parameters"] or {})
            bad = sorted(set(new) - set(self.parameters))
            if bad:
                raise ValueError(f"unknown parameter(s) {bad}; this MultiPhaseOCP has {sorted(self.parameters)}")
            changes["parameters"] = {**self.parameters, **new}
        return dataclasses.replace(self, **changes)


@dataclasses.dataclass(repr=False)
class MultiPhaseSolution(Solution):
    """The result of a multi-phase solve: a :class:`Solution` over the whole horizon,
    plus one per phase.

    Attributes
    ----------
    phases : list of Solution
        One per phase, on its own nodes in absolute time (``t_initial`` is the
        phase's start, ``t_final`` its end), with its own cost (its running cost's
        quadrature plus its terminal cost), its costate where the method has one, and
        its own verification (the phase re-integrated from its first state with its
        applied control, clipped to its ``u_bounds``).
    phase_times : ndarray, shape (n_phases + 1,)
        The boundaries in s, from 0 to ``t_final``.
    link_errors : list of float
        Per entry of the problem's links, the largest ``|residual|`` at the NLP's
        phase endpoints (states, and applied controls clipped to their bounds).
    t, x, u : ndarray
        The phases' nodes concatenated; every boundary appears twice (the end of one
        phase, then the start of the next), so a jump in the state shows.
    costate : ndarray or None
        The phases' costates concatenated when every phase has one.
    cost : float
        The NLP's objective: the sum of the phases' costs.
    success, status : bool, str
        The solver's, for the one NLP.
    verification : Verification
        The phases' verifications combined: each figure the largest over the phases
        (``cost_reintegrated`` their sum, ``cost_error`` against ``cost``);
        ``passed`` only when every phase passed and every link error is within
        ``verify_tol``.
    stats : dict
        As for one phase (one build, one solve); ``verify_time_s`` covers every phase
        and link. With ``mesh="adaptive"``: ``mesh`` (one mesh dict per phase),
        ``mesh_history`` (one row per solve: ``iteration``, per phase ``meshes``,
        ``max_errors`` and ``switch_residuals``, ``success``, and ``verified`` where
        it was checked), ``mesh_status`` (text) and ``mesh_converged``.
    ocp : MultiPhaseOCP
        The problem; ``problem`` (names, bounds) is the first phase's.

    Notes
    -----
    ``state_at`` and ``control_at`` take absolute times over ``[0, t_final]``; a
    boundary time belongs to the later phase (to the last at ``t_final``).
    """

    phases: list = dataclasses.field(default_factory=list)
    phase_times: np.ndarray = None
    link_errors: list = dataclasses.field(default_factory=list)

    def __repr__(self) -> str:
        return (
            f"MultiPhaseSolution(method={self.method!r}, phases={len(self.phases)}, success={self.success}, "
            f"verified={self.verified}, cost={self.cost:.10g}, t_final={self.t_final:.6g} s, "
            f"max_error={self.max_error():.2e})"
        )


class _Across:
    """A function of absolute time over all phases: each time goes to its phase's
    ``state_at`` or ``control_at`` (the later phase at a boundary)."""

    def __init__(self, phases, times, which):
        self._fns = [getattr(ph, which) for ph in phases]
        self._inner = np.asarray(times[1:-1], dtype=float)

    def point(self, t):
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


# ---------------------------------------------------------------------------------


def solve_phases(mp: MultiPhaseOCP, method: type, guess=None, phase_options=None, **options) -> MultiPhaseSolution:
    """Solve a :class:`MultiPhaseOCP` with a direct method (``methods.solve`` calls this).

    Parameters
    ----------
    mp : MultiPhaseOCP
    method : DirectMethod subclass
    guess : MultiPhaseSolution, list or None
        An earlier solution of a problem with as many phases (each phase's guess
        is its trajectory stretched onto the new duration; a solution of this very
        NLP is also a warm start of its multipliers), or one guess per phase in any
        form ``solve`` accepts for an OCP, as functions of the time since the
        phase's start, or None (straight lines in each phase).
    phase_options : list of dict, optional
        One dict per phase, over ``options`` for that phase: ``nodes``, ``segments``,
        ``mesh``, ... The NLP's solver options (``tol``, ``max_iter``, ``ipopt``,
        ``symbolic``, ``compile``, ``verbose``, ``dual_warm_start``) are the first
        phase's; a phase's ``verify_tol`` also bounds the residual of the links at
        its end.
    **options
        The method's options, for every phase.

    Raises
    ------
    ValueError
        A method that is not direct, ``phase_options`` of the wrong length or not
        dicts, an unknown or invalid option, a bad guess; before any work.
    """
    name = getattr(method, "name", method)
    if not (isinstance(method, type) and issubclass(method, DirectMethod)):
        raise ValueError(
            f"method {name!r} does not solve multi-phase problems (MultiPhaseOCP); use a direct "
            "method: lgl, lg, lgr, cgl, trapezoid, hermite-simpson or multiple-shooting"
        )
    n = mp.n_phases
    if phase_options is None:
        phase_options = [{}] * n
    if (
        not isinstance(phase_options, (list, tuple))
        or len(phase_options) != n
        or not all(isinstance(o, dict) for o in phase_options)
    ):
        raise ValueError(f"`phase_options` must be a list of one dict per phase ({n} phases), got {phase_options!r}")
    methods = [method(**{**options, **o}) for o in phase_options]
    guesses = _phase_guesses(mp, guess)
    if any(m.adaptive for m in methods):
        sol = _solve_adaptive(mp, methods, guesses, guess)
    else:
        sol = _solve_once(mp, methods, guesses, guess)
        if methods[0].opts["verify"]:
            _verify(sol, methods, mp)
    sol.stats["options"] = {k: v for k, v in methods[0].opts.items() if v is not None}
    sol.stats["phase_options"] = [dict(o) for o in phase_options]
    return sol


def _phase_guesses(mp: MultiPhaseOCP, guess) -> list[Guess]:
    if isinstance(guess, MultiPhaseSolution):
        if len(guess.phases) != mp.n_phases:
            raise ValueError(f"`guess` has {len(guess.phases)} phases, the problem {mp.n_phases}")
        return [_stretched(ph, g) for ph, g in zip(mp.phases, guess.phases)]
    if guess is None:
        guess = [None] * mp.n_phases
    if not isinstance(guess, (list, tuple)) or len(guess) != mp.n_phases:
        raise ValueError(
            "`guess` of a MultiPhaseOCP must be a MultiPhaseSolution, a list of one guess per "
            f"phase ({mp.n_phases}), or None"
        )
    return [Guess.from_user(ph, g) for ph, g in zip(mp.phases, guess)]


def _stretched(ph: OCP, sol: Solution) -> Guess:
    """A phase's guess from a phase solution: its trajectory, from its start, on the
    time since the phase's start, stretched onto the new duration."""
    d_old = sol.t_final - sol.t_initial
    d_new = ph.t_final if ph.t_final is not None else min(max(d_old, ph.t_final_bounds[0]), ph.t_final_bounds[1])
    k, t0 = d_old / d_new, sol.t_initial
    return Guess(
        lambda t: sol.state_at(t0 + np.asarray(t, dtype=float) * k),
        lambda t: sol.control_at(t0 + np.asarray(t, dtype=float) * k),
        d_new,
    )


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
    """Verify every phase (:func:`methods.solution.verify` on its own horizon) and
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


def _estimate(m: DirectMethod, mesh: Mesh, ph: Solution):
    """A phase's segment errors (per unit of normalised time for a local scheme, as
    for one phase), its switches (s from its start), their residual on ``mesh``, and
    its duration (s)."""
    errors = segment_errors(ph, mesh, m.opts["verify_integrator"])
    if m.mesh_order is not None:
        errors = errors / mesh.widths
    duration = ph.t_final - ph.t_initial
    switches = [ts - ph.t_initial for ts in switch_times(ph, own_costate=m.smooth_costate)]
    return errors, switches, switch_residual(mesh, switches, duration), duration


def _next_mesh(m: DirectMethod, mesh: Mesh, estimate, target: float, force: bool) -> Mesh:
    """The refined mesh of one phase; ``force``: every segment refined as if its error
    were ten times the target when the estimates alone change nothing."""
    errors, switches, _, duration = estimate

    def step(e):
        return refine(
            mesh, e, target, min_nodes=m.opts["mesh_min_nodes"], max_nodes=m.opts["mesh_max_nodes"], order=m.mesh_order
        )

    refined = step(errors)
    if refined == mesh and force:
        refined = step(np.maximum(errors, 10 * target))
    return place_switches(refined, switches, duration, default_nodes=1 if m.mesh_order is not None else None)


def _solve_adaptive(mp: MultiPhaseOCP, methods, guesses, prior) -> MultiPhaseSolution:
    """``mesh="adaptive"``: the rule of :meth:`DirectMethod._solve_adaptive`, phase by
    phase. After each solve, every adaptive phase's segment errors and switches are
    estimated on its own horizon; a phase within ``mesh_tol`` (and its breaks within
    ``sqrt(10 mesh_tol)`` of its switches) keeps its mesh, the others are refined
    (:func:`methods.mesh.refine`, :func:`methods.mesh.place_switches`), and all are
    re-solved warm-started from the last solution, until every phase is within its
    tolerances and the solution verifies (else the targets tighten tenfold), the
    first phase's ``max_mesh_iterations`` are spent, or no mesh changes."""
    o = methods[0].opts
    t_start = time.perf_counter()
    meshes = []
    for m in methods:
        mesh = getattr(m, "mesh", None)
        if m.adaptive and m.mesh_order is not None:  # local schemes refine interval by interval
            grid = mesh.interval_grid()
            mesh = Mesh(tuple(float(v) for v in grid), (1,) * (grid.size - 1))
        meshes.append(mesh)
    targets = [m.opts["mesh_tol"] for m in methods]
    history, totals, status = [], {"solve_time_s": 0.0, "build_time_s": 0.0, "iterations": 0}, ""
    for it in range(o["max_mesh_iterations"] + 1):
        fixed = [m._on_mesh(mesh) if m.adaptive else m for m, mesh in zip(methods, meshes)]
        sol = _solve_once(mp, fixed, guesses, prior)
        for k in totals:
            totals[k] += max(0, sol.stats.get(k) or 0)
        row = {
            "iteration": it,
            "meshes": [None if mesh is None else mesh.as_dict() for mesh in meshes],
            "success": sol.success,
        }
        history.append(row)
        if not sol.success:
            status = f"stopped: the NLP failed on mesh iteration {it} ({sol.status})"
            break
        estimates = [_estimate(m, mesh, ph) if m.adaptive else None for m, mesh, ph in zip(methods, meshes, sol.phases)]
        row.update(
            max_errors=[None if e is None else float(np.max(e[0])) for e in estimates],
            switch_residuals=[None if e is None else e[2] for e in estimates],
        )
        within = [
            e is None or (float(np.max(e[0])) <= t and e[2] <= math.sqrt(10 * t)) for e, t in zip(estimates, targets)
        ]
        failed = set()
        if all(within):
            check = _verify(sol, methods, mp) if o["verify"] else None
            row["verified"] = None if check is None else bool(check.passed)
            if check is None or check.passed or it == o["max_mesh_iterations"]:
                status = f"converged: every phase within its mesh_tol at iteration {it}" + (
                    ""
                    if check is None or check.passed
                    else "; its solution failed verification, and max_mesh_iterations is spent"
                )
                break
            # Within the estimates but not verified (they restart each segment from the
            # solution's state, so over many segments they can add up past verify_tol):
            # the phases that failed, or all when only a link did, aim tenfold lower.
            failed = {i for i, ph in enumerate(sol.phases) if not ph.verification.passed} or set(range(len(meshes)))
            targets = [t / REFINE_MARGIN if i in failed else t for i, t in enumerate(targets)]
        elif it == o["max_mesh_iterations"]:
            status = (
                f"not converged after {it} refinements (max_mesh_iterations): max error estimates "
                f"{row['max_errors']}, switch residuals {row['switch_residuals']}"
            )
            break
        new = [
            mesh if e is None else _next_mesh(m, mesh, e, t, force=i in failed)
            for i, (m, mesh, e, t) in enumerate(zip(methods, meshes, estimates, targets))
        ]
        if new == meshes:
            status = (
                f"stalled at iteration {it}: the refinement returns the same meshes; max error estimates "
                f"{row['max_errors']}"
            )
            break
        meshes, prior = new, sol
        guesses = [_stretched(ph_ocp, ph) for ph_ocp, ph in zip(mp.phases, sol.phases)]
    if o["verify"] and sol.verification is None:
        _verify(sol, methods, mp)
    sol.stats.update(totals)
    sol.stats.update(
        mesh=[None if mesh is None else mesh.as_dict() for mesh in meshes],
        mesh_history=history,
        mesh_status=status,
        mesh_converged=status.startswith("converged"),
        mesh_time_s=time.perf_counter() - t_start,
    )
    return sol
