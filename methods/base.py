"""The interface every method implements, and the shared machinery of direct methods.

A method is a small class: a registry ``name``, its options (declared as data and
validated in ``__init__``) and ``solve(ocp, guess=None) -> Solution``. The base
class does validation, timing, verification and status, so a method file holds
only its transcription.

Direct methods subclass :class:`DirectMethod` and implement two hooks:
``_transcribe`` declares variables, constraints and the objective on an
:class:`NLPBuilder`; ``_unpack`` turns the optimal values into nodes and
interpolants. The NLP is built once per problem structure (:attr:`OCP.structure_key`)
and option set, then re-solved with new numbers: boundary values and bounds travel
as variable bounds, the fixed final time and the OCP's parameters as NLP parameters.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import time
from typing import Any, Callable, ClassVar

import casadi as ca
import numpy as np

from . import ipopt_options, jit, size
from .cache import LRUCache
from .mesh import REFINE_MARGIN, Mesh, count_or_list
from .refinement import HRule, MeshOutcome, PhRule, refine_adaptively
from .ocp import OCP
from .reintegrate import INTEGRATORS
from .solution import Solution
from .verification import verify

__all__ = ["Option", "Method", "DirectMethod", "NLPBuilder", "Guess"]


@dataclasses.dataclass(frozen=True)
class Option:
    """A method option: default, type and the check its value must pass.

    Attributes
    ----------
    default : object
        Value when the option is not given.
    kind : type or tuple of types
        Accepted types (ints are accepted for floats).
    check : callable or None
        ``check(value) -> bool``; False raises ``ValueError``.
    requirement : str
        What ``check`` demands, for the error message ("an integer >= 2").
    doc : str
        One line for ``--help`` and the docs.
    """

    default: Any
    kind: Any
    check: Callable | None = None
    requirement: str = ""
    doc: str = ""

    def validate(self, name: str, value):
        kinds = self.kind if isinstance(self.kind, tuple) else (self.kind,)
        if float in kinds and isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            value = float(value)
        if int in kinds and isinstance(value, np.integer):
            value = int(value)
        if (isinstance(value, bool) and bool not in kinds) or not isinstance(value, kinds):
            raise ValueError(f"option `{name}` must be {self.requirement or kinds}, got {value!r}")
        if isinstance(value, float) and math.isnan(value):
            raise ValueError(f"option `{name}` must be {self.requirement or 'a number'}, got nan")
        if self.check is not None and not self.check(value):
            raise ValueError(f"option `{name}` must be {self.requirement}, got {value!r}")
        return value


COMMON_OPTIONS = {
    "tol": Option(1e-8, float, lambda v: 0 < v < 1, "a number in (0, 1)", "solver tolerance (IPOPT `tol`)"),
    "max_iter": Option(3000, int, lambda v: v >= 1, "an integer >= 1", "iteration limit"),
    "verify_tol": Option(
        1e-6,
        float,
        lambda v: v > 0,
        "a positive number",
        "verification tolerance: terminal and boundary error (state units), "
        "relative cost error, invariant drift, path violation",
    ),
    "deviation_tol": Option(
        1e-4,
        float,
        lambda v: v > 0,
        "a positive number",
        "verification tolerance of the largest state deviation between nodes (state units)",
    ),
    "verify": Option(True, bool, None, "True or False", "re-integrate and check the solution"),
    "verify_integrator": Option(
        "cvodes",
        str,
        lambda v: v in INTEGRATORS,
        'one of "cvodes", "scipy"',
        "verification's re-integrator: CasADi's CVODES (compiled) or scipy's DOP853",
    ),
    "verbose": Option(False, bool, None, "True or False", "print the solver's iterations"),
}


def mesh_options(min_nodes: int, default_nodes: int, nodes_doc: str) -> dict:
    """The mesh options of a method with segments (:mod:`methods.mesh`).

    Names follow GPOPS-II's mesh settings (tolerance, maximum iterations, points per
    interval between a minimum and a maximum) as dymos spells refinement options.
    """
    return {
        "nodes": Option(
            default_nodes,
            (int, list, tuple),
            count_or_list(min_nodes),
            f"an integer >= {min_nodes} or a list of them (one per segment)",
            f"{nodes_doc}, or one count per segment",
        ),
        "segments": Option(
            1,
            (int, list, tuple),
            count_or_list(1),
            "an integer >= 1 or a list of breakpoints in [0, 1]",
            "equal mesh segments, or their breakpoints as fractions of the final time",
        ),
        "mesh": Option(
            "auto",
            str,
            lambda v: v in MESH_MODES,
            'one of "auto", "fixed", "adaptive"',
            '"adaptive": refine the mesh from the one above until every segment\'s '
            "relative error estimate is below mesh_tol, with a free knot at every switch; "
            '"fixed": solve exactly that mesh; "auto" (the default, for solve() and the '
            'command line alike): "adaptive" from the default mesh when neither `nodes` nor '
            '`segments` is given, so a bounded problem verifies, else "fixed"',
        ),
        "mesh_tol": Option(
            1e-7,
            float,
            lambda v: 0 < v < 1,
            "a number in (0, 1)",
            "adaptive mesh: target of each segment's relative state error estimate",
        ),
        "max_mesh_iterations": Option(
            10, int, lambda v: v >= 0, "an integer >= 0", "adaptive mesh: refinements after the first solve, at most"
        ),
        "mesh_min_nodes": Option(
            6,
            int,
            lambda v: v >= min_nodes,
            f"an integer >= {min_nodes}",
            "adaptive mesh: nodes of a segment made by splitting",
        ),
        "mesh_max_nodes": Option(
            20,
            int,
            lambda v: v >= min_nodes,
            f"an integer >= {min_nodes}",
            "adaptive mesh (pseudospectral): the highest degree before a segment splits",
        ),
        "mesh_max_total_nodes": Option(
            None,
            (int, type(None)),
            lambda v: v is None or v >= 1,
            "None or an integer >= 1",
            "adaptive mesh: the loop stops (outcome node-limit) rather than solve a "
            "mesh with more nodes in all; None (the default): no limit",
        ),
        "mesh_from_guess": Option(
            True,
            bool,
            None,
            "True or False",
            "adaptive mesh: when the guess is a converged adaptive solution of the same method "
            "(a sweep's "
            "neighbour), the first refinement is the guess's final mesh",
        ),
    }


#: Values of the option ``mesh``.
MESH_MODES = ("auto", "fixed", "adaptive")

#: Options that only steer the adaptive mesh, not one NLP.
MESH_STEERING = frozenset(
    {
        "mesh",
        "mesh_tol",
        "max_mesh_iterations",
        "mesh_min_nodes",
        "mesh_max_nodes",
        "mesh_max_total_nodes",
        "mesh_from_guess",
    }
)


class Method:
    """Base class of all methods.

    Subclasses set ``name`` (the registry key), extend ``options`` (a dict of
    :class:`Option`) and implement ``_solve(ocp, guess) -> Solution`` (without
    verification; :meth:`solve` adds it and the timing).

    Parameters
    ----------
    **options
        Values for the names in ``options``; unknown names raise ``ValueError``
        listing the valid ones.
    """

    name: ClassVar[str] = ""
    options: ClassVar[dict] = COMMON_OPTIONS

    # Capabilities, read by the reports, the command line and the tests, so a newly
    # registered method is ranked, documented and tested by what it declares here.
    #: Convergence rank, the trust a reference is chosen by (higher first): 5 the
    #: indirect method (optimality conditions to solve_bvp's tolerance), 4 the
    #: pseudospectral methods (spectral for smooth solutions), 3 fourth-order local
    #: schemes, 2 second-order ones, 0 (the default) unknown.
    order: ClassVar[int] = 0
    #: Whether :attr:`Solution.costate` is an estimate (else it is None).
    has_costate: ClassVar[bool] = False
    #: Whether the method sizes its own mesh (as ``solve_bvp`` does), so the size of a
    #: solution's mesh is a result, not the ``nodes`` option.
    own_mesh: ClassVar[bool] = False
    #: Whether the method offers ``mesh="adaptive"`` (the options of
    #: :func:`mesh_options`; tests/test_contract.py checks the two agree).
    adaptive_mesh: ClassVar[bool] = False

    def __init__(self, **options):
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            raise ValueError(
                f"unknown option(s) {unknown} for method {self.name!r}; valid options: {sorted(self.options)}"
            )
        self.opts = {}
        for key, spec in self.options.items():
            value = options.get(key, spec.default)
            self.opts[key] = value if value is None and key not in options else spec.validate(key, value)

    #: Options that act after the solve (or choose between solvers of one NLP), so
    #: they are not part of :attr:`structure_options`.
    solve_time_options: ClassVar[frozenset] = frozenset({"verify", "verify_tol", "deviation_tol", "verify_integrator"})

    @property
    def structure_options(self) -> tuple:
        """The options a built NLP depends on, as a hashable key."""
        return tuple(sorted((k, repr(v)) for k, v in self.opts.items() if k not in self.solve_time_options))

    def solve(self, ocp: OCP, guess=None) -> Solution:
        """Solve ``ocp`` and verify the result independently.

        Parameters
        ----------
        ocp : OCP
        guess : Solution, tuple of callables ``(x(t), u(t))``, dict, or None
            Initial guess; see :class:`Guess`. Default: straight lines between the
            boundary values for the states, controls that best fit their slope
            (:meth:`Guess.straight_line`).

        Returns
        -------
        Solution
            Non-convergence is ``success=False`` with the solver's status, never an
            exception.

        Raises
        ------
        ValueError
            A problem larger than :data:`methods.size.LIMITS` (its unknowns or its
            estimated memory), before any work.
        """
        if not isinstance(ocp, OCP):
            raise ValueError(
                f"`ocp` must be a methods.OCP, got {type(ocp).__name__} (a MultiPhaseOCP is solved "
                "by methods.solve with a direct method)"
            )
        size.check(self, ocp.n_x, ocp.n_u)  # before any work: a million nodes is refused at once
        guess = Guess.from_user(ocp, guess)
        sol = self._solve(ocp, guess)
        sol.stats.setdefault("method", self.name)
        sol.stats["options"] = {k: v for k, v in self.opts.items() if v is not None}
        if self.opts["verify"] and sol.verification is None:  # (an adaptive mesh verified its last solve)
            self._verify(sol)
        return sol

    def _verify(self, sol: Solution):
        """Verify ``sol`` with this method's options; sets ``sol.verification`` and
        ``stats["verify_time_s"]`` and returns the verification."""
        t0 = time.perf_counter()
        sol.verification = verify(
            sol,
            tol=self.opts["verify_tol"],
            deviation_tol=self.opts["deviation_tol"],
            integrator=self.opts["verify_integrator"],
        )
        sol.stats["verify_time_s"] = time.perf_counter() - t0
        return sol.verification

    def _solve(self, ocp: OCP, guess: "Guess") -> Solution:
        raise NotImplementedError


@dataclasses.dataclass
class Guess:
    """An initial guess as functions of time.

    Attributes
    ----------
    x : callable
        ``x(t) -> (len(t), n_x)`` for an array of times in s.
    u : callable
        ``u(t) -> (len(t), n_u)``.
    t_final : float
        Guess of the final time (the fixed one when it is fixed).
    solution : Solution or None
        The earlier solution the guess came from, if any (``indirect`` reuses its
        costate).
    """

    x: Callable
    u: Callable
    t_final: float
    solution: Solution | None = None

    @classmethod
    def from_user(cls, ocp: OCP, guess) -> "Guess":
        """Accept a Solution, ``(x_fn, u_fn)``, ``{"x":, "u":, "t_final":}`` or None."""
        t_final = ocp.t_final if ocp.t_final is not None else ocp.t_final_guess
        line_x, zero_u = cls.straight_line(ocp, t_final)
        if guess is None:
            return cls(line_x, zero_u, t_final)
        if isinstance(guess, Guess):
            return guess
        if isinstance(guess, Solution):
            tf_g = guess.t_final
            if ocp.t_final is None:
                lo, hi = ocp.t_final_bounds
                t_final = min(max(tf_g, lo), hi)
            # A guess from another horizon still spans [0, t_final].
            return cls(
                rescale_time(guess.state_at, tf_g, t_final),
                rescale_time(guess.control_at, tf_g, t_final),
                t_final,
                guess,
            )
        if isinstance(guess, dict):
            unknown = sorted(set(guess) - {"x", "u", "t_final"})
            if unknown:
                raise ValueError(f"`guess` has unknown key(s) {unknown}; valid: ['t_final', 'u', 'x']")
            xf, uf = guess.get("x"), guess.get("u")
            if "t_final" in guess and ocp.t_final is None:
                t_final = float(guess["t_final"])
        elif isinstance(guess, (tuple, list)) and len(guess) == 2:
            xf, uf = guess
        else:
            raise ValueError(
                "`guess` must be a Solution, a pair of callables (x(t), u(t)), "
                "a dict with keys 'x', 'u', 't_final', or None"
            )
        for label, fn in (("x", xf), ("u", uf)):
            if fn is not None and not callable(fn):
                raise ValueError(f"`guess` {label} must be callable")
        return cls(
            _vectorised(xf, ocp.n_x, "x") if xf else line_x, _vectorised(uf, ocp.n_u, "u") if uf else zero_u, t_final
        )

    @staticmethod
    def straight_line(ocp: OCP, t_final: float):
        """States on the straight line between the boundary values; controls that
        best reproduce its slope.

        A free boundary entry takes the other end's value (0 when both are free).
        The controls are one Gauss-Newton step from ``u = 0`` on
        ``min_u |f(t, x_line(t), u) - dx_line/dt|``, exact for control-affine
        dynamics: a guess whose controls contradict its states costs IPOPT many
        short steps. Everything is clipped into the bounds.
        """
        x0 = np.array(
            [a if a is not None else (b if b is not None else 0.0) for a, b in zip(ocp.x_initial, ocp.x_final)]
        )
        x1 = np.array(
            [b if b is not None else (a if a is not None else 0.0) for a, b in zip(ocp.x_initial, ocp.x_final)]
        )
        xlo, xhi = (np.asarray(v, dtype=float) for v in ocp.x_bounds)
        ulo, uhi = (np.asarray(v, dtype=float) for v in ocp.u_bounds)
        u0 = np.clip(np.zeros(ocp.n_u), ulo, uhi)
        slope = (x1 - x0) / t_final
        fns, p = ocp.functions(), ocp.parameter_vector

        def x(t):
            s = np.atleast_1d(np.asarray(t, dtype=float))[:, None] / t_final
            return np.clip(x0 + s * (x1 - x0), xlo, xhi)

        def u(t):
            ts = np.atleast_1d(np.asarray(t, dtype=float))
            out = np.tile(u0, (ts.size, 1))
            if not ocp.n_u:
                return out
            for k, (tk, xk) in enumerate(zip(ts, x(ts))):
                B = np.asarray(fns.f_u(tk, xk, u0, p)).reshape(ocp.n_x, ocp.n_u)
                r = slope - np.asarray(fns.f(tk, xk, u0, p)).ravel()
                out[k] = u0 + np.linalg.lstsq(B, r, rcond=None)[0]
            return np.clip(out, ulo, uhi)

        return x, u


def rescale_time(fn: Callable, t_from: float, t_to: float) -> Callable:
    """A function of time on ``[0, t_from]`` stretched onto ``[0, t_to]`` (times in s).

    Returns ``t -> fn(t * t_from / t_to)`` (``fn`` itself when the horizons agree), so a
    guess or a stored trajectory of one flight time starts a problem of another at
    the same fraction of its horizon.
    """
    if t_to == t_from:
        return fn
    k = t_from / t_to
    return lambda t: fn(np.asarray(t, dtype=float) * k)


def _vectorised(fn, n, label):
    """Wrap a user's ``fn(t)`` (scalar or vectorised) to return ``(len(t), n)``."""

    def wrapped(t):
        ts = np.atleast_1d(np.asarray(t, dtype=float))
        try:
            out = np.asarray(fn(ts), dtype=float)
            if out.shape == (ts.size, n) or (out.shape == (n, ts.size) and n != ts.size):
                return out if out.shape == (ts.size, n) else out.T
        except Exception:  # not vectorised: fall back to one call per time
            pass
        out = np.array([np.asarray(fn(ti), dtype=float).ravel() for ti in ts])
        if out.shape != (ts.size, n):
            raise ValueError(f"`guess` {label}(t) must return {n} values per time, got shape {out.shape[1:]}")
        return out

    return wrapped


