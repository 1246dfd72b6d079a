"""The paper report's claims in order, each judged under every reading of the conventions that affect it.

Each checkable claim of Sections 4 and 5 has its rule and, under every reading of the
conventions that affect it (:mod:`.readings`), the value the study reproduces and the
verdict; the claims' words, rules and judges are in their groups' modules
(:mod:`.claims_seed`, :mod:`.claims_window`, :mod:`.claims_cost`, :mod:`.claims_flight`).

One rule per claim, applied the same way under every reading: a reading only changes what
the rule reads (the paper's P0, the angle curves, the bound of the figures, the stand-in
groups). A rule that holds on part of its domain only gives a scoped verdict: "reproduced"
with ``scope`` saying where ("for T >= 0.141 s", "on seed-umax15; not on seed-T1").
"""

from __future__ import annotations

from . import claims_cost, claims_flight, claims_seed, claims_window
from .data import NOT_COMPARABLE, NOT_EVALUATED, NOT_REPRODUCED, REPRODUCED
from .readings import full_readings, project, readings
from .study import Study

__all__ = ["CLAIMS", "evaluate", "summary", "VERDICTS"]

VERDICTS = (REPRODUCED, NOT_REPRODUCED, NOT_COMPARABLE, NOT_EVALUATED)

#: Every claim, in the order of their numbers: each group's module holds its words, rules and judges.
CLAIMS = (*claims_seed.CLAIMS, *claims_window.CLAIMS, *claims_cost.CLAIMS, *claims_flight.CLAIMS)


def evaluate(st: Study) -> list[dict]:
    """Every claim under every reading of the conventions that affect it.

    Returns
    -------
    list of dict
        One per claim and reading: ``id``, ``claim``, ``reading`` (a key of
        :mod:`.readings`), ``verdict`` (one of :data:`VERDICTS`), ``scope`` ("" or where a
        scoped verdict holds), ``value``, ``rule``, ``anchors``, ``section``.
    """
    out = []
    for c in CLAIMS:
        text, rule = c.text(st), c.rule(st)
        for rd in readings(st.readings, c.affects):
            value, verdict, scope = c.judge(st, rd)
            out.append(
                {
                    "id": c.id,
                    "claim": text,
                    "reading": rd.key,
                    "verdict": verdict,
                    "scope": scope,
                    "value": value,
                    "rule": rule,
                    "anchors": list(c.anchors),
                    "section": c.section,
                }
            )
    return out


def summary(st: Study, rows: list[dict]) -> list[dict]:
    """Per full reading (every declared convention fixed): the count of each verdict over
    the claims, each claim judged under that reading's projection on what affects it."""
    by = {(r["id"], r["reading"]): r for r in rows}
    out = []
    for rd in full_readings(st.readings):
        counts = dict.fromkeys(VERDICTS, 0)
        scoped = 0
        for c in CLAIMS:
            r = by[(c.id, project(rd, c.affects))]
            counts[r["verdict"]] += 1
            scoped += bool(r["scope"]) and r["verdict"] == REPRODUCED
        out.append({"reading": rd.key, **counts, "of them scoped": scoped})
    return out
