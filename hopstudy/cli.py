"""The ``hopstudy`` command line.

Exit status: 0 for a verified solution, 1 for a solve that did not converge or did
not verify (what the solver said is still printed) or a study run in which a case
raised an error, 2 for bad input or an environment the command cannot use (a store
or output folder that is a file or is read-only, an unreachable Dask scheduler).
Errors are one line on stderr; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import threading

__all__ = ["main", "parse_scenario_value", "parse_option_value"]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad input with exit status 2 and the usage line."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _floats(text: str, key: str, n: int) -> tuple:
    parts = [p for p in text.replace(" ", "").split(",") if p]
    if len(parts) != n:
        raise ValueError(f"`{key}` takes {n} comma-separated numbers, got {text!r}")
    try:
        return tuple(float(p) for p in parts)
    except ValueError:
        raise ValueError(f"`{key}` takes {n} comma-separated numbers, got {text!r}") from None


def parse_scenario_value(key: str, text: str):
    """Turn ``--set KEY=VALUE`` text into a value for ``Scenario.replace``.

    Postures take three comma-separated degrees (``x0_deg=-5,-25,-18``), ``T`` takes
    ``none`` for a free flight time, ``u_max`` takes ``inf`` for unbounded,
    ``T_bounds`` two numbers, ``toe_clearance`` true/false, ``params.NAME`` a
    physical parameter (``params.m1=4.0``).
    """
    from hopmodel import HopperParams, Scenario

    if key.startswith("params."):
        name = key.split(".", 1)[1]
        if name not in HopperParams.fields():
            raise ValueError(
                f"unknown --set key {key!r}; physical parameters: {['params.' + f for f in HopperParams.fields()]}"
            )
        return _number(text, key)
    if key not in Scenario.fields() or key == "params":
        valid = [f for f in Scenario.fields() if f != "params"] + ["params.NAME"]
        raise ValueError(f"unknown --set key {key!r}; valid keys: {valid}")
    if key in ("x0_deg", "xT_deg"):
        return _floats(text, key, 3)
    if key == "T_bounds":
        return _floats(text, key, 2)
    if key == "T" and text.strip().lower() == "none":
        return None
    if key == "toe_clearance":
        return _boolean(text, key)
    return _number(text, key)


def _number(text: str, key: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"`{key}` must be a number, got {text!r}") from None
    if math.isnan(v):
        raise ValueError(f"`{key}` must be a number, got NaN")
    return v


def _boolean(text: str, key: str) -> bool:
    t = text.strip().lower()
    if t in ("1", "true", "yes", "on"):
        return True
    if t in ("0", "false", "no", "off"):
        return False
    raise ValueError(f"`{key}` must be true or false, got {text!r}")


def parse_option_value(text: str):
    """Turn ``--option KEY=VALUE`` text into an int, float, bool or string."""
    t = text.strip()
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    for kind in (int, float):
        try:
            return kind(t)
        except ValueError:
            pass
    return t


def _pairs(items, flag):
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"{flag} takes KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def _solve_command(args) -> int:
    import hopmodel
    from methods import get_method
    from studies.limits import check_nlp_memory

    try:
        sc = hopmodel.paper_scenario(args.scenario)
        sets = _pairs(args.set, "--set")
        scen = {k: parse_scenario_value(k, v) for k, v in sets.items() if not k.startswith("params.")}
        phys = {k.split(".", 1)[1]: parse_scenario_value(k, v) for k, v in sets.items() if k.startswith("params.")}
        if phys:
            scen["params"] = sc.params.replace(**phys)
        sc = sc.replace(**scen)
        options = {k: parse_option_value(v) for k, v in _pairs(args.option, "--option").items()}
        method_cls = get_method(args.method)
        if args.nodes is not None:  # the indirect method's nodes are its warm start's
            options[method_cls.renamed_options.get("nodes", "nodes")] = args.nodes
        if args.segments is not None:
            options["segments"] = args.segments
        if "mesh" in method_cls.options:
            # The method's own default ("auto"), as in methods.solve.
            if args.mesh is not None:
                options.setdefault("mesh", args.mesh)
        elif args.mesh not in (None, "auto"):
            raise ValueError(f"method {args.method!r} has no `mesh` option")
        method = method_cls(**options)  # validates every option before any work
        check_nlp_memory(args.method, options, _gib(args.max_memory))
        ocp = hopmodel.flight_ocp(sc, name=args.scenario)
        _check_finite_dynamics(ocp)
        if args.plot:
            _check_output_file(args.plot, "--plot")
    except ValueError as exc:
        print(f"hopstudy solve: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT

    if not args.json:
        print(f"solving {args.scenario} with {args.method} ...", file=sys.stderr, flush=True)
    sol = method.solve(ocp)
    if args.plot:
        from reports.figures import solution_figure

        solution_figure(sol, sc, args.plot)
    diagnosis = None
    if not sol.success:
        from hopstudy.diagnose import diagnose

        if not args.json:
            print("the solver did not converge; checking the control bound ...", file=sys.stderr, flush=True)
        diagnosis = diagnose(sc)
    if args.json:
        from methods.solution_file import json_default

        print(json.dumps(_solution_record(args.scenario, sc, sol, diagnosis), indent=2, default=json_default))
        return EXIT_OK if sol.verified else EXIT_FAILED
    print(f"scenario      {args.scenario}: {_scenario_text(sc.as_dict())}")
    if not sol.success:
        # The verdict first, and the solver's last iterate marked as such: its cost is no result.
        print(f"result        the solver did not converge: {sol.status}")
        for line in diagnosis.lines() if diagnosis is not None else []:
            print(f"              {line}")
        print("solver output (its last iterate, NOT a solution: the cost below is no result)")
    print(sol.summary())
    if args.plot:
        print(f"plot          {args.plot}")
    if sol.success and not sol.verified:
        print(f"result        converged but did NOT pass verification: {sol.verification.message}")
    return EXIT_OK if sol.verified else EXIT_FAILED


def _check_finite_dynamics(ocp) -> None:
    """Refuse a scenario whose dynamics are NaN or infinite at its end postures (physical
    parameters so extreme they overflow), which would fail deep in the solver."""
    import numpy as np

    for which, x in (("initial", ocp.x_initial), ("final", ocp.x_final)):
        with np.errstate(all="ignore"):
            xdot = np.asarray(ocp.f(0.0, np.asarray(x, dtype=float), np.zeros(ocp.n_u), ocp.parameters), dtype=float)
        if not np.all(np.isfinite(xdot)):
            raise ValueError(
                f"the scenario's dynamics are not finite at its {which} posture (xdot = "
                f"{xdot.tolist()}): check the --set values (physical parameters in SI units)"
            )


def _gib(value):
    return None if value is None else value * 2**30


def _check_output_file(path, flag) -> None:
    """A file about to be written: its folder exists and is writable, and it is no folder."""
    from pathlib import Path

    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ValueError(f"{flag} {path}: is a folder, not a file")
    if not parent.is_dir():
        raise ValueError(f"{flag} {path}: no folder {parent}")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ValueError(f"{flag} {path}: not writable")


def _check_output_folder(path, flag) -> None:
    """A folder about to be written into (created if missing): no file, writable."""
    from pathlib import Path

    p = Path(path)
    q = p
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        raise ValueError(f"{flag} {path}: {q} is a file, not a folder")
    if not os.access(q, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} {path}: {q} is not writable")


def _scenario_text(fields) -> str:
    """One line of a scenario's fields (a mapping, e.g. ``Scenario.as_dict()``)."""
    T = "free" if fields["T"] is None else f"{fields['T']:g} s"
    return (
        f"x0 = {list(fields['x0_deg'])} deg, xT = {list(fields['xT_deg'])} deg, T = {T}, "
        f"P0 = {fields['P0']:g} kg m^2/s, u_max = {fields['u_max']:g} rad/s"
    )


