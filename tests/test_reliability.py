"""Reliability of a study's store (issue 26): a study always resumes, a record that
was altered is not believed, derived tables follow the records, shared stores.

The studies here are tiny warm-started sweeps whose cases all verify (lgl at 16 nodes
at P0 = 0.035 ... 0.05 on ``seed-umax15``), so that a chain's first case to compute
has a verified case stored before it: the warm start then comes from the store.
"""

import json
import os
import re
import shutil
import textwrap
from pathlib import Path

import pytest

from studies import run
from studies.store import Store
from tests.test_faults import dask_cluster, dask_scheduler  # noqa: F401 (fixtures)

SWEEP = """
[study]
name = "warm"
case_timeout_s = 120

[scenarios.s15]
base = "seed-umax15"

[[group]]
id = "p0"
scenario = "s15"
sweep = {{ P0 = [{values}] }}
methods = [{{ method = "lgl", nodes = 16, ipopt = {{ print_level = 0 }} }}]
continuation = true
"""
ALL = (0.035, 0.04, 0.045)


def sweep_file(d, values=ALL):
    p = d / "warm.toml"
    p.write_text(textwrap.dedent(SWEEP.format(values=", ".join(map(str, values)))))
    return p


def by_p0(res) -> dict:
    t = res.solves
    return {float(p): (bool(v), float(c)) for p, v, c in zip(t["P0"], t["verified"], t["cost"])}


@pytest.fixture(scope="module")
def warm_reference(tmp_path_factory):
    """The uninterrupted run of the whole sweep: P0 -> (verified, cost)."""
    d = tmp_path_factory.mktemp("warm-ref")
    res = run(sweep_file(d), workers=1, quiet=True, store=d / "store")
    ref = by_p0(res)
    assert all(v for v, _ in ref.values()), ref  # the premise: every case verifies
    ref_store = d / "store"
    return ref, ref_store


def assert_as_reference(res, ref):
    got = by_p0(res)
    assert set(got) == set(ref)
    for p0, (verified, cost) in got.items():
        # A case warm-started from a stored neighbour rather than an in-memory one:
        # the same optimum, to IPOPT's tolerance.
        assert verified == ref[p0][0] and cost == pytest.approx(ref[p0][1], rel=1e-6), p0


def runner_kwargs(runner, request):
    if runner == "dask":
        address, add_worker = request.getfixturevalue("dask_cluster")
        add_worker()
        return {"scheduler": address, "cluster_timeout_s": 60}
    return {"workers": int(runner)}


# -- 1. warm starts from the store pickle: every way a chain resumes ---------------------


@pytest.mark.slow
@pytest.mark.parametrize("runner", ["1", "2", "dask"])
def test_a_sweep_extended_by_one_value_resumes_from_its_stored_neighbour(tmp_path, warm_reference, runner, request):
    ref, _ = warm_reference
    kw = runner_kwargs(runner, request)
    run(sweep_file(tmp_path, ALL[:2]), quiet=True, store=tmp_path / "store", **kw)
    res = run(sweep_file(tmp_path), quiet=True, store=tmp_path / "store", **kw)
    assert (res.ran, res.skipped) == (1, 2)
    assert res.table["status"].ne("error").all(), res.table["error"].tolist()
    assert_as_reference(res, ref)


@pytest.mark.slow
def test_only_a_subset_then_the_whole_study(tmp_path, warm_reference):
    ref, _ = warm_reference
    p = sweep_file(tmp_path)
    first = run(p, workers=1, quiet=True, store=tmp_path / "store", only="*P0=0.035")
    assert first.ran == 1
    res = run(p, workers=1, quiet=True, store=tmp_path / "store")
    assert (res.ran, res.skipped) == (2, 1)
    assert_as_reference(res, ref)


