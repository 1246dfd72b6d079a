"""Every script in examples/ runs as a user would run it, from a fresh process, and
does what its docstring says."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

#: Slow: solves, subprocesses or studies (CI runs them; `pytest -m "not slow"` skips them).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted(p for p in (ROOT / "examples").glob("*.py") if not p.name.startswith("_"))


def _run(script: Path, out: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(script), str(out)], cwd=out, env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def test_every_example_is_tested():
    assert {p.stem for p in EXAMPLES} == {
        "custom_ocp",
        "sweep_study",
        "read_results",
        "plot_solution",
        "multiphase",
        "first_hour",
    }


def test_custom_ocp_finds_the_known_optimum(tmp_path):
    text = _run(ROOT / "examples" / "custom_ocp.py", tmp_path)
    gaps = [float(g) for g in re.findall(r"J - J\* = (\S+),", text)]
    assert len(gaps) == 2
    assert abs(gaps[0]) < 1e-8  # lgl: exact for this polynomial optimum
    assert 0 < gaps[1] < 0.1  # trapezoid: above J*, by O(h^2)


def test_multiphase_finds_the_bang_bang_switch(tmp_path):
    """Minimum time 0 -> 1 at rest with |u| <= 1 (the example of docs/phases.md): the
    known optimum t_f = 2 with the switch at 1, by both methods, verified."""
    text = _run(ROOT / "examples" / "multiphase.py", tmp_path)
    found = re.findall(r"t_f = (\S+) s .*switch at (\S+) s, verified (\w+)", text)
    assert len(found) == 2
    for t_f, switch, verified in found:
        assert abs(float(t_f) - 2) < 1e-8 and abs(float(switch) - 1) < 1e-8 and verified == "True"


def test_sweep_study_stores_and_reuses_its_cases(tmp_path):
    text = _run(ROOT / "examples" / "sweep_study.py", tmp_path)
    assert "6 cases solved, 0 found" in text and "run again: 0 solved, 6 from the store" in text
    assert len(list((tmp_path / "p0-sweep" / "cases").glob("*.json"))) == 6


def test_read_results_rebuilds_and_round_trips_a_solution(tmp_path):
    text = _run(ROOT / "examples" / "read_results.py", tmp_path)
    assert "6 cases, 0 not verified" in text
    assert "same cost True, same verification True" in text
    assert (tmp_path / "best.npz").is_file()


def test_plot_solution_writes_images(tmp_path):
    _run(ROOT / "examples" / "plot_solution.py", tmp_path)
    for name in ("seed-T1.png", "seed-T1-controls-costates.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_first_hour_verifies_runs_the_study_and_ends_in_a_plot(tmp_path):
    text = _run(ROOT / "examples" / "first_hour.py", tmp_path)
    assert "seed-umax15 by lgl: verified=True" in text
    # The summary's counts: 6 cases in group p0, all verified (the unbounded sweep is feasible).
    assert re.search(r"^p0\s+6\s+6\s*$", text, re.M), text
    data = (tmp_path / "first-hour.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_examples_have_a_docstring_saying_how_to_run_them(script):
    head = script.read_text().split('"""')[1]
    assert f"python examples/{script.name}" in head
