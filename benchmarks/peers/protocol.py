"""What ``benchmarks.peers`` and a peer script in another interpreter share.

A peer that cannot live in hopstudy's interpreter (MPOPT needs Python >= 3.12, YAPSS
pins ``casadi <= 3.7.2``) runs as ``<package>_script.py`` in its own: it reads one
problem as JSON on stdin and writes its raw answer as JSON on stdout, and the peers
run verifies that answer in hopstudy's interpreter. This module needs only CasADi (for
:func:`tape` and :func:`hopper_rhs`) and the standard library, so a peer's interpreter
can import it.

The dynamics cross as a *tape*: the instructions of a CasADi SX function with the
operations named, replayed in the peer's own algebra (sympy for pycollo, YAPSS's
traced numpy symbols). Unlike ``Function.serialize`` it does not depend on the CasADi
version (CasADi 3.7 cannot read 3.8's serialization).
"""

from __future__ import annotations

import contextlib
import io
import json
import operator
import sys
import traceback

#: The arithmetic operations, by tape name, the same in every algebra.
ARITHMETIC = {
    "add": operator.add,
    "sub": operator.sub,
    "mul": operator.mul,
    "div": operator.truediv,
    "pow": operator.pow,
    "neg": operator.neg,
    "sq": lambda a: a * a,
    "twice": lambda a: 2 * a,
    "inv": lambda a: 1 / a,
    "assign": lambda a: a,
}


def tape(fn) -> dict:
    """The instructions of the CasADi SX function ``fn`` as JSON-ready data:
    ``nnz_out`` (the nonzeros of each output) and ``ops``, a list of ``[name,
    inputs, outputs, constant]`` with ``name`` CasADi's operation code in lower case
    without ``OP_`` (``"sin"``, ``"input"``, ``"const"``...)."""
    import casadi as ca

    names = {getattr(ca, n): n[3:].lower() for n in dir(ca) if n.startswith("OP_")}
    ops = []
    for k in range(fn.n_instructions()):
        name = names[fn.instruction_id(k)]
        ops.append(
            [
                name,
                list(fn.instruction_input(k)),
                list(fn.instruction_output(k)),
                float(fn.instruction_constant(k)) if name == "const" else None,
            ]
        )
    return {"nnz_out": [fn.nnz_out(i) for i in range(fn.n_out())], "ops": ops}


def hopper_rhs(ocp):
    """``F(x, u) -> dx/dt`` (rad/s): the flight dynamics as a CasADi SX function of
    the states and controls alone, the form every peer takes them in."""
    import casadi as ca

    xs, us = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    return ca.Function("F", [xs, us], [ocp.functions().f(0, xs, us, ocp.parameter_vector)])


def replay(tp: dict, inputs, ops: dict, constant=float) -> list[list]:
    """The outputs of a :func:`tape` rebuilt in another algebra: ``inputs[i][j]`` is
    nonzero ``j`` of input ``i``, ``ops`` maps operation names to that algebra's
    functions (one argument per operand), ``constant`` makes its constants. Each
    output is a list of its nonzeros."""
    work = {}
    outs = [[constant(0.0)] * n for n in tp["nnz_out"]]
    for name, i_in, i_out, value in tp["ops"]:
        if name == "input":
            work[i_out[0]] = inputs[i_in[0]][i_in[1]]
        elif name == "output":
            outs[i_out[0]][i_out[1]] = work[i_in[0]]
        elif name == "const":
            work[i_out[0]] = constant(value)
        elif name in ops:
            work[i_out[0]] = ops[name](*(work[i] for i in i_in))
        else:
            raise ValueError(f"CasADi operation {name!r} has no translation here")
    return outs


def answer(solve, problem: dict) -> dict:
    """``solve(problem)`` as a peer script's answer: never raises (an error is the
    answer's ``error`` and ``traceback`` fields), and whatever the peer prints goes
    nowhere (the script's stdout is the JSON answer)."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            return solve(problem)
    except Exception as exc:  # a peer failing is a result
        return {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc(limit=4)}


def serve(solve) -> None:
    """A peer script's ``__main__``: one problem from stdin, its :func:`answer` to stdout."""
    json.dump(answer(solve, json.load(sys.stdin)), sys.stdout)
