"""What the quick commands print, kept as data so that they need no CasADi.

``hopstudy --help``, ``hopstudy methods`` and ``hopstudy scenarios`` read
``catalog.json`` (beside this module) instead of importing the registry and the
model, which import CasADi, SciPy and pandas (1.5-4 s). The file is generated from
the classes themselves, and tests/test_cli.py fails when it is out of date::

    python -m hopstudy.catalog     # rewrites hopstudy/catalog.json
"""

from __future__ import annotations

import json
import re
from pathlib import Path

__all__ = ["load", "live", "plain_text", "PATH"]

PATH = Path(__file__).with_name("catalog.json")

#: reST roles (``:class:`X```, ``:func:`~a.b```), literals (````x````, ```x```) and
#: citations (``[2]``, whose reference list a terminal does not show).
_ROLE = re.compile(r":[a-z]+:`~?([^`]*)`")
_LITERAL = re.compile(r"`{1,2}([^`]*)`{1,2}")
_CITATION = re.compile(r"\s*\[\d+\]")


def plain_text(text: str) -> str:
    """Docstring text for a terminal: reST markup removed, whitespace collapsed."""
    text = _ROLE.sub(r"\1", text)
    text = _LITERAL.sub(r"\1", text)
    text = _CITATION.sub("", text)
    return " ".join(text.split())


def _summary(cls) -> str:
    """The first paragraph of a class's docstring, as plain text."""
    doc = (cls.__doc__ or "").strip()
    return plain_text(doc.split("\n\n", 1)[0]) if doc else ""


def live() -> dict:
    """The catalog computed from the registry and the model (imports CasADi).

    Returns
    -------
    dict
        ``methods``: name -> ``{"summary": str, "options": [[key, default repr, doc], ...]}``
        in the registry's order of names; ``scenarios``: name -> the fields ``hopstudy
        scenarios`` prints (degrees, s, kg m^2/s, rad/s); ``max_cases``: the default of
        ``--max-cases``.
    """
    import hopmodel
    from methods import METHODS, available_methods
    from studies.limits import MAX_CASES

    out = {"methods": {}, "scenarios": {}, "max_cases": MAX_CASES}
    for name in available_methods():
        cls = METHODS[name]
        out["methods"][name] = {
            "summary": _summary(cls),
            "options": [[key, repr(opt.default), plain_text(opt.doc)] for key, opt in cls.options.items()],
        }
    for name in hopmodel.paper_scenarios():
        sc = hopmodel.paper_scenario(name)
        out["scenarios"][name] = {
            "x0_deg": list(sc.x0_deg),
            "xT_deg": list(sc.xT_deg),
            "T": sc.T,
            "P0": sc.P0,
            "u_max": sc.u_max,
        }
    return out


def load() -> dict:
    """The stored catalog (what :func:`live` returned when it was generated)."""
    return json.loads(PATH.read_text())


def _write() -> None:
    # allow_nan: u_max may be inf (unbounded), which JSON spells Infinity here.
    PATH.write_text(json.dumps(live(), indent=1) + "\n")


if __name__ == "__main__":
    _write()
    print(f"wrote {PATH}")
