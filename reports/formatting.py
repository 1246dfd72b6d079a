"""How the method comparison writes its numbers: exponents, table cells, errors and the accuracy targets.

Shared by the comparison's sections (:mod:`reports.comparison` and the modules it
assembles), so that a number reads the same in every table and sentence.
"""

from __future__ import annotations

import re

from .comparison_data import finite
from .recommend import TARGETS

__all__ = ["ACCURACY_TARGETS", "exp_text", "targets_text", "number_cell", "count_cell", "seconds_cell", "error_text"]

#: Relative cost errors the summary and the recommendation ask about, loosest first.
ACCURACY_TARGETS = TARGETS


def exp_text(v: float) -> str:
    """``1e-04`` as ``1e-4``."""
    return re.sub(r"e([-+])0*(\d)", r"e\1\2", f"{v:.0e}")


def targets_text() -> str:
    """The accuracy targets as a sentence names them: ``1e-4 and 1e-6 and 1e-8``."""
    return " and ".join(exp_text(t) for t in ACCURACY_TARGETS)


def number_cell(v: object, spec: str) -> str | None:
    """A number as text, None (rendered as a dash) where it is missing."""
    return format(float(v), spec) if finite(v) else None


def count_cell(v: object) -> str | None:
    """A count as text, None (rendered as a dash) where it is missing."""
    return str(int(v)) if finite(v) else None


def seconds_cell(v: object) -> str | None:
    """A time (s) to 3 significant digits, None (rendered as a dash) where it is missing."""
    return number_cell(v, ".3g")


def error_text(v: float) -> str:
    """An error (or another small number) as ``1.2e-05``, ``-`` where it is missing."""
    return f"{v:.1e}" if finite(v) else "-"
