"""The command line. The quick commands (``--help``, ``methods``, ``scenarios``) read a
catalog kept in step with the classes, so they import no CasADi, SciPy, pandas or
matplotlib; the ``methods`` listing is complete, plain text, and wrapped at word
boundaries. ``solve`` says when a scenario is infeasible, with the bound it needs and the
nearest feasible variant, and its JSON holds the trajectory."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import methods
from hopstudy import catalog
from hopstudy.cli import main

HEAVY = ("casadi", "scipy", "pandas", "matplotlib")


def test_the_catalog_is_what_the_classes_say():
    # Regenerate with `python -m hopstudy.catalog` when an option, a docstring or a
    # scenario changes.
    assert catalog.load() == catalog.live(), "hopstudy/catalog.json is stale: run python -m hopstudy.catalog"


@pytest.mark.parametrize("args", [["--help"], ["methods"], ["scenarios"], ["solve", "--help"], ["run", "--help"]])
def test_quick_commands_import_no_heavy_module(args):
    # A fresh interpreter: this one has imported everything already.
    code = (
        "import sys\nfrom hopstudy.cli import main\ntry:\n    main(%r)\nexcept SystemExit:\n    pass\n"
        "print('IMPORTED', *sorted(m for m in sys.modules if m.split('.')[0] in %r), file=sys.stderr)" % (args, HEAVY)
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stdout.strip(), proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == "IMPORTED", proc.stderr


def _sections(text):
    """``hopstudy methods`` output as (header, {key: (default, doc)}) per block."""
    out = []
    for block in text.strip().split("\n\n"):
        lines = block.splitlines()
        i = 1
        while i < len(lines) and not re.match(r"  \S+ \(default ", lines[i]):
            i += 1  # the header's wrapped lines
        header = " ".join(ln.strip() for ln in lines[:i])
        options = {}
        while i < len(lines):
            key, default = re.fullmatch(r"  (\S+) \(default (.*)\)", lines[i]).groups()
            i += 1
            doc = []
            while i < len(lines) and lines[i].startswith(" " * 6):
                doc.append(lines[i].strip())
                i += 1
            assert key not in options, f"{key} twice in {header!r}"
            options[key] = (default, " ".join(doc))
        out.append((header, options))
    return out


@pytest.fixture(scope="module")
def listing():
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(["methods"]) == 0
    return buf.getvalue()


def test_methods_lists_every_option_of_every_method_once(listing):
    sections = _sections(listing)
    assert sections[0][0].startswith("Options of every method")
    applies = {name: [] for name in methods.available_methods()}
    for header, options in sections:
        if header.startswith("Options of every method"):
            who = list(applies)
        elif header.startswith("Options of "):
            who = header[len("Options of ") :].rstrip(":").split(", ")
        else:
            who = [header.split(":", 1)[0]]
        for name in who:
            applies[name].append(options)
    for name, blocks in applies.items():
        cls = methods.get_method(name)
        seen = {}
        for options in blocks:
            for key, value in options.items():
                assert key not in seen, f"{name}: option {key} listed twice"
                seen[key] = value
        expected = {k: (repr(o.default), catalog.plain_text(o.doc)) for k, o in cls.options.items()}
        assert seen == expected, name
    # The options every method shares are printed once, in the first block.
    assert "verify_tol" in sections[0][1] and listing.count("  verify_tol (default") == 1


def test_methods_text_is_plain_and_wrapped_at_word_boundaries(listing):
    assert "``" not in listing
    assert not re.search(r":[a-z]+:`", listing), "reST role in the listing"
    assert max(len(ln) for ln in listing.splitlines()) <= 88
    headers = [h for h, _ in _sections(listing) if not h.startswith("Options of ")]
    assert [h.split(":", 1)[0] for h in headers] == methods.available_methods()
    for header in headers:
        name, summary = header.split(": ", 1)
        cls = methods.get_method(name)
        # Rejoined at the breaks, the summary is the docstring's whole first paragraph
        # (so no word and no sentence was cut), and that paragraph ends a sentence.
        first = catalog.plain_text(cls.__doc__.strip().split("\n\n")[0])
        assert summary == first
        assert summary.endswith("."), f"{name}: summary stops mid-sentence: {summary!r}"


def test_plain_text_removes_rest_markup():
    assert (
        catalog.plain_text("see :class:`methods.Solution` and ``nodes``\n   points [2].")
        == "see methods.Solution and nodes points."
    )
    assert catalog.plain_text(":func:`~a.b` of `x`") == "a.b of x"


def test_scenarios_lists_the_registered_scenarios(capsys):
    import hopmodel

    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines] == hopmodel.paper_scenarios()
    seed = next(ln for ln in lines if ln.startswith("seed "))
    assert "u_max = 6 rad/s" in seed and "T = 0.5 s" in seed


# -- hopstudy solve: the infeasibility message and the JSON record ----------------------------


def _about(text):
    """The bound of 'needs u_max of about X rad/s'."""
    return float(re.search(r"about ([0-9.]+) rad/s", text).group(1))


def test_solve_infeasible_seed_says_so_with_the_bound_and_the_variant(capsys):
    # The seed has no solution at 6 rad/s; its smallest feasible bound is 13.456 rad/s
    # (studies.min_control_bound at its defaults, tests/test_feasibility.py).
    assert main(["solve", "seed"]) == 1
    out = capsys.readouterr().out
    verdict = out[: out.index("solver output")]
    assert "INFEASIBLE at u_max = 6 rad/s" in verdict
    assert _about(verdict) == pytest.approx(13.456, rel=0.01)
    assert "nearest feasible variant: seed-umax15" in verdict
    # The last iterate's cost is printed only with its caveat.
    (cost_line,) = [ln for ln in out.splitlines() if ln.startswith("cost J")]
    assert "not a result" in cost_line


def test_a_summary_marks_the_cost_of_a_solver_that_did_not_converge_as_no_result():
    """summary() itself says the cost of a failed solve is the last iterate's (the CLI
    prints summary() as it is, rather than editing its text)."""
    import problems

    ocp = problems.get("bryson-denham").ocp
    for options, converged in (({}, True), ({"max_iter": 2}, False)):
        sol = methods.solve(ocp, method="lgl", nodes=8, **options)
        assert sol.success is converged
        (cost_line,) = [line for line in sol.summary().splitlines() if line.startswith("cost J")]
        assert cost_line.endswith("(last iterate, not a result)") is not converged
        assert f"{sol.cost:.10g}" in cost_line


def test_a_failure_that_is_not_the_bound_is_not_called_infeasible(capsys):
    # seed-umax15 is feasible (15 > 13.46 rad/s); three iterations cannot converge.
    assert main(["solve", "seed-umax15", "--mesh", "fixed", "--nodes", "10", "--option", "max_iter=3"]) == 1
    out = capsys.readouterr().out
    assert "INFEASIBLE" not in out
    assert "the control bound is not the obstacle" in out
    assert _about(out) < 15


@pytest.mark.parametrize("method", ["lgl", "cgl"])
def test_solve_json_holds_the_trajectory(method, capsys):
    import json

    import hopmodel

    assert main(["solve", "seed-T1", "--method", method, "--mesh", "fixed", "--nodes", "12", "--json"]) in (0, 1)
    rec = json.loads(capsys.readouterr().out)
    t, x, u = (np.asarray(rec[k], dtype=float) for k in ("t", "x", "u"))
    K = t.size
    assert K >= 12 and np.all(np.diff(t) > 0)
    assert t[0] == 0.0 and t[-1] == pytest.approx(1.0)  # seed-T1 flies 1 s
    assert x.shape == (K, 3) and u.shape == (K, 2)
    assert rec["state_names"] == ["th1", "th12", "th23"] and len(rec["control_names"]) == 2
    # The first node is the take-off posture (rad).
    np.testing.assert_allclose(x[0], hopmodel.paper_scenario("seed-T1").x0, atol=1e-9)
    if methods.get_method(method).has_costate:
        assert np.asarray(rec["costate"], dtype=float).shape == (K, 3)
    else:
        assert rec["costate"] is None
    assert rec["diagnosis"] is None or not rec["success"]
    # Flags are JSON booleans, never the text "True" (numpy booleans included).
    assert isinstance(rec["success"], bool) and isinstance(rec["verified"], bool)


def test_one_json_default_for_records():
    """The store's records and the CLI's --json share methods.solution_file.json_default:
    numpy booleans are booleans (the CLI's own encoder wrote np.bool_ as "True")."""
    import json

    from methods.solution_file import json_default

    row = {"ok": np.bool_(True), "n": np.int64(3), "x": np.float64(0.5), "a": np.arange(2), "p": Path("r")}
    assert json.loads(json.dumps(row, default=json_default)) == {"ok": True, "n": 3, "x": 0.5, "a": [0, 1], "p": "r"}
    from studies.store import _canonical

    assert json.loads(_canonical(row)) == {"ok": True, "n": 3, "x": 0.5, "a": [0, 1], "p": "r"}


# -- hopstudy export -----------------------------------------------------------------------------

TINY = """
[study]
name = "tinyexport"
[scenarios.s15]
base = "seed-umax15"
[[group]]
id = "g"
scenario = "s15"
sweep = { nodes = [8, 10] }
continuation = false
methods = [{ method = "lgl" }]
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    from studies import run

    root = tmp_path_factory.mktemp("export")
    study = root / "tiny.toml"
    study.write_text(TINY)
    store = root / "store"
    return study, store, run(study, store=store, workers=1, quiet=True).table


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_export_writes_the_study_table(tiny, fmt, tmp_path, capsys):
    import pandas as pd

    study, store, table = tiny
    out = tmp_path / f"t.{fmt}"
    # The format once given, once from the suffix.
    args = ["--format", fmt] if fmt == "csv" else []
    assert main(["export", str(study), "--out", str(out), "--store", str(store), "--quiet", *args]) == 0
    assert str(out) in capsys.readouterr().out
    back = pd.read_csv(out) if fmt == "csv" else pd.read_parquet(out)
    assert list(back.columns) == list(table.columns)
    assert list(back["case"]) == list(table["case"]) and len(back) == 2
    np.testing.assert_allclose(back["cost"].astype(float), table["cost"].astype(float), rtol=1e-12)
    if fmt == "parquet":  # a typed format keeps the dtypes
        assert list(back.dtypes) == list(table.dtypes)


def _json_dict(text) -> bool:
    try:
        return isinstance(json.loads(text), dict)
    except ValueError:
        return False


def test_the_exported_table_has_typed_option_columns_and_no_json_text(tiny, tmp_path):
    """The table's record is its typed columns (issue 24): the method options are ``nodes``
    and the like, no column of JSON text (the stored record keeps the options' JSON, the
    case's identity)."""
    import pandas as pd

    study, store, table = tiny
    out = tmp_path / "t.csv"
    assert main(["export", str(study), "--out", str(out), "--store", str(store), "--quiet"]) == 0
    back = pd.read_csv(out, dtype=str, keep_default_na=False)
    assert "options" not in back and "options" not in table
    assert list(back["nodes"]) == ["8", "10"] and str(table["nodes"].dtype) == "Int64"
    json_text = {c for c in back.columns if any(_json_dict(v) for v in back[c])}
    # solver_messages ({kind: count}, studies.capture) is the one JSON text column left.
    assert json_text <= {"solver_messages"}, json_text


@pytest.mark.parametrize(
    "out, args, says",
    [
        ("t.xlsx", [], "suffix"),
        ("t.csv", ["--format", "xlsx"], "unknown --format 'xlsx'"),
        (".", ["--format", "csv"], "is a folder"),
        ("missing/t.csv", [], "no folder"),
        ("/proc/t.csv", [], "not writable"),
    ],
)
def test_export_refuses_a_bad_format_or_out_in_one_line(tiny, tmp_path, capsys, out, args, says, monkeypatch):
    study, store, _ = tiny
    monkeypatch.chdir(tmp_path)
    assert main(["export", str(study), "--out", out, "--store", str(store), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert says in err and len(err.strip().splitlines()) == 1, err
    assert [p.name for p in tmp_path.iterdir()] == []


#: A methods-report study whose first case prints IPOPT's whole log (``verbose``), the
#: raw dump that compiled code writes past ``sys.stdout``; its second is a CVODES one.
LOUD = """
[study]
name = "loud"
title = "Solver output"

[scenarios.s15]
base = "seed-umax15"

[[group]]
id = "g"
scenario = "s15"
continuation = false
methods = [{ method = "lgl", nodes = 10, verbose = true }, { method = "multiple-shooting", nodes = 5 }]
"""

#: Text of raw solver output: IPOPT's banner and iterations, a CasADi Function's
#: printout, SUNDIALS' messages.
RAW = re.compile(
    r"This is Ipopt|iter\s+objective|EXIT:|IpoptInterface|CvodesInterface|Function\(|"
    r"CV_[A-Z_]+|NaN detected|\[CVODES"
)


def test_report_prints_no_solver_output_and_keeps_it_in_the_record(tmp_path, capfd):
    import json

    study = tmp_path / "loud.toml"
    study.write_text(LOUD)
    store, out = tmp_path / "store", tmp_path / "out"
    args = [str(study), "--store", str(store), "--workers", "1"]
    assert main(["report", *args, "--out", str(out)]) == 0
    # capfd sees file descriptors 1 and 2 of this process and of its worker processes.
    printed = capfd.readouterr()
    assert not RAW.search(printed.out + printed.err), printed.out + printed.err
    assert len((printed.out + printed.err).splitlines()) < 20
    rows = [json.loads(p.read_text()) for p in (store / "loud" / "cases").glob("*.json")]
    loud = next(r for r in rows if "verbose" in r["case"])
    assert "This is Ipopt" in loud["solver_output"] and "EXIT:" in loud["solver_output"]
    # --verbose shows what the record holds.
    assert main(["run", *args, "--quiet", "--verbose"]) == 0
    assert "This is Ipopt" in capfd.readouterr().out


def test_solver_messages_are_counted_by_kind():
    from studies.capture import message_kinds, summary_lines

    text = "[CVODES ERROR]  CVode\n  At t=0.1, mxstep steps taken (CV_TOO_MUCH_WORK)\niter 1\nNaN detected for output\n"
    kinds = dict(message_kinds(text + text, ["RuntimeWarning: overflow at 1.5e3", "RuntimeWarning: overflow at 2"]))
    assert kinds["CVODES/IDAS: too much work (CV_TOO_MUCH_WORK)"] == 2
    assert kinds["CasADi: NaN detected"] == 2
    assert kinds["warning RuntimeWarning: overflow at #"] == 2
    lines = summary_lines(
        [{"solver_messages": '{"CasADi: NaN detected": 3}'}, {"solver_messages": '{"CasADi: NaN detected": 1}'}, {}]
    )
    assert lines == ["CasADi: NaN detected: 4 times in 2 cases"]
    # The record's column is text, so a table with messages writes to Parquet (a list of
    # [kind, count] pairs mixes str and int, which pyarrow refuses).
    import io

    from studies.tables import Tables

    row = {"case": "c", "kind": "solve", "solver_messages": '{"CasADi: NaN detected": 3}', "options": "{}"}
    Tables([row]).table.to_parquet(io.BytesIO())


def test_quick_is_the_paper_study_only_and_a_stated_subset_of_it(tmp_path, capsys):
    from studies import load_study

    assert main(["report", "methods", "--quick", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "--quick applies to the paper and suite studies only" in capsys.readouterr().err
    quick, full = load_study("paper-quick"), load_study("paper")
    # Every figure's group is there, each with fewer cases than the paper study's.
    groups = {c.group for c in quick.cases}
    assert {"seed", "variants", "fig5", "fig6", "fig7", "fig8"} <= groups <= {c.group for c in full.cases}
    for g in ("fig5", "fig6", "fig7", "fig8"):
        assert 0 < sum(c.group == g for c in quick.cases) < sum(c.group == g for c in full.cases)
