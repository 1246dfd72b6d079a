"""Run, then render: a study's missing cases are solved, then its report is written.

This sits above ``studies`` (which runs) and ``reports`` (which renders), so neither
needs the other's caller.
"""

from __future__ import annotations

__all__ = ["build", "load_checked"]


def load_checked(name, max_cases=None, max_memory_bytes=None):
    """Load a study and check its ``[study] report`` key against the reports.

    Parameters
    ----------
    name : str or Path
        ``paper``, ``methods`` or a study file.
    max_cases, max_memory_bytes
        As for :func:`studies.load_study`.

    Returns
    -------
    studies.Study

    Raises
    ------
    studies.StudyFileError
        A malformed study or a report name that :data:`reports.REPORT_KINDS` lacks,
        before any case runs.
    """
    from reports import report_kind
    from studies import load_study
    from studies.suite import is_suite, load_suite

    study = (
        load_suite(name) if is_suite(name) else load_study(name, max_cases=max_cases, max_memory_bytes=max_memory_bytes)
    )
    report_kind(study)
    return study


def build(
    name, out="report", store=None, workers=None, quiet=False, max_cases=None, max_memory_bytes=None, quick=False
) -> dict:
    """Build ``out/NAME.html`` and ``out/NAME.pdf`` for a study, running what is missing.

    Parameters
    ----------
    name : str or Path
        ``paper``, ``methods`` or a study file; its ``[study] report`` key (default:
        ``paper`` for the paper study, else ``methods``) picks the report.
    out : str or Path
        Output folder (created); figures go to ``out/NAME_files/``.
    store, workers, quiet, max_cases, max_memory_bytes
        As for :func:`studies.run`, which runs the cases missing from the store.
    quick : bool
        A suite study (``[suite]`` table, :mod:`studies.suite`): only its quick subset.

    Returns
    -------
    dict
        ``html``, ``pdf`` (paths) and ``result`` (the :class:`studies.StudyResult`), as
        :func:`reports.render` returns them.
    """
    from reports import render
    from studies import run
    from studies.suite import is_suite
    from studies.suite_runner import run_suite

    load_checked(name, max_cases=max_cases, max_memory_bytes=max_memory_bytes)
    if is_suite(name):
        return render(run_suite(name, store=store, workers=workers, quiet=quiet, quick=quick), out=out, quiet=quiet)
    result = run(
        name, store=store, workers=workers, quiet=quiet, max_cases=max_cases, max_memory_bytes=max_memory_bytes
    )
    return render(result, out=out, quiet=quiet)
