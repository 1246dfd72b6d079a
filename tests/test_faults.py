"""Faults and bad input, driven through the real command line in subprocesses.

After each fault the store is checked against an uninterrupted run: every finished
case present exactly once, with the same cost (to 1e-9) and the same verified flag,
and nothing partial counted as done. The study's cases are cold solves
(``continuation = false``), so a case's result does not depend on where a run was
interrupted; warm-started chains are compared across runners in test_studies.
"""

import contextlib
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

#: Slow: solves, subprocesses or studies (CI runs them; `pytest -m "not slow"` skips them).
pytestmark = pytest.mark.slow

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


def cli(*args, timeout=240, prefix=(), **kw):
    return subprocess.run(
        [*prefix, *CLI, *map(str, args)], env=ENV, capture_output=True, text=True, timeout=timeout, **kw
    )


def cli_many(*commands, timeout=240):
    """Run independent CLI commands at once (bad inputs: most of their time is the
    start-up); their CompletedProcess, in order."""
    procs = [
        subprocess.Popen([*CLI, *map(str, c)], env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for c in commands
    ]
    out = []
    for proc in procs:
        stdout, stderr = proc.communicate(timeout=timeout)
        out.append(subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr))
    return out


def start(*args):
    return subprocess.Popen(
        [*CLI, *map(str, args)],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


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
    """The same verdicts, and the same cost where the solver converged. Where it
    declared the problem infeasible, the cost is wherever IPOPT's restoration stopped,
    which follows the rounding of the process that solved it (a case recomputed in a
    fresh worker after a kill: 7.6e-9 relative, measured 2026-12-24); the verdict is
    the result there."""
    from methods.outcome import Outcome, outcome_of

    if complete:
        assert set(got) == set(ref)
    for case, (cost, verified, status) in got.items():
        assert verified == ref[case][1] and status == ref[case][2], case
        if outcome_of(status) is not Outcome.INFEASIBLE:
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
    res = cli("run", study_file(d), "--store", d / "store", "--workers", "2", "--quiet")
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
    bad = {
        cases[0]: b"{}",
        cases[1]: b"[]",
        cases[2]: b"null",
        cases[3]: cases[3].read_bytes()[:40],
        cases[4]: b"\xff\xfe garbage",
    }
    for f, data in bad.items():
        f.write_bytes(data)
    wrong_key = json.loads(cases[5].read_text())
    wrong_key["key"] = "0" * 20
    cases[5].write_text(json.dumps(wrong_key))
    npz = store / "tiny" / "traj" / f"{cases[6].stem}.npz"
    npz.write_bytes(npz.read_bytes()[:100])  # a truncated trajectory
    res = cli("run", p, "--store", store, "--workers", "2", "--quiet")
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
    st.write_case(
        "k" * 20, {"case": "c", "status": "x", "verified": False, "success": False, "cost": 1.0}, {"t": np.arange(3.0)}
    )
    umask = os.umask(0)
    os.umask(umask)
    for f in (st.cases_dir / f"{'k' * 20}.json", st.traj_dir / f"{'k' * 20}.npz"):
        assert f.stat().st_mode & 0o777 == 0o666 & ~umask
    from studies.store_files import _temp_name

    live = _temp_name(st.cases_dir / "a.json")
    live.write_text("being written")
    dead_pid = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    dead = Path(str(live).replace(f".{os.getpid()}.", f".{dead_pid}."))
    dead.write_text("left by a killed run")
    assert st.clean_temporaries() == 1
    assert live.exists() and not dead.exists()


# -- kill -9 of the command line and of a worker ---------------------------------------------


@pytest.mark.parametrize("after, sig", [(1, signal.SIGKILL), (4, signal.SIGKILL), (2, signal.SIGTERM)])
def test_kill_of_the_cli_on_a_pool_run_then_resume(tmp_path, reference, after, sig):
    # More repeats than the reference's (not part of a case's id): with compiled
    # verification a case takes tens of ms, and the run could end before the kill lands.
    p, store = study_file(tmp_path, repeats=8), tmp_path / "store"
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
    res = cli("run", p, "--store", store, "--workers", "2", "--quiet")
    assert res.returncode == 0, res.stderr
    assert_same(records(store), reference)
    assert not list((store / "tiny" / "locks").iterdir())  # the killed run's are cleaned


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
    assert not list((store / "tiny" / "locks").iterdir())  # each removed by its holder


def test_a_case_another_run_holds_is_waited_for_not_computed_again(tmp_path, reference):
    p, store = study_file(tmp_path), tmp_path / "store"
    ref = Store(reference.store, "tiny")
    (key,) = [k for k in ref.keys() if ref.row(k)["case"].endswith("P0=0.035")]
    holder = Store(store, "tiny")  # another run, computing the case
    holder.claim(key)
    proc = start("run", p, "--store", store, "--workers", "2", "--quiet", "--only", "p0/*/P0=0.03*")
    try:
        wait_for_records(store, 1, proc)  # P0=0.03, while P0=0.035 waits for its lock
        time.sleep(1.0)
        assert proc.poll() is None and not (holder.cases_dir / f"{key}.json").exists()
        holder.write_case(key, ref.row(key), ref.trajectory(key))
        written = (holder.cases_dir / f"{key}.json").read_bytes()
    finally:
        holder.release(key)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert (holder.cases_dir / f"{key}.json").read_bytes() == written  # taken from the store, not redone
    assert_same(records(store), {c: v for c, v in reference.items() if c.startswith("p0/") and "P0=0.03" in c})


def test_lock_files_are_removed_by_their_holder_and_those_of_dead_holders_cleaned(tmp_path):
    import threading

    a, b = Store(tmp_path, "s"), Store(tmp_path, "s")  # two holders, as two processes: two open files
    a.claim("k")
    lock = a.locks_dir / "k.lock"
    got = threading.Event()
    waiter = threading.Thread(target=lambda: (b.claim("k"), got.set()))
    waiter.start()
    time.sleep(0.3)  # b now waits on the file a holds
    assert not got.is_set()
    a.release("k")  # removes the file, then unlocks: b is granted a removed file, and retries
    waiter.join(timeout=10)
    assert got.is_set() and lock.exists()
    assert b.clean_stale_locks() == 0 and lock.exists()  # held: not stale
    c = Store(tmp_path, "s")
    blocked = threading.Thread(target=c.claim, args=("k",), daemon=True)
    blocked.start()
    blocked.join(timeout=0.3)
    assert blocked.is_alive()  # b holds the file at the path: no second holder
    b.release("k")
    blocked.join(timeout=10)
    c.release("k")
    assert not lock.exists()
    dead = a.locks_dir / "dead.lock"  # a process killed while it held a lock leaves the file
    subprocess.run(
        [
            sys.executable,
            "-c",
            f"import fcntl, os; fd = os.open({str(dead)!r}, os.O_RDWR | os.O_CREAT);"
            " fcntl.flock(fd, fcntl.LOCK_EX); os.kill(os.getpid(), 9)",
        ]
    )
    assert dead.exists()
    a.claim("live")
    assert a.clean_stale_locks() == 1
    assert not dead.exists() and (a.locks_dir / "live.lock").exists()
    a.release("live")


# -- Dask: a real scheduler and worker processes ----------------------------------------------


@pytest.fixture(scope="module")
def dask_scheduler(tmp_path_factory):
    """One real scheduler for the module's Dask tests (each test starts its own workers)."""
    pytest.importorskip("distributed")
    sched_file = tmp_path_factory.mktemp("dask") / "scheduler.json"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(sched_file),
        ],
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline, address = time.time() + 60, None
    while address is None and time.time() < deadline:
        # The scheduler creates the file before it writes it: wait until it parses.
        try:
            address = json.loads(sched_file.read_text())["address"]
        except (FileNotFoundError, ValueError, KeyError):
            time.sleep(0.1)
    assert address is not None, "the Dask scheduler wrote no address within 60 s"
    yield address
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@pytest.fixture
def dask_cluster(dask_scheduler):
    """``(address, add_worker)``: the module's scheduler, and a function that starts a
    worker process (``nanny=True``: under a nanny, as ``dask worker`` runs by default,
    which makes the worker daemonic); every worker is killed at the test's end."""
    procs = []

    def add_worker(nanny=False):
        w = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                dask_scheduler,
                "--nthreads",
                "1",
                *([] if nanny else ["--no-nanny"]),
                "--no-dashboard",
            ],
            env=ENV,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        procs.append(w)
        return w

    yield dask_scheduler, add_worker
    for proc in procs:
        with contextlib.suppress(ProcessLookupError):  # the worker, its nanny and the chain's process
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_dask_streams_cases_so_a_killed_cli_keeps_them(tmp_path, reference, dask_cluster):
    address, add_worker = dask_cluster
    add_worker()
    # One chain (a warm-started sweep) on one worker: before streaming, nothing came
    # back until the whole chain ended. (A sweep's cases are final after its backward
    # pass, so they may all arrive before the kill; none may be lost.)
    p = study_file(
        tmp_path,
        text=STUDY.format(name="tiny", timeout=120, repeats=2).replace("continuation = false", "continuation = true"),
    )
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
    proc = start("run", p, "--store", store, "--scheduler", address, "--quiet", "--cluster-timeout", "3")
    wait_for_records(store, 1, proc)
    os.killpg(worker.pid, signal.SIGKILL)
    out, err = proc.communicate(timeout=90)
    assert proc.returncode == 2, err
    assert "no worker" in err and "Traceback" not in err
    assert len([ln for ln in err.splitlines() if ln.strip()]) == 1
    records(store)  # what was stored is whole