def _solution_record(name, sc, sol, diagnosis=None) -> dict:
    v = sol.verification
    return {
        "scenario": name,
        "scenario_fields": {k: val for k, val in sc.as_dict().items()},
        "method": sol.method,
        "success": sol.success,
        "status": sol.status,
        "verified": sol.verified,
        "cost": sol.cost,
        "t_final": sol.t_final,
        "verification": v.as_dict() if v is not None else None,
        "stats": sol.stats,
        # The trajectory at the nodes: t (s), x and u (rows a node, columns
        # state_names / control_names: rad, rad/s), costate None where the method has none.
        "state_names": list(sol.ocp.state_names),
        "control_names": list(sol.ocp.control_names),
        "t": sol.t,
        "x": sol.x,
        "u": sol.u,
        "costate": sol.costate,
        # Why a failed solve failed (hopstudy.diagnose); None for a converged one.
        "diagnosis": diagnosis.as_dict() if diagnosis is not None else None,
    }


def build_parser() -> argparse.ArgumentParser:
    from hopstudy import catalog

    # From the catalog, not the registry and the model: --help needs no CasADi.
    known = catalog.load()
    p = _Parser(
        prog="hopstudy",
        description="Compare optimal-control methods on the flight phase of a three-link hopping robot.",
    )
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    s = sub.add_parser(
        "solve",
        help="solve one scenario with one method and verify it",
        description="Solve one scenario with one method, verify it by re-integration, and "
        "print cost, solver status, verification figures and timing. Exit status: "
        "0 verified, 1 not converged or not verified, 2 bad input.",
    )
    s.add_argument("scenario", help=f"a paper scenario: {', '.join(known['scenarios'])}")
    s.add_argument("--method", default="lgl", help="method name (default lgl; see `hopstudy methods`)")
    s.add_argument("--nodes", type=int, default=None, help="collocation points or intervals (method default: 40)")
    s.add_argument("--segments", type=int, default=None, help="mesh segments of pseudospectral methods")
    s.add_argument(
        "--mesh",
        choices=("auto", "adaptive", "fixed"),
        default=None,
        help="auto (default, as in methods.solve: adaptive from the method's default mesh unless "
        "--nodes or --segments is given, then fixed), adaptive or fixed, for methods with a mesh",
    )
    s.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="change a scenario field, e.g. --set u_max=15 --set T=1.0 --set x0_deg=-5,-25,-18",
    )
    s.add_argument(
        "--option",
        action="append",
        metavar="KEY=VALUE",
        help="a method option, e.g. --option tol=1e-10 --option max_iter=500",
    )
    s.add_argument("--plot", metavar="FILE.png", help="write joint angles, joint rates and postures")
    s.add_argument("--json", action="store_true", help="print the result as JSON")
    s.add_argument(
        "--max-memory",
        type=float,
        metavar="GIB",
        default=None,
        help="refuse a mesh whose NLP would need more (default: this machine's RAM)",
    )
    s.set_defaults(func=_solve_command)
    r = sub.add_parser(
        "run",
        help="run a study (paper, methods or a TOML file) into the results store",
        description="Run a study: every case is solved, verified and stored; finished cases "
        "are skipped on a rerun (resume). Exit status: 0 when every case ran "
        "(infeasible and timed-out cases are results), 1 when a case raised an "
        "error, 2 for a malformed study file, bad arguments, or a store or "
        "cluster that cannot be used.",
    )
    r.add_argument("study", help="paper, methods, or a path to a study file (.toml)")
    r.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    r.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, tcp://HOST:PORT")
    r.add_argument("--store", metavar="DIR", help="results folder (default: results/ beside the study)")
    r.add_argument("--force", action="store_true", help="solve again the cases already stored")
    r.add_argument("--only", metavar="CASE-GLOB", help="only the cases whose id matches, e.g. 'fig6/*'")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    _verbose_argument(r)
    r.add_argument(
        "--retry-failed",
        action="store_true",
        help="solve again the stored cases that did not verify (failed, timed out, errors)",
    )
    r.add_argument("--quick", action="store_true", help="a suite study: only its quick subset (CI)")
    _limit_arguments(r, known["max_cases"])
    r.add_argument(
        "--cluster-timeout",
        type=float,
        default=30.0,
        metavar="S",
        help="seconds a Dask cluster may go without workers (default 30); a scheduler must answer within this or 10 s",
    )
    r.set_defaults(func=_run_command)
    rp = sub.add_parser(
        "report",
        help="build a study's report as HTML and PDF (runs what is missing)",
        description="Build OUT/NAME.html and OUT/NAME.pdf for a study, running the cases "
        "missing from its store first. Exit status 0 when the report was "
        "written, 2 for a malformed study file or bad arguments.",
    )
    rp.add_argument("study", help="paper, methods, or a path to a study file (.toml)")
    rp.add_argument(
        "--out", default="report", metavar="DIR", help="output folder (default: report, in the current folder)"
    )
    rp.add_argument("--store", metavar="DIR", help="results folder (default: results/ beside the study)")
    rp.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    _verbose_argument(rp)
    rp.add_argument(
        "--quick",
        action="store_true",
        help="paper: the quick look, a stated subset of every figure (the study paper-quick), marked as "
        "a subset in the report; suite: its quick subset (CI)",
    )
    _limit_arguments(rp, known["max_cases"])
    rp.set_defaults(func=_report_command)
    e = sub.add_parser(
        "export",
        help="write a study's table (one row a case) as CSV or Parquet",
        description="Write the table of a study's results (studies.StudyResult.table) to "
        "FILE, running the cases missing from its store first. Exit status 0 "
        "when the file was written, 2 for an unknown format, an --out that is a "
        "folder or not writable, or a malformed study file.",
    )
    e.add_argument("study", help="paper, methods, or a path to a study file (.toml)")
    e.add_argument("--out", required=True, metavar="FILE", help="the file to write")
    e.add_argument(
        "--format",
        default=None,
        metavar="FORMAT",
        help=f"{' or '.join(EXPORT_FORMATS)} (default: from the suffix of --out)",
    )
    e.add_argument("--store", metavar="DIR", help="results folder (default: results/ beside the study)")
    e.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    e.set_defaults(func=_export_command)
    for sp in (s, r, rp, e):  # also after the command; SUPPRESS keeps a --debug given before it
        sp.add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of an error"
        )
    m = sub.add_parser("methods", help="list the registered methods and their options")
    m.set_defaults(func=_methods_command)
    sc = sub.add_parser("scenarios", help="list the paper scenarios")
    sc.set_defaults(func=_scenarios_command)
    return p


