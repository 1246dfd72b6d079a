"""A problem of your own, solved by two methods and checked against its known optimum.

The double integrator: move a unit mass from rest at 0 to rest at 1 in 1 s with the
least control effort, J = integral of u^2 dt. Its optimum is u*(t) = 6 - 12 t, J* = 12.

    python examples/custom_ocp.py
"""

import casadi as ca
import numpy as np

from methods import OCP, solve

ocp = OCP(
    n_x=2,
    n_u=1,
    dynamics=lambda t, x, u: ca.vertcat(x[1], u[0]),  # position' = velocity, velocity' = force
    running_cost=lambda t, x, u: u[0] ** 2,
    t_final=1.0,
    x_initial=[0.0, 0.0],
    x_final=[1.0, 0.0],
    state_names=["position", "velocity"],
    control_names=["force"],
)

t = np.linspace(0.0, 1.0, 11)
for method, options in (("lgl", {"nodes": 12}), ("trapezoid", {"nodes": 40})):
    sol = solve(ocp, method=method, **options)
    gap = np.max(np.abs(sol.control_at(t)[:, 0] - (6 - 12 * t)))
    print(sol)
    print(f"  J - J* = {sol.cost - 12:.2e}, max |u - u*| = {gap:.2e} on an even grid")
print(sol.to_dataframe().head())
