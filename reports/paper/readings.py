"""Readings of the paper's open conventions, as the study declares them (``[readings.NAME]``).

The paper leaves three conventions open, and a careful reader may take each of two ways:

``p0``
    the sign of P0. ``model``: Eq. (3) with mu = P0, the drift +P0/D1 of docs/model.md.
    ``p0-as-printed``: Eq. (4) as printed, drift -P0/D1, so the paper's P0 is the model's
    ``P0_sign * P0`` (``P0_sign = -1``), and stand-in groups solve the paper's seed and
    variants at the model's -P0.
``angles``
    the angles of Fig. 3. ``model``: th1, th12 = th1 - th2, th23 = th2 - th3.
    ``absolute-angles``: the absolute link angles th1, th2, th3.
``bound``
    the control bound of Figs. 6-9 and of the claims at P0 = 0. ``model``: the seed's
    u_max as stated. ``unbounded``: the reading's ``u_max`` (inf).

A reading fixes one way for each convention. Its key joins the names of the ways that
are not ``model``, in the order above, with ``+`` ("model" when all are): "model",
"p0-as-printed", "absolute-angles", "unbounded", "p0-as-printed+absolute-angles",
"p0-as-printed+unbounded", "absolute-angles+unbounded",
"p0-as-printed+absolute-angles+unbounded". A claim is judged under every reading of the
conventions that affect it, and only those, so its rows carry the keys of that projection.
"""

from __future__ import annotations

import dataclasses
import itertools

__all__ = ["Reading", "CONVENTIONS", "readings", "full_readings", "project"]

#: Convention -> the name of its non-model way (a ``[readings.NAME]`` key).
CONVENTIONS = {"p0": "p0-as-printed", "angles": "absolute-angles", "bound": "unbounded"}


@dataclasses.dataclass(frozen=True)
class Reading:
    """One way of reading each open convention.

    Attributes
    ----------
    ways : frozenset of str
        The conventions read the non-model way (keys of :data:`CONVENTIONS`).
    P0_sign : float
        The paper's P0 is ``P0_sign`` times the model's (1 or -1).
    absolute : bool
        Fig. 3 in absolute link angles.
    u_max : float or None
        rad/s: the bound Figs. 6-9 are read with; None for the seed's bound as stated.
    stand_in : dict
        Group id -> the group that solves it under this reading.
    """

    ways: frozenset
    P0_sign: float = 1.0
    absolute: bool = False
    u_max: float | None = None
    stand_in: dict = dataclasses.field(default_factory=dict, hash=False, compare=False)

    @property
    def key(self) -> str:
        """ "model", or the non-model ways' names joined by "+" in :data:`CONVENTIONS` order."""
        names = [CONVENTIONS[c] for c in CONVENTIONS if c in self.ways]
        return "+".join(names) or "model"

    def paper_P0(self, p0: float) -> float:
        """The paper's P0 (kg m^2/s) for a model P0 under this reading."""
        return self.P0_sign * p0

    def bound(self, stated: float) -> float:
        """The control bound (rad/s) of the figures under this reading, given the seed's."""
        return stated if self.u_max is None else self.u_max

    def group(self, gid: str) -> str:
        """The group that solves group ``gid`` under this reading (its stand-in, or itself)."""
        return self.stand_in.get(gid, gid)


def readings(declared: dict, affects) -> list[Reading]:
    """Every reading of the conventions in ``affects`` that the study declares.

    Parameters
    ----------
    declared : dict
        The study's ``[readings.NAME]`` tables (:attr:`studies.Study.readings`).
    affects : iterable of str
        Conventions (keys of :data:`CONVENTIONS`) that change the claim's verdict.

    Returns
    -------
    list of Reading
        The model reading first, then each combination of declared non-model ways.
    """
    open_ = [c for c in CONVENTIONS if c in set(affects) and CONVENTIONS[c] in declared]
    out = []
    for n in range(len(open_) + 1):
        for ways in itertools.combinations(open_, n):
            kw = {"ways": frozenset(ways)}
            stand_in = {}
            for c in ways:
                table = declared[CONVENTIONS[c]]
                if c == "p0":
                    kw["P0_sign"] = float(table.get("P0_sign", -1.0))
                    stand_in.update(table.get("stand_in", {}))
                elif c == "angles":
                    kw["absolute"] = True
                else:
                    kw["u_max"] = float(table.get("u_max", float("inf")))
            out.append(Reading(**kw, stand_in=stand_in))
    return out


def full_readings(declared: dict) -> list[Reading]:
    """Every reading of all declared conventions (the summary's columns)."""
    return readings(declared, CONVENTIONS)


def project(reading: Reading, affects) -> str:
    """The key of ``reading`` restricted to the conventions in ``affects``."""
    names = [CONVENTIONS[c] for c in CONVENTIONS if c in reading.ways and c in set(affects)]
    return "+".join(names) or "model"
