"""Reports: a study's results rendered as HTML and PDF.

The paper reproduction, the method comparison, the suite and the robustness report
(``hopstudy.build`` runs the study first).

>>> from studies import run
>>> from reports import render
>>> paths = render(run("paper"), out="report")   # doctest: +SKIP
>>> paths["html"], paths["pdf"]                  # doctest: +SKIP
"""

from .build import REPORT_KINDS, render, report_kind

__all__ = ["render", "report_kind", "REPORT_KINDS"]
