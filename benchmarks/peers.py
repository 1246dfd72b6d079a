"""hopstudy against the peer tools, side by side in one run, every answer verified by hopstudy.

Usage::

    python benchmarks/peers.py [--quick] [--out DIR] [--repeats N] [--intervals N]
                               [--tools NAME,...] [--scenarios NAME,...] [--timeout S]
                               [--python PATH] [--yapss-python PATH]

Each tool solves the same problems: the paper scenarios ``seed-umax15`` (T = 0.5 s,
|u| <= 15 rad/s) and ``seed-T1`` (T = 1 s, |u| <= 6 rad/s), with the same boundary
postures, bounds and initial guess (states on the straight line from x0 to xT, joint
rates constant at (xT - x0)[1:] / T), tolerance 1e-10 where the tool accepts one,
and about 40 intervals (``--intervals``):

==============================  ==========================================================
``hopstudy:<method>``           every direct method at ``nodes = intervals`` (IPOPT, MUMPS)
``hopstudy:lgl/K``, ``lgr/K``   on ``K`` equal segments of ``intervals / K`` nodes (K = 2, 4)
``hopstudy:lgr/adaptive``,      ``mesh="adaptive", mesh_tol=1e-8``: hopstudy's own mesh
``lgl/adaptive``                refinement from the method's default mesh;
                                ``/adaptive@1e-6``: ``mesh_tol=1e-6``
``rockit:MultipleShooting``     ``MultipleShooting(N=intervals, intg="rk")`` (RK4), IPOPT
``rockit:DirectCollocation``    ``DirectCollocation(N=intervals)`` (rockit's default:
                                degree 4, Radau points), IPOPT
``pycollo:Radau``               ``intervals / 4`` mesh sections of 5 nodes, one mesh
                                iteration, IPOPT (pycollo's own settings otherwise)
``dymos:GaussLobatto``          ``num_segments = intervals / 2``, order 3; SLSQP
``dymos:Radau``                 ``num_segments = intervals / 2``, order 3; SLSQP (IPOPT
                                needs pyoptsparse, which is not on PyPI)
``python-control:collocation``  ``solve_ocp(trajectory_method="collocation")`` with
                                ``intervals + 1`` time points, SLSQP (hopstudy's
                                ``python-control`` method)
``yapss:LG``, ``LGR``, ``LGL``  YAPSS 0.2.3, ``intervals`` collocation points; ``/K``
                                (K = 2, 4): ``K`` equal segments of ``intervals / K``;
                                CasADi derivatives (``"auto"``), IPOPT through YAPSS's
                                own binding, YAPSS's defaults otherwise
``mpopt:LGR``, ``LGL``          MPOPT 1.0.2, one polynomial of degree ``intervals``;
                                ``/K``: ``K`` segments of degree ``intervals / K``;
                                MPOPT's defaults otherwise (``midu = 1`` bounds the
                                control at the midpoints between nodes too)
``mpopt:LG``                    the same, LG (recorded: it fails at build)
``mpopt:ph-adaptive``           ``mpopt_ph_adaptive`` (LGR) from 4 segments of degree
                                ``intervals / 4``, ``max_residual=1e-6``, 10 iterations
==============================  ==========================================================

Every answer becomes a ``methods.Solution`` (the tool's nodes, its control as the
tool represents it) and goes through ``methods.verification.verify``, so a fast but wrong
answer shows as ``verified = no`` with the reason. Controls between nodes: rockit's
are piecewise constant; for every pseudospectral tool (hopstudy's, YAPSS, MPOPT,
pycollo, dymos) the control on a segment is the Lagrange polynomial through that
segment's control nodes (YAPSS's LGR and LG have none at the segment's end: the
polynomial is extended to it, as hopstudy's own). YAPSS's LGL adds one unknown per
segment to its derivative matrix (a zero mode), so its nodes are not hopstudy's LGL.
A tool that crashes is a row ``status = error`` with the tool's own exception
message; nothing inside a peer is patched.

MPOPT needs Python >= 3.12. ``--python PATH`` runs it in that interpreter (which
needs only mpopt, CasADi and numpy: the dynamics go to it as a serialized CasADi
function, see ``_mpopt_peer.py``), and its answer comes back to be verified here;
without ``--python``, on an older interpreter its rows are ``skipped`` with that reason.
YAPSS 0.2.3 pins ``casadi <= 3.7.2``: ``--yapss-python PATH`` runs it likewise in
another interpreter (``_yapss_peer.py``; ``python benchmarks/peer_envs.py yapss`` makes
one, once, with its own CasADi), so hopstudy keeps its CasADi; without it YAPSS runs
here. Either peer script runs in this interpreter when no other is given.

Columns: ``build_s`` (problem set-up until the first solve could start; for
hopstudy and rockit, the first call's time outside IPOPT), ``solve_s`` (median wall
time of ``--repeats`` re-solves of the built problem from the same guess, without
verification), ``solver_s`` (the solver's own clock where the tool exposes it),
``ratio`` (``solve_s`` over that of hopstudy's fastest verified method on the same
scenario), ``verify_s`` (hopstudy's verification of the answer), ``call_s``
(hopstudy: median of as many whole ``solve()`` calls with the default verification;
a peer: its ``solve_s``), the tool's reported ``cost``, the re-integrated cost, ``terminal_error``
(re-integrated final state against the tool's own, rad), ``boundary_error`` (against
xT), ``verified`` and ``success`` (the tool's own word). A tool that cannot be
imported, fails or runs past ``--timeout`` is a row that says why.

Each tool runs in its own subprocess (one per package and scenario, one per mesh
refinement), so a crash or a hang costs one row. ``--quick`` (CI): one scenario, 10 intervals, one repeat, the
SLSQP-based tools stopped after 15 iterations, two subprocesses at a time; its
times and answers mean nothing, it shows that every adapter still runs.
Time to accuracy (``DIR/peers_accuracy.csv``, ``.md``): per package, the time to its
best verified answer (the smallest distance from J_ref among its configurations) and
that distance; for hopstudy also its fastest verified answer within 1e-6 and within
1e-8 of J_ref. hopstudy's time is the whole verified ``solve()`` call, a peer's its own
re-solve (hopstudy's verification of it not counted).

Output: ``DIR/peers.csv`` and ``DIR/peers.md`` (default ``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (
    RESULTS,
    ROOT,
    SCENARIOS,
    CpuSteal,
    median_spread,
    problem,  # noqa: E402
    straight_line_guess,
    write_tables,
)
import _peer_protocol as protocol  # noqa: E402

HOPSTUDY_METHODS = ("lgl", "lgr", "lg", "cgl", "trapezoid", "hermite-simpson", "multiple-shooting")
#: Pseudospectral methods also on K equal segments of intervals / K nodes each
#: (``hopstudy:lgl/2``): the same number of nodes, a sparser KKT system.
HOPSTUDY_SEGMENTED = ("lgl/2", "lgr/2", "lgl/4", "lgr/4")
#: hopstudy's own mesh refinement (``mesh="adaptive"``) to ``ADAPTIVE_MESH_TOL``,
#: from the method's default mesh; ``/adaptive@1e-6`` to that ``mesh_tol`` instead
#: (a cheaper refinement, for the time-to-accuracy rows' 1e-6 target).
HOPSTUDY_ADAPTIVE = ("lgr/adaptive", "lgl/adaptive", "lgr/adaptive@1e-6", "lgl/adaptive@1e-6")
ADAPTIVE_MESH_TOL = 1e-8
#: YAPSS's three schemes and MPOPT's two that run, on 1, 2 and 4 equal segments
#: (``yapss:LGR/2``: 2 segments of intervals / 2 collocation points).
SEGMENTS = ("", "/2", "/4")
TOOLS = tuple(f"hopstudy:{m}" for m in HOPSTUDY_METHODS + HOPSTUDY_SEGMENTED + HOPSTUDY_ADAPTIVE) + (
    "rockit:MultipleShooting",
    "rockit:DirectCollocation",
    "pycollo:Radau",
    "dymos:GaussLobatto",
    "dymos:Radau",
    "python-control:collocation",
    *(f"yapss:{s}{k}" for s in ("LG", "LGR", "LGL") for k in SEGMENTS),
    *(f"mpopt:{s}{k}" for s in ("LGR", "LGL") for k in SEGMENTS),
    "mpopt:LG",
    "mpopt:ph-adaptive",
)
#: Repeats are capped for the slow SLSQP-based tools (minutes each otherwise) and
#: for the mesh refinements (a whole loop is one repeat).
MAX_REPEATS = {
    "dymos": 1,
    "python-control": 1,
    "mpopt:ph-adaptive": 1,
    **{f"hopstudy:{m}": 1 for m in HOPSTUDY_ADAPTIVE},
}
#: In --quick mode the SLSQP-based tools stop after this many iterations (CI only
#: shows that the adapters and the verification still run).
QUICK_SLSQP_MAXITER = 15
SLSQP_MAXITER = 3000
TOL = 1e-10
COLUMNS = [
    "scenario",
    "tool",
    "intervals",
    "nodes",
    "build_s",
    "solve_s",
    "solve_min_s",
    "solve_max_s",
    "repeats",
    "solver_s",
    "verify_s",
    "call_s",
    "ratio",
    "iterations",
    "cost",
    "cost_vs_reference",
    "cost_reintegrated",
    "cost_error",
    "terminal_error",
    "boundary_error",
    "verified",
    "success",
    "status",
    "note",
]
#: The reference optimum of each scenario: hopstudy's indirect method (the exact
#: multi-arc boundary-value problem, switching times as unknowns).
REFERENCE_METHOD = "indirect"


# ---------------------------------------------------------------------------------
# Interpolants of a peer's answer, for hopstudy's verification


class PiecewiseLagrange:
    """Piecewise polynomials: on each segment the Lagrange polynomial through that
    segment's nodes (how pseudospectral tools such as pycollo and dymos represent
    states and controls). ``segments`` is a list of ``(t_nodes, values)``; ``ends``
    the segments' right ends in s (default: each one's last node; a Radau or Gauss
    control has no node at its segment's end)."""

    def __init__(self, segments, ends=None):
        from scipy.interpolate import BarycentricInterpolator

        self.ends = np.array([seg[0][-1] for seg in segments] if ends is None else ends, dtype=float)
        self.polys = [BarycentricInterpolator(t, v, axis=0) for t, v in segments]

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.ends, t, side="left"), 0, len(self.polys) - 1)
        out = np.empty((t.size, np.asarray(self.polys[0](t[:1])).reshape(1, -1).shape[1]))
        for j in np.unique(k):
            out[k == j] = np.asarray(self.polys[j](t[k == j])).reshape(-1, out.shape[1])
        return out


