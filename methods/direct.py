"""Direct methods: the OCP transcribed into one NLP, built once and solved with IPOPT.

Direct methods subclass :class:`DirectMethod` and implement two hooks:
``_transcribe`` declares variables, constraints and the objective on an
:class:`~methods.nlp.NLPBuilder`; ``_unpack`` turns the optimal values into nodes and
interpolants. The NLP is built once per problem structure (:attr:`OCP.structure_key`)
and option set, then re-solved with new numbers: boundary values and bounds travel
as variable bounds, the fixed final time and the OCP's parameters as NLP parameters.
"""

from __future__ import annotations

import shutil
import time
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from . import ipopt_options, jit
from .base import Method
from .cache import LRUCache
from .guess import Guess
from .mesh import REFINE_MARGIN, Mesh
from .nlp import NLPBuilder, _Built
from .ocp import OCP
from .options import COMMON_OPTIONS, MESH_STEERING, Option
from .mesh_outcome import MeshOutcome
from .refinement import HRule, PhRule, refine_adaptively
from .solution import Solution

__all__ = ["DirectMethod"]


#: The C compiler of ``compile=True``.
JIT_COMPILER = "gcc"
#: Values of the option ``symbolic``.
SYMBOLIC = ("auto", "mx", "sx")
#: ``symbolic="auto"``: solves of a structure's MX build before it is rebuilt as SX.
#: Two, so that a mesh a sweep's neighbour lands on once more (its final mesh, which
#: the next case starts from) is not rebuilt for a solve or two.
AUTO_MX_SOLVES = 2


