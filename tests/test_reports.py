"""Both reports build from small studies: HTML and PDF agree, every section and the
claims table are in the PDF's text, every figure is a real image, no link is broken,
and all text is escaped. The paper report is built from a variant of the paper study
(another posture and P0 range), so its text must come from the study, and its claims
files must agree with its claims table."""

import csv
import html
import json
import re
import textwrap
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

pypdf = pytest.importorskip("pypdf")
from PIL import Image  # noqa: E402

from hopstudy import build  # noqa: E402
from reports.build import REPORT_DIGEST_FILE  # noqa: E402

PAPER = """
[study]
name = "tinypaper"
title = "Tiny <paper> & check"
report = "paper"

[scenarios.seed]
base = "seed"
x0_deg = [-4, -21, -16]

[scenarios.seed-umax15]
base = "seed-umax15"
x0_deg = [-4, -21, -16]

[readings.absolute-angles]
angles = "absolute"

[readings.unbounded]
u_max = inf

[[group]]
id = "seed"
scenario = "seed"
methods = [{ method = "lgl", nodes = 12 }]

[[group]]
id = "variants"
scenario = "seed-umax15"
methods = [{ method = "lgl", nodes = 20 }]

[[group]]
id = "fig6"
scenario = "seed"
sweep = { P0 = [-0.03, 0.0, 0.07], T = [0.5], u_max = [6.0, inf] }
screen = "min_control_bound"
methods = [{ method = "lgl", nodes = 16 }]

[[group]]
id = "fig8"
scenario = "seed"
set = { P0 = 0.0, u_max = inf }
sweep = { T = [0.1, 0.5], toe_clearance = [false, true] }
methods = [{ method = "lgl", nodes = 16 }]
"""

METHODS = """
[study]
name = "tinymethods"
title = "Tiny comparison"

[scenarios.s15]
base = "seed-umax15"

[[group]]
id = "g"
scenario = "s15"
sweep = { nodes = [10, 20] }
continuation = false
methods = [{ method = "lgl" }, { method = "trapezoid" }]

[[group]]
id = "robust"
scenario = "s15"
multistart = 2
continuation = false
methods = [{ method = "lgl", nodes = 10, segments = 2 }]
"""


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.ids, self.h2 = [], set(), []
        self._in_h2 = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        for k in ("src", "href"):
            if a.get(k):
                self.refs.append(a[k])
        self._in_h2 = tag == "h2"

    def handle_endtag(self, tag):
        self._in_h2 = False

    def handle_data(self, data):
        if self._in_h2 and data.strip():
            self.h2.append(data.strip())


def _build(tmp_path, text, name):
    study = tmp_path / f"{name}.toml"
    study.write_text(textwrap.dedent(text))
    return build(study, out=tmp_path / "out", workers=1, quiet=True)


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    return _build(tmp_path_factory.mktemp("paper"), PAPER, "tinypaper")


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    return _build(tmp_path_factory.mktemp("methods"), METHODS, "tinymethods")


def _check_document(paths):
    html_path, pdf_path = Path(paths["html"]), Path(paths["pdf"])
    assert html_path.is_file() and pdf_path.is_file()
    page = html_path.read_text()
    refs = _Refs()
    refs.feed(page)
    # Self-contained: every reference is an anchor in the page or a file beside it.
    for ref in refs.refs:
        assert not ref.startswith(("http://", "https://", "//")), ref
        if ref.startswith("#"):
            assert ref[1:] in refs.ids, f"broken anchor {ref}"
        else:
            assert (html_path.parent / ref).is_file(), f"missing file {ref}"
    images = [r for r in refs.refs if r.endswith((".png", ".gif"))]
    assert images
    for ref in images:
        with Image.open(html_path.parent / ref) as im:
            assert im.width > 100 and im.height > 100
            a = np.asarray(im.convert("L"))
            assert a.std() > 1.0, f"{ref} is blank"
    reader = pypdf.PdfReader(str(pdf_path))
    import weasyprint

    rendered = weasyprint.HTML(filename=str(html_path), base_url=str(html_path.parent)).render()
    assert len(reader.pages) == len(rendered.pages) >= 2
    text = re.sub(r"\s+", " ", " ".join(p.extract_text() for p in reader.pages))
    for title in refs.h2:
        assert re.sub(r"\s+", " ", title) in text, f"section {title!r} missing from the PDF"
    return page, text, refs


def test_paper_report(paper):
    page, text, refs = _check_document(paper)
    assert refs.h2[0].lower().startswith("claims")
    assert "Tiny &lt;paper&gt; &amp; check" in page and "<paper>" not in page
    for verdict in ("reproduced", "not evaluated"):
        assert verdict in text
    assert "Errata" in refs.h2 and "Reproducibility" in refs.h2
    # The infeasible seed is shown as such, not as a solution.
    assert "Infeasible_Problem_Detected" in text or "infeasible" in text.lower()
    # fig6 at u_max = 6 is screened (s* above 6 rad/s at P0 = -0.03 and 0, measured 25-33):
    # the figure marks those cases and its table counts them.
    assert "of which screened by s*" in text and "screened infeasible" in text