def _verbose_argument(p) -> None:
    p.add_argument(
        "--verbose",
        action="store_true",
        help="print each case's solver output (IPOPT, CasADi, CVODES, warnings), which is "
        "otherwise only kept in its record (solver_output) and counted by kind",
    )


def _print_solver_output(result) -> None:
    """``--verbose``: the solver output of each case of ``result`` that has any."""
    for row in result.tables.rows:
        text = (row.get("solver_output") or "").strip()
        if text:
            print(f"---- {row['case']}: solver output ----\n{text}")


def _limit_arguments(p, max_cases) -> None:
    p.add_argument(
        "--max-cases", type=int, default=None, metavar="N", help=f"refuse a study with more cases (default {max_cases})"
    )
    p.add_argument(
        "--max-memory",
        type=float,
        default=None,
        metavar="GIB",
        help="refuse a mesh whose NLP would need more (default: this machine's RAM)",
    )


def _run_command(args) -> int:
    from hopstudy.report import load_checked
    from studies import run
    from studies.progress import configure
    from studies.records import OUTCOMES
    from studies.suite import is_suite
    from studies.suite_runner import run_suite

    configure()  # progress lines (off a terminal) and messages on stderr
    # A report name the reports lack is a malformed study file: refused before any case runs.
    load_checked(args.study, max_cases=args.max_cases, max_memory_bytes=_gib(args.max_memory))
    if is_suite(args.study):  # problems x methods x meshes x guesses (studies.suite)
        res = run_suite(
            args.study, store=args.store, workers=args.workers, quick=args.quick, force=args.force, quiet=args.quiet
        )
        n = res.table["outcome"].value_counts()
        print(
            f"suite {res.study.name}: {len(res.table)} cases ({res.ran} solved now, {res.skipped} from the "
            f"store), " + ", ".join(f"{int(v)} {k}" for k, v in n.items())
        )
        print(f"results: {res.store.path}")
        return EXIT_FAILED if int(n.get("error", 0)) else EXIT_OK
    res = run(
        args.study,
        workers=args.workers,
        scheduler=args.scheduler,
        store=args.store,
        force=args.force,
        only=args.only,
        quiet=args.quiet,
        retry_failed=args.retry_failed,
        max_cases=args.max_cases,
        max_memory_bytes=_gib(args.max_memory),
        cluster_timeout_s=args.cluster_timeout,
    )
    if args.verbose:
        _print_solver_output(res)
    t = res.table
    n = t["outcome"].value_counts()
    errors = int(n.get("error", 0))
    print(
        f"study {res.study.name}: {len(t)} cases ({res.ran} solved now, {res.skipped} from the store), "
        + ", ".join(f"{int(n.get(k, 0))} {dict(timeout='timed out', error='errors').get(k, k)}" for k in OUTCOMES)
    )
    print(f"results: {res.store.path}")
    if errors:
        # An error is the code or the study failing, not a result of the problem: say so in the status.
        first = t[t["outcome"] == "error"].iloc[0]
        print(
            f"hopstudy run: {errors} cases raised an error; the first, {first['case']}: "
            f"{str(first['error']).splitlines()[0]}",
            file=sys.stderr,
        )
        return EXIT_FAILED
    return EXIT_OK