class DirectMethod(Method):
    """A method that transcribes the OCP into one NLP and solves it with IPOPT.

    Subclasses implement:

    ``_transcribe(b: NLPBuilder) -> layout``
        Declare variables and constraints, add the objective; return anything
        ``_unpack`` needs.
    ``_unpack(b, layout, w, lam_g, tf, p, t0=0.0) -> dict``
        Keys ``t``, ``x``, ``u``, ``state_interpolant``, ``control_interpolant``,
        ``breakpoints`` and optionally ``costate``, in absolute time: the nodes at
        ``t0 + s tf`` (``t0`` the start of a phase, 0 for a single problem). ``p`` is
        this solve's parameter vector: ``b.ocp`` is the problem the NLP was first
        built for, whose parameter values may be stale.

    Every solution of a direct method carries ``extras["nlp_point"]`` (dict: ``key``
    of the built NLP, its solution ``w`` and multipliers ``lam_x``, ``lam_g``, ``lam_p``), which
    a later solve of the same NLP given this solution as ``guess`` starts from, and
    ``stats["dual_warm_start"]`` (whether this solve did) with
    ``stats["dual_warm_start_build_time_s"]`` (the warm-start solver's one-off build).
    """

    options = {
        **COMMON_OPTIONS,
        "ipopt": Option(
            None,
            (dict, type(None)),
            ipopt_options.check,
            "a dict of IPOPT options",
            "extra IPOPT options, passed through",
        ),
        "dual_warm_start": Option.flag(
            True,
            "when the guess is a converged solution of the same NLP (a sweep's "
            "neighbour), start IPOPT from its multipliers too",
        ),
        "compile": Option.flag(
            False,
            "generate C code for the NLP's gradient, Jacobian and Hessian and compile it "
            "with the system C compiler (CasADi's JIT, gcc -O1): faster re-solves after a "
            "build of many seconds, so only for very long sweeps of one structure "
            "(docs/performance.md has the figures)",
        ),
        "symbolic": Option.choice(
            SYMBOLIC,
            "auto",
            'NLP graph: "sx" (one expanded SX graph: cheapest to evaluate, so best for '
            'sweeps that re-solve it), "mx" (SX model functions mapped in an MX graph: '
            'faster to build, slower to solve) or "auto" (MX for a '
            "structure's first two solves, SX from its third: an adaptive mesh's one-off "
            "refinements build fast, the NLP a sweep solves again and again runs fast; "
            "SX at once with compile)",
        ),
    }

    #: IPOPT options of this problem class, under the user's ``ipopt`` option (each
    #: subclass documents why its own differ from IPOPT's defaults).
    ipopt_defaults: ClassVar[dict] = {}

    solve_time_options = Method.solve_time_options | {"dual_warm_start"} | MESH_STEERING

    #: Whether the method's costate estimate converges, so adaptive meshes locate
    #: switches from it (else from :func:`methods.switches.adjoint_costate`).
    smooth_costate: ClassVar[bool] = False
    #: The smallest ``nodes`` of a segment (methods with a mesh).
    min_nodes: ClassVar[int] = 1
    #: The order of a local scheme for the h rule of :func:`methods.mesh.refine`; None
    #: for the pseudospectral ph rule.
    mesh_order: ClassVar[int | None] = None

    #: IPOPT options of a warm start (option ``dual_warm_start``): start from the given
    #: multipliers, push the start only slightly into the bounds, and begin with a
    #: small barrier parameter so the start is not pulled back to the central path.
    warm_start_ipopt: ClassVar[dict] = {
        "warm_start_init_point": "yes",
        "warm_start_bound_push": 1e-6,
        "warm_start_slack_bound_push": 1e-6,
        "warm_start_mult_bound_push": 1e-6,
        "mu_init": 1e-4,
    }

    # Built NLPs, shared across instances so a sweep through solve() builds once.
    _cache: ClassVar[LRUCache] = LRUCache(32)

    @classmethod
    def clear_cache(cls) -> None:
        """Forget every built NLP (and the OCPs' traced CasADi functions), so the next
        solve of any structure builds again: for benchmarks that time a cold build."""
        from .ocp import clear_function_cache

        DirectMethod._cache.clear()
        clear_function_cache()

    def _solver_options(self, graph: str) -> dict:
        """``nlpsol`` options of this method for an NLP built as ``graph`` ("mx" or "sx")."""
        o = self.opts
        ipopt = {
            "tol": o["tol"],
            "max_iter": o["max_iter"],
            "print_level": 5 if o["verbose"] else 0,
            "sb": "yes",
            "hessian_approximation": "exact",
            **self.ipopt_defaults,
        }
        ipopt.update(o["ipopt"] or {})
        return {
            "ipopt": ipopt,
            "print_time": bool(o["verbose"]),
            "expand": graph == "sx",
            "error_on_fail": False,
            "record_time": True,
        }

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        if self.opts.get("mesh") == "auto":
            # One spelling per mode, so equal meshes share one built NLP.
            self.opts["mesh"] = "fixed" if "nodes" in options or "segments" in options else "adaptive"
        if self.opts["compile"] and shutil.which(JIT_COMPILER) is None:
            raise ValueError(f"option `compile` needs the C compiler {JIT_COMPILER!r} on the PATH")
        if "segments" in self.options:
            self.mesh = Mesh.from_options(self.opts["nodes"], self.opts["segments"], self.min_nodes)
            # One spelling per mesh, so equal meshes share one built NLP.
            self.opts["nodes"] = list(self.mesh.nodes) if len(set(self.mesh.nodes)) > 1 else self.mesh.nodes[0]
            equal = np.allclose(self.mesh.widths, 1.0 / self.mesh.segments, rtol=0, atol=1e-15)
            self.opts["segments"] = self.mesh.segments if equal else list(self.mesh.breaks)

    @property
    def adaptive(self) -> bool:
        return self.opts.get("mesh") == "adaptive"

    def _on_mesh(self, mesh: Mesh, cost_judged: bool = False) -> "DirectMethod":
        """This method with the same options on a fixed ``mesh`` (``cost_judged``: the
        adaptive rule judges the cost too, ``mesh_cost_tol``)."""
        opts = {k: v for k, v in self.opts.items() if v is not None}
        opts.update(nodes=list(mesh.nodes), segments=list(mesh.breaks), mesh="fixed")
        if "mesh_tol" in self.options:
            # A mesh judged to mesh_tol needs an NLP solved more tightly than that; one
            # whose cost is judged, more tightly than mesh_cost_tol too: the cost is flat
            # to a free knot's place, and a looser solve leaves the knot where a control
            # is held on a bound too long (bounded double integrator, lgl, at mesh_tol
            # 1e-7: the knots 4e-4 off, the cost 1.8e-8 above J*).
            opts["tol"] = min(opts["tol"], opts["mesh_tol"] / REFINE_MARGIN)
            if cost_judged:
                opts["tol"] = min(opts["tol"], opts["mesh_cost_tol"] / REFINE_MARGIN)
        if "knots" in self.options:
            opts["knots"] = [None if k is None else list(k) for k in mesh.knots] or None
            opts["bound_arcs"] = [list(r) for r in mesh.bound_arcs] or None
            opts["state_arcs"] = [list(r) for r in mesh.state_arcs] or None
        if "control_bounds_between" in self.options and opts.get("control_bounds_between") is None:
            opts["control_bounds_between"] = True
        return type(self)(**opts)

    def _solve_adaptive(self, ocp: OCP, guess: Guess) -> Solution:
        """``mesh="adaptive"``: the loop of :func:`methods.refinement.refine_adaptively`
        with this method's rule (:meth:`_refinement_rule`), from the mesh of ``nodes`` and
        ``segments``, or from the guess's final mesh when the guess is a converged (so
        verified) adaptive solution of this method, a sweep's neighbour (option
        ``mesh_from_guess``): that mesh already resolves a nearby solution, so the
        refinements (and NLP builds) that led to it are skipped."""
        o = self.opts
        t_start = time.perf_counter()
        mesh = self.mesh
        prior = guess.solution
        if (
            o["mesh_from_guess"]
            and prior is not None
            and prior.method == self.name
            and prior.stats.get("mesh_converged")
        ):
            mesh = Mesh.from_dict(prior.stats["mesh"])
        elif self.mesh_order is not None:  # local schemes refine interval by interval
            grid = mesh.interval_grid()
            mesh = Mesh(tuple(float(v) for v in grid), (1,) * (grid.size - 1))
        totals = {"solve_time_s": 0.0, "build_time_s": 0.0, "iterations": 0}

        rule = self._refinement_rule()

        def solve_on(m, g):
            sol = self._on_mesh(m, rule.judges_cost)._solve_nlp(ocp, g)
            for k in totals:
                totals[k] += max(0, sol.stats.get(k) or 0)
            return sol

        sol, outcome, status, history, final = refine_adaptively(
            solve_on,
            self._verify if o["verify"] else None,
            rule,
            mesh,
            guess,
            lambda s: Guess.from_user(ocp, s),
            tol=o["mesh_tol"],
            max_iterations=o["max_mesh_iterations"],
            max_total_nodes=o["mesh_max_total_nodes"],
        )
        converged = outcome is MeshOutcome.CONVERGED
        sol.stats.update(totals)
        # The next case starts from the final mesh with each free knot re-bracketed
        # around where this solve put it.
        handed = final.with_free_knots(final.free) if final.free else final
        sol.stats.update(
            mesh=handed.as_dict(),
            mesh_history=history,
            mesh_status=status,
            mesh_outcome=outcome.value,
            mesh_converged=converged,
            mesh_time_s=time.perf_counter() - t_start,
        )
        return sol

    def _refinement_rule(self):
        """The rule of this method's adaptive mesh (:mod:`methods.refinement`)."""
        o = self.opts
        if self.mesh_order is not None:
            return HRule(order=self.mesh_order, integrator=o["verify_integrator"], own_costate=self.smooth_costate)
        return PhRule(
            min_nodes=o["mesh_min_nodes"],
            max_nodes=o["mesh_max_nodes"],
            integrator=o["verify_integrator"],
            own_costate=self.smooth_costate,
            free_knots=self._free_knots(),
            cost_tol=o["mesh_cost_tol"],
        )

    def _free_knots(self) -> bool:
        """Whether the adaptive loop puts free knots at the switches: unless ``knots`` is
        "fixed" (breaks placed at the estimated switches, the loop of hopstudy 0.4).
        Placed breaks miss their junctions by about the node spacing, and the cost keeps
        that error: from the default mesh, seed-umax15 with lgl 2.6e-7 and cgl 4.9e-8
        above the indirect cost, minimum-time problems 3e-4 to 8e-4 above the minimum
        time, all verified; with free knots and the cost judged (``mesh_cost_tol``)
        -3.8e-11, -2.5e-10 and at most 1.7e-10."""
        return self.opts["knots"] != "fixed"

    def _jit(self) -> dict:
        """CasADi's JIT options for ``compile=True`` (else ``{}``), given to the NLP's
        gradient, Jacobian and Hessian (:meth:`~methods.nlp.NLPBuilder.derivatives`). Sources and
        libraries get unique names in this process's JIT folder (:mod:`methods.jit`,
        removed once the process is dead), and CasADi removes them when their functions
        are freed. (Given to ``nlpsol`` itself, the JIT leaves a source file of the
        objective and constraints in the working folder.)"""
        if not self.opts["compile"]:
            return {}
        return {
            "jit": True,
            "compiler": "shell",
            "jit_cleanup": True,
            "jit_temp_suffix": True,
            "jit_name": "hopstudy_jit",
            "jit_options": {"compiler": JIT_COMPILER, "flags": ["-O1"], "verbose": False, "directory": jit.directory()},
        }

    def _key(self, ocp: OCP) -> tuple:
        return (type(self), self.structure_options, ocp.structure_key)

    def build(self, ocp: OCP) -> _Built:
        """The NLP for this structure and these options, built on first use.

        With ``symbolic="auto"`` the first build is an MX graph; once that has been
        solved :data:`AUTO_MX_SOLVES` times, the structure is rebuilt as SX, which
        replaces it: most NLPs of an adaptive mesh are solved once, and a sweep's NLP
        is solved many times (MX builds faster and solves slower; docs/performance.md
        has the figures).
        """
        key = self._key(ocp)
        graph = self.opts["symbolic"]
        built = self._cache.get(key)
        if built is not None and (graph != "auto" or built.graph == "sx" or built.solves < AUTO_MX_SOLVES):
            return built
        if graph == "auto":
            graph = "sx" if self.opts["compile"] or built is not None else "mx"
        t0 = time.perf_counter()
        b = NLPBuilder(ocp, ca.MX if graph == "mx" else ca.SX)
        layout = self._transcribe(b)
        # CasADi names allow letters, digits and single underscores, not the registry's hyphens.
        solver = ca.nlpsol(
            f"{self.name.replace('-', '_')}_nlp",
            "ipopt",
            b.nlp(),
            {**self._solver_options(graph), **b.derivatives(self._jit())},
        )
        built = _Built(b, solver, layout, time.perf_counter() - t0, ocp, graph)
        self._cache.put(key, built)
        return built

    def _warm_solver(self, built: _Built) -> ca.Function:
        """The same NLP with IPOPT's warm-start options. It reuses the built solver's
        derivative functions, so it costs a fraction of the first build."""
        if built.warm_solver is None:
            cold, options = built.solver, self._solver_options(built.graph)
            opts = {
                **options,
                "ipopt": {**options["ipopt"], **self.warm_start_ipopt},
                "grad_f": cold.get_function("nlp_grad_f"),
                "jac_g": cold.get_function("nlp_jac_g"),
                "hess_lag": cold.get_function("nlp_hess_l"),
            }
            built.warm_solver = ca.nlpsol(f"{cold.name()}_warm", "ipopt", built.builder.nlp(), opts)
        return built.warm_solver

    def _solve(self, ocp: OCP, guess: Guess) -> Solution:
        return self._solve_adaptive(ocp, guess) if self.adaptive else self._solve_nlp(ocp, guess)

    def _solve_nlp(self, ocp: OCP, guess: Guess) -> Solution:
        """One solve of the NLP of this method's mesh."""
        key = self._key(ocp)
        before = self._cache.get(key)
        built = self.build(ocp)
        fresh = built is not before
        built.solves += 1
        b = built.builder
        args = b.numeric(ocp, guess)
        # A converged solution of this very NLP carries its multipliers: a sweep's
        # neighbour is then a warm start of the whole primal-dual point.
        prior = guess.solution.extras.get("nlp_point") if guess.solution is not None else None
        warm = bool(
            self.opts["dual_warm_start"] and prior is not None and prior["key"] == key and guess.solution.success
        )
        solver = built.solver
        if warm:
            t0 = time.perf_counter()
            first_warm = built.warm_solver is None
            solver = self._warm_solver(built)
            warm_build = time.perf_counter() - t0 if first_warm else 0.0
            args.update(x0=np.clip(prior["w"], args["lbx"], args["ubx"]), lam_x0=prior["lam_x"], lam_g0=prior["lam_g"])
        t0 = time.perf_counter()
        res = solver(**args)
        solve_time = time.perf_counter() - t0
        st = solver.stats()
        w = np.asarray(res["x"]).ravel()
        lam_g = np.asarray(res["lam_g"]).ravel()
        tf = float(b.value("tf", w)[0, 0]) if ocp.free_final_time else ocp.t_final
        parts = self._unpack(b, built.layout, w, lam_g, tf, ocp.parameter_vector)
        n_w, n_g = w.size, lam_g.size
        stats = {
            "method": self.name,
            "build_time_s": built.build_time_s if fresh else 0.0,
            "graph": built.graph,
            "dual_warm_start": warm,
            "dual_warm_start_build_time_s": warm_build if warm else 0.0,
            "solve_time_s": solve_time,
            **_solver_times(st),
            # IPOPT leaves iter_count unset when it never started (a bad option, say).
            "iterations": it if 0 <= (it := int(st.get("iter_count", -1))) <= self.opts["max_iter"] else -1,
            "n_variables": n_w,
            "n_constraints": n_g,
        }
        return Solution(
            success=bool(st.get("success", False)),
            status=str(st.get("return_status", "unknown")),
            cost=float(res["f"]),
            t=parts["t"],
            x=parts["x"],
            u=parts["u"],
            t_final=tf,
            costate=parts.get("costate"),
            stats=stats,
            method=self.name,
            ocp=ocp,
            state_interpolant=parts["state_interpolant"],
            control_interpolant=parts["control_interpolant"],
            breakpoints=parts.get("breakpoints"),
            extras={
                **parts.get("extras", {}),
                "nlp_point": {
                    "key": key,
                    "w": w,
                    "lam_x": np.asarray(res["lam_x"]).ravel(),
                    "lam_g": lam_g,
                    # -dJ*/dp of the NLP parameters (methods.sensitivity)
                    "lam_p": np.asarray(res["lam_p"]).ravel(),
                },
            },
        )

    def _transcribe(self, b: NLPBuilder):
        raise NotImplementedError

    def _unpack(self, b: NLPBuilder, layout, w, lam_g, tf, p, t0=0.0) -> dict:
        raise NotImplementedError


def _solver_times(stats: dict) -> dict:
    """The solver's own clock: ``solver_time_s`` (the whole nlpsol call as CasADi
    records it) and ``function_time_s`` (of which in evaluating the NLP's functions),
    so the time outside IPOPT and outside the model functions can be told apart."""
    total = stats.get("t_wall_total")
    funcs = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp_"))
    return {"solver_time_s": float(total) if total is not None else None, "function_time_s": float(funcs)}
