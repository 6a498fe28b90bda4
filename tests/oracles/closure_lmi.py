"""The closure margin by its definition, as an LMI in x (cvxpy + Clarabel's PSD cone):
t* = max t s.t. Q(x) - t I >= 0 (the full block-diagonal Q of eq. (7)), G x = 0, x_n <= 1.
The oracle of ``problems.closure.closure_margin``, which solves it as k SOC(4) cones."""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from gfobench.problems.problem import GraspProblem


def lmi_closure_margin(p: GraspProblem) -> float:
    if p.rank_G < 6:
        return 0.0
    x, t = cp.Variable(p.n), cp.Variable()
    basis = [p.Q(np.eye(p.n)[j]) for j in range(p.n)]  # Q is linear in x
    Qx = sum(x[j] * basis[j] for j in range(p.n))
    cons = [p.G @ x == 0, x[p.normal_index] <= 1, Qx - t * np.eye(len(basis[0])) >> 0]
    cp.Problem(cp.Maximize(t), cons).solve(solver=cp.CLARABEL)
    return max(float(t.value), 0.0)
