"""Building a report: run what is missing of the study, then render its sections."""

from __future__ import annotations

import logging
import os
import shutil
import socket
import tempfile
from pathlib import Path

__all__ = ["build", "REPORT_KINDS"]

#: Where a build reports its steps (:mod:`studies.progress`).
LOGGER = logging.getLogger("hopstudy.reports")

#: Report kind -> (module with ``sections(result, figdir)``, title, abstract).
REPORT_KINDS = {
    "paper": ("reports.paper", "Reproducing Ni & Meng: energy-optimal flight of a three-link hopper",
              "Every figure and checkable claim of the paper's Sections 4 and 5, recomputed under the "
              "model of docs/model.md with independently verified solutions; where the model "
              "makes a scenario infeasible, the evidence and the nearest feasible variants."),
    "methods": ("reports.comparison", "Transcriptions compared on the flight-phase hopper",
                "Every registered method on the same scenarios: cost, accuracy against the finest "
                "verified solution, independent verification, runtime and NLP size."),
}


def build(name, out="reports", store=None, workers=None, quiet=False, max_cases=None,
          max_memory_bytes=None) -> dict:
    """Build ``out/NAME.html`` and ``out/NAME.pdf`` for a study.

    Parameters
    ----------
    name : str or Path
        ``paper``, ``methods`` or a study file; its ``[study] report`` key (default:
        ``paper`` for the paper study, else ``methods``) picks the report.
    out : str or Path
        Output folder (created); figures go to ``out/NAME_files/``.
    store, workers, quiet, max_cases, max_memory_bytes
        As for :func:`studies.run`, which runs the cases missing from the store.

    Returns
    -------
    dict
        ``html``, ``pdf`` (paths) and ``result`` (the :class:`studies.StudyResult`). The
        paper report also writes ``out/NAME_claims.json`` and ``out/NAME_claims.csv``.

    Notes
    -----
    Everything is rendered into a temporary folder beside ``out`` first and moved in
    place at the end, so a failed build leaves an earlier report as it was. The
    folder's name carries the builder's host and pid; a build removes the folders
    left by builders that were killed (whose pid is dead).
    """
    import importlib

    from studies import load_study, run
    from studies.progress import step

    from .document import Document, render, reproducibility

    study = load_study(name, max_cases=max_cases, max_memory_bytes=max_memory_bytes)
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    _clean_stale_stages(out)
    result = run(name, store=store, workers=workers, quiet=quiet, max_cases=max_cases,
                 max_memory_bytes=max_memory_bytes)
    module, title, abstract = REPORT_KINDS[study.report]
    stage = Path(tempfile.mkdtemp(prefix=f".{study.name}-stage-{_HOST}-{os.getpid()}-", dir=out))
    try:
        figdir = stage / f"{study.name}_files"
        figdir.mkdir()
        with step(study.name, "report sections and figures", LOGGER, quiet):
            sections = importlib.import_module(module).sections(result, figdir)
        versions = {k: result.table[k].iloc[0] for k in ("hopstudy", "casadi", "numpy", "scipy", "python")
                    if k in result.table and len(result.table)}
        doc = Document(study.name, study.title or title, abstract, sections,
                       reproducibility(study.path, versions))
        with step(study.name, "report HTML and PDF", LOGGER, quiet):
            html_path, pdf_path = render(doc, stage)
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
