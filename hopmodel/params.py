"""Physical parameters of the three-link hopper (paper, Table 1)."""

from __future__ import annotations

import dataclasses
import math
import numbers

__all__ = ["HopperParams"]


@dataclasses.dataclass(frozen=True)
class HopperParams:
    """Lengths, centroid offsets, masses and inertias of body (1), leg (2), foot (3).

    Frozen and hashable, so the CasADi functions of the model can be built once
    per parameter set and cached on it.

    Parameters
    ----------
    l1, l2, l3 : float
        Link lengths in m.
    lS1, lS2, lS3 : float
        Distance from the link's proximal joint (hip for body and leg, ankle for
        the foot) to its centroid, in m.
    m1, m2, m3 : float
        Link masses in kg.
    I1, I2, I3 : float
        Link moments of inertia about their own centroids, in kg m^2.
    g : float
        Gravitational acceleration in m/s^2 (>= 0).

    Raises
    ------
    ValueError
        A value that is not a finite real number, or a length, mass or inertia
        that is not > 0 (``g`` < 0); the message names the field.

    Notes
    -----
    The defaults are the paper's Table 1. The paper gives ``lS1 = l1`` although its
    text asks for ``0 < lS_i / l_i < 1``; the model uses the table.
    """

    l1: float = 0.11
    l2: float = 0.26
    l3: float = 0.174
    lS1: float = 0.11
    lS2: float = 0.105
    lS3: float = 0.082
    m1: float = 4.24
    m2: float = 0.06
    m3: float = 0.14
    I1: float = 0.034
    I2: float = 0.0033
    I3: float = 0.0038
    g: float = 9.81

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"`{f.name}` must be a real number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"`{f.name}` must be finite, got {value}")
            if f.name == "g":
                if value < 0:
                    raise ValueError(f"`g` must be >= 0 m/s^2, got {value}")
            elif value <= 0:
                raise ValueError(f"`{f.name}` must be > 0, got {value}")
            # Store floats so equal parameter sets hash equally whatever number type came in.
            object.__setattr__(self, f.name, value)

    @classmethod
    def fields(cls) -> tuple[str, ...]:
        """Names of the settable fields, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes) -> "HopperParams":
        """Return a validated copy with some fields changed.

        Raises
        ------
        ValueError
            For an unknown field name (the message lists the valid ones) or an
            invalid value.
        """
        return replace_checked(self, changes)

    @property
    def l(self) -> tuple[float, float, float]:
        """Link lengths ``(l1, l2, l3)`` in m."""
        return (self.l1, self.l2, self.l3)

    @property
    def lS(self) -> tuple[float, float, float]:
        """Joint-to-centroid distances ``(lS1, lS2, lS3)`` in m."""
        return (self.lS1, self.lS2, self.lS3)

    @property
    def m(self) -> tuple[float, float, float]:
        """Link masses ``(m1, m2, m3)`` in kg."""
        return (self.m1, self.m2, self.m3)

    @property
    def I(self) -> tuple[float, float, float]:  # noqa: E743  (the paper's symbol)
        """Centroidal inertias ``(I1, I2, I3)`` in kg m^2."""
        return (self.I1, self.I2, self.I3)

    @property
    def total_mass(self) -> float:
        """``m1 + m2 + m3`` in kg."""
        return self.m1 + self.m2 + self.m3


def replace_checked(obj, changes: dict):
    """``dataclasses.replace`` that names unknown fields and lists the valid ones."""
    fields = [f.name for f in dataclasses.fields(obj)]
    unknown = sorted(set(changes) - set(fields))
    if unknown:
        raise ValueError(f"unknown {type(obj).__name__} field(s) {unknown}; valid fields: {fields}")
    return dataclasses.replace(obj, **changes)