def _report_command(args) -> int:
    from hopstudy.report import build
    from studies.progress import configure

    configure()  # progress lines (off a terminal) and messages on stderr

    _check_output_folder(args.out, "--out")
    if args.quick and args.study not in ("paper", "suite"):
        raise ValueError(f"--quick applies to the paper and suite studies only, not to {args.study!r}")
    quick_paper = args.quick and args.study == "paper"
    paths = build(
        "paper-quick" if quick_paper else args.study,
        out=args.out,
        store=args.store,
        workers=args.workers,
        quiet=args.quiet,
        max_cases=args.max_cases,
        max_memory_bytes=_gib(args.max_memory),
        quick=args.quick and not quick_paper,
    )
    if args.verbose:
        _print_solver_output(paths["result"])
    print(f"report: {paths['html']}")
    print(f"        {paths['pdf']}")
    return EXIT_OK


#: ``hopstudy export`` formats: name -> the suffix it is inferred from.
EXPORT_FORMATS = {"csv": ".csv", "parquet": ".parquet"}


def _export_format(fmt, out) -> str:
    from pathlib import Path

    if fmt is None:
        by_suffix = {suffix: name for name, suffix in EXPORT_FORMATS.items()}
        fmt = by_suffix.get(Path(out).suffix.lower())
        if fmt is None:
            raise ValueError(f"--out {out}: no --format given and the suffix is not one of {list(by_suffix)}")
    if fmt not in EXPORT_FORMATS:
        raise ValueError(f"unknown --format {fmt!r}; one of {list(EXPORT_FORMATS)}")
    return fmt


