"""Flight-phase scenarios, the paper's ones, and the optimal control problem they pose."""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers

import numpy as np

from .ballistics import toe_height_expression, vy0, yG0
from .momentum import angular_momentum, dynamics
from .params import HopperParams, replace_checked

__all__ = ["Scenario", "paper_scenario", "paper_scenarios", "flight_ocp"]


def _real(name: str, value, *, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"`{name}` must be a real number, got {value!r}")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise ValueError(f"`{name}` must be finite, got {value}")
    return value


def _angles(name: str, value) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ValueError(f"`{name}` must be 3 angles [th1, th12, th23] in degrees, got {value!r}")
    return tuple(_real(f"{name}[{i}]", v) for i, v in enumerate(value))


@dataclasses.dataclass(frozen=True)
class Scenario:
    """One flight phase: boundary postures, flight time, angular momentum, control bound.

    Immutable and hashable; :meth:`replace` returns a validated copy.

    Parameters
    ----------
    x0_deg, xT_deg : sequence of 3 float
        Take-off and landing postures ``[th1, th12, th23]`` in degrees.
    T : float or None
        Flight time in s; ``None`` makes it free within ``T_bounds``.
    P0 : float
        Angular momentum about the centre of mass in kg m^2/s (conserved in flight).
    u_max : float
        Bound on both joint rates ``|u_i| <= u_max`` in rad/s; ``inf`` for unbounded.
    vx0 : float
        Horizontal take-off velocity of the centre of mass in m/s (not in the paper).
    params : HopperParams
        Physical parameters (default: Table 1).
    T_bounds : (float, float)
        Bounds on a free flight time in s (used when ``T`` is None).
    toe_clearance : bool
        Require the toe height ``h(t) >= 0`` along the flight (needs a fixed ``T``).

    Raises
    ------
    ValueError
        A non-number or NaN, ``u_max <= 0``, ``T <= 0``, postures that are not
        3-vectors, bad ``T_bounds``, or ``toe_clearance`` with a free ``T``; the
        message names the field.
    """

    x0_deg: tuple[float, float, float]
    xT_deg: tuple[float, float, float]
    T: float | None
    P0: float
    u_max: float
    vx0: float = 1.0
    params: HopperParams = dataclasses.field(default_factory=HopperParams)
    T_bounds: tuple[float, float] = (0.01, 10.0)
    toe_clearance: bool = False

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731  (frozen dataclass)
        set_("x0_deg", _angles("x0_deg", self.x0_deg))
        set_("xT_deg", _angles("xT_deg", self.xT_deg))
        if self.T is not None:
            T = _real("T", self.T)
            if T <= 0:
                raise ValueError(f"`T` must be > 0 s (or None for a free flight time), got {T}")
            set_("T", T)
        set_("P0", _real("P0", self.P0))
        u_max = self.u_max
        if isinstance(u_max, bool) or not isinstance(u_max, numbers.Real) or not float(u_max) > 0:
            raise ValueError(f"`u_max` must be > 0 rad/s (inf for unbounded), got {u_max!r}")
        set_("u_max", float(u_max))
        set_("vx0", _real("vx0", self.vx0))
        if not isinstance(self.params, HopperParams):
            raise ValueError(f"`params` must be a HopperParams, got {type(self.params).__name__}")
        tb = self.T_bounds
        if isinstance(tb, (str, bytes)) or not hasattr(tb, "__len__") or len(tb) != 2:
            raise ValueError(f"`T_bounds` must be a pair (lower, upper) in s, got {tb!r}")
        lo, hi = _real("T_bounds[0]", tb[0]), _real("T_bounds[1]", tb[1])
        if not 0 < lo < hi:
            raise ValueError(f"`T_bounds` must satisfy 0 < lower < upper (s), got {(lo, hi)}")
        set_("T_bounds", (lo, hi))
        if not isinstance(self.toe_clearance, (bool, np.bool_)):
            raise ValueError(f"`toe_clearance` must be True or False, got {self.toe_clearance!r}")
        set_("toe_clearance", bool(self.toe_clearance))
        if self.toe_clearance and self.T is None:
            raise ValueError("`toe_clearance` needs a fixed flight time `T`: the take-off velocity vy0 depends on T")

    @classmethod
    def fields(cls) -> tuple[str, ...]:
        """Names of the settable fields, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes) -> "Scenario":
        """Return a validated copy with some fields changed.

        Ints are accepted for floats and lists for tuples; strings are not parsed.

        Raises
        ------
        ValueError
            For an unknown field name (the message lists the valid ones) or an
            invalid value.
        """
        return replace_checked(self, changes)

    @property
    def x0(self) -> np.ndarray:
        """Take-off posture ``[th1, th12, th23]`` in rad."""
        return np.radians(self.x0_deg)

    @property
    def xT(self) -> np.ndarray:
        """Landing posture ``[th1, th12, th23]`` in rad."""
        return np.radians(self.xT_deg)

    @property
    def free_time(self) -> bool:
        """True when the flight time is a decision variable."""
        return self.T is None

    def as_dict(self) -> dict:
        """Plain-data form (params as a dict), inverse of :meth:`from_dict`."""
        d = {f: getattr(self, f) for f in self.fields()}
        d["x0_deg"], d["xT_deg"], d["T_bounds"] = list(self.x0_deg), list(self.xT_deg), list(self.T_bounds)
        d["params"] = dataclasses.asdict(self.params)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Scenario":
        """Build from :meth:`as_dict` output; ``params`` may be a dict of HopperParams fields."""
        d = dict(d)
        if isinstance(d.get("params"), dict):
            d["params"] = HopperParams(**d["params"])
        unknown = sorted(set(d) - set(cls.fields()))
        if unknown:
            raise ValueError(f"unknown Scenario field(s) {unknown}; valid fields: {list(cls.fields())}")
        return cls(**d)


_SEED = dict(x0_deg=(-5.0, -25.0, -18.0), xT_deg=(-5.0, -125.0, -35.0), T=0.5, P0=0.02, u_max=6.0)
_PAPER = {
    "seed": {},
    "seed-umax15": {"u_max": 15.0},
    "seed-T1": {"T": 1.0},
}


def paper_scenarios() -> list[str]:
    """Names accepted by :func:`paper_scenario`."""
    return list(_PAPER)


def paper_scenario(name: str) -> Scenario:
    """A scenario from the paper (model.md, "The paper's scenarios").

    Parameters
    ----------
    name : str
        ``"seed"``: x0 = [-5, -25, -18] deg, xT = [-5, -125, -35] deg, T = 0.5 s,
        P0 = 0.02 kg m^2/s, u_max = 6 rad/s. ``"seed-umax15"``: the seed with
        u_max = 15 rad/s. ``"seed-T1"``: the seed with T = 1 s.

    Raises
    ------
    ValueError
        For an unknown name; the message lists the valid ones.
    """
    if name not in _PAPER:
        raise ValueError(f"unknown paper scenario {name!r}; valid names: {paper_scenarios()}")
    return Scenario(**{**_SEED, **_PAPER[name]})


@functools.lru_cache(maxsize=None)
def _flight_callables(params: HopperParams, toe_clearance: bool) -> tuple:
    """The OCP callables, one set per structure, so methods can reuse a built NLP.

    Methods recognise an unchanged problem by callable identity; everything that
    varies between scenarios arrives as an OCP value or parameter ``p``.
    """

    def flight_dynamics(t, x, u, p):
        return dynamics(x, u, p["P0"], params)

    def control_energy(t, x, u, p):
        return u[0] ** 2 + u[1] ** 2

    def toe_above_ground(t, x, u, p):
        return toe_height_expression(t, x, p["yG0"], p["vy0"], params)

    def momentum_residual(t, x, u, p):
        return angular_momentum(x, dynamics(x, u, p["P0"], params), params) - p["P0"]

    return (flight_dynamics, control_energy, toe_above_ground if toe_clearance else None, momentum_residual)


def flight_ocp(scenario: Scenario, name: str | None = None):
    """The energy-optimal flight-phase problem of a scenario (paper Eq. 4-6, 23).

    Parameters
    ----------
    scenario : Scenario
    name : str, optional
        Label for reports; default ``"hopper-flight"``.

    Returns
    -------
    methods.OCP
        States ``[th1, th12, th23]`` (rad), controls ``[u1, u2]`` (rad/s), cost
        ``J = integral (u1^2 + u2^2) dt`` (rad^2/s), ``x(0) = x0``, ``x(T) = xT``,
        ``|u_i| <= u_max``; parameter ``P0`` (kg m^2/s), and with
        ``toe_clearance`` also ``yG0`` (m) and ``vy0`` (m/s) for the path
        constraint ``h(t) >= 0``. The invariant ``"angular_momentum"`` is the
        momentum about G from the absolute link velocities minus ``P0``.

    Notes
    -----
    Scenarios with equal ``params`` and ``toe_clearance`` give OCPs with the same
    callables (same objects), so a method builds one NLP for a whole sweep over
    ``P0``, ``T``, ``u_max``, ``x0``, ``xT``.
    """
    from methods.ocp import OCP  # lazily: the model itself must import without methods/

    if not isinstance(scenario, Scenario):
        raise ValueError(f"`scenario` must be a Scenario, got {type(scenario).__name__}")
    f, L, g, residual = _flight_callables(scenario.params, scenario.toe_clearance)
    parameters = {"P0": scenario.P0}
    if scenario.toe_clearance:
        parameters.update(yG0=yG0(scenario), vy0=vy0(scenario))
    u = scenario.u_max
    return OCP(
        n_x=3,
        n_u=2,
        dynamics=f,
        running_cost=L,
        path_constraints=g,
        t_final=scenario.T,
        t_final_bounds=scenario.T_bounds if scenario.free_time else None,
        x_initial=list(scenario.x0),
        x_final=list(scenario.xT),
        u_bounds=([-u, -u], [u, u]),
        state_names=["th1", "th12", "th23"],
        control_names=["u1", "u2"],
        state_units=["rad"] * 3,
        control_units=["rad/s"] * 2,
        parameters=parameters,
        invariants={"angular_momentum": residual},
        name=name or "hopper-flight",
    )
