"""The min-max screen of sweep cases (issue 15, item 5): its verdicts are the energy
solves' verdicts, its bound is the closed-form one, and the study file validates it.

Measured when written (lgl, 4 x 10 nodes, T = 0.5 s, u_max = 6 rad/s, see
benchmarks/README.md): s* = 22.0, 13.6 and 3.49 rad/s at P0 = 0, 0.04 and 0.08
kg m^2/s, and P0 = 0.08 and 0.09 verify without the screen, 0 and 0.04 do not. So on
this grid the screen decides P0 = 0; P0 = 0.04 is screened, then solved from its
verified right neighbour (the neighbour rule); P0 = 0.09 follows a verified case and
is not screened; P0 = 0.08 is re-solved in the backward pass from P0 = 0.09.
"""

import math
import textwrap

import casadi as ca
import pytest

from methods import OCP
from studies import StudyFileError, load_study
from studies.chain import run_chain
from studies.screen import SCREEN_MARGIN, SCREENED_STATUS, BoundScreen, screen_options

GRID = """
[study]
name = "screen-test"
[scenarios.seed]
base = "seed"
[[group]]
id = "g"
scenario = "seed"
sweep = {{ P0 = [0.0, 0.04, 0.08, 0.09] }}
{screen}
methods = [{{ method = "lgl", nodes = 10, segments = 4, mesh = "adaptive" }}]
"""


def _chain(tmp_path, screen: str):
    p = tmp_path / f"{bool(screen)}.toml"
    p.write_text(textwrap.dedent(GRID.format(screen=screen)))
    cases = list(load_study(p).groups[0].cases)
    rows = [row for _, row, _ in run_chain(cases, None, "screen-test", "test", 300.0)]
    return {row["P0"]: row for row in rows}


def test_screened_verdicts_equal_the_energy_solves(tmp_path):
    plain = _chain(tmp_path, "")
    screened = _chain(tmp_path, 'screen = "min_control_bound"')
    assert {p: r["verified"] for p, r in screened.items()} == {p: r["verified"] for p, r in plain.items()}
    assert any(r["verified"] for r in plain.values()) and not all(r["verified"] for r in plain.values())
    # Every row of a screened group says what the screen did, re-solved rows too.
    verdicts = {p: r["screen_verdict"] for p, r in screened.items()}
    assert set(verdicts.values()) == {"infeasible", "solve", "not screened"}, verdicts
    for p, r in screened.items():
        assert r["screen_margin"] == SCREEN_MARGIN
        if r["screen_verdict"] == "infeasible":
            # Decided by the bound alone: no energy solve, s* is the evidence.
            assert r["status"] == SCREENED_STATUS and not r["verified"] and math.isnan(r["cost"])
            assert r["screen_bound"] > 6.0 * (1 + SCREEN_MARGIN)
        elif r["screen_verdict"] == "not screened":
            left = max(q for q in screened if q < p)
            assert screened[left]["verified"]  # its left neighbour verified
        if r["verified"]:
            # The energy solve is today's; where the screen ran, s* is at most u_max.
            assert r["cost"] == pytest.approx(plain[p]["cost"], rel=1e-6)
            if r["screen_verdict"] != "not screened":
                assert r["screen_bound"] <= 6.0 * (1 + 1e-6)
    assert "backward" in screened[0.08]["start_labels"]
    assert "screen_verdict" not in plain[0.08]


def _di_dynamics(t, x, u):
    return ca.vertcat(x[1], u[0])


def _energy(t, x, u):
    return u[0] ** 2


@pytest.mark.parametrize("u_max, verdict", [(3.0, "infeasible"), (4.1, "solve"), (6.0, "solve")])
def test_bound_of_the_double_integrator(u_max, verdict):
    # x'' = u from rest to rest over 1 in 1 s: the smallest bound is 4 (bang-bang at +-4).
    ocp = OCP(
        n_x=2,
        n_u=1,
        dynamics=_di_dynamics,
        running_cost=_energy,
        t_final=1.0,
        x_initial=[0.0, 0.0],
        x_final=[1.0, 0.0],
        u_bounds=([-u_max], [u_max]),
    )
    r = BoundScreen("lgl").check(ocp, {"nodes": 10, "segments": 4, "mesh": "adaptive"})
    assert r["screen_verdict"] == verdict
    assert r["screen_bound"] == pytest.approx(4.0, rel=2e-2)


def test_not_applicable_without_a_finite_bound():
    ocp = OCP(
        n_x=2, n_u=1, dynamics=_di_dynamics, running_cost=_energy, t_final=1.0, x_initial=[0.0, 0.0], x_final=[1.0, 0.0]
    )
    r = BoundScreen("lgl").check(ocp, {"nodes": 10})
    assert r["screen_verdict"] == "not applicable" and math.isnan(r["screen_bound"])


def test_screen_runs_on_the_energy_solves_first_mesh():
    # The adaptive mesh's first NLP: the same nodes and segments, fixed, bounded between nodes.
    opts = screen_options({"nodes": 10, "segments": 4, "mesh": "adaptive", "mesh_tol": 1e-8, "tol": 1e-9})
    assert opts == {"nodes": 10, "segments": 4, "tol": 1e-9, "control_bounds_between": True, "verify": False}
    assert screen_options({"nodes": 40})["verify"] is False
    assert "control_bounds_between" not in screen_options({"nodes": 40})


@pytest.mark.parametrize(
    "extra, kind, match",
    [
        ('screen = "bound"', "solve", r"group\[g\]\.screen.*min_control_bound"),
        ("screen = true", "solve", r"group\[g\]\.screen"),
        ('screen = "min_control_bound"', "min_control_bound", r"group\[g\]\.screen"),
    ],
)
def test_screen_key_is_validated(tmp_path, extra, kind, match):
    p = tmp_path / "bad.toml"
    p.write_text(
        f"[study]\nname='x'\n[scenarios.s]\n[[group]]\nid='g'\nkind='{kind}'\nscenario='s'\n{extra}\n"
        "methods=[{method='lgl'}]\n"
    )
    with pytest.raises(StudyFileError, match=match):
        load_study(p)


def test_screen_is_part_of_the_case_identity(tmp_path):
    keys = []
    for screen in ("", 'screen = "min_control_bound"'):
        p = tmp_path / "s.toml"
        p.write_text(textwrap.dedent(GRID.format(screen=screen)))
        case = load_study(p).groups[0].cases[0]
        keys.append(case.key("v"))
        assert case.kind_args == ({"screen": "min_control_bound"} if screen else {})
    assert keys[0] != keys[1]
