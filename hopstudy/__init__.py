"""The ``hopstudy`` command line and the "run, then render" step, above ``studies`` and
``reports`` (which never import it).

>>> from hopstudy import build
>>> paths = build("paper", out="report")     # doctest: +SKIP
>>> paths["html"], paths["pdf"]              # doctest: +SKIP
"""

from .report import build

__all__ = ["build"]
