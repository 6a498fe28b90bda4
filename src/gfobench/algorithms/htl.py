"""Han-Trinkle-Li: the max-det problem (15) by an interior-point (damped Newton) method,
started from the HTL phase I (18)-(20); status ``singular`` where phase I is singular."""

from __future__ import annotations

from gfobench.algorithms.base import Deadline
from gfobench.algorithms.initial import InitialPoint, infeasible_balance, warm_start
from gfobench.algorithms.maxdet_solver import NewtonMaxDet
from gfobench.algorithms.newton import htl_phase1
from gfobench.problems.grasp import is_singular


def htl_initial(problem, start, deadline: Deadline) -> InitialPoint:
    """A warm start if strictly feasible, else HTL phase I (never the gradient method)."""
    bad = infeasible_balance(problem)
    if bad is not None:
        return bad
    y = warm_start(problem, start)
    if y is not None:
        return InitialPoint("optimal", problem.x0 + problem.V @ y, y, "start", 0, "warm start")
    if is_singular(problem.lmi, problem.V):  # the rank test of Section III.A, on-line
        return InitialPoint("singular", None, None, "phase1", 0,
                            "rank [vec G~1 ... vec G~m vec I] < m + 1: phase I is singular")
    ph = htl_phase1(problem.lmi, problem.x0, problem.V, deadline=deadline)
    x = problem.x0 + problem.V @ ph.y if ph.status == "optimal" else None
    return InitialPoint(ph.status, x, ph.y, "phase1", ph.iterations, ph.message)


class HTL(NewtonMaxDet):
    name = "htl"
    description = "Han-Trinkle-Li max-det interior point from the HTL phase I (fails if singular)"

    def initial(self, problem, start, deadline):
        return htl_initial(problem, start, deadline)
