"""Rendering a report from a study's results.

Running the study is the layer above's job (``hopstudy.build``)."""

from __future__ import annotations

import logging
import os
import shutil
import socket
import tempfile
from pathlib import Path

__all__ = ["render", "report_kind", "REPORT_KINDS", "REPORT_DIGEST_FILE"]

#: Where a build reports its steps (:mod:`studies.progress`).
LOGGER = logging.getLogger("hopstudy.reports")

#: Report kind -> (module with ``sections(result, figdir)``, title, abstract).
REPORT_KINDS = {
    "paper": (
        "reports.paper",
        "Reproducing Ni & Meng: energy-optimal flight of a three-link hopper",
        "Every figure and checkable claim of the paper's Sections 4 and 5, recomputed under the "
        "model of docs/model.md with independently verified solutions; where the model "
        "makes a scenario infeasible, the evidence and the nearest feasible variants.",
    ),
    "methods": (
        "reports.comparison",
        "Transcriptions compared on the flight-phase hopper",
        "Every registered method on the same scenarios: cost, accuracy against the finest "
        "verified solution, independent verification, runtime and NLP size.",
    ),
    "robustness": (
        "reports.robustness",
        "The flight plan under errors",
        "The energy-optimal plan flown by robots whose angular momentum, masses, inertias and "
        "take-off posture differ from the planned ones, open loop and tracked by time-varying "
        "LQR; and the optimum's own slope dJ/dP0 from the NLP's multipliers.",
    ),
    "suite": (
        "reports.suite",
        "Transcriptions compared on a suite of problems with known optima",
        "Every method on benchmark problems whose optima are derived or cited (problems/): "
        "performance and quality profiles, robustness over initial guesses, every failure with "
        "its reason, and a recommendation per problem feature.",
    ),
}


def report_kind(study) -> str:
    """The report a study asks for: its ``[study] report`` key, checked against
    :data:`REPORT_KINDS`.

    Parameters
    ----------
    study : studies.Study
        A loaded study; without a ``report`` key the paper study gets ``paper`` and
        every other study ``methods``.

    Raises
    ------
    studies.StudyFileError
        The key names no report; the message names the file and ``study.report``.
    """
    from studies import StudyFileError

    kind = study.report or ("paper" if study.name == "paper" else "methods")
    if kind not in REPORT_KINDS:
        raise StudyFileError(f"{study.path}: `study.report`: expected one of {list(REPORT_KINDS)}, got {kind!r}")
    return kind


