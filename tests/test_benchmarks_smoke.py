"""The benchmark scripts still run (quick mode): their tables are written, one row a tool.

Their timings are not checked (timed tests are not used, issue 6); the full runs are
commands in benchmarks/README.md. A peer that is not installed (CI installs only
``.[test]``) is still a row, saying so.
"""

from __future__ import annotations

import csv
import importlib
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

#: Slow: solves, subprocesses or studies (CI runs them; `pytest -m "not slow"` skips them).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"
#: Whole-script limits (s): together about a minute on the 2-core machine, idle. (An
#: adaptive LGL tool of the peers run, six whole refinements with free knots, takes
#: 20 s alone; beside the rest of the suite its subprocess needed more than 60.)
PEERS_BUDGET_S, PAPER_BUDGET_S, SUITES_BUDGET_S = 240, 90, 180


def _run(args, timeout):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _bench_module(name: str):
    """A module of benchmarks/ (a folder of scripts, not a package)."""
    sys.path.insert(0, str(BENCH))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(BENCH))


def test_peers_quick_writes_one_row_per_tool(tmp_path):
    from benchmarks.peers.settings import TOOLS

    proc = _run(["-m", "benchmarks.peers", "--quick", "--timeout", "120", "--out", str(tmp_path)], PEERS_BUDGET_S)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / "peers.md").is_file()
    rows = _rows(tmp_path / "peers.csv")
    assert [r["tool"] for r in rows] == list(TOOLS)
    assert {r["scenario"] for r in rows} == {"seed-umax15"}
    # hopstudy itself always runs; its rows carry a verdict of the verification.
    ours = [r for r in rows if r["tool"].startswith("hopstudy:")]
    assert all(r["verified"] in ("True", "False") for r in ours), ours
    # Each cost is compared with the indirect optimum of the same scenario: even at 10
    # nodes every direct method is within 10 % of it.
    far = [(r["tool"], r["cost_vs_reference"]) for r in ours if not 0 <= float(r["cost_vs_reference"]) < 0.1]
    assert not far, far
    # The time-to-accuracy table: a best answer per package, hopstudy's two targets.
    acc = _rows(tmp_path / "peers_accuracy.csv")
    packages = list(dict.fromkeys(t.split(":")[0] for t in TOOLS))
    assert [r["package"] for r in acc if r["answer"] == "best verified"] == packages
    assert [r["answer"] for r in acc if r["package"] == "hopstudy"] == [
        "best verified",
        "fastest verified within 1e-06",
        "fastest verified within 1e-08",
    ]


def test_time_to_accuracy_on_synthetic_rows():
    from benchmarks.peers.summary import _accuracy_target_line, time_to_accuracy

    row = lambda tool, err, call, solve, ok=True: {  # noqa: E731
        "scenario": "s",
        "tool": tool,
        "cost_vs_reference": err,
        "call_s": call,
        "solve_s": solve,
        "verified": ok,
    }
    rows = [
        row("hopstudy:a", 1e-5, 0.01, 0.005),
        row("hopstudy:b", 5e-7, 0.30, 0.2),
        row("hopstudy:c", 2e-7, 0.50, 0.3),
        row("hopstudy:d", 1e-9, 2.0, 1.0, ok=False),
        row("hopstudy:e", 3e-9, 4.0, 3.0),
        row("rock:x", 1e-3, None, 0.05),
        row("rock:y", 1e-3, None, 0.04),
        row("rock:z", 1e-9, None, 0.01, ok=False),
    ]
    acc = {(r["package"], r["answer"]): r for r in time_to_accuracy(rows, "s")}
    # The smallest error among verified answers, the faster of equals; hopstudy's time
    # is its whole verified call, a peer's its solve.
    assert acc["hopstudy", "best verified"]["tool"] == "hopstudy:e"
    assert acc["hopstudy", "best verified"]["time_s"] == 4.0
    assert acc["hopstudy", "fastest verified within 1e-06"]["tool"] == "hopstudy:b"
    assert acc["hopstudy", "fastest verified within 1e-08"]["tool"] == "hopstudy:e"
    assert acc["rock", "best verified"]["tool"] == "rock:y" and acc["rock", "best verified"]["time_s"] == 0.04
    line = _accuracy_target_line(list(acc.values()), "s")
    assert "hopstudy:b" in line and "rock:y" in line and "ratio 7.50" in line