READING_KEY = re.compile(r"^(model|(p0-as-printed)?(\+?absolute-angles)?(\+?unbounded)?)$")


def _claims_json(paths):
    return json.loads((Path(paths["html"]).parent / "tinypaper_claims.json").read_text())


def test_paper_report_is_written_from_the_study(paper):
    page = html.unescape(Path(paper["html"]).read_text())
    assert "x0 = [-4, -21, -16] deg" in page  # the variant's posture, in the seed's words
    assert "x0 = [-5, -25, -18]" not in page
    assert "P0 swept from -0.03 to 0.07 kg m^2/s (3 values)" in page


def test_paper_claims_json_schema(paper):
    rows = _claims_json(paper)
    assert isinstance(rows, list) and rows
    text = (Path(paper["html"]).parent / "tinypaper_claims.json").read_text()
    assert not re.search(r"\bnan\b", text, re.IGNORECASE)  # a missing value is said, not printed
    for r in rows:
        assert {"id", "claim", "reading", "verdict", "value", "rule"} <= set(r)
        assert isinstance(r["id"], int) and r["claim"] and r["rule"] and isinstance(r["value"], str)
        assert r["verdict"] in ("reproduced", "not reproduced", "not comparable", "not evaluated")
        assert READING_KEY.match(r["reading"]) and not r["reading"].startswith("+"), r["reading"]
    ids = [r["id"] for r in rows]
    assert sorted(set(ids)) == list(range(1, max(ids) + 1))
    # Each claim is judged under the model reading and, where the reading affects it, the declared others;
    # this study declares no p0 reading.
    assert all(r["reading"] != "p0-as-printed" for r in rows)
    by_id = {i: [r["reading"] for r in rows if r["id"] == i] for i in set(ids)}
    assert all(rs[0] == "model" and len(set(rs)) == len(rs) for rs in by_id.values())
    assert "unbounded" in by_id[9] and "absolute-angles" in by_id[3]


def _cells(table: str) -> list[list[str]]:
    return [
        [html.unescape(re.sub("<.*?>", "", c)).strip() for c in re.findall(r"<td[^>]*>(.*?)</td>", tr, re.S)]
        for tr in re.findall(r"<tr[^>]*>(.*?)</tr>", table, re.S)[1:]
    ]


def test_paper_claims_matrix_evidence_csv_and_json_agree(paper):
    from reports.paper.verdicts import MARKS

    rows = _claims_json(paper)
    page = Path(paper["html"]).read_text()
    ids = list(dict.fromkeys(r["id"] for r in rows))
    # The matrix: one row a claim, its text once, the model reading's mark in the model column.
    matrix = re.search(r'<table[^>]*id="tab-claims".*?</table>', page, re.S).group(0)
    head = [html.unescape(re.sub("<.*?>", "", h)) for h in re.findall(r"<th[^>]*>(.*?)</th>", matrix)]
    cells = _cells(matrix)
    assert [int(c[0]) for c in cells] == ids
    for c, cid in zip(cells, ids):
        model = next(r for r in rows if r["id"] == cid and r["reading"] == "model")
        assert c[1] == model["claim"]
        mark = MARKS[model["verdict"]]
        assert c[head.index("model")] == (f"({mark})" if model["scope"] and model["verdict"] == "reproduced" else mark)
    # The appendix: each claim's rule once, then one row a reading with its verdict and value.
    for cid in ids:
        mine = [r for r in rows if r["id"] == cid]
        block = re.search(rf'<details[^>]*id="claim-{cid}".*?</details>', page, re.S).group(0)
        assert html.unescape(block).count(mine[0]["rule"]) == 1
        ev = _cells(re.search(r"<table.*?</table>", block, re.S).group(0))
        assert [(c[0], c[1], c[2]) for c in ev] == [
            (r["reading"], r["verdict"] + (f" {r['scope']}" if r["scope"] else ""), r["value"]) for r in mine
        ]
    with open(Path(paper["html"]).parent / "tinypaper_claims.csv", newline="") as fh:
        from_csv = list(csv.DictReader(fh))
    assert [(int(r["id"]), r["reading"], r["verdict"], r["value"]) for r in from_csv] == [
        (r["id"], r["reading"], r["verdict"], r["value"]) for r in rows
    ]


def test_method_comparison_report(comparison):
    page, text, refs = _check_document(comparison)
    for method in ("lgl", "trapezoid"):
        assert method in text
    for title in (
        "Recommendation",
        "Timing: build, repeats and the machine",
        "The reference's accuracy",
        "Robustness to the initial guess",
        "Trajectories and costates against the reference",
    ):
        assert title in refs.h2
    # One timed repeat a case: the timing section says so in its warning box.
    assert re.search(r'<p class="warning">[^<]*fewer than 5 repeats', page)
    # The wide table gets the landscape page.
    assert 'class="data wide"' in page


def _csv(paths, name):
    import pandas as pd

    return pd.read_csv(Path(paths["html"]).parent / name, keep_default_na=True)


