"""Algorithm 1 alone: ascent on the minimal eigenvalue of Q~(y) (Theorem 1) to a strictly
feasible point; works where HTL phase I is singular.  Options: h (step; None = scale-free
Polyak step along the steepest ascent direction, see ``min_eig_ascent``), delta (stall
tolerance), N (max steps; also ``max_iter``), y0 (start; default 0 as in Example 2).

A strictly feasible point is the result (``maxdet = False``).  lambda_min(Q~(y)) is concave
in y, so when the ascent fails the grasp is probably infeasible; the status says
``infeasible`` only when the HTL phase I certifies it (it is nonsingular wherever the grasp
is infeasible, since a singular configuration always has a strictly feasible point).
"""

from __future__ import annotations

from gfobench.algorithms.base import RunOutput, Solver
from gfobench.algorithms.initial import infeasible_balance
from gfobench.algorithms.newton import htl_phase1, min_eig_ascent
from gfobench.problems.grasp import is_singular


class Gradient(Solver):
    name = "gradient"
    description = "Liu-Li Algorithm 1: gradient ascent on lambda_min(Q~(y)) to a feasible point"
    maxdet = False
    default_max_iter = 1000

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        bad = infeasible_balance(problem)
        if bad is not None:
            return RunOutput(bad.status, message=bad.message)
        opts = self.options
        gr = min_eig_ascent(problem.lmi, problem.x0, problem.V, opts.get("y0"),
                            h=opts.get("h"), delta=opts.get("delta", 1e-9),
                            N=opts.get("N", max_iter), deadline=deadline)
        if gr.status == "optimal":
            return RunOutput("optimal", problem.x0 + problem.V @ gr.y, gr.y, gr.message,
                             gr.iterations, own_objective=gr.lam)
        status, msg = gr.status, gr.message
        if not is_singular(problem.lmi, problem.V):
            ph = htl_phase1(problem.lmi, problem.x0, problem.V, deadline=deadline)
            if ph.status == "infeasible":
                status, msg = "infeasible", f"{gr.message}; certified by phase I: {ph.message}"
        return RunOutput(status, None, gr.y, msg, gr.iterations, own_objective=gr.lam)
