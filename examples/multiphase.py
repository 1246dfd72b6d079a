"""A problem made of phases: minimum time to move a unit mass from rest at 0 to rest at 1
with |u| <= 1, written as two phases of free duration, full thrust then full brake.

The optimum is bang-bang: u = +1 for 1 s, then u = -1 for 1 s, t_f = 2. Each phase
holds its control at one bound, the default link keeps the state continuous, and the
NLP places the switch itself, to solver precision, for a pseudospectral method and a
local scheme alike.

    python examples/multiphase.py
"""

import casadi as ca

from methods import OCP, MultiPhaseOCP, solve


def dynamics(t, x, u):
    return ca.vertcat(x[1], u[0])  # position' = velocity, velocity' = force


thrust = OCP(
    n_x=2,
    n_u=1,
    dynamics=dynamics,
    running_cost=lambda t, x, u: 0,
    t_final=None,
    t_final_bounds=(0.1, 3.0),  # a free duration
    x_initial=[0.0, 0.0],
    u_bounds=([1.0], [1.0]),
)  # u = +1 throughout
brake = OCP(
    n_x=2,
    n_u=1,
    dynamics=dynamics,
    terminal_cost=lambda tf, xf: tf,  # tf: absolute end time
    t_final=None,
    t_final_bounds=(0.1, 3.0),
    x_final=[1.0, 0.0],
    u_bounds=([-1.0], [-1.0]),
)  # u = -1 throughout
problem = MultiPhaseOCP([thrust, brake])  # links=None: the state is continuous at the switch

for method, options in (("lgr", {"nodes": 5}), ("hermite-simpson", {"phase_options": [{"nodes": 4}, {"nodes": 6}]})):
    sol = solve(problem, method=method, tol=1e-12, **options)
    switch, t_f = sol.phase_times[1], sol.phase_times[2]
    print(
        f"{method}: t_f = {t_f:.10f} s (t_f - 2 = {t_f - 2:.1e}), switch at {switch:.10f} s, "
        f"verified {sol.verified}, state at the switch {sol.state_at(switch).round(10)}"
    )
