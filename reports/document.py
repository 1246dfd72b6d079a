"""The report document: sections into HTML by one Jinja2 template, and that HTML into PDF.

WeasyPrint lays out the same HTML, so the two always agree."""

from __future__ import annotations

import dataclasses
import datetime
import html
import platform
from pathlib import Path

import pandas as pd

__all__ = ["Figure", "Section", "Document", "table_html", "render"]

TEMPLATES = Path(__file__).with_name("templates")


@dataclasses.dataclass
class Figure:
    """An image written beside the HTML.

    Attributes
    ----------
    path : Path
        The image file (inside the report's ``NAME_files`` folder).
    caption : str
        Plain text (escaped when rendered).
    id : str
        Anchor for links (``#fig-...``).
    original : str
        Plain text on the figure this one reproduces (the paper's), shown beside it;
        "" for none.
    """

    path: Path
    caption: str
    id: str
    original: str = ""


@dataclasses.dataclass
class Section:
    """One section of a report.

    Attributes
    ----------
    id : str
        Anchor (``#id``).
    title : str
        Plain text.
    paragraphs : list of str
        Plain text, escaped when rendered.
    tables : list of str
        HTML made by :func:`table_html` (already escaped).
    figures : list of Figure
    links : list of (str, str)
        ``(text, relative href)`` pairs, e.g. an animation beside the report.
    warnings : list of str
        Plain text shown in a warning box at the top of the section (a timing taken
        on a loaded machine, say).
    appendix : bool
        An appendix (its heading says so; the PDF runs on into it).
    """

    id: str
    title: str
    paragraphs: list = dataclasses.field(default_factory=list)
    tables: list = dataclasses.field(default_factory=list)
    figures: list = dataclasses.field(default_factory=list)
    links: list = dataclasses.field(default_factory=list)
    warnings: list = dataclasses.field(default_factory=list)
    appendix: bool = False


@dataclasses.dataclass
class Document:
    """A whole report: title, abstract, sections and the reproducibility facts."""

    name: str
    title: str
    abstract: str
    sections: list
    reproducibility: dict


