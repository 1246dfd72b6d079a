"""Faults and bad input, driven through the real command line in subprocesses.

After each fault the store is checked against an uninterrupted run: every finished
case present exactly once, with the same cost (to 1e-9) and the same verified flag,
and nothing partial counted as done. The study's cases are cold solves
(``continuation = false``), so a case's result does not depend on where a run was
interrupted; warm-started chains are compared across runners in test_studies.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from studies.store import Store

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
CLI = [sys.executable, "-c", "import sys; from hopstudy.cli import main; sys.exit(main())"]

STUDY = """
[study]
name = "{name}"
case_timeout_s = {timeout}

[scenarios.s15]
base = "seed-umax15"

[[group]]
id = "p0"
scenario = "s15"
sweep = {{ P0 = [0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035] }}
methods = [{{ method = "lgl", nodes = 16, ipopt = {{ print_level = 0 }} }}]
continuation = false
repeats = {repeats}
"""
N_CASES = 8


def study_file(d: Path, name="tiny", timeout=120, repeats=2, text=None) -> Path:
    p = d / f"{name}.toml"
    p.write_text(textwrap.dedent(text or STUDY.format(name=name, timeout=timeout, repeats=repeats)))
    return p


def cli(*args, timeout=240, **kw):
    return subprocess.run([*CLI, *map(str, args)], env=ENV, capture_output=True, text=True, timeout=timeout,
                          **kw)


def start(*args):
    return subprocess.Popen([*CLI, *map(str, args)], env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def records(store: Path, name="tiny") -> dict:
    """case id -> (cost, verified) of every record that passes the store's checks;
    asserts that no case appears twice."""
    st = Store(store, name, report=lambda msg: None)
    out = {}
    for p in sorted((store / name / "cases").glob("*.json")):
        row = st.load(p.stem)
        assert row is not None, f"{p} is in cases/ but fails the store's checks"
        assert row["case"] not in out, f"case {row['case']} stored twice"
        out[row["case"]] = (row["cost"], row["verified"], row["status"])
    return out


def assert_same(got: dict, ref: dict, complete=True):
    if complete:
        assert set(got) == set(ref)
    for case, (cost, verified, status) in got.items():
        assert verified == ref[case][1] and status == ref[case][2], case
        assert cost == pytest.approx(ref[case][0], rel=1e-9), case


def wait_for_records(store: Path, n: int, proc, name="tiny", limit=180):
    cases = store / name / "cases"
    deadline = time.time() + limit
    while time.time() < deadline and proc.poll() is None:
        if cases.is_dir() and len(list(cases.glob("*.json"))) >= n:
            return
        time.sleep(0.02)
    raise AssertionError(f"the run ended or stalled before {n} records ({proc.poll()=})")


def _live_processes(field: int, value: int) -> list[int]:
    """Pids of the live processes whose /proc stat field (after the name) equals ``value``:
    1 is the parent pid, 2 the process group."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[field]) == value and fields[0] != "Z":
                out.append(int(d.name))
    return out


def group_members(pgid: int) -> list[int]:
    return _live_processes(2, pgid)


def children(pid: int) -> list[int]:
    return _live_processes(1, pid)


def one_line_error(res):
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, res.stderr
    return lines[0]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("reference")
    res = cli("run", study_file(d), "--store", d / "store", "--workers", "1", "--quiet")
    assert res.returncode == 0, res.stderr
    ref = Reference(records(d / "store"))
    ref.store = d / "store"
    assert len(ref) == N_CASES and any(v for _, v, _ in ref.values())
    return ref


class Reference(dict):
    """case id -> (cost, verified, status) of the uninterrupted run; ``store`` its folder."""


# -- the store checks what it reads ----------------------------------------------------


