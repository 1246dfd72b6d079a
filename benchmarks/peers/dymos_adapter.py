"""The dymos adapter: ``GaussLobatto`` and ``Radau`` on the hopper, an OpenMDAO ODE component, SLSQP."""

from __future__ import annotations

import time

import numpy as np

from . import settings
from .interpolants import PiecewiseLagrange, _segments_from, peer_solution
from .settings import TOL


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
    p.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=TOL, maxiter=settings.SLSQP_MAXITER, disp=False)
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
