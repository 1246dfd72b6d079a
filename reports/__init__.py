"""Reports: the paper reproduction and the method comparison, as HTML and PDF, rendered
from a study's results (``hopstudy.build`` runs the study first).

>>> from studies import run
>>> from reports import render
>>> paths = render(run("paper"), out="report")   # doctest: +SKIP
>>> paths["html"], paths["pdf"]                  # doctest: +SKIP
"""

from .build import REPORT_KINDS, render, report_kind

__all__ = ["render", "report_kind", "REPORT_KINDS"]
