"""Runs the tools: one on one scenario as a row, each group in a worker subprocess (a row per tool whatever happens)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
import traceback
import warnings

from .._common import ROOT, median_spread, problem
from .dymos_adapter import run_dymos
from .hopstudy_adapter import run_hopstudy
from .interpreters import PeerError, PeerSkipped
from .mpopt_adapter import run_mpopt
from .pycollo_adapter import run_pycollo
from .python_control_adapter import run_python_control
from .rockit_adapter import run_rockit
from .settings import MAX_REPEATS, TOOLS
from .yapss_adapter import run_yapss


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


def _worker(tools, sc_name, intervals, repeats) -> int:
    from methods.solution_file import json_default  # numpy flags as true/false, integers as integers

    for tool in tools:
        row = run_tool(tool, sc_name, intervals, repeats)
        print("ROW " + json.dumps(row, default=json_default), flush=True)
    return 0


def _run_group(tools, sc_name, intervals, repeats, timeout_s, quick, interpreters=()) -> list[dict]:
    cmd = [
        sys.executable,
        "-m",
        __package__,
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
