"""Size limits checked before any work: the number of cases, and an NLP's memory.

Each limit has an override (``max_cases``, ``max_memory_bytes``; on the command line
``--max-cases`` and ``--max-memory``), so a limit never forbids what a user means.
"""

from __future__ import annotations

import os

__all__ = ["MAX_CASES", "nlp_memory_bytes", "physical_memory_bytes", "check_nlp_memory"]

#: The most cases a study may expand to unless ``max_cases`` raises it.
MAX_CASES = 100_000

#: Bytes per (collocation point)^2 of one pseudospectral segment: its dense
#: differentiation matrix enters every state's defects, and CasADi's expression
#: graph, the Jacobian and IPOPT/MUMPS hold it several times over. Measured: `hopstudy
#: solve seed-umax15 --nodes N --option max_iter=3` peaked at 0.90 GB (N = 500) and
#: 2.69 GB (N = 1000) resident, 2.4 kB per N^2 between the two.
PSEUDOSPECTRAL_BYTES_PER_NODE2 = 2.4e3


def physical_memory_bytes() -> int:
    """This machine's RAM (bytes)."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def nlp_memory_bytes(method, options: dict) -> float | None:
    """Estimated peak memory (bytes) of building and solving one case, or None where
    the method's memory grows only linearly with its mesh (no estimate is needed)."""
    from methods import get_method
    from methods.pseudospectral import Pseudospectral

    cls = get_method(method)
    if not issubclass(cls, Pseudospectral):
        return None
    n = int(options.get("nodes", cls.options["nodes"].default))
    segments = int(options.get("segments", cls.options["segments"].default))
    return PSEUDOSPECTRAL_BYTES_PER_NODE2 * n * n * segments


def check_nlp_memory(method, options: dict, max_memory_bytes: float | None = None) -> None:
    """Raise ValueError when the case's NLP would not fit in ``max_memory_bytes``
    (default: this machine's RAM), with the estimate."""
    need = nlp_memory_bytes(method, options)
    limit = physical_memory_bytes() if max_memory_bytes is None else max_memory_bytes
    if need is not None and need > limit:
        raise ValueError(f"`nodes` = {options.get('nodes')}: the NLP would need about {need / 2**30:.3g} GiB "
                         f"(about {PSEUDOSPECTRAL_BYTES_PER_NODE2:g} bytes per node^2 per segment), more than "
                         f"{limit / 2**30:.3g} GiB; use more `segments` of fewer nodes, or raise the limit "
                         f"with --max-memory GIB")