def _export_command(args) -> int:
    from hopstudy.report import load_checked
    from studies import run

    fmt = _export_format(args.format, args.out)
    _check_output_file(args.out, "--out")
    load_checked(args.study)  # a malformed study is refused before any case runs
    table = run(args.study, store=args.store, workers=args.workers, quiet=args.quiet).table
    _write_table(table, args.out, fmt)
    print(f"{len(table)} cases, {table.shape[1]} columns: {args.out}")
    return EXIT_OK


def _write_table(table, out, fmt) -> None:
    """Write beside ``out`` first, then move in place: a failed write leaves no half file."""
    import tempfile
    from pathlib import Path

    out = Path(out)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}-", dir=out.parent if str(out.parent) else ".")
    except OSError as exc:  # what os.access could not tell (root, a read-only mount, /proc)
        raise ValueError(f"--out {out}: not writable ({exc.strerror or exc})") from None
    os.close(fd)
    try:
        if fmt == "csv":
            table.to_csv(tmp, index=False)
        else:
            table.to_parquet(tmp, index=False)
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _methods_command(args) -> int:
    from hopstudy import catalog

    print("\n".join(methods_text(catalog.load()["methods"])))
    return EXIT_OK


def methods_text(methods: dict, width: int = 88) -> list[str]:
    """``hopstudy methods``: the options every method has, once; the options several
    methods share, once per group; then each method with its summary and its own options.

    Parameters
    ----------
    methods : dict
        ``catalog.load()["methods"]``: name -> summary and ``[key, default, doc]`` rows.
    width : int
        Line width (characters); text wraps at word boundaries.

    Notes
    -----
    An option counts as shared where its key, default and description are the same, so
    a method whose version differs (the indirect method's ``tol`` is solve_bvp's) lists
    its own under its name.
    """
    import textwrap

    names = list(methods)
    rows = {n: {r[0]: tuple(r) for r in methods[n]["options"]} for n in names}
    owners: dict[tuple, list[str]] = {}
    for n in names:
        for row in rows[n].values():
            owners.setdefault(row, []).append(n)
    common = [row for row in rows[names[0]].values() if len(owners[row]) == len(names)]
    shown = {(row, n) for row in common for n in owners[row]}
    groups: dict[tuple, list[tuple]] = {}
    for row, who in owners.items():
        if len(who) > 1 and row not in common:
            groups.setdefault(tuple(who), []).append(row)
            shown.update((row, n) for n in who)

    def option(row):
        key, default, doc = row
        return [f"  {key} (default {default})"] + textwrap.wrap(
            doc, width, initial_indent=" " * 6, subsequent_indent=" " * 6
        )

    out = ["Options of every method (hopstudy solve --option KEY=VALUE):"]
    for row in common:
        out += option(row)
    for who, group in sorted(groups.items(), key=lambda g: -len(g[0])):
        out += [""] + textwrap.wrap(f"Options of {', '.join(who)}:", width, subsequent_indent="  ")
        for row in group:
            out += option(row)
    for n in names:
        out += [""] + textwrap.wrap(f"{n}: {methods[n]['summary']}", width, subsequent_indent="  ")
        own = [row for row in rows[n].values() if (row, n) not in shown]
        for row in own:
            out += option(row)
    return out


