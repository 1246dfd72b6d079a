"""The NLP derivatives the builder supplies against CasADi's own AD of the same NLP.

Pseudospectral defects declare their differentiation-matrix part as ``linear``, and
:meth:`NLPBuilder.derivatives` then assembles IPOPT's constraint Jacobian (that part
evaluated numerically) and the Lagrangian Hessian (that part contributes nothing)
itself. Both must equal symbolic AD of the whole constraint vector, at any point.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import hopmodel
import methods
from methods.nlp import NLPBuilder


@pytest.mark.parametrize("symbolic", ["sx", "mx"])
@pytest.mark.parametrize("method,nodes,segments", [("lgl", 9, 1), ("lgr", 7, 2), ("lg", 6, 3), ("cgl", 8, 1)])
def test_supplied_jacobian_and_hessian_equal_automatic_ones(method, nodes, segments, symbolic):
    ocp = hopmodel.flight_ocp(hopmodel.paper_scenario("seed-umax15"))
    m = methods.get_method(method)(nodes=nodes, segments=segments, symbolic=symbolic)
    b = NLPBuilder(ocp, ca.SX if symbolic == "sx" else ca.MX)
    m._transcribe(b)
    d = b.derivatives()
    assert set(d) == {"grad_f", "jac_g", "hess_lag"}
    nlp = b.nlp()
    w, p, f, g = nlp["x"], nlp["p"], nlp["f"], nlp["g"]
    lam_f, lam_g = b.sym.sym("lf"), b.sym.sym("lg", g.shape[0])
    jac_ad = ca.Function("j", [w, p], [g, ca.jacobian(g, w)])
    grad_ad = ca.Function("gf", [w, p], [f, ca.gradient(f, w)])
    hess_ad = ca.Function("h", [w, p, lam_f, lam_g], [ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), w)[0])])
    rng = np.random.default_rng(7)
    for _ in range(3):
        wv, pv = rng.normal(size=w.shape[0]), np.concatenate([[0.02], rng.uniform(0.3, 1.0, p.shape[0] - 1)])
        lf, lg = rng.normal(), rng.normal(size=g.shape[0])
        g1, J1 = d["jac_g"](wv, pv)
        g2, J2 = jac_ad(wv, pv)
        np.testing.assert_allclose(np.asarray(g1), np.asarray(g2), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(np.asarray(ca.densify(J1)), np.asarray(ca.densify(J2)), rtol=1e-12, atol=1e-9)
        for a, b_ in zip(d["grad_f"](wv, pv), grad_ad(wv, pv)):
            np.testing.assert_allclose(np.asarray(a), np.asarray(b_), rtol=1e-12, atol=1e-9)
        H1 = d["hess_lag"](wv, pv, lf, lg)
        H2 = hess_ad(wv, pv, lf, lg)
        np.testing.assert_allclose(np.asarray(ca.densify(H1)), np.asarray(ca.densify(H2)), rtol=1e-10, atol=1e-8)


def test_a_linear_part_with_a_constant_or_parameters_is_refused():
    ocp = hopmodel.flight_ocp(hopmodel.paper_scenario("seed-umax15"))
    for bad in (lambda b, X: X[0, 0] + 1.0, lambda b, X: b.pvec[0] * X[0, 0]):
        b = NLPBuilder(ocp, ca.SX)
        X = b.variable("X", 3, ocp.n_x, "x", s=np.linspace(0, 1, 3))
        b.constrain(X[1, 0] ** 2, linear=bad(b, X))
        with pytest.raises(ValueError, match="linear"):
            b.derivatives()
