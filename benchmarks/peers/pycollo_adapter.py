"""The pycollo adapter: Radau mesh sections on the hopper, its dynamics as sympy expressions."""

from __future__ import annotations

import time

import numpy as np

from . import protocol
from .interpolants import PiecewiseLagrange, _segments_from, peer_solution
from .protocol import hopper_rhs
from .settings import TOL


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
