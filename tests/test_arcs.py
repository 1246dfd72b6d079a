"""The time-extremal problem on its arcs (studies.feasibility.arcs): known optima."""

from __future__ import annotations

import math
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import OCP
from studies.feasibility import flight_time_window
from studies.feasibility.arcs import ARC_ADAPTIVE_MAX_OPTIONS, PREFER, arc_structure, solve_on_arcs
from studies.feasibility.transforms import solve_time_extremal
from tests.test_feasibility import _di_moving


def _history(tau, u):
    """A converged solution as arc_structure reads it: nodes, controls (nodes, n_u), T."""
    return SimpleNamespace(t=np.asarray(tau, dtype=float), u=np.asarray(u, dtype=float), t_final=1.0)


def test_arc_structure_reads_bang_arcs_an_interior_arc_and_chatter_inside_it():
    tau = np.linspace(0.0, 1.0, 21)  # nodes every 0.05
    u1 = np.where(tau < 0.29, 1.0, -1.0)  # one switch between 0.25 and 0.3
    u2 = np.where(tau < 0.39, -1.0, np.where(tau > 0.61, 1.0, 0.3))  # off both bounds on [0.4, 0.6]
    u2[10] = 1.0  # a lone node on the bound inside the interior arc: chatter
    st = arc_structure(_history(tau, np.column_stack([u1, u2])), ([-1.0, -1.0], [1.0, 1.0]))
    assert st.edges == pytest.approx([0.0, 0.275, 0.375, 0.625, 1.0])
    assert st.signs == ((1, -1), (-1, -1), (-1, 0), (-1, 1))
    assert st.text() == "+- | -- | -0 | -+"


def test_arc_structure_reads_a_short_interior_run_as_a_switch_or_as_an_arc():
    tau = np.linspace(0.0, 1.0, 11)
    u = np.where(tau < 0.45, 1.0, -1.0)
    u[5] = 0.2  # one node between the two bang arcs: a smeared switch
    history = _history(tau, u[:, None])
    assert arc_structure(history, ([-1.0], [1.0])).signs == ((1,), (-1,))
    assert arc_structure(history, ([-1.0], [1.0]), smeared=False).signs == ((1,), (0,), (-1,))
    # No arc at all without finite bounds, or when the control never reaches one.
    assert arc_structure(history, ([-math.inf], [math.inf])) is None
    assert arc_structure(_history(tau, 0.1 * u[:, None]), ([-1.0], [1.0])) is None


def test_minimum_time_on_arcs_places_the_switch_of_the_double_integrator():
    # x'' = u, |u| <= 1, from (0, 0.5) to rest at 1: u = +1 until t1 = (sqrt(4.5) - 1) / 2,
    # then -1; T_min = sqrt(4.5) - 0.5. The switch falls between the 16 segments' breaks, so
    # LGL's minimum time does not verify; on its two arcs the NLP places it.
    ocp = _di_moving()
    T_star, t1 = math.sqrt(4.5) - 0.5, (math.sqrt(4.5) - 1.0) / 2.0
    start = solve_time_extremal(ocp, "min", (1e-3, 10.0), "lgl", nodes=10, segments=16)
    assert start.success and not start.verified
    sol, st = solve_on_arcs(ocp, "min", start, 10.0)
    assert st.signs == ((1,), (-1,))
    assert sol.verified
    assert sol.t_final == pytest.approx(T_star, rel=1e-10)
    assert sol.phase_times[1] == pytest.approx(t1, rel=1e-9)


def _two_rates(t, x, u):
    return ca.vertcat(u[0], u[1])