def _scenarios_command(args) -> int:
    from hopstudy import catalog

    for name, fields in catalog.load()["scenarios"].items():
        print(f"{name:<14s} {_scenario_text(fields)}")
    return EXIT_OK


def main(argv=None) -> int:
    """Entry point of the ``hopstudy`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    # SIGTERM (a batch system, `kill`) ends a command as Ctrl-C does: finished cases
    # stay stored, workers are stopped, and the message is one line.
    on_main_thread = threading.current_thread() is threading.main_thread()
    old_term = signal.signal(signal.SIGTERM, _on_sigterm) if on_main_thread else None
    _SIGNALLED.clear()
    try:
        return _guarded(args)
    finally:
        if on_main_thread:
            signal.signal(signal.SIGTERM, old_term)


# The signals that arrived during the command. An interrupt raised inside an
# extension module's import (SciPy loads its modules lazily, mid-solve) comes out
# as an ImportError ("initialization failed"), so the exception alone cannot say
# that the user stopped the command.
_SIGNALLED: set = set()


def _on_sigterm(signum, frame):
    _SIGNALLED.add(signum)
    raise KeyboardInterrupt


def _guarded(args) -> int:
    """Run the command; every error becomes one line and an exit status (or a
    traceback with ``--debug``)."""
    try:
        return args.func(args)
    except BrokenPipeError:
        # Output piped into `head` and the like: stop quietly, as Unix tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt:
        if args.debug:
            raise
        return _interrupted(args)
    except (ValueError, OSError, RuntimeError, MemoryError) as exc:
        # Bad input (ValueError), a store or folder the command cannot use (OSError),
        # a lost cluster or pool (RuntimeError): one line, unless --debug asks for more.
        if args.debug:
            raise
        if _SIGNALLED or _caused_by_interrupt(exc):
            return _interrupted(args)
        print(f"hopstudy {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # a bug: still one line, with the way to see more
        if args.debug:
            raise
        if _SIGNALLED or _caused_by_interrupt(exc):
            return _interrupted(args)
        print(
            f"hopstudy {args.command}: internal error: {_one_line(exc)} (rerun with --debug for the traceback)",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT


def _interrupted(args) -> int:
    # Only a study has a store to resume from.
    resumes = " (finished cases are stored; a rerun resumes)" if args.command == "run" else ""
    print(f"hopstudy {args.command}: interrupted{resumes}", file=sys.stderr)
    return 130


def _caused_by_interrupt(exc: BaseException) -> bool:
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, OSError) and exc.filename is not None:
        text = f"{exc.filename}: {exc.strerror or text}"
    elif not isinstance(exc, ValueError):
        text = f"{type(exc).__name__}: {text}"
    return text