def table_html(
    df: pd.DataFrame,
    *,
    caption: str = "",
    table_id: str = "",
    classes: str = "data",
    row_classes=None,
    float_format="{:.6g}".format,
    links: dict | None = None,
    fold: int = 1,
) -> str:
    """An escaped HTML table.

    Parameters
    ----------
    df : DataFrame
        Cell values are escaped; floats formatted with ``float_format``.
    row_classes : sequence of str, optional
        A CSS class per row (``"failed"`` marks failed or infeasible cases).
    links : dict, optional
        ``column -> list of hrefs``: that column's cells become links.
    fold : int
        Blocks side by side (default 1): a long, narrow table is cut into ``fold``
        runs of consecutive rows, the second run to the right of the first and so on,
        so that it reads down each block in turn in a ``fold``-th of the height.
    """

    def cell(v):
        if isinstance(v, float):
            return html.escape(float_format(v)) if pd.notna(v) else "&ndash;"
        if v is None or (not isinstance(v, (list, tuple, dict)) and pd.isna(v)):
            return "&ndash;"
        return html.escape(str(v))

    if not isinstance(fold, int) or fold < 1:
        raise ValueError(f"`fold` must be an integer >= 1, got {fold!r}")

    def cells_of(i: int, r, block: int) -> list[str]:
        # Folded, a row's class goes on its own cells (one table row holds several).
        cls = [row_classes[i]] if block >= 0 and row_classes is not None and row_classes[i] else []
        out = []
        for k, c in enumerate(df.columns):
            text = cell(r[c])
            if links and c in links and links[c][i]:
                text = f'<a href="{html.escape(links[c][i])}">{text}</a>'
            names = " ".join(cls + (["fold"] if block > 0 and k == 0 else []))
            out.append(f'<td class="{html.escape(names)}">{text}</td>' if names else f"<td>{text}</td>")
        return out

    def head_cell(block: int, k: int, c) -> str:
        return f'<th class="fold">{html.escape(str(c))}</th>' if block and not k else f"<th>{html.escape(str(c))}</th>"

    records = list(df.iterrows())
    if fold == 1:
        head = "".join(head_cell(0, k, c) for k, c in enumerate(df.columns))
        rows = []
        for i, (_, r) in enumerate(records):
            cls = f' class="{html.escape(row_classes[i])}"' if row_classes is not None and row_classes[i] else ""
            rows.append(f"<tr{cls}>{''.join(cells_of(i, r, -1))}</tr>")
    else:
        per = max(1, -(-len(df) // fold))
        blocks = max(1, -(-len(df) // per))
        head = "".join(head_cell(b, k, c) for b in range(blocks) for k, c in enumerate(df.columns))
        rows = []
        for j in range(per):
            cells = []
            for b in range(blocks):
                i = b * per + j
                if i < len(records):
                    cells += cells_of(i, records[i][1], b)
                else:  # the last block's empty tail
                    cells += ['<td class="fold"></td>' if b and not k else "<td></td>" for k in range(len(df.columns))]
            rows.append(f"<tr>{''.join(cells)}</tr>")
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    tid = f' id="{html.escape(table_id)}"' if table_id else ""
    return f'<table class="{classes}"{tid}>{cap}<thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>'


def reproducibility(study_path: Path, versions: dict) -> dict:
    """Software versions, git commit, study file, date and machine."""
    from methods.provenance import source_commit

    return {
        **{f"version of {k}": v for k, v in versions.items()},
        "git commit": source_commit(),
        "study file": str(study_path),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": f"{platform.node()} ({platform.machine()}, {platform.system()} {platform.release()})",
    }


#: In a report's ``NAME_files`` folder: the SHA-256 of its HTML without the render date,
#: so that a build of the same document reuses the earlier PDF (:func:`render`).
PAGE_DIGEST_FILE = ".page-digest"


def render(doc: Document, out: Path, earlier: Path | None = None, inputs: str = "") -> tuple[Path, Path]:
    """Write ``out/NAME.html`` and ``out/NAME.pdf`` from the one template.

    Figures must already lie in ``out``'s ``NAME_files`` folder; links are relative,
    so the folder can be moved and opened with no network.

    Parameters
    ----------
    doc : Document
    out : Path
        The folder written.
    earlier : Path, optional
        The folder of an earlier build. When its ``NAME.html`` and ``NAME.pdf`` are of
        the same document (equal HTML but for the render date, by the digest beside
        them, in ``NAME_files``), both are copied instead of laying the PDF out again (WeasyPrint takes
        most of a warm build); they keep the earlier date, HTML and PDF alike.
    inputs : str
        A digest of what the figures are drawn from (``reports.build.data_digest``),
        part of the document's digest: the HTML names its images but does not hold them.
    """
    import hashlib
    import shutil

    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True, undefined=jinja2.StrictUndefined
    )
    template = env.get_template("report.html.j2")

    def page_of(d: Document) -> str:
        return template.render(doc=d, rel=lambda p: Path(p).relative_to(out).as_posix())

    page = page_of(doc)
    undated = dataclasses.replace(doc, reproducibility={k: v for k, v in doc.reproducibility.items() if k != "date"})
    digest = hashlib.sha256(inputs.encode() + page_of(undated).encode()).hexdigest()
    html_path = out / f"{doc.name}.html"
    pdf_path = out / f"{doc.name}.pdf"
    digest_path = out / f"{doc.name}_files" / PAGE_DIGEST_FILE
    if earlier is not None:
        old = [Path(earlier) / p.relative_to(out) for p in (html_path, pdf_path, digest_path)]
        if all(p.is_file() for p in old) and old[2].read_text().strip() == digest:
            for src, dst in zip(old, (html_path, pdf_path, digest_path)):
                shutil.copyfile(src, dst)
            return html_path, pdf_path
    import weasyprint

    html_path.write_text(page, encoding="utf-8")
    # Whole fonts: subsetting them (fontTools) took a third of the PDF's time, for some
    # hundred kB less PDF.
    weasyprint.HTML(filename=str(html_path), base_url=str(out)).write_pdf(str(pdf_path), full_fonts=True)
    digest_path.write_text(digest + "\n")
    return html_path, pdf_path