def render(result, out="report", quiet=False) -> dict:
    """Write ``out/NAME.html`` and ``out/NAME.pdf`` from a study's stored results.

    Parameters
    ----------
    result : studies.StudyResult
        What :func:`studies.run` returned; nothing is solved here (``hopstudy.build``
        runs what is missing, then calls this).
    out : str or Path
        Output folder (created); figures go to ``out/NAME_files/``.
    quiet : bool
        No progress lines for the long steps.

    Returns
    -------
    dict
        ``html``, ``pdf`` (paths) and ``result`` (``result`` itself). The paper report
        also writes ``out/NAME_claims.json`` and ``out/NAME_claims.csv``.

    Notes
    -----
    Everything is rendered into a temporary folder beside ``out`` first and moved in
    place at the end, so a failed build leaves an earlier report as it was. The
    folder's name carries the builder's host and pid; a build removes the folders
    left by builders that were killed (whose pid is dead).

    A build records in ``out/NAME_files/`` (:data:`REPORT_DIGEST_FILE`) the digest of
    everything the report is made from (:func:`data_digest` and the reproducibility
    rows but for the date) and the files it wrote. A build whose digest is that of
    the report already in ``out``, with every one of those files still there, writes
    nothing: the report is the same, date included.
    """
    import importlib

    from studies.progress import step

    from .document import Document, render as render_document, reproducibility
    from .figures import DIGEST_FILE, figure_cache

    study = result.study
    module, title, abstract = REPORT_KINDS[report_kind(study)]
    versions = {
        k: result.table[k].iloc[0]
        for k in ("hopstudy", "casadi", "numpy", "scipy", "python")
        if k in result.table and len(result.table)
    }
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    _clean_stale_stages(out)
    stage = Path(tempfile.mkdtemp(prefix=f".{study.name}-stage-{_HOST}-{os.getpid()}-", dir=out))
    try:
        figdir = stage / f"{study.name}_files"
        figdir.mkdir()
        digest = data_digest(result)
        report_module = importlib.import_module(module)
        # A report may add rows of its own (the paper report: its audit's summary).
        extra = getattr(report_module, "reproducibility", None)
        rows = {**reproducibility(study.path, versions), **(extra(result) if extra else {})}
        whole = _report_digest(digest, rows)
        if _unchanged(out, study.name, whole):
            if not quiet:
                LOGGER.info(
                    "%s: report unchanged (same results, code and study file): %s",
                    study.name,
                    out / f"{study.name}.html",
                )
            return {"html": out / f"{study.name}.html", "pdf": out / f"{study.name}.pdf", "result": result}
        with step(study.name, "report sections and figures", LOGGER, quiet), figure_cache(out / figdir.name, digest):
            sections = report_module.sections(result, figdir)
        (figdir / DIGEST_FILE).write_text(digest + "\n")
        doc = Document(study.name, study.title or title, abstract, sections, rows)
        with step(study.name, "report HTML and PDF", LOGGER, quiet):
            render_document(doc, stage, earlier=out, inputs=digest)
        written = sorted(f.name for f in stage.iterdir() if f.is_file())
        (figdir / REPORT_DIGEST_FILE).write_text("\n".join([whole, *written]) + "\n")
        final_files = out / figdir.name
        if final_files.exists():
            shutil.rmtree(final_files)
        os.replace(figdir, final_files)
        # The HTML, the PDF and any data files the sections wrote (the paper's claims).
        for f in stage.iterdir():
            if f.is_file():
                os.replace(f, out / f.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return {"html": out / f"{study.name}.html", "pdf": out / f"{study.name}.pdf", "result": result}


#: In a report's ``NAME_files`` folder: the digest of all the report is made from, then
#: the names of the files the build wrote beside the folder, a line each (:func:`render`).
REPORT_DIGEST_FILE = ".report-digest"


def _report_digest(data: str, rows: dict) -> str:
    """SHA-256 of a report's inputs: the data digest and the reproducibility rows
    without the render date (the git commit, the audit's summary, the machine)."""
    import hashlib
    import json

    undated = {k: v for k, v in rows.items() if k != "date"}
    return hashlib.sha256((data + json.dumps(undated, sort_keys=True, default=str)).encode()).hexdigest()


def _unchanged(out: Path, name: str, digest: str) -> bool:
    """``out`` holds the report of ``digest`` whole: its digest file and every file it names."""
    f = out / f"{name}_files" / REPORT_DIGEST_FILE
    try:
        first, *files = f.read_text().splitlines()
    except (OSError, ValueError):
        return False
    return first == digest and all((out / n).is_file() for n in files) and bool(files)


def data_digest(result) -> str:
    """SHA-256 of what a report's figures are drawn from: the study file, every stored
    row of the run (with its trajectory's digest, ``traj_sha256``), and the source of the
    report code and its templates; equal digests draw equal figures.

    Parameters
    ----------
    result : studies.StudyResult

    Returns
    -------
    str
        Hex digest.
    """
    import hashlib
    import json

    import matplotlib

    h = hashlib.sha256(getattr(result.study, "text", repr(result.study)).encode() + matplotlib.__version__.encode())
    tables = getattr(result, "tables", None)
    rows = tables.rows if tables is not None else result.table.to_dict("records")  # a suite's one typed table
    for row in rows:
        h.update(json.dumps(row, sort_keys=True, default=str).encode())
    here = Path(__file__).parent
    for p in sorted([*here.rglob("*.py"), *here.rglob("*.j2")]):
        h.update(p.relative_to(here).as_posix().encode())
        h.update(p.read_bytes())
    return h.hexdigest()


_HOST = socket.gethostname().replace("-", "_")


def _clean_stale_stages(out: Path) -> None:
    """Remove the stage folders of builds that were killed (their pid is dead on this host)."""
    for p in out.glob(".*-stage-*-*-*"):
        parts = p.name.rsplit("-", 3)  # ".NAME-stage", host, pid, random
        if len(parts) != 4 or parts[1] != _HOST or not parts[2].isdigit() or not p.is_dir():
            continue
        try:
            os.kill(int(parts[2]), 0)
        except ProcessLookupError:
            shutil.rmtree(p, ignore_errors=True)
        except PermissionError:
            pass