def test_unreachable_scheduler_is_one_line(tmp_path):
    line = one_line_error(
        cli("run", study_file(tmp_path), "--scheduler", "tcp://127.0.0.1:9", "--cluster-timeout", "2", "--quiet")
    )
    assert "cannot reach the Dask scheduler" in line


# -- keys, retries and time limits ---------------------------------------------------------


def test_repeats_is_in_the_key_and_failed_cases_are_retried(tmp_path):
    # In Python (studies.run is what the CLI calls; `ran` is its "N solved now"), so
    # five runs in a row do not pay five command-line start-ups.
    from studies import run

    def again(timeout, repeats, **kw):
        p = study_file(tmp_path, timeout=timeout, repeats=repeats)
        return run(p, store=tmp_path / "store", workers=1, quiet=True, only="p0/*/P0=0.02", **kw).ran

    # 1 ms: less than any build and solve (an MX build of this NLP alone takes ~15 ms).
    assert again(0.001, 1) == 1
    (status,) = [s for _, _, s in records(tmp_path / "store").values()]
    assert status in ("timeout", "Maximum_WallTime_Exceeded")
    assert again(0.001, 1) == 0  # the same limits: the failure is the result
    assert again(120, 1) == 1  # a larger limit: it is solved again
    ((_, verified, status),) = records(tmp_path / "store").values()
    assert status == "Solve_Succeeded"
    # --retry-failed solves again what did not verify (16 nodes may miss the
    # verification tolerance), and keeps what did.
    assert again(120, 1, retry_failed=True) == (0 if verified else 1)
    assert again(120, 2) == 1