@pytest.mark.slow
def test_retry_failed_on_a_reversed_sweep(tmp_path, warm_reference):
    ref, ref_store = warm_reference
    # The sweep runs from 0.045 down; its last case is stored as failed (an error), so
    # the retry's only case to compute has two verified cases stored before it.
    p = sweep_file(tmp_path, ALL[::-1])
    store = tmp_path / "store"
    shutil.copytree(ref_store, store)
    st = Store(store, "warm")
    (key,) = [k for k in st.keys() if st.row(k)["case"].endswith("P0=0.035")]
    row = {**st.row(key), "verified": False, "success": False, "status": "error", "error": "made up"}
    st.write_case(key, row, None)
    res = run(p, workers=1, quiet=True, store=store, retry_failed=True)
    assert (res.ran, res.skipped) == (1, 2)
    assert_as_reference(res, ref)


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["record", "trajectory"])
def test_a_damaged_record_mid_chain_is_recomputed_from_its_stored_neighbour(tmp_path, warm_reference, damage, capfd):
    ref, ref_store = warm_reference
    store = tmp_path / "store"
    shutil.copytree(ref_store, store)
    st = Store(store, "warm")
    (key,) = [k for k in st.keys() if st.row(k)["case"].endswith("P0=0.04")]
    if damage == "record":
        (st.cases_dir / f"{key}.json").write_text('{"key": ')
    else:
        npz = st.traj_dir / f"{key}.npz"
        npz.write_bytes(npz.read_bytes()[:100])
    res = run(sweep_file(tmp_path), workers=1, quiet=True, store=store)
    assert (res.ran, res.skipped) == (1, 2)
    assert "moved to" in capfd.readouterr().err
    assert_as_reference(res, ref)


# -- 2. records that check themselves ---------------------------------------------------


def _key_of(st, p0_suffix):
    (key,) = [k for k in st.keys() if st.row(k)["case"].endswith(p0_suffix)]
    return key


@pytest.mark.slow
@pytest.mark.parametrize("edit", ["cost", "verified", "copied", "copied-and-resigned"])
def test_an_altered_record_is_moved_aside_and_recomputed(tmp_path, warm_reference, edit, capfd):
    from studies.store import record_digest

    ref, ref_store = warm_reference
    store = tmp_path / "store"
    shutil.copytree(ref_store, store)
    st = Store(store, "warm", report=lambda msg: None)
    key = _key_of(st, "P0=0.045")  # the chain's last case: recomputed from its stored neighbour
    path = st.cases_dir / f"{key}.json"
    row = json.loads(path.read_text())
    if edit == "cost":
        row["cost"] = 1.0
    elif edit == "verified":
        row["verified"] = False  # a verified case made to look failed (and the reverse below)
    else:  # another case's record and trajectory under this key, only `key` edited
        other = _key_of(st, "P0=0.035")
        row = {**json.loads((st.cases_dir / f"{other}.json").read_text()), "key": key}
        shutil.copy(st.traj_dir / f"{other}.npz", st.traj_dir / f"{key}.npz")
        if edit == "copied-and-resigned":  # with a digest made to match: the identity check refuses it
            row["record_sha256"] = record_digest(row)
    path.write_text(json.dumps(row))
    res = run(sweep_file(tmp_path), workers=1, quiet=True, store=store)
    err = capfd.readouterr().err
    assert (res.ran, res.skipped) == (1, 2)
    assert sum(path.name in ln and "moved to" in ln for ln in err.splitlines()) == 1, err
    assert ("another case" in err) == (edit == "copied-and-resigned")
    assert len(list((store / "warm" / "corrupt").glob("*.json"))) == 1
    assert_as_reference(res, ref)


def test_a_record_whose_verified_was_set_is_not_counted(tmp_path):
    st = Store(tmp_path, "s", report=lambda msg: None)
    st.write_case(
        "k" * 20,
        {"case": "c", "status": "Infeasible_Problem_Detected", "verified": False, "success": False, "cost": 3.0},
        None,
    )
    assert st.load("k" * 20)["verified"] is False
    path = st.cases_dir / f"{'k' * 20}.json"
    path.write_text(path.read_text().replace('"verified": false', '"verified": true'))
    assert st.load("k" * 20) is None and not path.exists()


# -- 3. bad input named before any work, in the API and in study files -------------------


def test_an_infinite_bound_on_the_wrong_side_is_refused_by_ocp_naming_the_field():
    from methods import OCP

    inf = float("inf")
    common = dict(
        n_x=1,
        n_u=1,
        dynamics=lambda t, x, u: u,
        running_cost=lambda t, x, u: u[0] ** 2,
        t_final=1.0,
        x_initial=[0.0],
        x_final=[1.0],
    )
    for field, bounds in (("u_bounds", ([inf], [inf])), ("u_bounds", ([-inf], [-inf])), ("x_bounds", ([inf], [inf]))):
        with pytest.raises(ValueError, match=f"`{field}`.*index 0"):
            OCP(**common, **{field: bounds})
    OCP(**common, u_bounds=([-inf], [inf]))  # unbounded is fine


