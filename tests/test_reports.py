"""Both reports build from small studies: HTML and PDF agree, every section and the
claims table are in the PDF's text, every figure is a real image, no link is broken,
and all text is escaped."""

import re
import textwrap
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

pypdf = pytest.importorskip("pypdf")
from PIL import Image  # noqa: E402

from reports import build  # noqa: E402

PAPER = """
[study]
name = "tinypaper"
title = "Tiny <paper> & check"
report = "paper"

[scenarios.seed]
base = "seed"

[scenarios.seed-umax15]
base = "seed-umax15"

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
sweep = { P0 = [0.02, 0.05], T = [0.5], u_max = [inf] }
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


def test_method_comparison_report(comparison):
    page, text, refs = _check_document(comparison)
    for method in ("lgl", "trapezoid"):
        assert method in text


def test_a_failed_build_keeps_the_earlier_report(paper, tmp_path, monkeypatch):
    out = Path(paper["html"]).parent
    before = Path(paper["html"]).read_bytes()
    import reports.document as document

    def broken(*a, **k):
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(document, "render", broken)
    study = Path(paper["result"].study.path)
    with pytest.raises(RuntimeError):
        build(study, out=out, workers=1, quiet=True)
    assert Path(paper["html"]).read_bytes() == before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_cli_report_bad_study_exits_2(tmp_path, capsys):
    from studies.cli import main

    p = tmp_path / "bad.toml"
    p.write_text("[study]\nname='x'\nreport='poster'\n[scenarios.s]\n[[group]]\nid='g'\nscenario='s'\n"
                 "methods=[{method='lgl'}]\n")
    assert main(["report", str(p), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "study.report" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
