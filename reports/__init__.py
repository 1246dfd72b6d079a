"""Reports: the paper reproduction and the method comparison, as HTML and PDF.

>>> from reports import build
>>> paths = build("paper", out="report")     # doctest: +SKIP
>>> paths["html"], paths["pdf"]              # doctest: +SKIP
"""

from .build import build

__all__ = ["build"]