def test_the_shipped_ipopt_table_is_ipopts_own_option_list():
    from methods import ipopt_options

    live = ipopt_options.documented()
    assert len(live) > 200 and live == json.loads(ipopt_options.TABLE_FILE.read_text())
    assert live["max_iter"]["type"] == "integer" and live["tol"]["type"] == "real"
    assert live["mu_strategy"] == {"type": "string", "values": ["monotone", "adaptive"]}


@pytest.mark.parametrize(
    "ipopt, message",
    [
        ({"max_iter": "x"}, "`max_iter` is an integer option"),
        ({"tol": "small"}, "`tol`.*number"),
        ({"print_level": True}, "`print_level`.*integer"),
        ({"mu_strategy": "fast"}, "`mu_strategy` must be one of"),
        ({"max_itr": 5}, "'max_itr' is not an IPOPT option.*'max_iter'"),
    ],
)
def test_ipopt_options_are_checked_against_ipopts_list_with_their_name(tmp_path, ipopt, message):
    import hopmodel
    import methods
    from studies import StudyFileError, load_study

    ocp = hopmodel.flight_ocp(hopmodel.paper_scenario("seed-umax15"))
    for m in ("lgl", "trapezoid", "multiple-shooting"):
        with pytest.raises(ValueError, match=message):
            methods.solve(ocp, method=m, ipopt=ipopt)
    value = json.dumps(next(iter(ipopt.values())))  # TOML spells these values as JSON does
    text = (
        SWEEP.format(values="0.04")
        .replace("ipopt = {{ print_level = 0 }}", "")
        .replace("ipopt = { print_level = 0 }", f"ipopt = {{ {next(iter(ipopt))} = {value} }}")
    )
    p = tmp_path / "bad.toml"
    p.write_text(textwrap.dedent(text))
    with pytest.raises(StudyFileError, match=message) as err:
        load_study(p)
    assert str(p) in str(err.value)
    methods.get_method("lgl")(ipopt={"print_level": 0, "sb": "yes", "tol": 1, "linear_solver": "ma27"})  # valid


@pytest.mark.parametrize(
    "edit, field",
    [
        (("case_timeout_s = 120", "case_timeout_s = 1e20"), "study.case_timeout_s"),
        (("case_timeout_s = 120", "case_timeout_s = 0"), "study.case_timeout_s"),
        (('name = "warm"', 'name = "' + "n" * 250 + '"'), "study.name"),
        (('id = "p0"', 'id = "' + "g" * 250 + '"'), "group[0].id"),
    ],
)
def test_study_values_that_would_fail_later_are_refused_naming_the_field(tmp_path, edit, field):
    from studies import StudyFileError, load_study

    p = tmp_path / "s.toml"
    p.write_text(textwrap.dedent(SWEEP.format(values="0.04")).replace(*edit))
    with pytest.raises(StudyFileError, match=f"{p}: `{re.escape(field)}`"):
        load_study(p)