def test_ipopt_table_in_a_study_file_and_an_unknown_ipopt_option_is_refused(tmp_path):
    p, store = study_file(tmp_path), tmp_path / "store"
    bad = study_file(
        tmp_path,
        name="bad",
        text=STUDY.format(name="bad", timeout=60, repeats=1).replace("print_level = 0", "no_such_ipopt_option = 1"),
    )
    ok, res = cli_many(
        *[("run", f, "--store", store, "--workers", "1", "--quiet", "--only", "p0/*/P0=0.02") for f in (p, bad)]
    )
    assert ok.returncode == 0, ok.stderr
    assert [s for _, _, s in records(store).values()] == ["Solve_Succeeded"]
    # An option IPOPT does not have is refused before any work (methods.ipopt_options),
    # naming the file and the option, rather than failing every case at run time.
    line = one_line_error(res)
    assert str(bad) in line and "'no_such_ipopt_option' is not an IPOPT option" in line


LIMIT_STUDY = """
[study]
name = "slow"
case_timeout_s = 0.3

[scenarios.s15]
base = "seed-umax15"

# 100,000 solves, each well inside the limit (so IPOPT's max_wall_time never stops
# one): not stopped, the case would run for hours.
[[group]]
id = "many"
scenario = "s15"
methods = [{ method = "lgl", nodes = 12, ipopt = { print_level = 0 } }]
repeats = 100000

# Building a 200-node NLP takes seconds, outside IPOPT.
[[group]]
id = "big"
scenario = "s15"
methods = [{ method = "lgl", nodes = 200, ipopt = { print_level = 0 } }]
"""


