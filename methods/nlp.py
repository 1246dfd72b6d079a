"""NLP builder: the variables, constraints and objective of one transcription.

A direct method's ``_transcribe`` declares them on an :class:`NLPBuilder`, which makes
the CasADi NLP (and, where it pays, its derivatives) once per problem structure and
computes the bounds, guess and parameters of each solve from the OCP's numbers.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .guess import Guess
from .ocp import OCP

__all__ = ["NLPBuilder"]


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

    def __init__(self, ocp: OCP, sym: type[ca.MX] | type[ca.SX] = ca.MX, t0: ca.MX | ca.SX | None = None) -> None:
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
        self,
        name: str,
        rows: int,
        cols: int,
        kind: str,
        s: ArrayLike | None = None,
        initial: bool = False,
        final: bool = False,
        guess: ArrayLike | Callable[[Guess], ArrayLike] = 0.0,
        lb: float = -math.inf,
        ub: float = math.inf,
    ) -> ca.MX | ca.SX:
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

    def pin(self, sym: ca.MX | ca.SX, rows: Iterable[int], column: int, side: int) -> None:
        """Fix the state or control ``column`` of the ``"x"`` or ``"u"`` block ``sym`` to
        its upper (``side`` +1) or lower (-1) bound at ``rows``; the bound's value is read
        at solve time."""
        block = next(b for b in self.blocks if b.sym is sym)
        block.pins.append((list(rows), int(column), int(side)))

    def constrain(
        self,
        expr: ca.MX | ca.SX | ca.DM | ArrayLike,
        lb: ArrayLike = 0.0,
        ub: ArrayLike = 0.0,
        name: str = "g",
        linear: ca.MX | ca.SX | None = None,
    ) -> None:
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

    def times(self, s: ArrayLike | ca.DM | ca.MX | ca.SX) -> ca.MX | ca.SX:
        """Absolute times (s) of the normalised times ``s`` in [0, 1]: ``t0 + tf s``."""
        return self.tf * s if self.t0 is None else self.t0 + self.tf * s

    def add_cost(self, expr: ca.MX | ca.SX) -> None:
        self.objective = self.objective + expr

    def mayer(self, xf: ca.MX | ca.SX) -> None:
        """Add the terminal cost at the final state ``xf`` and the absolute final time."""
        t_end = self.tf if self.t0 is None else self.t0 + self.tf
        self.add_cost(self.fns.M(t_end, xf, self.pvec))

    # -- after transcription -----------------------------------------------------

    def nlp(self) -> dict:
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

    def constraint_rows(self, name: str) -> list[tuple[int, int]]:
        """Index ranges of the constraints added under ``name`` (for multipliers)."""
        return [(a, b) for n, a, b in self.g_names if n == name]

    def numeric(self, ocp: OCP, guess: Guess) -> dict:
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

    def value(self, sym_or_name: str | ca.MX | ca.SX, w: ArrayLike) -> np.ndarray:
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
