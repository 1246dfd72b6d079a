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

Layout, one job a module:

- the study and its analyses: :mod:`.study` reads the rows and trajectories, :mod:`.text`
  writes values and states, :mod:`.data` holds the analyses the claims and figures share,
  :mod:`.readings` the readings, :mod:`.audit` the independent audit's rows;
- the claims: :mod:`.judging` (the Claim record and what the judges share), one module
  per group of claims (:mod:`.claims_seed` 1-6, :mod:`.claims_window` 7-8,
  :mod:`.claims_cost` 9-12, :mod:`.claims_flight` 13-15), :mod:`.claims` the list and
  its evaluation;
- the figures: :mod:`.plotting` (how a figure is written), one module per figure family
  (:mod:`.figures_posture` Figs. 2-4, :mod:`.figures_window` Fig. 5,
  :mod:`.figures_cost` Figs. 6-7, :mod:`.figures_toe` Figs. 8-9), with their tables;
  :mod:`.original` the box on the paper's own figure;
- the text sections: :mod:`.verdicts` (claims matrix and evidence appendix),
  :mod:`.feasibility`, :mod:`.errata`, and :mod:`.sections`, which writes the claims
  files and assembles the report.
"""

from .audit import audit_summary as reproducibility
from .sections import sections

__all__ = ["sections", "reproducibility"]