def test_a_deeply_nested_study_file_is_an_error_naming_the_file(tmp_path):
    from studies import StudyFileError, load_study

    p = tmp_path / "deep.toml"
    p.write_text(textwrap.dedent(SWEEP.format(values="0.04")) + "x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(StudyFileError, match=f"{p}: .*nested too deeply"):
        load_study(p)


def test_a_million_nodes_is_refused_at_once_by_solve_for_every_method_with_the_estimate():
    import hopmodel
    import methods

    ocp = hopmodel.flight_ocp(hopmodel.paper_scenario("seed-umax15"))
    for m in methods.available_methods():  # a ValueError before any work, not numpy's MemoryError
        option = "warm_start_nodes" if m == "indirect" else "nodes"
        with pytest.raises(ValueError, match=rf"`{option}` = 1000000.*unknowns.*GiB"):
            methods.solve(ocp, method=m, **{option: 10**6})
    n, need = methods.size.estimate(methods.get_method("lgl")(nodes=10**6), 3, 2)
    assert n == 5 * 10**6 and need == methods.size.PSEUDOSPECTRAL_BYTES_PER_NODE2 * 1e12


def test_the_command_line_refuses_a_million_nodes_in_one_line():
    from tests.test_faults import cli, one_line_error

    line = one_line_error(cli("solve", "seed-umax15", "--method", "trapezoid", "--nodes", "1000000"))
    assert "`nodes` = 1000000" in line and "GiB" in line


# -- 4. shared stores ----------------------------------------------------------------------


def as_user(uid: int, gid: int) -> list | None:
    """A command prefix that runs as user ``uid`` of group ``gid`` (no other groups)
    with umask 022, able to read everything (the interpreter lives under /root) but
    to write only where the files' modes let it; None when not root or no setpriv."""
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        return None
    return [
        "setpriv",
        f"--reuid={uid}",
        f"--regid={gid}",
        "--clear-groups",
        "--inh-caps=+dac_read_search",
        "--ambient-caps=+dac_read_search",
    ]


USER_RUN = """
import os, sys
import numpy as np
from studies.store import Store
os.umask(0o022)
st = Store(sys.argv[1], "s")
row = {"case": "c", "status": "Solve_Succeeded", "verified": True, "success": True, "cost": 1.0}
"""


@pytest.mark.slow
@pytest.mark.skipif(as_user(1001, 1500) is None, reason="needs root and setpriv to act as two users")
def test_a_setgid_store_is_shared_by_two_users_with_umask_022(tmp_path):
    import subprocess
    import sys
    import tempfile

    from tests.test_faults import ENV

    shared = Path(tempfile.mkdtemp(dir="/tmp"))
    try:
        os.chown(shared, 0, 1500)
        shared.chmod(0o2775)  # the group's folder: setgid, group-writable
        # User A writes a case, then dies holding the lock of another.
        a = subprocess.run(
            [
                *as_user(1001, 1500),
                sys.executable,
                "-c",
                USER_RUN
                + textwrap.dedent("""
            st.write_case("a" * 20, row, {"t": np.arange(3.0)})
            st.claim("b" * 20)
            os.kill(os.getpid(), 9)
        """),
                shared,
            ],
            env=ENV,
            capture_output=True,
            text=True,
        )
        assert a.returncode == -9, a.stderr
        lock = shared / "s" / "locks" / f"{'b' * 20}.lock"
        for p in (lock, shared / "s" / "cases" / f"{'a' * 20}.json", shared / "s" / "locks"):
            assert p.stat().st_uid == 1001 and p.stat().st_gid == 1500
            assert p.stat().st_mode & 0o060 == 0o060, (p, oct(p.stat().st_mode))  # despite umask 022
        # User B reads A's case, clears A's stale lock, computes that case and redoes A's.
        b = subprocess.run(
            [
                *as_user(1002, 1500),
                sys.executable,
                "-c",
                USER_RUN
                + textwrap.dedent("""
            assert st.load("a" * 20)["cost"] == 1.0
            assert st.clean_stale_locks() == 1
            st.write_case("b" * 20, row, {"t": np.arange(3.0)})
            st.write_case("a" * 20, {**row, "cost": 2.0}, None)
            assert st.load("a" * 20)["cost"] == 2.0 and st.load("b" * 20) is not None
        """),
                shared,
            ],
            env=ENV,
            capture_output=True,
            text=True,
        )
        assert b.returncode == 0, b.stderr
        assert not lock.exists()
    finally:
        shutil.rmtree(shared)


def test_a_lock_file_another_user_left_is_locked_read_only(tmp_path, monkeypatch):
    import stat as stat_mod

    st = Store(tmp_path, "s")
    st.locks_dir.mkdir(parents=True)
    lock = st.locks_dir / "k.lock"
    lock.write_text("")
    lock.chmod(stat_mod.S_IRUSR | stat_mod.S_IRGRP | stat_mod.S_IROTH)  # 0444: as another user's 0644 looks
    real_open = os.open

    def no_write(path, flags, *args):  # root writes any file: refuse as the kernel would a non-owner
        if str(path) == str(lock) and flags & (os.O_RDWR | os.O_WRONLY):
            raise PermissionError(13, "Permission denied", str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "open", no_write)
    assert st.clean_stale_locks() == 1
    lock.write_text("")
    st.claim("k")  # not "Permission denied"
    st.release("k")


# -- 5. derived tables follow the records -------------------------------------------------


@pytest.mark.parametrize("damage", ["truncated", "missing", "stale rows", "garbage meta"])
def test_derived_tables_are_rebuilt_when_they_disagree_with_the_records(tmp_path, warm_reference, damage):
    import pandas as pd

    ref, ref_store = warm_reference
    store = tmp_path / "store"
    shutil.copytree(ref_store, store)
    folder = store / "warm"
    if damage == "truncated":
        (folder / "table.parquet").write_bytes((folder / "table.parquet").read_bytes()[:50])
    elif damage == "missing":
        (folder / "windows.parquet").unlink()
    elif damage == "stale rows":  # as a disk-full run leaves them: fewer rows than records
        t = pd.read_parquet(folder / "solves.parquet")
        t.iloc[:2].to_parquet(folder / "solves.parquet", index=False)
    else:
        (folder / "tables.json").write_text("[1, 2")
    res = run(sweep_file(tmp_path), workers=1, quiet=True, store=store)
    assert res.ran == 0  # nothing to compute, and still the tables are rebuilt
    for name in ("table", "solves", "bounds", "windows"):
        got = pd.read_parquet(folder / f"{name}.parquet")
        assert len(got) == len(getattr(res, name)), name
    assert sorted(pd.read_parquet(folder / "solves.parquet")["cost"]) == sorted(c for _, c in ref.values())


def test_tables_of_a_complete_store_are_not_rewritten(tmp_path, warm_reference):
    _, ref_store = warm_reference
    store = tmp_path / "store"
    shutil.copytree(ref_store, store)
    before = {p.name: p.stat().st_mtime_ns for p in (store / "warm").glob("*.parquet")}
    run(sweep_file(tmp_path), workers=1, quiet=True, store=store)
    assert {p.name: p.stat().st_mtime_ns for p in (store / "warm").glob("*.parquet")} == before


# -- 6. the small things -----------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gcc") is None, reason="compile=True needs gcc")
def test_jit_files_of_a_killed_compiled_case_are_removed_by_the_next_process():
    import subprocess
    import sys

    import methods
    from tests.test_faults import ENV

    killed = subprocess.run(
        [
            sys.executable,
            "-c",
            textwrap.dedent("""
        import os, sys
        import methods
        from problems.classic import double_integrator
        methods.solve(double_integrator()[0], method="trapezoid", nodes=10, compile=True)
        print(methods.jit.directory(), flush=True)
        os.kill(os.getpid(), 9)  # the compiled functions are alive: CasADi never frees their files
    """),
        ],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert killed.returncode == -9, killed.stderr
    folder = Path(killed.stdout.strip())
    assert folder.name.startswith(methods.jit.PREFIX) and any(folder.iterdir())  # what it left
    assert methods.jit.clean_dead() >= 1
    assert not folder.exists()


def test_a_full_disk_names_the_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    import errno

    from hopstudy.cli import _one_line
    from studies import store_files

    st = Store(tmp_path, "s")

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store_files.os, "fsync", full)  # _atomic_write's
    with pytest.raises(OSError) as err:
        st.write_case(
            "k" * 20, {"case": "c", "status": "x", "verified": False, "success": False, "cost": 1.0}, {"t": [0.0, 1.0]}
        )
    line = _one_line(err.value)
    assert err.value.errno == errno.ENOSPC and str(st.traj_dir / f"{'k' * 20}.npz") in line
    assert "No space left on device" in line
    assert not list(st.path.rglob("*.tmp")) and not list(st.path.rglob(".*.tmp"))


@pytest.mark.slow
def test_concurrent_runs_count_each_case_once_as_solved(tmp_path):
    import re as re_mod

    from tests.test_faults import N_CASES, start, study_file

    p, store = study_file(tmp_path), tmp_path / "store"
    procs = [start("run", p, "--store", store, "--workers", "1") for _ in range(3)]
    solved = []
    for proc in procs:
        out, err = proc.communicate(timeout=400)
        assert proc.returncode == 0, err
        (m,) = re_mod.findall(r"(\d+) solved now, (\d+) from the store", out)
        solved.append(int(m[0]))
        assert int(m[0]) + int(m[1]) == N_CASES
    assert sum(solved) == N_CASES  # each record was written once, by one of them


@pytest.mark.slow
def test_a_script_without_a_main_guard_is_told_so_in_a_few_lines(tmp_path):
    import subprocess
    import sys

    from tests.test_faults import ENV

    script = tmp_path / "unguarded.py"
    script.write_text(
        f"import studies\nstudies.run({str(sweep_file(tmp_path, (0.04,)))!r}, workers=1, quiet=True, "
        f"store={str(tmp_path / 'store')!r})\n"
    )
    res = subprocess.run([sys.executable, str(script)], env=ENV, capture_output=True, text=True, timeout=300)
    assert res.returncode != 0
    assert 'if __name__ == "__main__":' in res.stderr and str(script) in res.stderr
    assert "lost its workers" not in res.stderr
    assert len([ln for ln in res.stderr.splitlines() if "__main__" in ln]) <= 2  # the worker's line and ours


def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` (its /proc status SigCgt mask)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    return False


@pytest.mark.slow
def test_solve_on_sigterm_is_interrupted_without_talking_of_a_store():
    import signal
    import time

    from tests.test_faults import start

    proc = start("solve", "seed-umax15", "--method", "trapezoid", "--nodes", "20000")
    try:
        deadline = time.time() + 120
        while proc.poll() is None and not _catches(proc.pid, signal.SIGTERM) and time.time() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # into the solve
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "store" not in err and "Traceback" not in err


@pytest.mark.slow
def test_reruns_are_bit_identical_where_their_start_is_the_same(tmp_path, warm_reference):
    """What docs/reliability.md states: a rerun with nothing to compute returns the
    records as stored, and a recomputed case whose start is the same (a chain's first
    case, a cold start) is bit-identical; a case recomputed mid-chain starts from its
    neighbour's stored Solution instead of the one in memory (resampled interpolants,
    no multipliers), so it reaches the same optimum within IPOPT's tolerance only
    (measured: cost 7e-14 relative, states 1.3e-9 rad)."""
    import numpy as np

    _, ref_store = warm_reference
    store = tmp_path / "store"
    shutil.copytree(ref_store, store)
    st = Store(store, "warm")
    keys = {p0: _key_of(st, f"P0={p0:g}") for p0 in ALL}
    before = {p0: (st.row(k), st.trajectory(k)) for p0, k in keys.items()}
    cases = {p0: (st.cases_dir / f"{k}.json").read_bytes() for p0, k in keys.items()}
    res = run(sweep_file(tmp_path), workers=1, quiet=True, store=store)
    assert res.ran == 0 and all((st.cases_dir / f"{k}.json").read_bytes() == cases[p0] for p0, k in keys.items())
    for p0 in (ALL[0], ALL[-1]):  # the chain's first case (cold) and its last (warm, mid-chain in effect)
        (st.cases_dir / f"{keys[p0]}.json").unlink()
        assert run(sweep_file(tmp_path), workers=1, quiet=True, store=store).ran == 1
        row, traj = st.row(keys[p0]), st.trajectory(keys[p0])
        if p0 == ALL[0]:
            assert row["cost"] == before[p0][0]["cost"] and np.array_equal(traj["x"], before[p0][1]["x"])
        else:
            assert row["cost"] == pytest.approx(before[p0][0]["cost"], rel=1e-12, abs=0)
            assert np.abs(traj["x"] - before[p0][1]["x"]).max() < 1e-7


def test_a_signal_that_lands_inside_an_import_is_still_an_interrupt(capsys):
    """A SIGTERM raised while an extension module initialises comes out of the import
    as ``ImportError: initialization failed`` (seen on CI, mid-solve, when SciPy loaded
    a module lazily); the command still ends as interrupted, with 130."""
    import argparse
    import signal

    from hopstudy import cli

    def solve(args):
        cli._SIGNALLED.add(signal.SIGTERM)
        raise ImportError("initialization failed")

    cli._SIGNALLED.clear()
    try:
        code = cli._guarded(argparse.Namespace(func=solve, debug=False, command="solve"))
    finally:
        cli._SIGNALLED.clear()
    assert code == 130 and capsys.readouterr().err.strip() == "hopstudy solve: interrupted"

    def chained(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise ImportError("initialization failed")

    assert cli._guarded(argparse.Namespace(func=chained, debug=False, command="run")) == 130
    assert "interrupted (finished cases are stored" in capsys.readouterr().err