def test_corrupt_and_empty_records_are_moved_aside_and_recomputed(tmp_path, reference):
    p, store = study_file(tmp_path), tmp_path / "store"
    shutil.copytree(reference.store, store)
    cases = sorted((store / "tiny" / "cases").glob("*.json"))
    bad = {cases[0]: b"{}", cases[1]: b"[]", cases[2]: b"null", cases[3]: cases[3].read_bytes()[:40],
           cases[4]: b"\xff\xfe garbage"}
    for f, data in bad.items():
        f.write_bytes(data)
    wrong_key = json.loads(cases[5].read_text())
    wrong_key["key"] = "0" * 20
    cases[5].write_text(json.dumps(wrong_key))
    npz = store / "tiny" / "traj" / f"{cases[6].stem}.npz"
    npz.write_bytes(npz.read_bytes()[:100])  # a truncated trajectory
    res = cli("run", p, "--store", store, "--workers", "1", "--quiet")
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    moved = [ln for ln in res.stderr.splitlines() if "corrupt" in ln]
    assert len(moved) == 7
    for f in [*bad, cases[5], cases[6]]:
        assert sum(f.name in ln for ln in moved) == 1  # one line each, naming the file
    assert "7 solved now, 1 from the store" in res.stdout
    assert len(list((store / "tiny" / "corrupt").glob("*.json"))) == 7
    assert_same(records(store), reference)


def test_store_files_respect_the_umask_and_temporaries_of_live_writers_stay(tmp_path):
    st = Store(tmp_path, "s")
    st.write_case("k" * 20, {"case": "c", "status": "x", "verified": False, "success": False, "cost": 1.0},
                  {"t": np.arange(3.0)})
    umask = os.umask(0)
    os.umask(umask)
    for f in (st.cases_dir / f"{'k' * 20}.json", st.traj_dir / f"{'k' * 20}.npz"):
        assert f.stat().st_mode & 0o777 == 0o666 & ~umask
    from studies.store import _temp_name

    live = _temp_name(st.cases_dir / "a.json")
    live.write_text("being written")
    dead_pid = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                              text=True).stdout.strip()
    dead = Path(str(live).replace(f".{os.getpid()}.", f".{dead_pid}."))
    dead.write_text("left by a killed run")
    assert st.clean_temporaries() == 1
    assert live.exists() and not dead.exists()


# -- kill -9 of the command line and of a worker ---------------------------------------------


@pytest.mark.parametrize("after, sig", [(1, signal.SIGKILL), (4, signal.SIGKILL), (2, signal.SIGTERM)])
def test_kill_of_the_cli_on_a_pool_run_then_resume(tmp_path, reference, after, sig):
    p, store = study_file(tmp_path), tmp_path / "store"
    proc = start("run", p, "--store", store, "--workers", "2", "--quiet")
    wait_for_records(store, after, proc)
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGTERM:  # stopped at once, in one line
        assert "interrupted" in err and "Traceback" not in err
    # The pool's workers notice their parent is gone and stop (no orphan keeps writing).
    deadline = time.time() + 30
    while group_members(proc.pid) and time.time() < deadline:
        time.sleep(0.1)
    orphans = group_members(proc.pid)
    for pid in orphans:  # leave nothing running, whatever the outcome
        os.kill(pid, signal.SIGKILL)
    assert not orphans, "the CLI's children outlived it"
    partial = records(store)
    assert after <= len(partial) < N_CASES
    assert_same(partial, reference, complete=False)
    res = cli("run", p, "--store", store, "--workers", "1", "--quiet")
    assert res.returncode == 0, res.stderr
    assert_same(records(store), reference)


