"""The indirect method: Pontryagin's necessary conditions as a boundary-value problem.

With the Hamiltonian ``H = L + lam^T f`` the extremals satisfy

    x'   =  dH/dlam = f(t, x, u*),
    lam' = -dH/dx,
    u*   =  argmin_{u in U} H(t, x, u, lam),

plus the boundary and transversality conditions. CasADi derives ``dH/dx``, ``dH/du``
and every Jacobian symbolically from the OCP's own functions; ``scipy.integrate.
solve_bvp`` (4th-order Lobatto IIIA collocation with residual-controlled mesh
refinement) solves the boundary-value problem, starting from a direct method's
states and costate estimate. Bounded controls are solved in two stages: first with
the saturated control law, then exactly on the arc structure that stage reveals.

The modules: :mod:`.pmp` derives the conditions, :mod:`.bvp` is the multi-arc
boundary-value problem solve_bvp solves, :mod:`.method` the method, :class:`Indirect`.

References
----------
.. [1] L. S. Pontryagin, V. G. Boltyanskii, R. V. Gamkrelidze, E. F. Mishchenko,
   "The Mathematical Theory of Optimal Processes", Interscience, 1962.
.. [2] A. E. Bryson, Y.-C. Ho, "Applied Optimal Control", Hemisphere, 1975, Ch. 2-3.
.. [3] J. Kierzenka, L. F. Shampine, "A BVP solver based on residual control and the
   MATLAB PSE", ACM Trans. Math. Software 27(3), 2001 (the algorithm of solve_bvp).
"""

from .method import Indirect

__all__ = ["Indirect"]
