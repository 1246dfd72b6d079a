"""Reading and checking a study file: its declarative format (below) and :func:`load_study`.

A study file is TOML. Everything is checked before any case runs; an error names
the file, the key and what was expected (:class:`StudyFileError`, a ``ValueError``).

Format (every key, its unit and default)::

    [study]
    name = "paper"              # str, required: the results folder's name
    title = "..."               # str, default "": for reports
    case_timeout_s = 300.0      # float s in (0, 604800] (a week), default 600: a case running longer is failed
    verify_tol = 1e-6           # float > 0, optional: passed to every method
    report = "methods"          # str, optional: which report `hopstudy report` builds; the
                                # report layer checks the name (reports.REPORT_KINDS) and picks
                                # the default

    [scenarios.NAME]            # named scenarios (at least one)
    base = "seed"               # str: a hopmodel.paper_scenario name, default "seed"
    T = 0.5                     # any Scenario field: T (s, or "free"), P0 (kg m^2/s),
    u_max = 6.0                 # u_max (rad/s, inf for unbounded), vx0 (m/s),
    x0_deg = [-5, -25, -18]     # x0_deg/xT_deg (deg), T_bounds (s), toe_clearance (bool),
    params = { m1 = 4.24 }      # params: HopperParams fields (SI)

    [[group]]                   # one or more
    id = "fig6"                 # str, required, unique; letters, digits, - and _
    kind = "solve"              # "solve" (default) | "min_control_bound" | "flight_time_window"
                                # | "robustness" (its keys: studies.robustness)
    scenario = "seed"           # str, required: a [scenarios] name
    set = { u_max = inf }       # table, default {}: Scenario overrides for this group
    methods = [ { method = "lgl", nodes = 40 } ]   # required, non-empty: method + its options
    sweep = { P0 = { start = -0.1, stop = 0.2, num = 31 } }
                                # table, default {}: a grid over Scenario fields or method
                                # options; each a non-empty list or {start, stop, num}
    best_optimum = false        # solve groups only, bool, default false: after the chains, each
                                # case is re-solved from its neighbours' kept optima (both
                                # directions) and, with unbounded rates and no toe clearance,
                                # from the optima of the group's cases that the time scaling
                                # J(T, P0) = J(1, T P0) / T makes the same problem
                                # (docs/symmetries.md); the best verified one is kept
                                # (studies.bestopt)
    best_optimum_starts = 0     # with best_optimum only, int >= 0, default 0: seeded random
                                # starts the pass adds to each problem of the time scaling
                                # (unbounded rates: one set a class of cases that are the
                                # same problem), before it re-seeds from neighbours and partners
    continuation = true         # bool, default true: solve groups continue along the first
                                # sweep key from both ends (a forward pass from the left
                                # neighbour, a backward pass from the right one; the best
                                # verified optimum of a case is kept); analyses never do
    multistart = 0              # int >= 0, default 0: seeded perturbed extra starts, for every
                                # kind (sweeps, plain solves and analyses); best verified kept,
                                # distinct optima counted
    repeats = 1                 # int >= 1, default 1: solves of the same case (median time)
    T_cap = 10.0                # flight_time_window only: s, default 10
    exact_method = "lgr"        # flight_time_window only: the exact minimum-time solve's method
                                # (default "lgr", an adaptive mesh with free knots), or false
    margin = 0.01               # min_control_bound only: default 0.01
    screen = "min_control_bound"   # solve groups only, default none: decide a case at a finite
                                # u_max by its min-max bound s* first; s* > u_max (1 + 0.05)
                                # records it infeasible without the energy solve (studies.screen)
    global_search = true        # analyses only: true (default), false, or a number of starts
                                # (studies.feasibility: flight times spread over the bracket
                                # for flight_time_window, perturbed starts for
                                # min_control_bound); false is the local search

    [readings.p0-as-printed]    # optional: the paper's open conventions, read by the paper report
    P0_sign = -1.0              # the paper's P0 is P0_sign times the model's
    stand_in = { seed = "seed-p0" }   # group id -> the group that solves it under this reading
    [readings.absolute-angles]
    angles = "absolute"         # Fig. 3 in absolute link angles th1, th2, th3
    [readings.unbounded]
    u_max = inf                 # rad/s: the bound the figures' flights are read with

Cases are the product of the group's methods and its sweep grid (:mod:`studies.study`).
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

from .spec_checks import StudyFileError, _err, _exact_method, _grid, _method_entry, _number, _scenario
from .study import Group, Study, _expand

__all__ = ["load_study", "builtin_study_path", "BUILTIN_STUDIES"]

KINDS = ("solve", "min_control_bound", "flight_time_window", "robustness")
BUILTIN_STUDIES = ("paper", "methods", "robustness", "paper-quick")
#: The longest study name or group id: each becomes part of file names (the store's
#: folder, a report's files and their temporaries), which a file system limits to 255
#: bytes.
MAX_NAME_LENGTH = 100
#: The longest ``case_timeout_s`` (s), a week: beyond it the time limit means "none",
#: and a limit near 1e20 s overflows the clock (a timestamp out of range).
MAX_CASE_TIMEOUT_S = 7 * 86400.0

_STUDY_KEYS = {"name": str, "title": str, "case_timeout_s": float, "verify_tol": float, "report": str}
_GROUP_KEYS = {
    "id",
    "kind",
    "scenario",
    "set",
    "methods",
    "sweep",
    "continuation",
    "multistart",
    "repeats",
    "T_cap",
    "margin",
    "global_search",
    "exact_method",
    "screen",
    "best_optimum",
    "best_optimum_starts",
    "samples",
    "seed",
    "blocks",
    "errors",
    "controllers",
}  # the last five: studies.robustness
_KIND_KEYS = {
    "flight_time_window": {"T_cap", "global_search", "exact_method"},
    "min_control_bound": {"margin", "global_search"},
    "solve": {"screen", "best_optimum", "best_optimum_starts"},
    "robustness": {"samples", "seed", "blocks", "errors", "controllers"},
}
#: The readings a study may declare, and the keys of each.
READINGS = {"p0-as-printed": {"P0_sign", "stand_in"}, "absolute-angles": {"angles"}, "unbounded": {"u_max"}}


def builtin_study_path(name: str) -> Path:
    """Path of a study shipped with the package (``paper``, ``methods``, ``paper-quick``)."""
    return Path(__file__).with_name(f"{name}.toml")


def load_study(name_or_path: str | Path, max_cases: int | None = None, max_memory_bytes: float | None = None) -> Study:
    """Read and validate a study (a built-in name or a path to a TOML file).

    Parameters
    ----------
    name_or_path : str or Path
    max_cases : int, optional
        The most cases the study may have (default :data:`studies.limits.MAX_CASES`),
        checked before the grid is expanded.
    max_memory_bytes : float, optional
        The most memory one case's NLP may need by :func:`studies.limits.nlp_memory_bytes`
        (default: this machine's RAM).

    Raises
    ------
    StudyFileError
        For a missing file, a file that is not UTF-8, bad TOML, an unknown key, a wrong
        type, an empty grid, an unknown method or option, a name that is not a plain
        folder name, more cases than ``max_cases``, a mesh that would not fit in
        memory; nothing has run when it is raised.
    """
    import hopmodel

    from .limits import MAX_CASES

    max_cases = MAX_CASES if max_cases is None else max_cases
    if isinstance(max_cases, bool) or not isinstance(max_cases, int) or max_cases < 1:
        raise ValueError(f"`max_cases` must be an integer >= 1, got {max_cases!r}")

    path = Path(name_or_path)
    if str(name_or_path) in BUILTIN_STUDIES and not path.is_file():
        path = builtin_study_path(str(name_or_path))
    if not path.is_file():
        raise StudyFileError(f"{path}: no such study file (built-in studies: {list(BUILTIN_STUDIES)})")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StudyFileError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    except OSError as exc:
        raise StudyFileError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise StudyFileError(
            f"{path}: not a study file: its arrays or tables are nested too deeply for Python's TOML parser"
        ) from None
    bad = sorted(set(doc) - {"study", "scenarios", "group", "readings"})
    if bad:
        raise _err(path, bad[0], "one of the sections [study], [scenarios.NAME], [[group]], [readings.NAME]")

    st = doc.get("study")
    if not isinstance(st, dict):
        raise _err(path, "study", "a [study] table with at least `name`")
    for k in st:
        if k not in _STUDY_KEYS:
            raise _err(path, f"study.{k}", f"one of {sorted(_STUDY_KEYS)}")
    name = st.get("name")
    if (
        not isinstance(name, str)
        or not re.fullmatch(r"[A-Za-z0-9_.-]{1,%d}" % MAX_NAME_LENGTH, name)
        or name.startswith(".")
    ):
        # The name is a folder of the store: no separator, and not "." or ".." (which
        # would write into the store's root or its parent) nor any hidden name.
        raise _err(
            path,
            "study.name",
            f"a folder name of at most {MAX_NAME_LENGTH} letters, digits, '.', '-', '_', not starting with '.'",
            name,
        )
    title = st.get("title", "")
    if not isinstance(title, str):
        raise _err(path, "study.title", "a string", title)
    timeout = _number(path, "study.case_timeout_s", st.get("case_timeout_s", 600.0), positive=True)
    if timeout > MAX_CASE_TIMEOUT_S:
        raise _err(
            path, "study.case_timeout_s", f"a number of seconds in (0, {MAX_CASE_TIMEOUT_S:g}] (a week)", timeout
        )
    # Which reports exist is the report layer's business (reports.report_kind); here only the type.
    report = st.get("report")
    if report is not None and not isinstance(report, str):
        raise _err(path, "study.report", "a report name (a string)", report)
    verify_tol = st.get("verify_tol")
    if verify_tol is not None:
        verify_tol = _number(path, "study.verify_tol", verify_tol, positive=True)

    scen_tables = doc.get("scenarios")
    if not isinstance(scen_tables, dict) or not scen_tables:
        raise _err(path, "scenarios", "at least one [scenarios.NAME] table")
    scenarios = {k: _scenario(path, f"scenarios.{k}", v) for k, v in scen_tables.items()}

    groups_doc = doc.get("group")
    if not isinstance(groups_doc, list) or not groups_doc:
        raise _err(path, "group", "at least one [[group]] table")
    groups, seen, n_cases = [], set(), 0
    for gi, g in enumerate(groups_doc):
        gkey = f"group[{gi}]"
        if not isinstance(g, dict):
            raise _err(path, gkey, "a table", g)
        for k in g:
            if k not in _GROUP_KEYS:
                raise _err(path, f"{gkey}.{k}", f"one of {sorted(_GROUP_KEYS)}")
        gid = g.get("id")
        if not isinstance(gid, str) or not re.fullmatch(r"[A-Za-z0-9_-]{1,%d}" % MAX_NAME_LENGTH, gid):
            raise _err(path, f"{gkey}.id", f"a name of at most {MAX_NAME_LENGTH} letters, digits, '-', '_'", gid)
        if gid in seen:
            raise _err(path, f"{gkey}.id", "a unique group id", gid)
        seen.add(gid)
        gkey = f"group[{gid}]"
        kind = g.get("kind", "solve")
        if kind not in KINDS:
            raise _err(path, f"{gkey}.kind", f"one of {list(KINDS)}", kind)
        for k in sorted(set().union(*_KIND_KEYS.values())):
            if k in g and k not in _KIND_KEYS[kind]:
                raise _err(path, f"{gkey}.{k}", f"no `{k}` for kind {kind!r}")
        kind_args = {}
        if kind == "flight_time_window":
            from .feasibility import DEFAULT_T_CAP

            kind_args["T_cap"] = _number(path, f"{gkey}.T_cap", g.get("T_cap", DEFAULT_T_CAP), positive=True)
            kind_args["exact_method"] = _exact_method(path, f"{gkey}.exact_method", g.get("exact_method", True))
        if kind == "min_control_bound":
            m = _number(path, f"{gkey}.margin", g.get("margin", 0.01), positive=True)
            if not m < 0.5:
                raise _err(path, f"{gkey}.margin", "a number in (0, 0.5)", m)
            kind_args["margin"] = m
        if "screen" in g:
            from .screen import SCREENS

            if g["screen"] not in SCREENS:
                raise _err(path, f"{gkey}.screen", f"one of {list(SCREENS)}", g["screen"])
            kind_args["screen"] = g["screen"]
        if kind == "robustness":
            from .robustness import parse

            kind_args.update(parse(path, gkey, g))
        elif kind != "solve":
            gs = g.get("global_search", True)
            if not isinstance(gs, (bool, int)) or (not isinstance(gs, bool) and gs < 0):
                raise _err(path, f"{gkey}.global_search", "true, false or an integer >= 0 (starts)", gs)
            kind_args["global_search"] = gs
        sname = g.get("scenario")
        if sname not in scenarios:
            raise _err(path, f"{gkey}.scenario", f"one of the [scenarios] names {sorted(scenarios)}", sname)
        base = _scenario(path, f"{gkey}.set", g.get("set", {}), scenarios[sname])
        methods_doc = g.get("methods")
        if not isinstance(methods_doc, list) or not methods_doc:
            raise _err(path, f"{gkey}.methods", "a non-empty list of { method = ..., options... }", methods_doc)
        entries = [_method_entry(path, f"{gkey}.methods[{i}]", e, verify_tol) for i, e in enumerate(methods_doc)]
        sweep_doc = g.get("sweep", {})
        if not isinstance(sweep_doc, dict):
            raise _err(path, f"{gkey}.sweep", "a table of field = values", sweep_doc)
        grid = {k: _grid(path, f"{gkey}.sweep.{k}", v, max_cases) for k, v in sweep_doc.items()}
        n_cases += len(entries) * math.prod(len(v) for v in grid.values())
        if n_cases > max_cases:
            raise StudyFileError(
                f"{path}: `{gkey}`: the study has {n_cases} cases or more, over the limit of "
                f"{max_cases} (raise it with --max-cases)"
            )
        for k in grid:
            if k not in hopmodel.Scenario.fields() and not all(k in _method_options(m) for m, _ in entries):
                raise _err(path, f"{gkey}.sweep.{k}", "a Scenario field or an option every method of the group takes")
        flags = {}
        for k, default in (("continuation", True), ("best_optimum", False)):
            v = g.get(k, default)
            if not isinstance(v, bool):
                raise _err(path, f"{gkey}.{k}", "true or false", v)
            flags[k] = v
        for k, default, lo in (("multistart", 0, 0), ("repeats", 1, 1)):
            v = g.get(k, default)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise _err(path, f"{gkey}.{k}", f"an integer >= {lo}", v)
            flags[k] = v
        v = g.get("best_optimum_starts", 0)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise _err(path, f"{gkey}.best_optimum_starts", "an integer >= 0", v)
        if v and not flags["best_optimum"]:
            raise _err(path, f"{gkey}.best_optimum_starts", "no random starts without `best_optimum = true`", v)
        flags["best_optimum_starts"] = v
        groups.append(
            Group(
                gid,
                kind,
                tuple(_expand(path, name, gid, kind, base, entries, grid, kind_args, flags, max_memory_bytes)),
            )
        )
    ids = [c.case_id for g in groups for c in g.cases]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise StudyFileError(f"{path}: case {dup!r} appears twice (a method listed twice in one group?)")
    readings = _readings(path, doc.get("readings", {}), {g.id for g in groups})
    return Study(name, title, path, timeout, tuple(groups), text, report, readings)


def _readings(path, doc, group_ids) -> dict:
    """The ``[readings.NAME]`` tables, checked: known names and keys, a non-zero ``P0_sign``,
    ``angles = "absolute"``, ``u_max > 0`` (rad/s, inf allowed), stand-ins between existing groups."""
    if not isinstance(doc, dict):
        raise _err(path, "readings", "[readings.NAME] tables", doc)
    out = {}
    for name, table in doc.items():
        key = f"readings.{name}"
        if name not in READINGS:
            raise _err(path, key, f"one of {sorted(READINGS)}")
        if not isinstance(table, dict):
            raise _err(path, key, "a table", table)
        for k in table:
            if k not in READINGS[name]:
                raise _err(path, f"{key}.{k}", f"one of {sorted(READINGS[name])}")
        r = dict(table)
        if "P0_sign" in r:
            r["P0_sign"] = _number(path, f"{key}.P0_sign", r["P0_sign"])
            if r["P0_sign"] not in (-1.0, 1.0):
                raise _err(path, f"{key}.P0_sign", "-1 or 1", r["P0_sign"])
        if "u_max" in r:
            r["u_max"] = _number(path, f"{key}.u_max", r["u_max"], positive=True, allow_inf=True)
        if "angles" in r and r["angles"] != "absolute":
            raise _err(path, f"{key}.angles", '"absolute"', r["angles"])
        stand_in = r.get("stand_in", {})
        if not isinstance(stand_in, dict):
            raise _err(path, f"{key}.stand_in", "a table of group id = group id", stand_in)
        for a, b in stand_in.items():
            for k, gid in ((f"{key}.stand_in", a), (f"{key}.stand_in.{a}", b)):
                if gid not in group_ids:
                    raise _err(path, k, f"a group id of this study ({sorted(group_ids)})", gid)
        out[name] = r
    return out


def _method_options(name):
    from methods import get_method

    return get_method(name).options
