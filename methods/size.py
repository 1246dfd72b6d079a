"""The size of a method's problem, checked before any work (:meth:`Method.solve`).

A mesh of a million nodes is a typing slip more often than a plan: a pseudospectral
or indirect method then asks numpy for terabytes (a ``MemoryError`` after the build
began), a local method runs for an hour. :func:`check` refuses such a problem at once,
with its estimate; :data:`LIMITS` holds the limits, which a user who means it raises.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .base import Method

__all__ = [
    "LIMITS",
    "estimate",
    "check",
    "physical_memory_bytes",
    "PSEUDOSPECTRAL_BYTES_PER_NODE2",
    "LOCAL_BYTES_PER_VARIABLE",
]

#: Bytes per (collocation point)^2 of one pseudospectral segment: its dense
#: differentiation matrix enters every state's defects, and CasADi's expression
#: graph, the Jacobian and IPOPT/MUMPS hold it several times over. Measured: `hopstudy
#: solve seed-umax15 --nodes N --option max_iter=3` peaked at 0.90 GB (N = 500) and
#: 2.69 GB (N = 1000) resident, 2.4 kB per N^2 between the two.
PSEUDOSPECTRAL_BYTES_PER_NODE2 = 2.4e3
#: Bytes per NLP variable of a local method (trapezoid, Hermite-Simpson, multiple
#: shooting). Measured: trapezoid on seed-umax15 with ``ipopt={"max_iter": 3}`` peaked
#: at 113 MB (200 nodes) and 137 MB (2000 nodes) resident, 13 kB a node of 6 variables.
LOCAL_BYTES_PER_VARIABLE = 2.2e3
#: Bytes per (mesh node)^2 of a dense matrix (8-byte floats): the indirect method's
#: and python-control's (SLSQP's) dense linear algebra, which numpy refuses at a
#: million nodes as a 7.28 TiB allocation.
DENSE_BYTES_PER_ENTRY = 8.0

#: The limits :func:`check` applies: ``max_variables`` (NLP variables, or unknowns of
#: the boundary-value problem) and ``max_memory_bytes`` (None: this machine's RAM).
#: A million variables is 25 times the largest case of the shipped studies.
LIMITS = {"max_variables": 1_000_000, "max_memory_bytes": None}


def physical_memory_bytes() -> int:
    """This machine's RAM (bytes)."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def _points(method) -> list[int]:
    """The nodes of each segment of the method's mesh (one entry without segments)."""
    mesh = getattr(method, "mesh", None)
    if mesh is not None:
        return [int(n) for n in mesh.nodes]
    return [int(method.opts[_nodes_option(method)])]


def _nodes_option(method) -> str:
    """The option that sizes the method's mesh: ``nodes``; the indirect method's
    ``warm_start_nodes`` (solve_bvp refines its own mesh from the warm start's)."""
    from .indirect import Indirect

    return "warm_start_nodes" if isinstance(method, Indirect) else "nodes"


def estimate(method: Method, n_x: int, n_u: int) -> tuple[int, float]:
    """``(variables, bytes)``: the unknowns of ``method``'s problem for ``n_x`` states
    and ``n_u`` controls, and its estimated peak memory (bytes)."""
    from .indirect import Indirect
    from .python_control import PythonControl
    from .pseudospectral import Pseudospectral

    points = _points(method)
    total = sum(points)
    if isinstance(method, Indirect):  # states and costates on the mesh
        return 2 * n_x * total, DENSE_BYTES_PER_ENTRY * total**2
    if isinstance(method, PythonControl):  # SLSQP: dense in the variables
        n = (n_x + n_u) * (total + 1)
        return n, DENSE_BYTES_PER_ENTRY * n**2
    n = (n_x + n_u) * total
    if isinstance(method, Pseudospectral):
        return n, PSEUDOSPECTRAL_BYTES_PER_NODE2 * sum(p * p for p in points)
    return n, LOCAL_BYTES_PER_VARIABLE * n


def check(method: Method, n_x: int, n_u: int) -> None:
    """Raise ValueError when the problem exceeds :data:`LIMITS`, naming ``nodes``
    and the estimate."""
    n, need = estimate(method, n_x, n_u)
    limit = LIMITS["max_memory_bytes"] or physical_memory_bytes()
    name = _nodes_option(method)
    nodes = method.opts.get(name)
    if n > LIMITS["max_variables"]:
        raise ValueError(
            f"option `{name}` = {nodes}: method {method.name!r} would have {n:,} unknowns, more "
            f"than {LIMITS['max_variables']:,} (methods.size.LIMITS['max_variables']); about "
            f"{need / 2**30:.3g} GiB. Use fewer nodes, or raise the limit"
        )
    if need > limit:
        raise ValueError(
            f"option `{name}` = {nodes}: method {method.name!r} would need about "
            f"{need / 2**30:.3g} GiB, more than {limit / 2**30:.3g} GiB "
            f"(methods.size.LIMITS['max_memory_bytes'], default this machine's RAM); "
            f"use more `segments` of fewer nodes, or raise the limit"
        )