def test_minimum_time_on_arcs_with_an_interior_arc_has_the_known_optimum():
    # x1' = u1, x2' = u2, |u_i| <= 1, from the origin to (1, 0.5): T_min = 1 with u1 = +1
    # the whole time, while u2 only needs to move 0.5 in that time, off its bounds: an
    # interior arc (the control is not unique there, as on a singular arc).
    ocp = OCP(
        n_x=2,
        n_u=2,
        dynamics=_two_rates,
        running_cost=lambda t, x, u: u[0] ** 2 + u[1] ** 2,
        t_final=1.5,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.5],
        u_bounds=([-1.0, -1.0], [1.0, 1.0]),
    )
    start = solve_time_extremal(ocp, "min", (1e-3, 10.0), "lgl", nodes=10, segments=4)
    assert start.success
    sol, st = solve_on_arcs(ocp, "min", start, 10.0)
    assert all(signs[0] == 1 for signs in st.signs)  # u1 on its bound throughout
    assert sol.verified
    assert sol.t_final == pytest.approx(1.0, rel=1e-10)


@pytest.mark.slow
def test_fig5_shortest_flight_at_p0_001_is_a_verified_minimum_time_on_its_arcs():
    # Issues 21 and 25: at P0 = 0.01 the ankle rate leaves its bound on [0.500, 0.562] s
    # (measured 2026-12-25), and free knots do not verify. On its arcs the minimum time
    # verifies, 1.0903163 s, below the energy-confirmed 1.090469 s (1e-6 above the shortest
    # converged minimum time on LGL's 16 x 10 nodes); 20 nodes a phase give the same time.
    w = flight_time_window(paper_scenario("seed").replace(P0=0.01), "lgl")
    m = w.statuses["min"]
    assert m["source"] == "minimum time" and "arcs" in m
    sol = w.solutions["min"]
    assert sol.verified and sol.t_final == pytest.approx(w.T_min, rel=1e-12)
    assert w.T_min < 1.090469
    switches = [float(v) for v in m["switch_times"].split(",")]
    assert len(switches) >= 4 and all(0.0 < v < w.T_min for v in switches)
    ocp_start = [s for s in w.searches["min"] if s["start"].startswith("lg on arcs")]
    assert ocp_start and ocp_start[0]["verified"]
    finer = solve_on_arcs(flight_ocp(paper_scenario("seed").replace(P0=0.01)), "min", sol, 10.0, nodes=20)
    assert finer is not None and finer[0].verified
    assert finer[0].t_final == pytest.approx(w.T_min, rel=1e-8)


def test_solve_on_arcs_rejects_an_unknown_reading_before_any_solve(monkeypatch):
    import methods

    ocp = _di_moving()
    start = solve_time_extremal(ocp, "min", (1e-3, 10.0), "lgl", nodes=10, segments=16)
    monkeypatch.setattr(methods, "solve", lambda *a, **k: pytest.fail("solved"))
    with pytest.raises(ValueError, match="`prefer`"):
        solve_on_arcs(ocp, "min", start, 10.0, prefer="most")


@pytest.mark.slow
def test_fig5_longest_flight_at_p0_01_is_the_same_on_both_readings_of_its_arcs():
    # Issue 25: at P0 = 0.1 the maximum time on LGL's 16 x 10 nodes converges at
    # 0.4704559 s but does not verify, nor on its arcs on fixed meshes (a bang-bang phase
    # misses the landing by 1e-2 rad). On adaptive meshes both readings of its structure
    # verify: two NLPs with different phases, whose final times agree (measured
    # 2026-12-25: 0.470458245 s and 0.470458235 s), longer than the fixed mesh's.
    ocp = flight_ocp(paper_scenario("seed").replace(P0=0.1))
    start = solve_time_extremal(ocp, "max", (1e-3, 10.0), "lgl", nodes=10, segments=16)
    assert start.success and not start.verified
    found = [solve_on_arcs(ocp, "max", start, 10.0, adaptive=ARC_ADAPTIVE_MAX_OPTIONS, prefer=p) for p in PREFER]
    (a, sa), (b, sb) = found
    assert a.verified and b.verified and sa.n_phases != sb.n_phases
    assert a.t_final == pytest.approx(b.t_final, rel=1e-7)
    assert a.t_final > start.t_final