@pytest.mark.parametrize("runner", ["--workers 1", "--workers 2", "dask"])
def test_a_case_past_its_limit_is_stopped_and_recorded_as_timed_out(tmp_path, runner, request):
    if runner == "dask":  # a worker under its nanny (a daemonic process, as `dask worker` starts)
        address, add_worker = request.getfixturevalue("dask_cluster")
        add_worker(nanny=True)
        args = ["--scheduler", address, "--cluster-timeout", "60"]
    else:
        args = runner.split()
    p, store = study_file(tmp_path, name="slow", text=LIMIT_STUDY), tmp_path / "store"
    res = cli("run", p, "--store", store, *args, "--quiet", timeout=180)
    assert res.returncode == 0, res.stderr
    got = records(store, "slow")
    assert sorted(c.split("/")[0] for c in got) == ["big", "many"]
    assert all(s == "timeout" and not v for _, v, s in got.values()), got


def test_the_hard_limit_kills_a_worker_that_never_returns_to_python(tmp_path):
    # What the pool's parent does with a case past case_timeout_s plus the grace:
    # the worker (here a process stuck in a C call that ignores signals' Python
    # handlers) is killed, and the case is recorded as timed out.
    from studies import load_study
    from studies.pool import _stop_overdue
    from studies.record_fields import versions

    study = load_study(study_file(tmp_path, timeout=0.5))
    case = study.cases[0]
    stuck = subprocess.Popen(
        [sys.executable, "-c", "import signal, time; signal.signal(signal.SIGALRM, signal.SIG_IGN); time.sleep(600)"]
    )

    class Progress:
        def update(self, case_id, outcome):
            self.outcome = outcome

    st, done, progress = Store(tmp_path / "store", study.name), set(), Progress()
    running = {case.chain: (case.case_id, stuck.pid, time.monotonic() - 10.0)}
    _stop_overdue(
        running, done, {case.case_id: case}, 3.0, st.write_case, study.case_timeout_s, versions()["hopstudy"], progress
    )
    assert stuck.wait(timeout=10) == -signal.SIGKILL
    row = st.load(case.key(versions()["hopstudy"]))
    assert row["status"] == "timeout" and not row["verified"] and done == {case.case_id}
    assert progress.outcome == "timeout"  # counted as a timeout, apart from errors and verdicts


# -- bad input: one line, exit status 2, before any work -------------------------------------


def test_a_study_name_that_would_leave_its_folder_is_refused(tmp_path):
    files = []
    for i, name in enumerate(["..", ".", ".hidden", "a/b"]):
        text = STUDY.format(name="x", timeout=60, repeats=1).replace('"x"', json.dumps(name))
        files.append(study_file(tmp_path, name=f"study{i}", text=text))
    for p, res in zip(files, cli_many(*[("run", p, "--store", tmp_path / "store") for p in files])):
        line = one_line_error(res)
        assert "study.name" in line and str(p) in line
    assert not (tmp_path / "store").exists()


