"""hopstudy against the peer tools, side by side in one run, every answer verified by hopstudy.

Usage::

    python -m benchmarks.peers [--quick] [--out DIR] [--repeats N] [--intervals N]
                               [--tools NAME,...] [--scenarios NAME,...] [--timeout S]
                               [--python PATH] [--yapss-python PATH]

from the repository root (or with it on ``PYTHONPATH``).

Each tool solves the same problems: the paper scenarios ``seed-umax15`` (T = 0.5 s,
|u| <= 15 rad/s) and ``seed-T1`` (T = 1 s, |u| <= 6 rad/s), with the same boundary
postures, bounds and initial guess (states on the straight line from x0 to xT, joint
rates constant at (xT - x0)[1:] / T), tolerance 1e-10 where the tool accepts one,
and about 40 intervals (``--intervals``):

==============================  ==========================================================
``hopstudy:<method>``           every direct method at ``nodes = intervals`` (IPOPT, MUMPS)
``hopstudy:lgl/K``, ``lgr/K``   on ``K`` equal segments of ``intervals / K`` nodes (K = 2, 4)
``hopstudy:lgr/adaptive``,      ``mesh="adaptive", mesh_tol=1e-8``: hopstudy's own mesh
``lgl/adaptive``                refinement from the method's default mesh;
                                ``/adaptive@1e-6``: ``mesh_tol=1e-6``
``rockit:MultipleShooting``     ``MultipleShooting(N=intervals, intg="rk")`` (RK4), IPOPT
``rockit:DirectCollocation``    ``DirectCollocation(N=intervals)`` (rockit's default:
                                degree 4, Radau points), IPOPT
``pycollo:Radau``               ``intervals / 4`` mesh sections of 5 nodes, one mesh
                                iteration, IPOPT (pycollo's own settings otherwise)
``dymos:GaussLobatto``          ``num_segments = intervals / 2``, order 3; SLSQP
``dymos:Radau``                 ``num_segments = intervals / 2``, order 3; SLSQP (IPOPT
                                needs pyoptsparse, which is not on PyPI)
``python-control:collocation``  ``solve_ocp(trajectory_method="collocation")`` with
                                ``intervals + 1`` time points, SLSQP (hopstudy's
                                ``python-control`` method)
``yapss:LG``, ``LGR``, ``LGL``  YAPSS 0.2.3, ``intervals`` collocation points; ``/K``
                                (K = 2, 4): ``K`` equal segments of ``intervals / K``;
                                CasADi derivatives (``"auto"``), IPOPT through YAPSS's
                                own binding, YAPSS's defaults otherwise
``mpopt:LGR``, ``LGL``          MPOPT 1.0.2, one polynomial of degree ``intervals``;
                                ``/K``: ``K`` segments of degree ``intervals / K``;
                                MPOPT's defaults otherwise (``midu = 1`` bounds the
                                control at the midpoints between nodes too)
``mpopt:LG``                    the same, LG (recorded: it fails at build)
``mpopt:ph-adaptive``           ``mpopt_ph_adaptive`` (LGR) from 4 segments of degree
                                ``intervals / 4``, ``max_residual=1e-6``, 10 iterations
==============================  ==========================================================

Every answer becomes a ``methods.Solution`` (the tool's nodes, its control as the
tool represents it) and goes through ``methods.verification.verify``, so a fast but wrong
answer shows as ``verified = no`` with the reason. Controls between nodes: rockit's
are piecewise constant; for every pseudospectral tool (hopstudy's, YAPSS, MPOPT,
pycollo, dymos) the control on a segment is the Lagrange polynomial through that
segment's control nodes (YAPSS's LGR and LG have none at the segment's end: the
polynomial is extended to it, as hopstudy's own). YAPSS's LGL adds one unknown per
segment to its derivative matrix (a zero mode), so its nodes are not hopstudy's LGL.
A tool that crashes is a row ``status = error`` with the tool's own exception
message; nothing inside a peer is patched.

MPOPT needs Python >= 3.12. ``--python PATH`` runs it in that interpreter (which
needs only mpopt, CasADi and numpy: the dynamics go to it as a serialized CasADi
function, see ``mpopt_script.py``), and its answer comes back to be verified here;
without ``--python``, on an older interpreter its rows are ``skipped`` with that reason.
YAPSS 0.2.3 pins ``casadi <= 3.7.2``: ``--yapss-python PATH`` runs it likewise in
another interpreter (``yapss_script.py``; ``python -m benchmarks.peers.envs yapss`` makes
one, once, with its own CasADi), so hopstudy keeps its CasADi; without it YAPSS runs
here. Either peer script runs in this interpreter when no other is given.

Columns: ``build_s`` (problem set-up until the first solve could start; for
hopstudy and rockit, the first call's time outside IPOPT), ``solve_s`` (median wall
time of ``--repeats`` re-solves of the built problem from the same guess, without
verification), ``solver_s`` (the solver's own clock where the tool exposes it),
``ratio`` (``solve_s`` over that of hopstudy's fastest verified method on the same
scenario), ``verify_s`` (hopstudy's verification of the answer), ``call_s``
(hopstudy: median of as many whole ``solve()`` calls with the default verification;
a peer: its ``solve_s``), the tool's reported ``cost``, the re-integrated cost, ``terminal_error``
(re-integrated final state against the tool's own, rad), ``boundary_error`` (against
xT), ``verified`` and ``success`` (the tool's own word). A tool that cannot be
imported, fails or runs past ``--timeout`` is a row that says why.

Each tool runs in its own subprocess (one per package and scenario, one per mesh
refinement), so a crash or a hang costs one row. ``--quick`` (CI): one scenario, 10 intervals, one repeat, the
SLSQP-based tools stopped after 15 iterations, two subprocesses at a time; its
times and answers mean nothing, it shows that every adapter still runs.
Time to accuracy (``DIR/peers_accuracy.csv``, ``.md``): per package, the time to its
best verified answer (the smallest distance from J_ref among its configurations) and
that distance; for hopstudy also its fastest verified answer within 1e-6 and within
1e-8 of J_ref. hopstudy's time is the whole verified ``solve()`` call, a peer's its own
re-solve (hopstudy's verification of it not counted).

Output: ``DIR/peers.csv`` and ``DIR/peers.md`` (default ``benchmarks/results``).

The package, one job a module: :mod:`.cli` (the command line and the tables),
:mod:`.runner` (each group of tools in a worker subprocess, a row per tool whatever
happens), :mod:`.settings` (the tools and their common settings), :mod:`.summary`
(the reference optimum, issue 6's and 15's targets, time to accuracy),
:mod:`.interpolants` (a peer's answer as a ``methods.Solution``), one adapter per tool
(``hopstudy_adapter``, ``rockit_adapter``, ``pycollo_adapter``, ``dymos_adapter``,
``python_control_adapter``, ``yapss_adapter``, ``mpopt_adapter``), and for the peers
that run in their own interpreter :mod:`.interpreters` (running a peer script there),
:mod:`.protocol` (what both sides share), the peer scripts ``yapss_script`` and
``mpopt_script``, and :mod:`.envs` (YAPSS's side environment). Importing the package
imports no peer tool: each adapter imports its tool when it runs.
"""
