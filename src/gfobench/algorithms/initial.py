"""The Liu-Li initial point (Algorithm 2, step 4): HTL phase I where it is nonsingular,
the gradient method (Algorithm 1) where it is singular.  Shared by liu-li and BHM."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gfobench.algorithms.base import Deadline
from gfobench.algorithms.newton import htl_phase1, min_eig_ascent
from gfobench.problems.grasp import singular_direction
from gfobench.problems.problem import GraspProblem


@dataclass
class InitialPoint:
    status: str  # optimal (strictly feasible x found) | infeasible | failed | max_iter | ...
    x: np.ndarray | None
    y: np.ndarray | None
    method: str  # start | phase1 | gradient | none
    iterations: int = 0
    message: str = ""


def warm_start(problem: GraspProblem, start: np.ndarray | None) -> np.ndarray | None:
    """y of ``start`` projected onto G x = f_o, if that point is strictly feasible."""
    if start is None:
        return None
    start = np.asarray(start, float)
    if start.shape != (problem.n,) or not np.all(np.isfinite(start)):
        return None
    y = problem.V.T @ (start - problem.x0)
    return y if problem.min_eig(problem.x0 + problem.V @ y) > 0 else None


def infeasible_balance(problem: GraspProblem) -> InitialPoint | None:
    """An ``infeasible`` InitialPoint when G x = f_o has no solution (or no freedom left)."""
    if not problem.balance_feasible:
        return InitialPoint("infeasible", None, None, "none", 0,
                            f"G x = f_o has no solution (rank G = {problem.rank_G}, "
                            f"residual {problem.reduction.balance_residual:.2e})")
    if problem.V.shape[1] == 0 and problem.min_eig(problem.x0) <= 0:
        return InitialPoint("infeasible", None, None, "none", 0,
                            "no internal forces and the unique x0 is not inside the cones")
    return None


def initial_point(
    problem: GraspProblem,
    *,
    start: np.ndarray | None = None,
    max_iter: int = 500,
    deadline: Deadline | None = None,
    h: float | None = None,
    gradient_start: str = "identity",
) -> InitialPoint:
    """A strictly feasible x (Q(x) > 0, G x = f_o), or a status saying why there is none.

    Where phase I is singular, Algorithm 1 runs from ``gradient_start``: ``"identity"``
    (default) takes y(0) on the direction y_I with Q(V y_I) = I that the rank test finds,
    scaled so that lambda_min(Q~(y(0))) = 0 - the ascent then needs at most a step or two;
    ``"zero"`` is the paper's y(0) = 0 (Example 2), which on hard grasps needs hundreds of
    steps.
    """
    bad = infeasible_balance(problem)
    if bad is not None:
        return bad
    x0, V = problem.x0, problem.V
    y = warm_start(problem, start)
    if y is not None:
        return InitialPoint("optimal", x0 + V @ y, y, "start", 0, "warm start")
    y_I = singular_direction(problem.lmi, V)  # Algorithm 2 step 4: the rank test, on-line
    if y_I is None:
        ph = htl_phase1(problem.lmi, x0, V, max_iter=max_iter, deadline=deadline)
        x = x0 + V @ ph.y if ph.status == "optimal" else None
        return InitialPoint(ph.status, x, ph.y, "phase1", ph.iterations, ph.message)
    y0 = None
    if gradient_start == "identity":
        lam0 = problem.min_eig(x0)
        y0 = (-lam0 + 0.1 * abs(lam0)) * y_I  # Q~(y0) = G~0 + (0.1|lam0| - lam0) I > 0
    gr = min_eig_ascent(problem.lmi, x0, V, y0, h=h, N=max_iter, deadline=deadline)
    x = x0 + V @ gr.y if gr.status == "optimal" else None
    return InitialPoint(gr.status, x, gr.y, "gradient", gr.iterations,
                        f"singular phase I, gradient method from y(0) = {gradient_start}: "
                        + gr.message)