def test_size_limits_are_checked_before_any_work(tmp_path):
    huge = study_file(
        tmp_path,
        name="huge",
        text=STUDY.format(name="huge", timeout=60, repeats=1).replace(
            "[0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035]", "{ start = 0, stop = 1, num = 10000000 }"
        ),
    )
    p = study_file(tmp_path)
    sweep, cases, zero, cluster, mesh = map(
        one_line_error,
        cli_many(
            ("run", huge, "--store", tmp_path / "store"),
            ("run", p, "--store", tmp_path / "store", "--max-cases", "4"),
            ("run", p, "--max-cases", "0"),
            ("run", p, "--cluster-timeout", "-1"),
            ("solve", "seed-umax15", "--nodes", "100000"),
            timeout=60,
        ),
    )
    assert "num" in sweep and "--max-cases" in sweep
    assert "8 cases" in cases and "--max-cases" in cases
    assert "`max_cases`" in zero and "`cluster_timeout_s`" in cluster
    assert "GiB" in mesh and "nodes" in mesh
    assert not (tmp_path / "store").exists()


def test_bad_files_and_folders_are_one_line_errors(tmp_path):
    p = study_file(tmp_path)
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(b"[study]\nname = 'caf\xe9'\n")
    store, out, plot, nan, utf8 = map(
        one_line_error,
        cli_many(
            ("run", p, "--store", a_file, "--quiet"),
            ("report", p, "--out", a_file, "--store", tmp_path / "s"),
            ("solve", "seed-umax15", "--nodes", "12", "--plot", tmp_path / "no" / "x.png"),
            ("solve", "seed-umax15", "--set", "params.lS1=1e308"),
            ("run", latin1),
        ),
    )
    assert "is a file" in store and "is a file" in out
    assert "no folder" in plot  # refused before the solve, so no result is lost
    assert "dynamics are not finite" in nan  # was "SVD did not converge", a traceback
    assert str(latin1) in utf8 and "UTF-8" in utf8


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


def unprivileged() -> list | None:
    """A command prefix under which read-only folders cannot be written: none for a
    user; for root, ``unshare -U`` (a user namespace without mappings: the files keep
    their owner, but root's capabilities do not apply to them there); None where
    neither works."""
    if os.geteuid() != 0:
        return []
    if shutil.which("unshare") and subprocess.run(["unshare", "-U", "true"], capture_output=True).returncode == 0:
        return ["unshare", "-U"]
    return None


@pytest.mark.skipif(unprivileged() is None, reason="root, and no user namespace (unshare -U) to drop its rights")
def test_read_only_store(tmp_path, reference):
    p, store = study_file(tmp_path), tmp_path / "store"
    shutil.copytree(reference.store, store)
    for d in [store, *store.rglob("*")]:
        if d.is_dir():
            d.chmod(0o555)
    try:
        probe = subprocess.run([*unprivileged(), "touch", store / "probe"], capture_output=True)
        assert probe.returncode != 0, "the store is writable: the test would prove nothing"
        res = cli("run", p, "--store", store, "--quiet", prefix=unprivileged())  # complete: read only
        assert res.returncode == 0, res.stderr
        res = cli("run", p, "--store", store, "--quiet", "--force", prefix=unprivileged())
        assert "not writable" in one_line_error(res)
    finally:
        for d in [store, *store.rglob("*")]:
            if d.is_dir():
                d.chmod(0o755)


def test_a_killed_report_build_leaves_no_stage_folder(tmp_path):
    from reports.build import _HOST, _clean_stale_stages

    dead_pid = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout.strip()
    stale = tmp_path / f".mixed-stage-{_HOST}-{dead_pid}-abc123"
    live = tmp_path / f".mixed-stage-{_HOST}-{os.getpid()}-def456"
    for d in (stale, live):
        (d / "mixed_files").mkdir(parents=True)
    _clean_stale_stages(tmp_path)
    assert not stale.exists() and live.exists()