def test_kill_9_of_a_pool_worker_mid_run(tmp_path, reference):
    p, store = study_file(tmp_path), tmp_path / "store"
    proc = start("run", p, "--store", store, "--workers", "2", "--quiet")
    wait_for_records(store, 2, proc)
    workers = [c for c in children(proc.pid) if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text()]
    assert workers
    os.kill(workers[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=240)
    assert proc.returncode == 0, err
    assert_same(records(store), reference)


def test_two_concurrent_runs_on_one_store(tmp_path, reference):
    p, store = study_file(tmp_path), tmp_path / "store"
    a = start("run", p, "--store", store, "--workers", "1", "--quiet")
    b = start("run", p, "--store", store, "--workers", "1", "--quiet")
    for proc in (a, b):
        out, err = proc.communicate(timeout=240)
        assert proc.returncode == 0, err
        assert "Traceback" not in err and "corrupt" not in err
    assert_same(records(store), reference)
    assert len(list((store / "tiny" / "cases").glob("*.json"))) == N_CASES
    assert not list((store / "tiny" / "cases").glob(".*.tmp"))


# -- Dask: a real scheduler and worker processes ----------------------------------------------


@pytest.fixture
def dask_cluster(tmp_path):
    pytest.importorskip("distributed")
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)],
                              env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)]
    deadline = time.time() + 60
    while not sched_file.exists() and time.time() < deadline:
        time.sleep(0.1)
    address = json.loads(sched_file.read_text())["address"]

    def add_worker():
        w = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                              "--no-nanny", "--no-dashboard"], env=ENV, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
        procs.append(w)
        return w

    yield address, add_worker
    for proc in procs:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_dask_streams_cases_so_a_killed_cli_keeps_them(tmp_path, reference, dask_cluster):
    address, add_worker = dask_cluster
    add_worker()
    # One chain (a warm-started sweep) on one worker: before streaming, nothing came
    # back until the whole chain ended. (A sweep's cases are final after its backward
    # pass, so they may all arrive before the kill; none may be lost.)
    p = study_file(tmp_path, text=STUDY.format(name="tiny", timeout=120, repeats=2)
                   .replace("continuation = false", "continuation = true"))
    store = tmp_path / "store"
    proc = start("run", p, "--store", store, "--scheduler", address, "--quiet", "--cluster-timeout", "60")
    wait_for_records(store, 2, proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = records(store)
    assert 2 <= len(partial) <= N_CASES
    for case, (cost, verified, status) in partial.items():
        assert status == reference[case][2] and verified == reference[case][1]
        # warm-started from the neighbour, not cold: the same optimum to IPOPT's tolerance
        assert cost == pytest.approx(reference[case][0], rel=1e-6)


def test_kill_9_of_a_dask_worker_mid_run(tmp_path, reference, dask_cluster):
    address, add_worker = dask_cluster
    doomed, _ = add_worker(), add_worker()
    p, store = study_file(tmp_path), tmp_path / "store"
    proc = start("run", p, "--store", store, "--scheduler", address, "--quiet", "--cluster-timeout", "60")
    wait_for_records(store, 2, proc)
    os.killpg(doomed.pid, signal.SIGKILL)  # the scheduler gives its chains to the other worker
    out, err = proc.communicate(timeout=240)
    assert proc.returncode == 0, err
    assert_same(records(store), reference)


def test_dask_cluster_that_loses_every_worker_is_a_clear_error(tmp_path, dask_cluster):
    address, add_worker = dask_cluster
    worker = add_worker()
    p, store = study_file(tmp_path, repeats=4), tmp_path / "store"
    proc = start("run", p, "--store", store, "--scheduler", address, "--quiet", "--cluster-timeout", "5")
    wait_for_records(store, 1, proc)
    os.killpg(worker.pid, signal.SIGKILL)
    out, err = proc.communicate(timeout=90)
    assert proc.returncode == 2, err
    assert "no worker" in err and "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1
    records(store)  # what was stored is whole


def test_unreachable_scheduler_is_one_line(tmp_path):
    line = one_line_error(cli("run", study_file(tmp_path), "--scheduler", "tcp://127.0.0.1:9",
                              "--cluster-timeout", "2", "--quiet"))
    assert "cannot reach the Dask scheduler" in line


# -- keys, retries and time limits ---------------------------------------------------------


def test_repeats_is_in_the_key_and_failed_cases_are_retried(tmp_path):
    p, store = study_file(tmp_path, timeout=0.05, repeats=1), tmp_path / "store"
    first = cli("run", p, "--store", store, "--workers", "1", "--quiet", "--only", "p0/*/P0=0.02")
    assert first.returncode == 0, first.stderr
    (status,) = [s for _, _, s in records(store).values()]
    assert status in ("timeout", "Maximum_WallTime_Exceeded")
    same = cli("run", p, "--store", store, "--workers", "1", "--quiet", "--only", "p0/*/P0=0.02")
    assert "0 solved now" in same.stdout  # the same limits: the failure is the result
    p = study_file(tmp_path, timeout=120, repeats=1)  # a larger limit: it is solved again
    again = cli("run", p, "--store", store, "--workers", "1", "--quiet", "--only", "p0/*/P0=0.02")
    assert "1 solved now" in again.stdout
    ((_, verified, status),) = records(store).values()
    assert status == "Solve_Succeeded"
    retry = cli("run", p, "--store", store, "--workers", "1", "--quiet", "--only", "p0/*/P0=0.02",
                "--retry-failed")
    # --retry-failed solves again what did not verify (16 nodes may miss the
    # verification tolerance), and keeps what did.
    assert f"{0 if verified else 1} solved now" in retry.stdout
    p = study_file(tmp_path, timeout=120, repeats=2)
    assert "1 solved now" in cli("run", p, "--store", store, "--workers", "1", "--quiet", "--only",
                                 "p0/*/P0=0.02").stdout


def test_ipopt_table_in_a_study_file_and_errors_make_the_run_fail(tmp_path):
    p, store = study_file(tmp_path), tmp_path / "store"
    ok = cli("run", p, "--store", store, "--workers", "1", "--quiet", "--only", "p0/*/P0=0.02")
    assert ok.returncode == 0, ok.stderr
    assert [s for _, _, s in records(store).values()] == ["Solve_Succeeded"]
    bad = study_file(tmp_path, name="bad", text=STUDY.format(name="bad", timeout=60, repeats=1).replace(
        "print_level = 0", "no_such_ipopt_option = 1"))
    res = cli("run", bad, "--store", store, "--workers", "1", "--quiet", "--only", "p0/*/P0=0.02")
    assert res.returncode == 1
    assert "raised an error" in res.stderr


def test_a_case_past_its_limit_is_a_timeout_whatever_it_is_made_of(tmp_path):
    # Building a 200-node pseudospectral NLP takes seconds outside IPOPT (whose
    # max_wall_time counts the solve only): the case is still stopped and recorded
    # as timed out, on the pool and in-process.
    text = STUDY.format(name="slow", timeout=0.3, repeats=1).replace("nodes = 16", "nodes = 200").replace(
        "[0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035]", "[0.01, 0.02]")
    p = study_file(tmp_path, name="slow", text=text)
    for workers in ("2", "1"):
        store = tmp_path / f"store{workers}"
        res = cli("run", p, "--store", store, "--workers", workers, "--quiet")
        assert res.returncode == 0, res.stderr
        got = records(store, "slow")
        assert len(got) == 2 and all(s == "timeout" for _, _, s in got.values())


def test_the_hard_limit_kills_a_worker_that_never_returns_to_python(tmp_path):
    # What the pool's parent does with a case past case_timeout_s plus the grace:
    # the worker (here a process stuck in a C call that ignores signals' Python
    # handlers) is killed, and the case is recorded as timed out.
    from studies import load_study
    from studies.runner import _stop_overdue, versions

    study = load_study(study_file(tmp_path, timeout=0.5))
    case = study.cases[0]
    stuck = subprocess.Popen([sys.executable, "-c", "import signal, time; signal.signal(signal.SIGALRM, "
                              "signal.SIG_IGN); time.sleep(600)"])

    class Progress:
        def update(self, case_id, outcome):
            self.outcome = outcome

    st, done, progress = Store(tmp_path / "store", study.name), set(), Progress()
    running = {case.chain: (case.case_id, stuck.pid, time.monotonic() - 10.0)}
    _stop_overdue(running, done, {case.case_id: case}, 3.0, st, study, versions()["hopstudy"], progress)
    assert stuck.wait(timeout=10) == -signal.SIGKILL
    row = st.load(case.key(versions()["hopstudy"]))
    assert row["status"] == "timeout" and not row["verified"] and done == {case.case_id}
    assert progress.outcome == "timeout"  # counted as a timeout, apart from errors and verdicts


# -- bad input: one line, exit status 2, before any work -------------------------------------


@pytest.mark.parametrize("name", ["..", ".", ".hidden", "a/b"])
def test_a_study_name_that_would_leave_its_folder_is_refused(tmp_path, name):
    p = study_file(tmp_path, text=STUDY.format(name="x", timeout=60, repeats=1).replace('"x"', json.dumps(name)))
    line = one_line_error(cli("run", p, "--store", tmp_path / "store"))
    assert "study.name" in line and str(p) in line
    assert not (tmp_path / "store").exists()


def test_size_limits_are_checked_before_any_work(tmp_path):
    huge = study_file(tmp_path, name="huge", text=STUDY.format(name="huge", timeout=60, repeats=1).replace(
        "[0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035]", "{ start = 0, stop = 1, num = 10000000 }"))
    line = one_line_error(cli("run", huge, "--store", tmp_path / "store", timeout=60))
    assert "num" in line and "--max-cases" in line
    line = one_line_error(cli("run", study_file(tmp_path), "--store", tmp_path / "store", "--max-cases", "4"))
    assert "8 cases" in line and "--max-cases" in line
    assert "`max_cases`" in one_line_error(cli("run", study_file(tmp_path), "--max-cases", "0"))
    assert "`cluster_timeout_s`" in one_line_error(cli("run", study_file(tmp_path), "--cluster-timeout", "-1"))
    line = one_line_error(cli("solve", "seed-umax15", "--nodes", "100000", timeout=60))
    assert "GiB" in line and "nodes" in line
    assert not (tmp_path / "store").exists()


def test_bad_files_and_folders_are_one_line_errors(tmp_path):
    p = study_file(tmp_path)
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    assert "is a file" in one_line_error(cli("run", p, "--store", a_file, "--quiet"))
    assert "is a file" in one_line_error(cli("report", p, "--out", a_file, "--store", tmp_path / "s"))
    line = one_line_error(cli("solve", "seed-umax15", "--nodes", "12", "--plot", tmp_path / "no" / "x.png"))
    assert "no folder" in line  # refused before the solve, so no result is lost
    line = one_line_error(cli("solve", "seed-umax15", "--set", "params.lS1=1e308"))
    assert "dynamics are not finite" in line  # was "SVD did not converge", a traceback
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(b"[study]\nname = 'caf\xe9'\n")
    line = one_line_error(cli("run", latin1))
    assert str(latin1) in line and "UTF-8" in line


def test_a_complete_store_is_only_read(tmp_path, reference):
    # What lets a report be built from a read-only store (testable as root too):
    # a run with nothing to do creates, changes and removes no file.
    p, store = study_file(tmp_path), tmp_path / "store"
    shutil.copytree(reference.store, store)
    before = {f: f.stat().st_mtime_ns for f in store.rglob("*")}
    res = cli("run", p, "--store", store, "--quiet")
    assert res.returncode == 0, res.stderr
    assert "0 solved now" in res.stdout
    assert {f: f.stat().st_mtime_ns for f in store.rglob("*")} == before


def test_a_store_that_cannot_be_written_is_refused_before_any_work(tmp_path, monkeypatch):
    from studies.store import StoreError

    st = Store(tmp_path / "store", "s")
    (tmp_path / "store").mkdir()
    monkeypatch.setattr(os, "access", lambda path, mode: False)  # what a read-only folder answers
    with pytest.raises(StoreError, match="not writable"):
        st.check(write=True)
    st.check(write=False)  # reading is fine


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_store(tmp_path, reference):
    p, store = study_file(tmp_path), tmp_path / "store"
    shutil.copytree(reference.store, store)
    for d in [store, *store.rglob("*")]:
        if d.is_dir():
            d.chmod(0o555)
    try:
        res = cli("run", p, "--store", store, "--quiet")  # complete: read only
        assert res.returncode == 0, res.stderr
        res = cli("run", p, "--store", store, "--quiet", "--force")
        assert "not writable" in one_line_error(res)
    finally:
        for d in [store, *store.rglob("*")]:
            if d.is_dir():
                d.chmod(0o755)


def test_a_killed_report_build_leaves_no_stage_folder(tmp_path):
    from reports.build import _HOST, _clean_stale_stages

    dead_pid = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                              text=True).stdout.strip()
    stale = tmp_path / f".mixed-stage-{_HOST}-{dead_pid}-abc123"
    live = tmp_path / f".mixed-stage-{_HOST}-{os.getpid()}-def456"
    for d in (stale, live):
        (d / "mixed_files").mkdir(parents=True)
    _clean_stale_stages(tmp_path)
    assert not stale.exists() and live.exists()