def _peer_rows(tmp_path, tools, *extra):
    proc = _run(
        [
            "-m",
            "benchmarks.peers",
            "--quick",
            "--timeout",
            "60",
            "--out",
            str(tmp_path),
            "--tools",
            ",".join(tools),
            *extra,
        ],
        PEERS_BUDGET_S,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return {r["tool"]: r for r in _rows(tmp_path / "peers.csv")}


def _yapss_python() -> list[str]:
    """``--yapss-python PATH`` for the YAPSS peer: none when this interpreter has
    yapss, else its side environment (``benchmarks.peers.envs``, made once; CI has
    no yapss, whose CasADi pin would move the whole suite's). Skips only when that
    env cannot be made for lack of a network."""
    if importlib.util.find_spec("yapss"):
        return []
    from benchmarks.peers import envs as peer_envs

    try:
        return ["--yapss-python", str(peer_envs.peer_python("yapss"))]
    except peer_envs.NoNetwork as exc:
        pytest.skip(f"YAPSS's side environment needs a network: {exc}")


def test_peers_quick_yapss_lgr_is_hopstudy_lgr(tmp_path):
    rows = _peer_rows(tmp_path, ["hopstudy:lgr", "yapss:LGR"], *_yapss_python())
    ours, yapss = rows["hopstudy:lgr"], rows["yapss:LGR"]
    assert yapss["status"] != "error" and yapss["verified"] in ("True", "False"), yapss
    # The same transcription (Radau collocation at the same 10 points, the same
    # quadrature, bounds and guess, both through IPOPT at tol 1e-10): the same optimum.
    assert float(yapss["cost"]) == pytest.approx(float(ours["cost"]), rel=1e-7)
    assert float(yapss["cost_reintegrated"]) == pytest.approx(float(ours["cost_reintegrated"]), rel=1e-6)


def test_peer_env_is_rebuilt_when_broken_and_reused_when_valid(tmp_path, monkeypatch):
    # A side environment whose one requirement this interpreter already satisfies
    # (pip installs nothing, needs no network): the machinery, not YAPSS's wheels.
    import numpy

    from benchmarks.peers import envs as peer_envs

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setitem(peer_envs.REQUIREMENTS, "yapss", (f"numpy=={numpy.__version__}",))
    final = peer_envs.env_dir("yapss")
    assert final.name == f"yapss-{numpy.__version__}-py{sys.version_info.major}.{sys.version_info.minor}"
    final.mkdir(parents=True)
    (final / "half-made").touch()  # a build that died here, with no interpreter
    python = peer_envs.peer_python("yapss")
    assert python.parent.parent == final and not (final / "half-made").exists()
    ran = subprocess.run(
        [str(python), "-c", "import sys, numpy; print(sys.prefix, numpy.__version__)"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert ran.stdout.split() == [str(final), numpy.__version__]
    # Valid: reused as it is, and no temporary build folder is left beside it.
    (final / "kept").touch()
    assert peer_envs.peer_python("yapss") == python and (final / "kept").exists()
    assert [p.name for p in final.parent.iterdir()] == [final.name]
    with pytest.raises(ValueError, match="package"):
        peer_envs.env_dir("nope")


def _mpopt_python() -> list[str]:
    """``--python PATH`` for the MPOPT peer (``HOPSTUDY_MPOPT_PYTHON``), none when
    this interpreter has mpopt; skips the test otherwise."""
    python = os.environ.get("HOPSTUDY_MPOPT_PYTHON")
    if python:
        return ["--python", python]
    if sys.version_info < (3, 12):
        pytest.skip(
            f"MPOPT needs Python >= 3.12 (this is {sys.version.split()[0]}); "
            "set HOPSTUDY_MPOPT_PYTHON to an interpreter with mpopt"
        )
    pytest.importorskip("mpopt", reason="MPOPT is a peer: pip install '.[peers]'")
    return []


def test_peers_quick_mpopt_lgr_is_verified_against_the_reference(tmp_path):
    rows = _peer_rows(tmp_path, ["mpopt:LGR"], *_mpopt_python())
    mp = rows["mpopt:LGR"]
    assert mp["status"] == "Solve_Succeeded" and mp["verified"] in ("True", "False"), mp
    # MPOPT's answer went through hopstudy's re-integration, and at 10 nodes its cost
    # is within 10 % of the indirect optimum, as every direct method's is (4.7 % when
    # this was written: MPOPT also bounds the control between its nodes).
    assert float(mp["cost_reintegrated"]) > 0
    assert 0 <= float(mp["cost_vs_reference"]) < 0.1, mp


def test_bench_paper_quick_cold_and_warm(tmp_path):
    proc = _run([str(BENCH / "bench_paper.py"), "--quick", "--out", str(tmp_path)], PAPER_BUDGET_S)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert (tmp_path / "bench_paper.md").is_file()
    rows = _rows(tmp_path / "bench_paper.csv")
    assert [r["run"] for r in rows] == ["cold", "warm"]
    cold, warm = rows
    assert int(cold["solved_now"]) == int(cold["cases"]) > 0
    assert int(warm["from_store"]) == int(cold["cases"]) and int(warm["solved_now"]) == 0
    assert float(cold["wall_s"]) > 0 and float(cold["peak_rss_single_MiB"]) > 0


def test_benchmark_suites_quick_write_their_tables(tmp_path):
    # The pytest-benchmark suites in quick mode, each benchmark run once.
    env = {**os.environ, "HOPSTUDY_BENCH_OUT": str(tmp_path)}
    env.pop("HOPSTUDY_BENCH_FULL", None)
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--benchmark-disable", str(BENCH)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=SUITES_BUDGET_S,
    )
    assert proc.returncode == 0, proc.stdout[-3000:]
    methods_rows = _rows(tmp_path / "methods.csv")
    assert {r["method"] for r in methods_rows} >= {"lgl", "lgr", "trapezoid", "multiple-shooting"}
    sweep = {r["arm"]: r for r in _rows(tmp_path / "sweep.csv")}
    assert {"reuse", "screen", "rebuild", "reuse vs rebuild", "screen vs rebuild"} <= set(sweep)
    # On the quick grid (6 P0 values, T = 0.5 s, u_max = 6, all infeasible) the screen
    # gives every case the verdict the energy solves give, and its min-max solves take
    # fewer IPOPT iterations than the energy solves' infeasibility verdicts (284
    # against 388 when this was written).
    cmp = sweep["screen vs rebuild"]
    assert int(cmp["agree"]) == int(cmp["cases"]) > 0 and int(cmp["only_one_verified"]) == 0
    assert int(sweep["screen"]["iterations"]) < int(sweep["rebuild"]["iterations"])


def test_ipopt_floor_quick_writes_its_rows(tmp_path):
    proc = _run(
        [str(BENCH / "ipopt_floor.py"), "--quick", "--out", str(tmp_path), "--peers", str(tmp_path / "no-peers.csv")],
        PAPER_BUDGET_S,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    rows = {r["case"]: r for r in _rows(tmp_path / "ipopt_floor.csv")}
    assert set(rows) == {"trivial:2", "lgl"}
    assert all(r["status"] == "Solve_Succeeded" for r in rows.values()), rows
    # The floor is the trivial NLP's cost an iteration times the row's own iteration
    # count (no timing is compared); without a peers table there is no target.
    trivial, lgl = rows["trivial:2"], rows["lgl"]
    assert int(lgl["iterations"]) > 0 and float(trivial["ms_per_iteration"]) > 0
    assert float(lgl["floor_ms"]) == pytest.approx(int(lgl["iterations"]) * float(trivial["ms_per_iteration"]))
    assert lgl["target_ms"] == "" and trivial["floor_ms"] == ""


def test_mesh_benchmark_quick_compares_fixed_and_adaptive(tmp_path):
    """Fixed meshes, the adaptive loop with the method's default knots (free for lgr), the
    loop with breaks placed at the switches (knots="fixed") and with knots="free" from
    the default mesh, each adaptive arm verified."""
    r = _run([str(BENCH / "mesh.py"), "--quick", "--methods", "lgr", "--out", str(tmp_path)], timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = _rows(tmp_path / "mesh.csv")
    assert {row["mesh"].split()[0] for row in rows} == {"fixed", "adaptive", "placed", "free"}
    adaptive = [row for row in rows if row["mesh"].startswith(("adaptive", "placed", "free"))]
    assert all(row["verified"] == "True" for row in adaptive)
    fastest = _rows(tmp_path / "mesh_fastest.csv")
    assert [row["mesh"] for row in fastest] == ["fixed", "adaptive", "placed", "free"]
    assert "none verified" not in fastest[1]["within 1e-06"]


def test_confirm_benchmark_quick_verifies_a_flight_just_above_the_candidate(tmp_path):
    """fig5 at P0 = 0.01: the shortest converged minimum time (unverified) and LGR's
    energy-optimal flight 0.1 % above it, verified, with its switches listed."""
    r = _run([str(BENCH / "confirm.py"), "--quick", "--p0", "0.01", "--out", str(tmp_path)], timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    (row,) = _rows(tmp_path / "confirm.csv")
    assert row["method"] == "lgr free knots" and row["verified"] == "True"
    assert float(row["T (s)"]) == pytest.approx(float(row["candidate (s)"]) * (1 + 1e-3), rel=1e-9)
    assert len(row["switches (s)"].split(",")) >= 4


def test_paper_search_cost_compares_the_shipped_study_with_its_local_search(tmp_path):
    # The script's local variant is the shipped study with only the search changed:
    # the same cases, every analysis from one start, no perturbed starts.
    from studies import load_study

    shipped = load_study("paper")
    path = tmp_path / "paper-local.toml"
    path.write_text(_bench_module("paper_search_cost").local_variant((ROOT / "studies" / "paper.toml").read_text()))
    local = load_study(path)
    assert local.name == "paper-local"
    assert [c.case_id for c in local.cases] == [c.case_id for c in shipped.cases]
    assert any(c.multistart for c in shipped.cases) and not any(c.multistart for c in local.cases)
    analyses = [c for c in local.cases if c.kind != "solve"]
    assert analyses and all(c.kind_args["global_search"] is False for c in analyses)
    assert all(c.kind_args.get("global_search", True) is not False for c in shipped.cases if c.kind != "solve")
    assert any(c.best_optimum for c in shipped.cases) and not any(c.best_optimum for c in local.cases)