# ---------------------------------------------------------------------------------
# Direct methods


@dataclasses.dataclass
class _Block:
    name: str
    sym: Any  # casadi MX or SX, shape (rows, cols)
    kind: str  # "x", "u", "tf" or "free"
    s: np.ndarray | None  # normalised times in [0, 1] of the rows ("x", "u")
    initial: bool = False  # first row carries x_initial
    final: bool = False  # last row carries x_final
    guess: Any = None  # for "free": a constant (or callable(Guess) -> array)
    lb: float = -math.inf
    ub: float = math.inf
    offset: int = 0
    pins: list = dataclasses.field(default_factory=list)  # "x", "u": (rows, column, +1 upper / -1 lower bound)


class NLPBuilder:
    """Collects the variables, constraints and objective of one transcription.

    Symbols available to ``_transcribe``: ``tf`` (final time: a variable when free,
    an NLP parameter when fixed), ``p`` (dict of the OCP's parameters as symbols),
    ``pvec`` (the same as a vector), and ``fns`` (the OCP's CasADi functions).
    Numeric bounds and guesses are computed at solve time from the OCP's values, so
    one build serves every re-solve of the same structure.

    ``t0`` is the start time: None for a problem on ``[0, t_f]``; for a phase of a
    :class:`methods.MultiPhaseOCP`, the symbolic sum of the earlier phases'
    durations, so that the phase spans ``[t0, t0 + tf]`` in absolute time and
    ``tf`` is its duration. Transcriptions write their times as :meth:`times`.
    """

    def __init__(self, ocp: OCP, sym=ca.MX, t0=None):
        self.ocp = ocp
        self.t0 = t0
        self.fns = ocp.functions()
        self.sym = sym
        self.pvec = sym.sym("p", len(ocp.parameters))
        self.p = {k: self.pvec[i] for i, k in enumerate(ocp.parameters)}
        self.blocks: list[_Block] = []
        self.g: list = []
        self.g_linear: list = []  # the constraints' parts linear in the variables
        self.g_bounds: list[tuple[np.ndarray, np.ndarray]] = []
        self.g_names: list[tuple[str, int, int]] = []
        self.objective = sym(0)
        self._n_w = 0
        if ocp.free_final_time:
            self.tf = self.variable("tf", 1, 1, "tf")[0]
            self._tf_param = None
        else:
            self._tf_param = sym.sym("tf")
            self.tf = self._tf_param

    def variable(
        self, name, rows, cols, kind, s=None, initial=False, final=False, guess=0.0, lb=-math.inf, ub=math.inf
    ):
        """Declare a block of decision variables and return its symbol (rows x cols).

        ``kind="x"`` rows are states at normalised times ``s`` (bounds from
        ``x_bounds``; ``initial``/``final`` pin the first/last row to the boundary
        values); ``kind="u"`` rows are controls at ``s`` (bounds from ``u_bounds``);
        ``kind="free"`` are other variables with constant bounds and guess.
        """
        sym = self.sym.sym(name, rows, cols)
        self.blocks.append(
            _Block(
                name,
                sym,
                kind,
                None if s is None else np.asarray(s, dtype=float),
                initial,
                final,
                guess,
                lb,
                ub,
                self._n_w,
            )
        )
        self._n_w += rows * cols
        return sym

    def pin(self, sym, rows, column: int, side: int):
        """Fix the state or control ``column`` of the ``"x"`` or ``"u"`` block ``sym`` to
        its upper (``side`` +1) or lower (-1) bound at ``rows``; the bound's value is read
        at solve time."""
        block = next(b for b in self.blocks if b.sym is sym)
        block.pins.append((list(rows), int(column), int(side)))

    def constrain(self, expr, lb=0.0, ub=0.0, name="g", linear=None):
        """Add ``lb <= linear + expr <= ub`` (any shape; bounds broadcast).

        ``linear``, if given, must be linear in the decision variables, without
        parameters or a constant term (a differentiation matrix times the states):
        its Jacobian is then taken numerically once instead of by symbolic AD,
        which for a dense matrix is most of the build time (:meth:`derivatives`).
        """
        e = ca.vec(self.sym(expr))
        n = e.shape[0]
        start = sum(len(b[0]) for b in self.g_bounds)
        self.g.append(e)
        self.g_linear.append(self.sym.zeros(n, 1) if linear is None else ca.vec(self.sym(linear)))
        if self.g_linear[-1].shape[0] != n:
            raise ValueError(f"constraint {name!r}: `linear` has {self.g_linear[-1].shape[0]} rows, `expr` {n}")
        self.g_bounds.append(
            (
                np.broadcast_to(np.asarray(lb, dtype=float), (n,)).copy(),
                np.broadcast_to(np.asarray(ub, dtype=float), (n,)).copy(),
            )
        )
        self.g_names.append((name, start, start + n))

    def times(self, s):
        """Absolute times (s) of the normalised times ``s`` in [0, 1]: ``t0 + tf s``."""
        return self.tf * s if self.t0 is None else self.t0 + self.tf * s

    def add_cost(self, expr):
        self.objective = self.objective + expr

    def mayer(self, xf):
        """Add the terminal cost at the final state ``xf`` and the absolute final time."""
        t_end = self.tf if self.t0 is None else self.t0 + self.tf
        self.add_cost(self.fns.M(t_end, xf, self.pvec))

    # -- after transcription -----------------------------------------------------

    def nlp(self):
        w = ca.vertcat(*[ca.vec(b.sym) for b in self.blocks])
        params = ca.vertcat(self.pvec, self._tf_param if self._tf_param is not None else self.sym(0, 1))
        g = ca.vertcat(*self.g) + ca.vertcat(*self.g_linear) if self.g else self.sym(0, 1)
        return {"x": w, "p": params, "f": self.objective, "g": g}

    def derivatives(self, function_options: dict | None = None) -> dict:
        """The objective gradient, constraint Jacobian and Lagrangian Hessian as
        ``nlpsol`` options, built here when some constraints have a ``linear`` part or
        ``function_options`` are given (the JIT options of ``compile=True``, for the
        three functions IPOPT evaluates most); else ``{}`` and CasADi derives them.

        The linear part ``A w`` contributes the constant ``A`` to the Jacobian and
        nothing to the Hessian. ``A`` is evaluated numerically, one column per
        variable in a single mapped call; symbolic AD through a dense ``A`` would
        build one derivative graph per colour of its columns.
        """
        linear = any(lin.nnz() for lin in self.g_linear)
        if not linear and not function_options:
            return {}
        nlp = self.nlp()
        w, p, f = nlp["x"], nlp["p"], nlp["f"]
        g_nl = ca.vertcat(*self.g) if self.g else self.sym(0, 1)
        jac_g = ca.jacobian(g_nl, w)
        if linear:
            g_lin = ca.vertcat(*self.g_linear)
            if ca.depends_on(g_lin, p):
                raise ValueError("a constraint's `linear` part depends on the NLP parameters")
            n_w = w.shape[0]
            lin = ca.Function("g_linear", [w], [g_lin, ca.jacobian(g_lin, w)])
            g0, A = lin(ca.DM.zeros(n_w))
            if ca.norm_inf(g0) != 0:
                raise ValueError("a constraint's `linear` part has a constant term")
            jac_g = self.sym(ca.sparsify(A)) + jac_g
        fopts = function_options or {}
        grad_f = ca.Function("nlp_grad_f", [w, p], [f, ca.gradient(f, w)], ["x", "p"], ["f", "grad_f_x"], fopts)
        jac = ca.Function("nlp_jac_g", [w, p], [nlp["g"], jac_g], ["x", "p"], ["g", "jac_g_x"], fopts)
        lam_f, lam_g = self.sym.sym("lam_f"), self.sym.sym("lam_g", g_nl.shape[0])
        hess = ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g_nl), w)[0])
        hess_lag = ca.Function(
            "nlp_hess_l", [w, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"], fopts
        )
        return {"grad_f": grad_f, "jac_g": jac, "hess_lag": hess_lag}

    def constraint_rows(self, name):
        """Index ranges of the constraints added under ``name`` (for multipliers)."""
        return [(a, b) for n, a, b in self.g_names if n == name]

    def numeric(self, ocp: OCP, guess: Guess):
        """Bounds, guess and parameter vector for one solve of ``ocp``."""
        tf_g = guess.t_final
        lbw, ubw, w0 = [], [], []
        xlo, xhi = (np.asarray(v, dtype=float) for v in ocp.x_bounds)
        ulo, uhi = (np.asarray(v, dtype=float) for v in ocp.u_bounds)
        for b in self.blocks:
            shape = b.sym.shape
            if b.kind == "tf":
                lo, hi = ocp.t_final_bounds
                lb, ub, g0 = np.array([lo]), np.array([hi]), np.array([tf_g])
            elif b.kind == "x":
                lb = np.tile(xlo, (shape[0], 1))
                ub = np.tile(xhi, (shape[0], 1))
                g0 = guess.x(b.s * tf_g)
                for row, values, flag in ((0, ocp.x_initial, b.initial), (-1, ocp.x_final, b.final)):
                    if flag:
                        for i, v in enumerate(values):
                            if v is not None:
                                lb[row, i] = ub[row, i] = g0[row, i] = v
                for rows, col, side in b.pins:
                    lb[rows, col] = ub[rows, col] = (xhi if side > 0 else xlo)[col]
                g0 = np.clip(g0, lb, ub)
            elif b.kind == "u":
                lb = np.tile(ulo, (shape[0], 1))
                ub = np.tile(uhi, (shape[0], 1))
                for rows, col, side in b.pins:
                    lb[rows, col] = ub[rows, col] = (uhi if side > 0 else ulo)[col]
                g0 = np.clip(guess.u(b.s * tf_g), lb, ub)
            else:
                lb = np.full(shape, b.lb)
                ub = np.full(shape, b.ub)
                g0 = np.broadcast_to(np.asarray(b.guess(guess) if callable(b.guess) else b.guess, dtype=float), shape)
            # CasADi's vec() is column-major.
            for arr, out in ((lb, lbw), (ub, ubw), (g0, w0)):
                out.append(np.asarray(arr, dtype=float).reshape(shape).ravel(order="F"))
        p = np.concatenate([ocp.parameter_vector, [] if ocp.free_final_time else [ocp.t_final]])
        lbg = np.concatenate([b[0] for b in self.g_bounds]) if self.g_bounds else np.zeros(0)
        ubg = np.concatenate([b[1] for b in self.g_bounds]) if self.g_bounds else np.zeros(0)
        return dict(lbx=np.concatenate(lbw), ubx=np.concatenate(ubw), x0=np.concatenate(w0), p=p, lbg=lbg, ubg=ubg)

    def value(self, sym_or_name, w):
        """Numeric value of a declared block (by name or symbol) from the vector ``w``."""
        for b in self.blocks:
            if b.name == sym_or_name or b.sym is sym_or_name:
                r, c = b.sym.shape
                return np.asarray(w[b.offset : b.offset + r * c]).reshape((r, c), order="F")
        raise KeyError(sym_or_name)


@dataclasses.dataclass
class _Built:
    builder: NLPBuilder
    solver: ca.Function
    layout: Any
    build_time_s: float
    owner: OCP  # keeps the structure key's callables alive
    graph: str  # "mx" or "sx"
    warm_solver: ca.Function | None = None  # made on the first warm start
    solves: int = 0


#: The C compiler of ``compile=True``.
JIT_COMPILER = "gcc"
#: Values of the option ``symbolic``.
SYMBOLIC = ("auto", "mx", "sx")
#: ``symbolic="auto"``: solves of a structure's MX build before it is rebuilt as SX.
#: Two, so that a mesh a sweep's neighbour lands on once more (its final mesh, which
#: the next case starts from) is not rebuilt for a solve or two.
AUTO_MX_SOLVES = 2


class DirectMethod(Method):
    """A method that transcribes the OCP into one NLP and solves it with IPOPT.

    Subclasses implement:

    ``_transcribe(b: NLPBuilder) -> layout``
        Declare variables and constraints, add the objective; return anything
        ``_unpack`` needs.
    ``_unpack(b, layout, w, lam_g, tf, p, t0=0.0) -> dict``
        Keys ``t``, ``x``, ``u``, ``state_interpolant``, ``control_interpolant``,
        ``breakpoints`` and optionally ``costate``, in absolute time: the nodes at
        ``t0 + s tf`` (``t0`` the start of a phase, 0 for a single problem). ``p`` is
        this solve's parameter vector: ``b.ocp`` is the problem the NLP was first
        built for, whose parameter values may be stale.

    Every solution of a direct method carries ``extras["nlp_point"]`` (dict: ``key``
    of the built NLP, its solution ``w`` and multipliers ``lam_x``, ``lam_g``, ``lam_p``), which
    a later solve of the same NLP given this solution as ``guess`` starts from, and
    ``stats["dual_warm_start"]`` (whether this solve did) with
    ``stats["dual_warm_start_build_time_s"]`` (the warm-start solver's one-off build).
    """

    options = {
        **COMMON_OPTIONS,
        "ipopt": Option(
            None,
            (dict, type(None)),
            ipopt_options.check,
            "a dict of IPOPT options",
            "extra IPOPT options, passed through",
        ),
        "dual_warm_start": Option(
            True,
            bool,
            None,
            "True or False",
            "when the guess is a converged solution of the same NLP (a sweep's "
            "neighbour), start IPOPT from its multipliers too",
        ),
        "compile": Option(
            False,
            bool,
            None,
            "True or False",
            "generate C code for the NLP's gradient, Jacobian and Hessian and compile it "
            "with the system C compiler (CasADi's JIT, gcc -O1): on the hopper at 40 nodes "
            "they run 2.3-3.7x and re-solves 1.1-1.35x faster, but compiling takes 20-35 s "
            "(see benchmarks/README.md), so it pays only for thousands of re-solves",
        ),
        "symbolic": Option(
            "auto",
            str,
            lambda v: v in SYMBOLIC,
            'one of "auto", "mx", "sx"',
            'NLP graph: "sx" (one expanded SX graph: cheapest to evaluate, so best for '
            'sweeps that re-solve it), "mx" (SX model functions mapped in an MX graph: '
            '5-10x faster to build, 1.1-1.5x slower to solve) or "auto" (MX for a '
            "structure's first two solves, SX from its third: an adaptive mesh's one-off "
            "refinements build fast, the NLP a sweep solves again and again runs fast; "
            "SX at once with compile)",
        ),
    }

    #: IPOPT options of this problem class, under the user's ``ipopt`` option (each
    #: subclass documents why its own differ from IPOPT's defaults).
    ipopt_defaults: ClassVar[dict] = {}

    solve_time_options = Method.solve_time_options | {"dual_warm_start"} | MESH_STEERING

    #: Whether the method's costate estimate converges, so adaptive meshes locate
    #: switches from it (else from :func:`methods.mesh.adjoint_costate`).
    smooth_costate: ClassVar[bool] = False
    #: The smallest ``nodes`` of a segment (methods with a mesh).
    min_nodes: ClassVar[int] = 1
    #: The order of a local scheme for the h rule of :func:`methods.mesh.refine`; None
    #: for the pseudospectral ph rule.
    mesh_order: ClassVar[int | None] = None

    #: IPOPT options of a warm start (option ``dual_warm_start``): start from the given
    #: multipliers, push the start only slightly into the bounds, and begin with a
    #: small barrier parameter so the start is not pulled back to the central path.
    warm_start_ipopt: ClassVar[dict] = {
        "warm_start_init_point": "yes",
        "warm_start_bound_push": 1e-6,
        "warm_start_slack_bound_push": 1e-6,
        "warm_start_mult_bound_push": 1e-6,
        "mu_init": 1e-4,
    }

    # Built NLPs, shared across instances so a sweep through solve() builds once.
    _cache: ClassVar[LRUCache] = LRUCache(32)

    @classmethod
    def clear_cache(cls) -> None:
        """Forget every built NLP (and the OCPs' traced CasADi functions), so the next
        solve of any structure builds again: for benchmarks that time a cold build."""
        from .ocp import clear_function_cache

        DirectMethod._cache.clear()
        clear_function_cache()

    def _solver_options(self, graph: str) -> dict:
        """``nlpsol`` options of this method for an NLP built as ``graph`` ("mx" or "sx")."""
        o = self.opts
        ipopt = {
            "tol": o["tol"],
            "max_iter": o["max_iter"],
            "print_level": 5 if o["verbose"] else 0,
            "sb": "yes",
            "hessian_approximation": "exact",
            **self.ipopt_defaults,
        }
        ipopt.update(o["ipopt"] or {})
        return {
            "ipopt": ipopt,
            "print_time": bool(o["verbose"]),
            "expand": graph == "sx",
            "error_on_fail": False,
            "record_time": True,
        }

    def __init__(self, **options):
        super().__init__(**options)
        if self.opts.get("mesh") == "auto":
            # One spelling per mode, so equal meshes share one built NLP.
            self.opts["mesh"] = "fixed" if "nodes" in options or "segments" in options else "adaptive"
        if self.opts["compile"] and shutil.which(JIT_COMPILER) is None:
            raise ValueError(f"option `compile` needs the C compiler {JIT_COMPILER!r} on the PATH")
        if "segments" in self.options:
            self.mesh = Mesh.from_options(self.opts["nodes"], self.opts["segments"], self.min_nodes)
            # One spelling per mesh, so equal meshes share one built NLP.
            self.opts["nodes"] = list(self.mesh.nodes) if len(set(self.mesh.nodes)) > 1 else self.mesh.nodes[0]
            equal = np.allclose(self.mesh.widths, 1.0 / self.mesh.segments, rtol=0, atol=1e-15)
            self.opts["segments"] = self.mesh.segments if equal else list(self.mesh.breaks)

    @property
    def adaptive(self) -> bool:
        return self.opts.get("mesh") == "adaptive"

    def _on_mesh(self, mesh: Mesh) -> "DirectMethod":
        """This method with the same options on a fixed ``mesh``."""
        opts = {k: v for k, v in self.opts.items() if v is not None}
        opts.update(nodes=list(mesh.nodes), segments=list(mesh.breaks), mesh="fixed")
        if "mesh_tol" in self.options:
            # A mesh judged to mesh_tol needs an NLP solved more tightly than that.
            opts["tol"] = min(opts["tol"], opts["mesh_tol"] / REFINE_MARGIN)
        if "knots" in self.options:
            opts["knots"] = [None if k is None else list(k) for k in mesh.knots] or None
            opts["bound_arcs"] = [list(r) for r in mesh.bound_arcs] or None
            opts["state_arcs"] = [list(r) for r in mesh.state_arcs] or None
        if "control_bounds_between" in self.options and opts.get("control_bounds_between") is None:
            opts["control_bounds_between"] = True
        return type(self)(**opts)

    def _solve_adaptive(self, ocp: OCP, guess: Guess) -> Solution:
        """``mesh="adaptive"``: the loop of :func:`methods.refinement.refine_adaptively`
        with this method's rule (:meth:`_refinement_rule`), from the mesh of ``nodes`` and
        ``segments``, or from the guess's final mesh when the guess is a converged (so
        verified) adaptive solution of this method, a sweep's neighbour (option
        ``mesh_from_guess``): that mesh already resolves a nearby solution, so the
        refinements (and NLP builds) that led to it are skipped."""
        o = self.opts
        t_start = time.perf_counter()
        mesh = self.mesh
        prior = guess.solution
        if (
            o["mesh_from_guess"]
            and prior is not None
            and prior.method == self.name
            and prior.stats.get("mesh_converged")
        ):
            mesh = Mesh.from_dict(prior.stats["mesh"])
        elif self.mesh_order is not None:  # local schemes refine interval by interval
            grid = mesh.interval_grid()
            mesh = Mesh(tuple(float(v) for v in grid), (1,) * (grid.size - 1))
        totals = {"solve_time_s": 0.0, "build_time_s": 0.0, "iterations": 0}

        def solve_on(m, g):
            sol = self._on_mesh(m)._solve_nlp(ocp, g)
            for k in totals:
                totals[k] += max(0, sol.stats.get(k) or 0)
            return sol

        sol, outcome, status, history, final = refine_adaptively(
            solve_on,
            self._verify if o["verify"] else None,
            self._refinement_rule(),
            mesh,
            guess,
            lambda s: Guess.from_user(ocp, s),
            tol=o["mesh_tol"],
            max_iterations=o["max_mesh_iterations"],
            max_total_nodes=o["mesh_max_total_nodes"],
        )
        converged = outcome is MeshOutcome.CONVERGED
        sol.stats.update(totals)
        # The next case starts from the final mesh with each free knot re-bracketed
        # around where this solve put it.
        handed = final.with_free_knots(final.free) if final.free else final
        sol.stats.update(
            mesh=handed.as_dict(),
            mesh_history=history,
            mesh_status=status,
            mesh_outcome=outcome.value,
            mesh_converged=converged,
            mesh_time_s=time.perf_counter() - t_start,
        )
        return sol

    def _refinement_rule(self):
        """The rule of this method's adaptive mesh (:mod:`methods.refinement`)."""
        o = self.opts
        if self.mesh_order is not None:
            return HRule(order=self.mesh_order, integrator=o["verify_integrator"], own_costate=self.smooth_costate)
        return PhRule(
            min_nodes=o["mesh_min_nodes"],
            max_nodes=o["mesh_max_nodes"],
            integrator=o["verify_integrator"],
            own_costate=self.smooth_costate,
            free_knots=self._free_knots(),
        )

    def _free_knots(self) -> bool:
        """Whether the adaptive loop puts free knots at the switches: on request
        (``knots`` "free" or brackets), else (None) for the methods whose own costate
        locates the switches (LG, LGR). LGL's and CGL's switch estimates come from the
        adjoint costate and their costs converge more slowly with the degree; there free
        knots settle late (seed-umax15 from 4 x 10 at mesh_tol 1e-8: 7 solves against
        4), so their default places the breaks at the switches."""
        knots = self.opts["knots"]
        return knots != "fixed" and (knots is not None or self.smooth_costate)

    def _jit(self) -> dict:
        """CasADi's JIT options for ``compile=True`` (else ``{}``), given to the NLP's
        gradient, Jacobian and Hessian (:meth:`NLPBuilder.derivatives`). Sources and
        libraries get unique names in this process's JIT folder (:mod:`methods.jit`,
        removed once the process is dead), and CasADi removes them when their functions
        are freed. (Given to ``nlpsol`` itself, the JIT leaves a source file of the
        objective and constraints in the working folder.)"""
        if not self.opts["compile"]:
            return {}
        return {
            "jit": True,
            "compiler": "shell",
            "jit_cleanup": True,
            "jit_temp_suffix": True,
            "jit_name": "hopstudy_jit",
            "jit_options": {"compiler": JIT_COMPILER, "flags": ["-O1"], "verbose": False, "directory": jit.directory()},
        }

    def _key(self, ocp: OCP) -> tuple:
        return (type(self), self.structure_options, ocp.structure_key)

    def build(self, ocp: OCP) -> _Built:
        """The NLP for this structure and these options, built on first use.

        With ``symbolic="auto"`` the first build is an MX graph; once that has been
        solved :data:`AUTO_MX_SOLVES` times, the structure is rebuilt as SX, which
        replaces it: most NLPs of an adaptive mesh are solved once, and a sweep's NLP
        is solved many times (measured on the hopper: 5-10x faster to build as MX,
        1.1-1.5x slower to solve).
        """
        key = self._key(ocp)
        graph = self.opts["symbolic"]
        built = self._cache.get(key)
        if built is not None and (graph != "auto" or built.graph == "sx" or built.solves < AUTO_MX_SOLVES):
            return built
        if graph == "auto":
            graph = "sx" if self.opts["compile"] or built is not None else "mx"
        t0 = time.perf_counter()
        b = NLPBuilder(ocp, ca.MX if graph == "mx" else ca.SX)
        layout = self._transcribe(b)
        # CasADi names allow letters, digits and single underscores, not the registry's hyphens.
        solver = ca.nlpsol(
            f"{self.name.replace('-', '_')}_nlp",
            "ipopt",
            b.nlp(),
            {**self._solver_options(graph), **b.derivatives(self._jit())},
        )
        built = _Built(b, solver, layout, time.perf_counter() - t0, ocp, graph)
        self._cache.put(key, built)
        return built

    def _warm_solver(self, built: _Built) -> ca.Function:
        """The same NLP with IPOPT's warm-start options. It reuses the built solver's
        derivative functions, so it costs a fraction of the first build."""
        if built.warm_solver is None:
            cold, options = built.solver, self._solver_options(built.graph)
            opts = {
                **options,
                "ipopt": {**options["ipopt"], **self.warm_start_ipopt},
                "grad_f": cold.get_function("nlp_grad_f"),
                "jac_g": cold.get_function("nlp_jac_g"),
                "hess_lag": cold.get_function("nlp_hess_l"),
            }
            built.warm_solver = ca.nlpsol(f"{cold.name()}_warm", "ipopt", built.builder.nlp(), opts)
        return built.warm_solver

    def _solve(self, ocp: OCP, guess: Guess) -> Solution:
        return self._solve_adaptive(ocp, guess) if self.adaptive else self._solve_nlp(ocp, guess)

    def _solve_nlp(self, ocp: OCP, guess: Guess) -> Solution:
        """One solve of the NLP of this method's mesh."""
        key = self._key(ocp)
        before = self._cache.get(key)
        built = self.build(ocp)
        fresh = built is not before
        built.solves += 1
        b = built.builder
        args = b.numeric(ocp, guess)
        # A converged solution of this very NLP carries its multipliers: a sweep's
        # neighbour is then a warm start of the whole primal-dual point.
        prior = guess.solution.extras.get("nlp_point") if guess.solution is not None else None
        warm = bool(
            self.opts["dual_warm_start"] and prior is not None and prior["key"] == key and guess.solution.success
        )
        solver = built.solver
        if warm:
            t0 = time.perf_counter()
            first_warm = built.warm_solver is None
            solver = self._warm_solver(built)
            warm_build = time.perf_counter() - t0 if first_warm else 0.0
            args.update(x0=np.clip(prior["w"], args["lbx"], args["ubx"]), lam_x0=prior["lam_x"], lam_g0=prior["lam_g"])
        t0 = time.perf_counter()
        res = solver(**args)
        solve_time = time.perf_counter() - t0
        st = solver.stats()
        w = np.asarray(res["x"]).ravel()
        lam_g = np.asarray(res["lam_g"]).ravel()
        tf = float(b.value("tf", w)[0, 0]) if ocp.free_final_time else ocp.t_final
        parts = self._unpack(b, built.layout, w, lam_g, tf, ocp.parameter_vector)
        n_w, n_g = w.size, lam_g.size
        stats = {
            "method": self.name,
            "build_time_s": built.build_time_s if fresh else 0.0,
            "graph": built.graph,
            "dual_warm_start": warm,
            "dual_warm_start_build_time_s": warm_build if warm else 0.0,
            "solve_time_s": solve_time,
            **_solver_times(st),
            # IPOPT leaves iter_count unset when it never started (a bad option, say).
            "iterations": it if 0 <= (it := int(st.get("iter_count", -1))) <= self.opts["max_iter"] else -1,
            "n_variables": n_w,
            "n_constraints": n_g,
        }
        return Solution(
            success=bool(st.get("success", False)),
            status=str(st.get("return_status", "unknown")),
            cost=float(res["f"]),
            t=parts["t"],
            x=parts["x"],
            u=parts["u"],
            t_final=tf,
            costate=parts.get("costate"),
            stats=stats,
            method=self.name,
            ocp=ocp,
            state_interpolant=parts["state_interpolant"],
            control_interpolant=parts["control_interpolant"],
            breakpoints=parts.get("breakpoints"),
            extras={
                **parts.get("extras", {}),
                "nlp_point": {
                    "key": key,
                    "w": w,
                    "lam_x": np.asarray(res["lam_x"]).ravel(),
                    "lam_g": lam_g,
                    # -dJ*/dp of the NLP parameters (methods.sensitivity)
                    "lam_p": np.asarray(res["lam_p"]).ravel(),
                },
            },
        )

    def _transcribe(self, b: NLPBuilder):
        raise NotImplementedError

    def _unpack(self, b: NLPBuilder, layout, w, lam_g, tf, p, t0=0.0) -> dict:
        raise NotImplementedError


def _solver_times(stats: dict) -> dict:
    """The solver's own clock: ``solver_time_s`` (the whole nlpsol call as CasADi
    records it) and ``function_time_s`` (of which in evaluating the NLP's functions),
    so the time outside IPOPT and outside the model functions can be told apart."""
    total = stats.get("t_wall_total")
    funcs = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp_"))
    return {"solver_time_s": float(total) if total is not None else None, "function_time_s": float(funcs)}