class PiecewiseConstant:
    """``u(t) = u_k`` on ``[t_k, t_{k+1})`` (rockit's controls)."""

    def __init__(self, grid, values):
        self.grid, self.values = np.asarray(grid, dtype=float), np.asarray(values, dtype=float)

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.grid, t, side="right") - 1, 0, self.values.shape[0] - 1)
        return self.values[k]


class HermiteState:
    """Cubic Hermite state between grid points with slopes ``f(x, u)`` from each
    interval's own (constant) control: for tools whose states are only known on the
    grid (rockit). Only ``max_state_deviation`` depends on it, not the terminal
    error or the cost."""

    def __init__(self, ocp, grid, x, u_const):
        fns, p = ocp.functions(), ocp.parameter_vector
        self.t, self.x = np.asarray(grid, dtype=float), np.asarray(x, dtype=float)
        n = self.t.size - 1
        f = fns.f.map(n)
        uk = np.asarray(u_const[:n], dtype=float).T
        P = np.repeat(p[:, None], n, axis=1)
        self.f0 = np.asarray(f(self.t[:-1][None, :], self.x[:-1].T, uk, P)).T
        self.f1 = np.asarray(f(self.t[1:][None, :], self.x[1:].T, uk, P)).T

    def __call__(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        h = (self.t[k + 1] - self.t[k])[:, None]
        s = (t - self.t[k])[:, None] / h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        return h00 * self.x[k] + h10 * h * self.f0[k] + h01 * self.x[k + 1] + h11 * h * self.f1[k]


def _segments_from(t, x, u, ends=None):
    """Split node arrays into segments, at repeated times (dymos) or at ``ends``."""
    t = np.asarray(t, dtype=float).ravel()
    if ends is None:
        cuts = np.flatnonzero(np.diff(t) <= 1e-14 * max(1.0, t[-1])) + 1
        bounds = np.concatenate([[0], cuts, [t.size]])
        segs = [(a, b) for a, b in zip(bounds[:-1], bounds[1:])]
    else:
        segs = ends
    return [(t[a:b], x[a:b]) for a, b in segs], [(t[a:b], u[a:b]) for a, b in segs]


def peer_solution(ocp, name, t, x, u, cost, success, status, state_fn, control_fn, breakpoints):
    """A ``methods.Solution`` from a peer's nodes and interpolants (for ``verify``)."""
    from methods import Solution

    t = np.asarray(t, dtype=float).ravel()
    keep = np.concatenate([[True], np.diff(t) > 1e-14 * max(1.0, t[-1])])
    return Solution(
        success=bool(success),
        status=str(status),
        cost=float(cost),
        t=t[keep],
        x=np.asarray(x, dtype=float)[keep],
        u=np.asarray(u, dtype=float)[keep],
        t_final=float(t[-1]),
        costate=None,
        stats={},
        method=name,
        ocp=ocp,
        state_interpolant=state_fn,
        control_interpolant=control_fn,
        breakpoints=np.asarray(breakpoints, dtype=float),
    )


# ---------------------------------------------------------------------------------
# The tools. Each returns (timing dict, Solution).


def run_hopstudy(method, sc, ocp, intervals, repeats):
    from methods import clear_build_cache, get_method
    from methods.direct import AUTO_MX_SOLVES

    guess = straight_line_guess(sc)
    method, _, k = method.partition("/")
    if k.startswith("adaptive"):
        mesh = {"mesh": "adaptive", "mesh_tol": float(k.partition("@")[2] or ADAPTIVE_MESH_TOL)}
    else:
        segments = int(k) if k else 1
        mesh = {"nodes": intervals // segments, "segments": segments} if k else {"nodes": intervals}
    m = get_method(method)(**mesh, tol=TOL, verify=False)
    clear_build_cache()  # the first call pays the build, whatever ran before in this process
    first = time.perf_counter()
    sol = m.solve(ocp, guess=guess)
    first = time.perf_counter() - first
    build = sol.stats.get("build_time_s", 0.0)
    # symbolic="auto" builds each structure as MX and rebuilds it as SX for its third
    # solve: solve until every NLP (an adaptive mesh's too) is on that final graph, so
    # the timed calls below reuse their builds, as the table says.
    for _ in range(AUTO_MX_SOLVES):
        m.solve(ocp, guess=guess)
    times, solver = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        s = m.solve(ocp, guess=guess)
        times.append(time.perf_counter() - t0)
        solver.append(s.stats.get("solver_time_s"))
    # The whole verified call a user makes (the default verification, CVODES), on
    # the NLPs built above.
    checked = get_method(method)(**mesh, tol=TOL)
    calls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        checked.solve(ocp, guess=guess)
        calls.append(time.perf_counter() - t0)
    note = ", ".join(f"{a}={b}" for a, b in mesh.items()) + "; IPOPT via CasADi"
    if k.startswith("adaptive"):
        note += f"; {sol.stats.get('mesh_status')}; solve_s is the whole refinement"
    return {
        "build_s": build,
        "first_call_s": first,
        "times": times,
        "call_s": median_spread(calls)[0],
        "solver_s": median_spread(solver)[0],
        "iterations": sol.stats.get("iterations"),
        "nodes": sol.t.size,
        "note": note,
    }, sol


def run_rockit(kind, sc, ocp, intervals, repeats):
    import casadi as ca
    from rockit import DirectCollocation, MultipleShooting, Ocp

    fns = ocp.functions()
    P = ca.DM(ocp.parameter_vector)
    t_start = time.perf_counter()
    o = Ocp(T=float(sc.T))
    x, u = o.state(3), o.control(2)
    o.set_der(x, fns.f(0, x, u, P))  # the dynamics do not depend on t
    o.subject_to(o.at_t0(x) == sc.x0)
    o.subject_to(o.at_tf(x) == sc.xT)
    o.subject_to(-sc.u_max <= (u <= sc.u_max))
    o.add_objective(o.integral(u[0] ** 2 + u[1] ** 2))
    o.set_initial(x, ca.DM(sc.x0) + ca.DM(sc.xT - sc.x0) * o.t / sc.T)
    o.set_initial(u, ca.DM((sc.xT - sc.x0)[1:] / sc.T))
    o.solver(
        "ipopt",
        {
            "expand": True,
            "print_time": False,
            "record_time": True,
            "ipopt.tol": TOL,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
        },
    )
    o.method(MultipleShooting(N=intervals, intg="rk") if kind == "MultipleShooting" else DirectCollocation(N=intervals))
    try:
        sol = o.solve()
    except RuntimeError:  # rockit raises when IPOPT does not succeed
        sol = o.non_converged_solution
    first = time.perf_counter() - t_start
    st = sol.stats
    build = first - float(st.get("t_wall_total", 0.0))
    times, solver = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        try:
            s = o.solve()
        except RuntimeError:
            s = o.non_converged_solution
        times.append(time.perf_counter() - t0)
        solver.append(s.stats.get("t_wall_total"))
    tg, xs = sol.sample(x, grid="control")
    _, us = sol.sample(u, grid="control")
    xs, us = np.asarray(xs), np.asarray(us)
    cost = float(sol.value(o.objective))
    if kind == "DirectCollocation":
        # The state is rockit's collocation polynomial on each interval: through the
        # interval's start and its collocation roots.
        tr, xr = sol.sample(x, grid="integrator_roots")
        tr, xr = np.asarray(tr, dtype=float).ravel(), np.asarray(xr, dtype=float).reshape(-1, 3)
        d = tr.size // intervals
        state = PiecewiseLagrange(
            [
                (np.concatenate([[tg[k]], tr[k * d : (k + 1) * d]]), np.vstack([xs[k], xr[k * d : (k + 1) * d]]))
                for k in range(intervals)
            ]
        )
    else:
        state = HermiteState(ocp, tg, xs, us)
    ps = peer_solution(
        ocp,
        f"rockit:{kind}",
        tg,
        xs,
        us,
        cost,
        st.get("success", False),
        st.get("return_status", ""),
        state,
        PiecewiseConstant(tg, us),
        tg,
    )
    note = (
        "MultipleShooting(N=%d, intg='rk')" % intervals
        if kind == "MultipleShooting"
        else "DirectCollocation(N=%d) (degree 4, radau)" % intervals
    )
    return {
        "build_s": build,
        "first_call_s": first,
        "times": times,
        "solver_s": median_spread(solver)[0],
        "iterations": st.get("iter_count"),
        "nodes": tg.size,
        "note": note,
    }, ps


def sx_to_sympy(fn, inputs):
    """The outputs of a CasADi SX function as sympy expressions."""
    import sympy as sp

    ops = {
        **protocol.ARITHMETIC,
        "atan2": sp.atan2,
        "sin": sp.sin,
        "cos": sp.cos,
        "tan": sp.tan,
        "sqrt": sp.sqrt,
        "exp": sp.exp,
        "log": sp.log,
        "fabs": sp.Abs,
    }
    return protocol.replay(protocol.tape(fn), inputs, ops, constant=lambda v: sp.Float(v, 17))


def hopper_rhs(ocp):
    """``F(x, u) -> dx/dt`` (rad/s): the flight dynamics as a CasADi SX function of
    the states and controls alone, the form every peer takes them in."""
    import casadi as ca

    xs, us = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    return ca.Function("F", [xs, us], [ocp.functions().f(0, xs, us, ocp.parameter_vector)])


def run_pycollo(sc, ocp, intervals, repeats):
    import pycollo
    import sympy as sp

    t_start = time.perf_counter()
    F = hopper_rhs(ocp)
    X, U = sp.symbols("th1 th12 th23"), sp.symbols("u1 u2")
    rhs = sx_to_sympy(F, [X, U])[0]
    prob = pycollo.OptimalControlProblem(name="hopper")
    ph = prob.new_phase(name="flight")
    ph.state_variables, ph.control_variables = list(X), list(U)
    ph.state_equations = {X[i]: rhs[i] for i in range(3)}
    ph.integrand_functions = [U[0] ** 2 + U[1] ** 2]
    prob.objective_function = ph.integral_variables[0]
    ph.bounds.initial_time, ph.bounds.final_time = 0.0, float(sc.T)
    # pycollo requires finite state bounds; these never bind (2 pi around the postures).
    ph.bounds.state_variables = {X[i]: [-2 * np.pi, 2 * np.pi] for i in range(3)}
    ph.bounds.control_variables = {U[i]: [-sc.u_max, sc.u_max] for i in range(2)}
    ph.bounds.integral_variables = [[0.0, 1e4]]
    ph.bounds.initial_state_constraints = {X[i]: float(sc.x0[i]) for i in range(3)}
    ph.bounds.final_state_constraints = {X[i]: float(sc.xT[i]) for i in range(3)}
    u_line = (sc.xT - sc.x0)[1:] / sc.T
    ph.guess.time = np.array([0.0, sc.T])
    ph.guess.state_variables = np.array([sc.x0, sc.xT]).T
    ph.guess.control_variables = np.array([u_line, u_line]).T
    ph.guess.integral_variables = np.array([float(u_line @ u_line * sc.T)])
    n_sec_nodes = 5
    ph.mesh.number_mesh_sections = max(1, intervals // (n_sec_nodes - 1))
    ph.mesh.number_mesh_section_nodes = n_sec_nodes
    s = prob.settings
    s.nlp_tolerance, s.max_mesh_iterations = TOL, 1
    s.console_out_progress = s.display_mesh_refinement_info = s.display_mesh_result_info = False
    s.quadrature_method = "radau"
    prob.initialise()
    prob.solve()
    first = time.perf_counter() - t_start
    it = prob._backend.mesh_iterations[-1]
    build = first - float(it._time_solve)
    st = prob._backend.nlp_solver.stats()
    times = []
    for _ in range(repeats):
        # The re-solve pycollo's backend offers: the same NLP call from the same guess.
        t0 = time.perf_counter()
        prob._backend.solve_nlp()
        times.append(time.perf_counter() - t0)
    sol = prob.solution
    t = np.asarray(sol._time_[0], dtype=float)
    x = np.asarray(sol.state[0], dtype=float).T
    u = np.asarray(sol.control[0], dtype=float).T
    step = n_sec_nodes - 1
    ends = [(a, a + step + 1) for a in range(0, t.size - 1, step)]
    xseg, useg = _segments_from(t, x, u, ends)
    ps = peer_solution(
        ocp,
        "pycollo:Radau",
        t,
        x,
        u,
        float(sol.objective),
        st.get("success", False),
        st.get("return_status", ""),
        PiecewiseLagrange(xseg),
        PiecewiseLagrange(useg),
        [seg[0][0] for seg in xseg] + [t[-1]],
    )
    return {
        "build_s": build,
        "first_call_s": first,
        "times": times,
        "solver_s": None,
        "iterations": st.get("iter_count"),
        "nodes": t.size,
        "note": f"{ph.mesh.number_mesh_sections} sections x {n_sec_nodes} nodes, radau; "
        "solve_s: pycollo's NLP call only (its post-processing excluded)",
    }, ps


def _dymos_ode(ocp):
    """An OpenMDAO component for the hopper ODE, values and sparse partials from
    hopstudy's CasADi functions, evaluated at all nodes in one mapped call."""
    import casadi as ca
    import openmdao.api as om

    xs, us = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    xd = ocp.functions().f(0, xs, us, ocp.parameter_vector)
    L = us[0] ** 2 + us[1] ** 2
    F = ca.Function("F", [xs, us], [xd, L, ca.jacobian(xd, xs), ca.jacobian(xd, us), ca.jacobian(L, us)])

    def block_pattern(nn, rows, cols):
        i = np.arange(nn)[:, None, None]
        r = i * rows + np.arange(rows)[None, :, None] + 0 * np.arange(cols)[None, None, :]
        c = i * cols + 0 * np.arange(rows)[None, :, None] + np.arange(cols)[None, None, :]
        return r.ravel(), c.ravel()

    class HopperODE(om.ExplicitComponent):
        def initialize(self):
            self.options.declare("num_nodes", types=int)

        def setup(self):
            nn = self.options["num_nodes"]
            self._F = F.map(nn)
            self.add_input("x", shape=(nn, 3), units="rad")
            self.add_input("u", shape=(nn, 2), units="rad/s")
            self.add_output("xdot", shape=(nn, 3), units="rad/s")
            self.add_output("Ldot", shape=(nn,), units="rad**2/s**2")
            for of, wrt, rows, cols in (("xdot", "x", 3, 3), ("xdot", "u", 3, 2), ("Ldot", "u", 1, 2)):
                r, c = block_pattern(nn, rows, cols)
                self.declare_partials(of, wrt, rows=r, cols=c)

        def _eval(self, inputs):
            return [np.asarray(v) for v in self._F(inputs["x"].T, inputs["u"].T)]

        def compute(self, inputs, outputs):
            xdot, Ldot, *_ = self._eval(inputs)
            outputs["xdot"], outputs["Ldot"] = xdot.T, Ldot.ravel()

        def compute_partials(self, inputs, J):
            nn = self.options["num_nodes"]
            _, _, jx, ju, jl = self._eval(inputs)
            # A mapped Jacobian is (rows, nn * cols): node k's block is columns k*cols..
            J["xdot", "x"] = jx.reshape(3, nn, 3).transpose(1, 0, 2).ravel()
            J["xdot", "u"] = ju.reshape(3, nn, 2).transpose(1, 0, 2).ravel()
            J["Ldot", "u"] = jl.reshape(1, nn, 2).transpose(1, 0, 2).ravel()

    return HopperODE


def run_dymos(kind, sc, ocp, intervals, repeats):
    import dymos as dm
    import openmdao.api as om

    t_start = time.perf_counter()
    segments = max(1, intervals // 2)
    tx = (
        dm.GaussLobatto(num_segments=segments, order=3)
        if kind == "GaussLobatto"
        else dm.Radau(num_segments=segments, order=3)
    )
    p = om.Problem(reports=False)
    traj = dm.Trajectory()
    phase = dm.Phase(ode_class=_dymos_ode(ocp), transcription=tx)
    traj.add_phase("phase0", phase)
    p.model.add_subsystem("traj", traj)
    phase.set_time_options(fix_initial=True, fix_duration=True, units="s")
    phase.add_state("x", rate_source="xdot", shape=(3,), fix_initial=True, fix_final=True, units="rad")
    phase.add_state("J", rate_source="Ldot", fix_initial=True, units="rad**2/s")
    phase.add_control(
        "u", shape=(2,), lower=-sc.u_max, upper=sc.u_max, continuity=True, rate_continuity=False, units="rad/s"
    )
    phase.add_objective("J", loc="final")
    p.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=TOL, maxiter=SLSQP_MAXITER, disp=False)
    p.driver.declare_coloring()
    p.setup()
    u_line = (sc.xT - sc.x0)[1:] / sc.T

    def initial_values():
        phase.set_time_val(initial=0.0, duration=float(sc.T))
        phase.set_state_val("x", [sc.x0, sc.xT])
        phase.set_state_val("J", [0.0, float(u_line @ u_line * sc.T)])
        phase.set_control_val("u", [u_line, u_line])

    initial_values()
    p.final_setup()
    build = time.perf_counter() - t_start
    times = []
    for _ in range(max(1, repeats)):
        initial_values()
        t0 = time.perf_counter()
        p.run_driver()
        times.append(time.perf_counter() - t0)
    res = p.driver.result
    t = p.get_val("traj.phase0.timeseries.time").ravel()
    x = np.asarray(p.get_val("traj.phase0.timeseries.x")).reshape(t.size, 3)
    u = np.asarray(p.get_val("traj.phase0.timeseries.u")).reshape(t.size, 2)
    J = float(np.asarray(p.get_val("traj.phase0.timeseries.J")).ravel()[-1])
    xseg, useg = _segments_from(t, x, u)
    ps = peer_solution(
        ocp,
        f"dymos:{kind}",
        t,
        x,
        u,
        J,
        bool(res.success),
        str(res.exit_status),
        PiecewiseLagrange(xseg),
        PiecewiseLagrange(useg),
        [seg[0][0] for seg in xseg] + [t[-1]],
    )
    return {
        "build_s": build,
        "first_call_s": build + times[0],
        "times": times,
        "solver_s": None,
        "iterations": int(res.iter_count),
        "nodes": int(np.unique(t).size),
        "note": f"{type(tx).__name__}(num_segments={segments}, order=3), ScipyOptimizeDriver SLSQP "
        "(pyoptsparse, for IPOPT, is not on PyPI); first solve includes the coloring",
    }, ps


def run_python_control(sc, ocp, intervals, repeats):
    from methods import get_method

    guess = straight_line_guess(sc)
    m = get_method("python-control")(nodes=intervals, tol=TOL, max_iter=SLSQP_MAXITER, verify=False)
    times, sol = [], None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        sol = m.solve(ocp, guess=guess)
        times.append(time.perf_counter() - t0)
    return {
        "build_s": sol.stats.get("build_time_s"),
        "first_call_s": times[0],
        "times": times,
        "solver_s": None,
        "iterations": sol.stats.get("iterations"),
        "nodes": sol.t.size,
        "note": f"hopstudy's python-control method, {intervals + 1} time points, SLSQP ftol={TOL:g}",
    }, sol


def _scheme_and_segments(kind):
    """``"LGR/2"`` -> ``("LGR", 2)``; no ``/K`` is one segment."""
    scheme, _, k = kind.partition("/")
    return scheme, int(k) if k else 1


class PeerError(RuntimeError):
    """A peer script that failed, in its own interpreter or in this one: its own message."""


class PeerSkipped(RuntimeError):
    """A peer this interpreter cannot run (the reason is the message)."""


#: Per package, the interpreter its peer script ``_<package>_peer.py`` runs in
#: (``--python`` for MPOPT, ``--yapss-python`` for YAPSS); a package not here runs
#: its script in this interpreter.
PEER_PYTHON: dict[str, str] = {}
#: The command-line option that names each package's interpreter.
PEER_PYTHON_OPTIONS = {"mpopt": "--python", "yapss": "--yapss-python"}
#: A run's --timeout, for a peer's own interpreter too (s).
PEER_TIMEOUT_S = 1800.0


def peer_answer(package, pr) -> dict:
    """The raw answer of ``_<package>_peer.py`` to the problem ``pr``: in the
    package's interpreter (:data:`PEER_PYTHON`) as a subprocess, JSON both ways,
    else in this one. Its failure raises :class:`PeerError` with its message
    (``ImportError`` when the package is not installed there)."""
    python = PEER_PYTHON.get(package)
    if python:
        script = Path(__file__).resolve().parent / f"_{package}_peer.py"
        proc = subprocess.run(
            [python, str(script)], input=json.dumps(pr), capture_output=True, text=True, timeout=PEER_TIMEOUT_S
        )
        if proc.returncode != 0 or not proc.stdout.strip():
            raise PeerError(
                f"{python} exited with {proc.returncode}: {(proc.stderr.strip().splitlines() or [''])[-1][:200]}"
            )
        ans = json.loads(proc.stdout)
    else:
        ans = protocol.answer(importlib.import_module(f"_{package}_peer").solve, pr)
    if "error" in ans:
        if ans["error"].startswith("ModuleNotFoundError"):
            raise ImportError(ans["error"] + (f" in {python}" if python else ""))
        raise PeerError(ans["error"])
    return ans


def run_yapss(kind, sc, ocp, intervals, repeats):
    scheme, K = _scheme_and_segments(kind)
    n = intervals // K
    pr = {
        "F": protocol.tape(hopper_rhs(ocp)),
        "x0": list(map(float, sc.x0)),
        "xT": list(map(float, sc.xT)),
        "T": float(sc.T),
        "u_max": float(sc.u_max),
        "scheme": scheme,
        "segments": K,
        "points": n,
        "tol": TOL,
        "repeats": repeats,
    }
    ans = peer_answer("yapss", pr)
    t, x, tc, uc = (np.asarray(ans[k], dtype=float) for k in ("t", "x", "t_c", "u_c"))
    # Each segment's support points (YAPSS's layout): LGL shares the segment ends; LGR
    # collocates the start, not the end; LG neither (its end state comes by quadrature).
    stride, count = {"LGL": (n - 1, n), "LGR": (n, n + 1), "LG": (n + 1, n + 1)}[scheme]
    x_seg = [(t[k * stride : k * stride + count], x[k * stride : k * stride + count]) for k in range(K)]
    mc = n - 1 if scheme == "LGL" else n
    u_seg = [(tc[k * mc : k * mc + n], uc[k * mc : k * mc + n]) for k in range(K)]
    breaks = np.linspace(0.0, float(sc.T), K + 1)
    control = PiecewiseLagrange(u_seg, ends=breaks[1:])
    u = control(t)
    own = np.isin(t, tc)  # where a state node is a control node, the tool's own value
    u[own] = uc[np.searchsorted(tc, t[own])]
    ps = peer_solution(
        ocp,
        f"yapss:{kind}",
        t,
        x,
        u,
        ans["cost"],
        ans["ipopt_status"] == 0,
        ans["message"],
        PiecewiseLagrange(x_seg),
        control,
        breaks,
    )
    return {
        "build_s": None,
        "first_call_s": ans["first_s"],
        "times": ans["times"],
        "solver_s": None,
        "iterations": None,
        "nodes": t.size,
        "note": f"{scheme.lower()}, {K} x {n} collocation points, derivatives 'auto' (CasADi), IPOPT "
        "through YAPSS's own binding; solve_s includes the NLP build, which every solve() repeats; "
        f"YAPSS {ans['yapss']}, Python {ans['python']}, CasADi {ans['casadi']}",
    }, ps


#: MPOPT's ph-adaptive refinement: its residual target and iterations (its own
#: measure, a relative state residual at Gauss quadrature points).
MPOPT_MAX_RESIDUAL, MPOPT_MAX_ITER = 1e-6, 10


def run_mpopt(kind, sc, ocp, intervals, repeats):
    adaptive = {"max_residual": MPOPT_MAX_RESIDUAL, "max_iter": MPOPT_MAX_ITER} if kind == "ph-adaptive" else None
    scheme, K = _scheme_and_segments("LGR/4" if adaptive else kind)  # the refinement starts from LGR 4 x n/4
    pr = {
        "F": hopper_rhs(ocp).serialize(),
        "x0": list(map(float, sc.x0)),
        "xT": list(map(float, sc.xT)),
        "T": float(sc.T),
        "u_max": float(sc.u_max),
        "scheme": scheme,
        "segments": K,
        "degree": intervals // K,
        "tol": TOL,
        "repeats": repeats,
        "adaptive": adaptive,
    }
    if "mpopt" not in PEER_PYTHON and sys.version_info < (3, 12):
        raise PeerSkipped(
            f"MPOPT needs Python >= 3.12, this is {sys.version.split()[0]}: "
            "pass --python PATH to an interpreter with mpopt"
        )
    ans = peer_answer("mpopt", pr)
    t, x, u = (np.asarray(ans[k], dtype=float) for k in ("t", "x", "u"))
    # MPOPT's layout: segment j holds degree_j + 1 nodes and shares its ends with its
    # neighbours; states and controls are the Lagrange polynomials through them.
    starts = np.concatenate([[0], np.cumsum(ans["degrees"])])
    ends = [(a, b + 1) for a, b in zip(starts[:-1], starts[1:])]
    x_seg, u_seg = _segments_from(t, x, u, ends)
    ps = peer_solution(
        ocp,
        f"mpopt:{kind}",
        t,
        x,
        u,
        ans["cost"],
        ans["success"],
        ans["status"],
        PiecewiseLagrange(x_seg),
        PiecewiseLagrange(u_seg),
        t[starts],
    )
    mesh = (
        f"{len(ans['degrees'])} segments of degrees {ans['degrees']}" if adaptive else f"{K} x degree {intervals // K}"
    )
    note = (
        f"{scheme}, {mesh}, MPOPT's defaults (control bounds also at the midpoints, midu = 1); "
        f"Python {ans['python']}, CasADi {ans['casadi']}"
    )
    if adaptive:
        note = (
            f"mpopt_ph_adaptive from 4 x degree {intervals // 4}, max_residual {MPOPT_MAX_RESIDUAL:g}, "
            f"max_iter {MPOPT_MAX_ITER}; solve_s is the whole refinement; " + note
        )
    return {
        "build_s": ans["build_s"],
        "first_call_s": None,
        "times": ans["times"],
        "solver_s": ans["solver_s"],
        "iterations": ans["iterations"],
        "nodes": int(np.unique(t).size),
        "note": note,
    }, ps


def run_tool(tool, sc_name, intervals, repeats):
    """One tool on one scenario: a row (never raises)."""
    from methods.verification import verify

    row = {"scenario": sc_name, "tool": tool, "intervals": intervals}
    package, _, kind = tool.partition(":")
    repeats = min(repeats, MAX_REPEATS.get(tool, MAX_REPEATS.get(package, repeats)))
    try:
        sc, ocp = problem(sc_name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if package == "hopstudy":
                timing, sol = run_hopstudy(kind, sc, ocp, intervals, repeats)
            elif package == "rockit":
                timing, sol = run_rockit(kind, sc, ocp, intervals, repeats)
            elif package == "pycollo":
                timing, sol = run_pycollo(sc, ocp, intervals, repeats)
            elif package == "dymos":
                timing, sol = run_dymos(kind, sc, ocp, intervals, repeats)
            elif package == "python-control":
                timing, sol = run_python_control(sc, ocp, intervals, repeats)
            elif package == "yapss":
                timing, sol = run_yapss(kind, sc, ocp, intervals, repeats)
            elif package == "mpopt":
                timing, sol = run_mpopt(kind, sc, ocp, intervals, repeats)
            else:
                raise ValueError(f"unknown tool {tool!r}; tools: {list(TOOLS)}")
    except ImportError as exc:
        row.update(status="not installed", note=f"not installed: {exc} (pip install '.[peers]')")
        return row
    except PeerSkipped as exc:
        row.update(status="skipped", note=str(exc))
        return row
    except PeerError as exc:  # the peer's own message, from its interpreter
        row.update(status="error", note=str(exc)[:300])
        return row
    except Exception as exc:  # a peer failing is a result, not a crash
        row.update(status="error", note=f"{type(exc).__name__}: {exc}"[:300], traceback=traceback.format_exc(limit=3))
        return row
    med, lo, hi = median_spread(timing["times"])
    row.update(
        build_s=timing["build_s"],
        first_call_s=timing["first_call_s"],
        solve_s=med,
        solve_min_s=lo,
        solve_max_s=hi,
        repeats=len(timing["times"]),
        solver_s=timing["solver_s"],
        iterations=timing["iterations"],
        nodes=timing["nodes"],
        note=timing["note"],
        cost=float(sol.cost),
        success=bool(sol.success),
        status=sol.status,
    )
    try:
        t0 = time.perf_counter()
        v = verify(sol)
        row["verify_s"] = time.perf_counter() - t0
        # hopstudy's call verifies itself; a peer's answer is its own call, verified here.
        row["call_s"] = timing.get("call_s", med)
        row.update(
            cost_reintegrated=v.cost_reintegrated,
            cost_error=v.cost_error,
            terminal_error=v.terminal_error,
            boundary_error=v.boundary_error,
            max_state_deviation=v.max_state_deviation,
            verified=bool(sol.success and v.passed),
            verification=v.message,
        )
        if v.reintegration != "cvodes":  # a control CVODES could not be fed exactly
            row["note"] += f"; re-integrated by {v.reintegration}"
        if not v.passed:
            row["note"] += f"; verification {v.message}"
    except Exception as exc:
        row.update(verified=False, verification=f"verification raised {type(exc).__name__}: {exc}")
        row["note"] += "; " + row["verification"]
    return row


# ---------------------------------------------------------------------------------
# The driver: one subprocess per package and scenario.


def _reference_cost(sc_name):
    """The scenario's reference optimum (None if it does not verify)."""
    from methods import solve

    _, ocp = problem(sc_name)
    ref = solve(ocp, method=REFERENCE_METHOD)
    return float(ref.cost) if ref.verified else None


#: Issue 6's accuracy condition on the timed lgl/lgr rows: cost within this of J_ref.
TARGET_COST_REL = 1e-6


def _target_line(rows, sc_name, ref) -> str:
    """Issue 6's solve-time target read off this run: the fastest lgl or lgr row (any
    mesh of ``intervals`` nodes) that is verified and within ``TARGET_COST_REL`` of
    the reference cost, against the fastest verified peer and rockit's
    DirectCollocation."""
    mine = [
        r
        for r in rows
        if r["scenario"] == sc_name
        and r.get("solve_s")
        and r.get("verified")
        and r["tool"].split(":")[1].split("/")[0] in ("lgl", "lgr")
        and (r.get("cost_vs_reference") or math.inf) <= TARGET_COST_REL
    ]
    peers = [
        r
        for r in rows
        if r["scenario"] == sc_name and r.get("solve_s") and r.get("verified") and not r["tool"].startswith("hopstudy:")
    ]
    dc = next(
        (r for r in rows if r["scenario"] == sc_name and r["tool"] == "rockit:DirectCollocation" and r.get("solve_s")),
        None,
    )
    if not mine:
        return f"{sc_name}: no lgl/lgr row is verified and within {TARGET_COST_REL:g} of the reference cost."
    best = min(mine, key=lambda r: r["solve_s"])
    text = (
        f"{sc_name}: fastest lgl/lgr row verified and within {TARGET_COST_REL:g} of J_ref is {best['tool']} "
        f"at {best['solve_s'] * 1e3:.1f} ms"
    )
    if ref is not None:
        text += f" (cost {best['cost_vs_reference']:.1e} from J_ref = {ref:.10g})"
    if peers:
        fp = min(peers, key=lambda r: r["solve_s"])
        text += (
            f"; fastest verified peer {fp['tool']} {fp['solve_s'] * 1e3:.1f} ms "
            f"(ratio {best['solve_s'] / fp['solve_s']:.2f}, target <= 0.2)"
        )
    if dc:
        text += (
            f"; rockit:DirectCollocation {dc['solve_s'] * 1e3:.1f} ms "
            f"(ratio {best['solve_s'] / dc['solve_s']:.2f}, target <= 0.1)"
        )
    return text + "."


#: The accuracies of the time-to-accuracy rows (issue 15): |J - J_ref| / J_ref.
ACCURACY_TARGETS = (1e-6, 1e-8)
ACCURACY_COLUMNS = ["scenario", "package", "answer", "tool", "time_s", "cost_vs_reference", "nodes", "verify_s"]


def _answer_time(r) -> float | None:
    """The time a row's answer costs: hopstudy's whole verified ``solve()`` call
    (``call_s``); a peer's own re-solve (``solve_s``; hopstudy's verification of it,
    ``verify_s``, is not counted)."""
    return r.get("call_s") if r["tool"].startswith("hopstudy:") else r.get("solve_s")


def time_to_accuracy(rows, sc_name) -> list[dict]:
    """Per package, its best verified answer (the smallest ``cost_vs_reference``, the
    faster of equals) and the time to it; for hopstudy also the fastest verified
    answer within each of :data:`ACCURACY_TARGETS`. A package with no verified answer
    is a row that says so."""
    out = []
    here = [r for r in rows if r["scenario"] == sc_name]
    for package in dict.fromkeys(r["tool"].split(":")[0] for r in here):
        ok = [
            r
            for r in here
            if r["tool"].split(":")[0] == package
            and r.get("verified")
            and r.get("cost_vs_reference") is not None
            and _answer_time(r)
        ]
        picks = [("best verified", min(ok, key=lambda r: (r["cost_vs_reference"], _answer_time(r))) if ok else None)]
        if package == "hopstudy":
            for target in ACCURACY_TARGETS:
                within = [r for r in ok if r["cost_vs_reference"] <= target]
                picks.append((f"fastest verified within {target:g}", min(within, key=_answer_time) if within else None))
        for answer, r in picks:
            row = {"scenario": sc_name, "package": package, "answer": answer}
            if r is None:
                row["tool"] = "none verified"
            else:
                row.update(
                    tool=r["tool"],
                    time_s=_answer_time(r),
                    cost_vs_reference=r["cost_vs_reference"],
                    nodes=r.get("nodes"),
                    verify_s=r.get("verify_s"),
                )
            out.append(row)
    return out


def _accuracy_target_line(acc, sc_name) -> str:
    """Issue 15's target read off this run: hopstudy's fastest verified answer within
    1e-6 of J_ref (its whole call) against the fastest verified peer's answer."""
    mine = next(
        (
            r
            for r in acc
            if r["scenario"] == sc_name
            and r["package"] == "hopstudy"
            and r["answer"] == f"fastest verified within {ACCURACY_TARGETS[0]:g}"
        ),
        None,
    )
    peers = [r for r in acc if r["scenario"] == sc_name and r["package"] != "hopstudy" and r.get("time_s")]
    if mine is None or not mine.get("time_s"):
        return f"{sc_name}: no hopstudy answer is verified and within {ACCURACY_TARGETS[0]:g} of J_ref."
    text = (
        f"{sc_name}: hopstudy's fastest verified answer within {ACCURACY_TARGETS[0]:g} of J_ref is "
        f"{mine['tool']}, {mine['time_s'] * 1e3:.0f} ms for the whole verified call"
    )
    if peers:
        fp = min(peers, key=lambda r: r["time_s"])
        text += (
            f"; the fastest verified peer answer is {fp['tool']}, {fp['time_s'] * 1e3:.0f} ms at "
            f"{fp['cost_vs_reference']:.1e} from J_ref (ratio {mine['time_s'] / fp['time_s']:.2f}, "
            "target <= 0.2)"
        )
    return text + "."


def _worker(tools, sc_name, intervals, repeats) -> int:
    for tool in tools:
        row = run_tool(tool, sc_name, intervals, repeats)
        print("ROW " + json.dumps(row, default=float), flush=True)
    return 0


def _run_group(tools, sc_name, intervals, repeats, timeout_s, quick, interpreters=()) -> list[dict]:
    cmd = [
        sys.executable,
        str(Path(__file__).resolve()),
        "--worker",
        ",".join(tools),
        "--scenarios",
        sc_name,
        "--intervals",
        str(intervals),
        "--repeats",
        str(repeats),
        "--timeout",
        str(timeout_s),
    ]
    cmd += (["--quick"] if quick else []) + list(interpreters)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    timed_out = False
    # A scratch working folder: OpenMDAO writes its coloring files beside the cwd.
    with tempfile.TemporaryDirectory(prefix="hopstudy-peers-") as scratch:
        try:
            proc = subprocess.run(cmd, cwd=scratch, env=env, capture_output=True, text=True, timeout=timeout_s)
            out, err, code = proc.stdout, proc.stderr, proc.returncode
        except subprocess.TimeoutExpired as exc:
            out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
            err, code, timed_out = "", None, True
    rows = {}
    for line in out.splitlines():
        if line.startswith("ROW "):
            r = json.loads(line[4:])
            rows[r["tool"]] = r
    why = (
        f"timed out after {timeout_s:g} s (--timeout)"
        if timed_out
        else f"worker exited with {code}: {(err.strip().splitlines() or [''])[-1][:200]}"
    )
    return [
        rows.get(t) or {"scenario": sc_name, "tool": t, "intervals": intervals, "status": "not run", "note": why}
        for t in tools
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="CI mode: one scenario, 10 intervals, one repeat (times are not meaningful)",
    )
    ap.add_argument("--out", type=Path, default=RESULTS, help="output folder (default benchmarks/results)")
    ap.add_argument("--repeats", type=int, default=None, help="timed re-solves per tool (default 7; quick 1)")
    ap.add_argument("--intervals", type=int, default=None, help="mesh intervals / nodes (default 40; quick 10)")
    ap.add_argument("--tools", default=None, help=f"comma-separated subset of {','.join(TOOLS)}")
    ap.add_argument("--scenarios", default=None, help=f"comma-separated (default {','.join(SCENARIOS)})")
    ap.add_argument(
        "--timeout", type=float, default=None, help="s per package and scenario subprocess (default 1800; quick 45)"
    )
    ap.add_argument(
        "--python",
        default=None,
        metavar="PATH",
        help="interpreter for the MPOPT peer (Python >= 3.12 with mpopt, casadi, numpy); default: this one",
    )
    ap.add_argument(
        "--yapss-python",
        default=None,
        metavar="PATH",
        help="interpreter for the YAPSS peer (with yapss, its casadi <= 3.7.2, numpy), e.g. the one "
        "`python benchmarks/peer_envs.py yapss` prints; default: this one",
    )
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    intervals = args.intervals or (10 if args.quick else 40)
    repeats = args.repeats or (1 if args.quick else 7)
    scenarios = args.scenarios.split(",") if args.scenarios else (["seed-umax15"] if args.quick else list(SCENARIOS))
    timeout = args.timeout or (45.0 if args.quick else 1800.0)
    # Each peer's interpreter given (PEER_PYTHON), and the options that pass them on to a worker.
    peer_python = {
        package: path
        for package, option in PEER_PYTHON_OPTIONS.items()
        if (path := getattr(args, option[2:].replace("-", "_")))
    }
    interpreters = [a for package, path in peer_python.items() for a in (PEER_PYTHON_OPTIONS[package], path)]
    if args.worker:
        global SLSQP_MAXITER, PEER_TIMEOUT_S
        if args.quick:
            SLSQP_MAXITER = QUICK_SLSQP_MAXITER
        PEER_PYTHON.update(peer_python)
        PEER_TIMEOUT_S = timeout
        return _worker(args.worker.split(","), scenarios[0], intervals, repeats)
    tools = args.tools.split(",") if args.tools else list(TOOLS)
    unknown = sorted(set(tools) - set(TOOLS))
    if unknown:
        ap.error(f"unknown tool(s) {unknown}; tools: {','.join(TOOLS)}")
    groups = []
    for sc_name in scenarios:
        by_package: dict[str, list[str]] = {}
        for t in tools:
            # A mesh refinement runs alone: however long it takes, it costs only its row.
            by_package.setdefault(t if "adaptive" in t else t.split(":")[0], []).append(t)
        groups += [(ts, sc_name) for ts in by_package.values()]
    # Full runs one subprocess at a time, so the timings do not compete for the cores.
    steal = CpuSteal().start()
    with ThreadPoolExecutor(max_workers=2 if args.quick else 1) as pool:
        results = list(
            pool.map(lambda g: _run_group(g[0], g[1], intervals, repeats, timeout, args.quick, interpreters), groups)
        )
    rows = [r for group in results for r in group]
    steal = steal.stop()
    targets, accuracy = [], []
    for sc_name in scenarios:
        ref = _reference_cost(sc_name)
        for r in rows:
            if r["scenario"] == sc_name and r.get("cost") is not None and ref is not None:
                r["cost_vs_reference"] = abs(r["cost"] - ref) / abs(ref)
        targets.append(_target_line(rows, sc_name, ref))
        accuracy += time_to_accuracy(rows, sc_name)
        targets.append(_accuracy_target_line(accuracy, sc_name))
        ours = [
            r
            for r in rows
            if r["scenario"] == sc_name and r["tool"].startswith("hopstudy:") and r.get("verified") and r.get("solve_s")
        ]
        best = min(ours, key=lambda r: r["solve_s"]) if ours else None
        for r in rows:
            if r["scenario"] == sc_name and best and r.get("solve_s"):
                r["ratio"] = r["solve_s"] / best["solve_s"]
        if best:
            print(f"{sc_name}: hopstudy's fastest verified method is {best['tool']} ({best['solve_s'] * 1e3:.1f} ms)")
    for r in rows:
        print(
            f"{r['scenario']:<12s} {r['tool']:<28s} build {r.get('build_s') or float('nan'):8.3f} s  "
            f"solve {r.get('solve_s') or float('nan'):8.4f} s  cost {r.get('cost') or float('nan'):11.6g}  "
            f"verified {r.get('verified')}  {r.get('status', '')}"
        )
    notes = [
        f"tolerance {TOL:g} where the tool takes one; {intervals} intervals; straight-line initial guess "
        "(states linear from x0 to xT, joint rates (xT - x0)[1:] / T); repeats: "
        f"{repeats} (dymos and python-control: 1).",
        "build_s: set-up until the first solve could start (hopstudy: NLP build; rockit, pycollo: first call "
        "minus its NLP solve); solve_s: median wall time of the re-solves from the same guess, verification "
        "excluded; solver_s: the solver's own clock (IPOPT t_wall_total) where exposed; verify_s: hopstudy's "
        "verification of the answer (CVODES); call_s: hopstudy's whole solve() call with its verification "
        "(median of the same repeats), for a peer its solve_s.",
        "ratio: solve_s / solve_s of hopstudy's fastest verified method on the same scenario.",
        "verified: hopstudy's verification (methods.verification.verify: re-integration of the tool's own "
        "control by CVODES at 1e-10; terminal, boundary and cost error <= 1e-6, state deviation <= 1e-4).",
        f"cost_vs_reference: |cost - J_ref| / J_ref, J_ref from hopstudy's `{REFERENCE_METHOD}` method "
        "(exact multi-arc boundary-value problem) on the same scenario.",
        "Controls between nodes, as each tool represents them (what verify re-integrates): on each "
        "segment the Lagrange polynomial through that segment's control nodes for hopstudy's pseudospectral "
        "methods, YAPSS, MPOPT, pycollo and dymos (for LGR and LG, whose control nodes exclude the segment "
        "end, extended to it); piecewise constant for rockit.",
        "A failure is a row: verified = no with the failed checks in the note (the answer came back and "
        "does not re-integrate); status error with the tool's own exception message (a crash, for MPOPT "
        "raised in its own interpreter); skipped with the reason; not installed; not run (the tool's "
        "subprocess timed out or died).",
        "YAPSS builds its NLP anew in every solve(), so its solve_s includes the build. YAPSS 0.2.3 pins "
        "casadi <= 3.7.2, so with '.[peers]' every tool here runs on that CasADi, unless YAPSS has its own "
        "interpreter (--yapss-python); YAPSS's and MPOPT's interpreters and CasADi are in their notes. "
        "MPOPT starts from its own guess built from the same end values (states "
        "linear in the node index, not in time).",
        *targets,
        "Command: python benchmarks/peers.py"
        + (" --quick" if args.quick else "")
        + "".join(f" {a}" for a in interpreters),
    ]
    csv_path, md_path = write_tables(
        rows, COLUMNS, args.out, "peers", "hopstudy and the peer tools on the hopper's flight phase", notes, steal
    )
    acc_csv, acc_md = write_tables(
        accuracy,
        ACCURACY_COLUMNS,
        args.out,
        "peers_accuracy",
        "Time to accuracy: each tool's best verified answer",
        [
            "time_s: hopstudy's whole verified solve() call (call_s: build reused, refinement and verification "
            "included); a peer's own re-solve (solve_s), hopstudy's verification of it (verify_s) not counted.",
            "cost_vs_reference: |cost - J_ref| / J_ref; best verified: the smallest, among the package's verified "
            "configurations in this run.",
            *targets[1::2],
            notes[-1],
        ],
        steal,
    )
    for r in accuracy:
        print(
            f"{r['scenario']:<12s} {r['package']:<15s} {r['answer']:<32s} {r['tool']:<30s} "
            f"{(r.get('time_s') or float('nan')) * 1e3:9.1f} ms  {r.get('cost_vs_reference') or float('nan'):.1e}"
        )
    print(f"wrote {csv_path}, {md_path}, {acc_csv} and {acc_md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
