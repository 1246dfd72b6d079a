"""The paper report's reproducibility rows from the independent audit (``benchmarks/paper_audit.py``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # a type only
    from studies import StudyResult

__all__ = ["audit_summary", "AUDIT_FILE"]

#: The file ``benchmarks/paper_audit.py`` writes into the study's store folder.
AUDIT_FILE = "audit.json"


def audit_summary(result: StudyResult) -> dict:
    """The reproducibility rows of the independent audit (``benchmarks/paper_audit.py``):
    what it re-solved and every point where it found a lower verified optimum, read from
    its file in the store; one row saying it was not run when the file is missing."""
    import json

    store = getattr(result, "store", None)
    path = getattr(store, "path", None)
    f = path / AUDIT_FILE if path is not None else None
    if f is None or not f.is_file():
        return {"independent audit": "not run (benchmarks/paper_audit.py writes it into the store)"}
    try:
        a = json.loads(f.read_text())
        head = (
            f"{a['audited']} of {a['verified_points']} verified points of {', '.join(a['groups'])} re-solved with "
            f"{a['method']} from {a['random_starts']} random starts, the neighbours' and the scaled partners' "
            f"optima (hopstudy {a['hopstudy']}): {a['with_lower_optimum']} with a verified optimum lower by more "
            f"than {a['rel']:g} (relative)"
        )
        lower = (
            "; ".join(
                f"{p['case']}: {p['stored']:.6g} in the study, {p['audit']:.6g} ({p['start']})" for p in a["lower"]
            )
            or "none"
        )
    except (ValueError, KeyError, TypeError) as exc:
        return {"independent audit": f"unreadable {f.name}: {type(exc).__name__}: {exc}"}
    return {"independent audit": head, "audit: points with a lower optimum": lower}
