"""The paper report: every checkable claim of Ni & Meng's Sections 4 and 5 against a stored study.

The report reads the study's stored rows (:attr:`studies.StudyResult.table`) and
trajectories (:meth:`studies.StudyResult.trajectory`) only; it never solves. A row
counts as solved only when it verified (independent re-integration); a row that
converged without verifying is shown, marked, and counted as not solved. Any
group of ``studies/paper.toml`` may be missing from the study (a small test
study has a few): its section says so and its claims are "not evaluated".

Angles drawn follow ``docs/model.md`` (absolute body angle ``th1``, relative hip
``th12 = th1 - th2`` and ankle ``th23 = th2 - th3``, counter-clockwise from +x),
shown in degrees.

Every claim is judged under each reading of the paper's open conventions that affects
it (:mod:`.readings`: the sign of P0, the angles of Fig. 3, the control bound of the
figures), as the study declares them in ``[readings.NAME]``.

Layout: :mod:`.study` reads the rows and trajectories, :mod:`.text` writes values and
states, :mod:`.data` holds the shared analyses, :mod:`.audit` the independent audit's
rows, :mod:`.readings` the readings, :mod:`.claims` the claims and their rules,
:mod:`.plotting` writes a figure, one module per figure family draws it with its tables
(:mod:`.figures_posture` Figs. 2-4, :mod:`.figures_window` Fig. 5, :mod:`.figures_cost`
Figs. 6-7, :mod:`.figures_toe` Figs. 8-9), and :mod:`.sections` writes the
text sections (claims table, feasibility, errata and findings), the claims files, and
assembles the report.
"""

from .audit import audit_summary as reproducibility
from .sections import sections

__all__ = ["sections", "reproducibility"]
