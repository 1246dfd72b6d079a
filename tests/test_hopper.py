"""The hopper scenarios through the public contract: verified solves, refinement, the
infeasible seed, and the command line."""

import json
import subprocess
import sys

import numpy as np
import pytest

from hopmodel import flight_ocp, paper_scenario
from methods import solve
from hopstudy.cli import main


@pytest.fixture(scope="module")
def umax15():
    # The bound saturates in six arcs; a fixed polynomial mesh overshoots it between
    # nodes and misses xT with the clipped control (tests/test_trust.py), so adaptive.
    # Breaks placed at the switches (knots="fixed"), so that mesh_tol alone decides the
    # mesh and the two tolerances give two meshes (with free knots the cost criterion,
    # mesh_cost_tol, takes both to the same one).
    sc = paper_scenario("seed").replace(u_max=15)
    ocp = flight_ocp(sc)
    return (
        sc,
        solve(ocp, method="lgl", nodes=10, segments=4, mesh="adaptive", knots="fixed"),
        solve(ocp, method="lgl", nodes=10, segments=4, mesh="adaptive", knots="fixed", mesh_tol=1e-9),
    )


def test_seed_umax15_solves_and_verifies(umax15):
    sc, sol, _ = umax15
    assert sol.success and sol.verified, sol.verification.message
    v = sol.verification
    assert v.terminal_error < 1e-6  # rad
    assert v.boundary_error < 1e-6
    np.testing.assert_allclose(sol.x[-1], sc.xT, atol=1e-8)
    np.testing.assert_allclose(sol.x[0], sc.x0, atol=1e-12)
    # The bound is respected at the nodes and active somewhere (the paper's Fig. 4 saturates).
    assert np.max(np.abs(sol.u)) <= 15 + 1e-6
    assert np.max(np.abs(sol.u)) > 15 - 1e-3
    assert v.invariant_drift["angular_momentum"] < 1e-9  # kg m^2/s, along the re-integration


def test_mesh_refinement_changes_cost_little(umax15):
    _, coarse, fine = umax15
    assert fine.verified
    assert fine.stats["mesh"]["nodes"] != coarse.stats["mesh"]["nodes"]
    assert abs(fine.cost - coarse.cost) / fine.cost < 1e-7


def test_seed_is_a_failed_result_not_an_exception():
    sol = solve(flight_ocp(paper_scenario("seed")), method="lgl", nodes=40)
    assert sol.success is False
    assert sol.verified is False
    assert sol.status != "Solve_Succeeded" and sol.status
    assert not sol.verification.passed


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "hopstudy", *args], capture_output=True, text=True, timeout=300)


def test_cli_seed_exits_1_and_says_why():
    r = _cli("solve", "seed")
    assert r.returncode == 1
    assert "did not converge" in r.stdout
    assert "success=False" in r.stdout


def test_cli_verified_solve_json_and_plot(tmp_path):
    png = tmp_path / "s.png"
    # --nodes alone is the fixed mesh it names (mesh="auto"); adaptive from it verifies.
    assert main(["solve", "seed-umax15", "--nodes", "30", "--mesh", "adaptive", "--plot", str(png), "--json"]) == 0
    assert png.stat().st_size > 10_000
    r = _cli("solve", "seed-T1", "--json", "--nodes", "30", "--mesh", "adaptive")
    assert r.returncode == 0
    rec = json.loads(r.stdout)
    assert rec["verified"] is True and rec["success"] is True
    assert rec["scenario_fields"]["T"] == 1.0
    assert rec["verification"]["terminal_error"] < 1e-6


@pytest.mark.parametrize(
    "args, field",
    [
        (["--set", "bogus=1"], "bogus"),
        (["--set", "u_max=0"], "`u_max`"),
        (["--set", "u_max=-3"], "`u_max`"),
        (["--set", "T=-1"], "`T`"),
        (["--set", "P0=nan"], "`P0`"),
        (["--set", "x0_deg=1,2"], "`x0_deg`"),
        (["--set", "params.m9=1"], "params.m9"),
        (["--set", "u_max"], "KEY=VALUE"),
        (["--method", "nope"], "nope"),
        (["--option", "bogus=1"], "bogus"),
        (["--nodes", "1"], "`nodes`"),
        (["--segments", "0"], "`segments`"),
    ],
)
def test_cli_bad_input_exits_2_naming_the_field(args, field, capsys):
    assert main(["solve", "seed", *args]) == 2
    err = capsys.readouterr().err
    assert field in err


def test_cli_unknown_scenario_and_command(capsys):
    assert main(["solve", "nowhere"]) == 2
    assert "nowhere" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["frobnicate"])
    assert e.value.code == 2


def test_cli_help_lists_commands():
    r = _cli("--help")
    assert r.returncode == 0
    for command in ("solve", "methods", "scenarios"):
        assert command in r.stdout