def test_methods_cases_csv_schema(comparison):
    from reports.cases import METHODS_CASES

    df = _csv(comparison, "tinymethods_cases.csv")
    table = comparison["result"].table
    assert list(df.columns) == list(METHODS_CASES)
    # One row per case, each case once.
    assert len(df) == len(table) and sorted(df["case"]) == sorted(table["case"])
    assert df["verified"].dtype == bool and df["success"].dtype == bool and df["is_reference"].dtype == bool
    for name, dtype in METHODS_CASES.items():
        if dtype in ("float", "Int64"):
            assert pd_numeric(df[name]), name
    assert set(df["mesh"]) == {"fixed"} and set(df["method"]) == {"lgl", "trapezoid"}
    timed = df[df["multistart"] == 0]
    assert (timed["solve_time_min_s"] <= timed["solve_time_median_s"]).all()
    assert (timed["cost_error"] >= 0).all() and timed["is_reference"].sum() == 1
    assert ((timed["nodes"] * timed["segments"]) == timed["total_nodes"]).all()
    robust = df[df["multistart"] == 2]
    assert len(robust) == 1 and robust["label"].iloc[0] == "lgl h2" and robust["segments"].iloc[0] == 2
    assert 0.0 <= robust["starts_verified_rate"].iloc[0] <= robust["starts_success_rate"].iloc[0] <= 1.0
    assert ((df["cpu_steal"] >= 0) & (df["cpu_steal"] <= 1)).all()


def pd_numeric(col) -> bool:
    import pandas as pd

    return pd.api.types.is_numeric_dtype(col) or col.isna().all()


def test_paper_cases_csv_schema(paper):
    from reports.cases import PAPER_CASES

    df = _csv(paper, "tinypaper_cases.csv")
    table = paper["result"].table
    assert list(df.columns) == list(PAPER_CASES)
    assert len(df) == len(table) and list(df["case"]) == list(table["case"])
    assert set(df["kind"]) <= {"solve", "min_control_bound", "flight_time_window"}
    assert df["verified"].dtype == bool and df["success"].dtype == bool
    for name, dtype in PAPER_CASES.items():
        if dtype in ("float", "Int64"):
            assert pd_numeric(df[name]), name
    assert (df.loc[df["verified"], "cost"] > 0).all()


def test_a_build_of_the_same_results_writes_nothing(paper, monkeypatch):
    import reports.paper

    out = Path(paper["html"]).parent
    files = sorted(p for p in out.iterdir() if p.is_file())
    assert {"tinypaper.html", "tinypaper.pdf", "tinypaper_claims.json"} <= {p.name for p in files}
    stamps = {p: p.stat().st_mtime_ns for p in files}

    def sections(*a, **k):
        raise RuntimeError("sections drawn again")

    monkeypatch.setattr(reports.paper, "sections", sections)
    study = Path(paper["result"].study.path)
    again = build(study, out=out, workers=1, quiet=True)
    assert Path(again["html"]) == Path(paper["html"])
    assert {p: p.stat().st_mtime_ns for p in files} == stamps
    # A file of the report missing: the report is built again.
    claims = out / "tinypaper_claims.json"
    kept = claims.read_bytes()
    claims.unlink()
    try:
        with pytest.raises(RuntimeError, match="sections drawn again"):
            build(study, out=out, workers=1, quiet=True)
    finally:
        claims.write_bytes(kept)


def test_a_failed_build_keeps_the_earlier_report(paper, tmp_path, monkeypatch):
    out = Path(paper["html"]).parent
    before = Path(paper["html"]).read_bytes()
    import reports.document as document

    def broken(*a, **k):
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(document, "render", broken)
    study = Path(paper["result"].study.path)
    # Without its digest the report in `out` is not known to be this one: it is rebuilt.
    (out / "tinypaper_files" / REPORT_DIGEST_FILE).unlink()
    with pytest.raises(RuntimeError):
        build(study, out=out, workers=1, quiet=True)
    assert Path(paper["html"]).read_bytes() == before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_cli_report_bad_study_exits_2(tmp_path, capsys):
    from hopstudy.cli import main

    p = tmp_path / "bad.toml"
    p.write_text(
        "[study]\nname='x'\nreport='poster'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\nmethods=[{method='lgl'}]\n"
    )
    assert main(["report", str(p), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "study.report" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_the_quick_look_runs_cold_and_prints_no_warning(tmp_path):
    """Issue 27's first command of the hour, end to end in its own process: the quick
    look from an empty store into an empty folder ends 0 with both documents and prints
    no warning (matplotlib warned of an empty legend where the subset leaves a Fig. 8
    panel without flights)."""
    import os
    import subprocess
    import sys

    out, store = tmp_path / "report", tmp_path / "store"
    proc = subprocess.run(
        [sys.executable, "-m", "hopstudy", "report", "paper", "--quick", "--out", str(out), "--store", str(store)],
        capture_output=True,
        text=True,
        timeout=900,
        env={**os.environ, "PYTHONPATH": os.getcwd()},
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    said = proc.stdout + proc.stderr
    assert "Warning" not in said and "Ipopt" not in said, said[-2000:]
    assert (out / "paper-quick.html").is_file() and (out / "paper-quick.pdf").is_file()
