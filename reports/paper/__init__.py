"""The paper report: every checkable claim of Ni & Meng's Sections 4 and 5 against a stored study.

The report reads the study's stored rows (:attr:`studies.StudyResult.table`) and
trajectories (:meth:`studies.StudyResult.trajectory`) only; it never solves. A row
counts as solved only when it verified (independent re-integration); a row that
converged without verifying is shown, marked, and counted as not solved. Any
group of ``studies/paper.toml`` may be missing from the study (a small test
study has a few): its section says so and its claims are "not evaluated".

Angles follow ``docs/model.md`` (absolute body angle ``th1``, relative hip
``th12 = th1 - th2`` and ankle ``th23 = th2 - th3``, counter-clockwise from +x),
shown in degrees.

Layout: :mod:`.data` reads the rows and holds the shared analyses, :mod:`.claims`
judges the claims, :mod:`.figures` draws Figures 2-9 with their tables, and
:mod:`.sections` writes the text sections and assembles the report.
"""

from .sections import sections

__all__ = ["sections"]
