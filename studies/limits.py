"""Size limits checked before any work: the number of cases, and an NLP's memory.

Each limit has an override (``max_cases``, ``max_memory_bytes``; on the command line
``--max-cases`` and ``--max-memory``), so a limit never forbids what a user means.
The estimate of a case's size is :func:`methods.size.estimate`, the one
:func:`methods.solve` applies to every solve.
"""

from __future__ import annotations

from methods.size import physical_memory_bytes

__all__ = ["MAX_CASES", "nlp_memory_bytes", "physical_memory_bytes", "check_nlp_memory"]

#: The most cases a study may expand to unless ``max_cases`` raises it.
MAX_CASES = 100_000

#: The hopper's states and controls (:func:`hopmodel.flight_ocp`), for the estimate
#: of a case before its problem is built.
HOPPER_N_X, HOPPER_N_U = 3, 2


def nlp_memory_bytes(method, options: dict) -> float:
    """Estimated peak memory (bytes) of building and solving one case
    (:func:`methods.size.estimate`)."""
    from methods import get_method, size

    return size.estimate(get_method(method)(**options), HOPPER_N_X, HOPPER_N_U)[1]


def check_nlp_memory(method, options: dict, max_memory_bytes: float | None = None) -> None:
    """Raise ValueError when the case's problem would not fit in ``max_memory_bytes``
    (default: this machine's RAM), or has more unknowns than
    ``methods.size.LIMITS["max_variables"]``, with the estimate."""
    from methods import get_method, size

    m = get_method(method)(**options)
    n, need = size.estimate(m, HOPPER_N_X, HOPPER_N_U)
    limit = physical_memory_bytes() if max_memory_bytes is None else max_memory_bytes
    if need > limit:
        raise ValueError(
            f"`nodes` = {options.get('nodes')}: the NLP would need about {need / 2**30:.3g} GiB, "
            f"more than {limit / 2**30:.3g} GiB; use more `segments` of fewer nodes, or raise the "
            f"limit with --max-memory GIB"
        )
    if n > size.LIMITS["max_variables"]:
        raise ValueError(
            f"`nodes` = {options.get('nodes')}: method {m.name!r} would have {n:,} unknowns, more "
            f"than {size.LIMITS['max_variables']:,} (methods.size.LIMITS['max_variables']), about "
            f"{need / 2**30:.3g} GiB; use fewer nodes"
        )
