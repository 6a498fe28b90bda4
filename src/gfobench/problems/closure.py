"""Force closure (Remark 1): rank G = 6 and an internal force strictly inside every cone.

Decided by one LMI feasibility problem (cvxpy + Clarabel), not by sampling:

    t* = max t  s.t.  Q_i(x) - t I >= 0 for every contact,  G x = 0,  x_n <= 1,

and the grasp is force closure iff rank G = 6 and t* > ``TOL``.  The bound on x_n makes
the homogeneous problem bounded; t = 0 at x = 0 keeps it feasible.

Every block Q_i(x_i) is the arrow matrix [[z_n I, w], [w^T, z_n]] of z = D x (D: mu on x_n,
mu / mu_t on x_tau, 1 elsewhere; conventions.md section 2).  Each contact gets the 4 x 4 arrow
of (z_t1, z_t2, z_n, z_tau), the components its model lacks held at 0 (which leaves the
block's eigenvalues those of Q_i), so the cvxpy problem depends only on the number of
contacts k: it is built once per k and re-solved for every grasp with three Parameters:
A (6 x 4k, orthonormal rows spanning the rows of G D^-1, so A z = 0 iff G x = 0), the mask
of absent components, and the bounds z_n <= mu_i (x_n <= 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cvxpy as cp
import numpy as np

from gfobench.errors import GfobenchError, InvalidProblem
from gfobench.problems.contact import ContactModel
from gfobench.problems.problem import GraspProblem

TOL = 1e-6  # t* above this (in N, with x_n <= 1) means an internal force inside every cone
MAX_CACHED = 64  # cvxpy problems kept, one per number of contacts


@dataclass(frozen=True, eq=False)
class _ClosureLMI:
    """The cached cvxpy problem for k contacts."""

    problem: cp.Problem
    A: cp.Parameter  # (6, 4k)
    absent: cp.Parameter  # (4k,), 1 on the components a contact's model lacks
    cap: cp.Parameter  # (k,), upper bound of z_n = mu_i x_n
    t: cp.Variable


def _arrow(z: cp.Expression, t: cp.Variable, o: int) -> cp.Expression:
    """Q_i - t I: the 4 x 4 arrow of z[o:o + 4] = (z_t1, z_t2, z_n, z_tau), minus t I."""
    d = z[o + 2] - t
    w = [z[o], z[o + 1], z[o + 3]]
    return cp.bmat([[d, 0, 0, w[0]], [0, d, 0, w[1]], [0, 0, d, w[2]], [*w, d]])


@lru_cache(maxsize=MAX_CACHED)
def _closure_lmi(k: int) -> _ClosureLMI:
    """max t s.t. Q_i(z) - t I >= 0, A z = 0, absent components 0, z_n <= cap."""
    z, t = cp.Variable(4 * k), cp.Variable()
    A, cap = cp.Parameter((6, 4 * k)), cp.Parameter(k, nonneg=True)
    absent = cp.Parameter(4 * k, nonneg=True)
    cons = [A @ z == 0, cp.multiply(absent, z) == 0, z[2::4] <= cap]
    cons += [_arrow(z, t, 4 * i) >> 0 for i in range(k)]
    return _ClosureLMI(cp.Problem(cp.Maximize(t), cons), A, absent, cap, t)


def _slots(problem: GraspProblem) -> tuple[np.ndarray, np.ndarray]:
    """Where each x component sits in z (4 slots per contact), and D's diagonal."""
    slots, d = np.empty(problem.n, int), np.ones(problem.n)
    for i, (o, c) in enumerate(zip(problem.lmi.offsets, problem.contacts, strict=True)):
        if c.model is ContactModel.FPC:
            slots[o] = 4 * i + 2
            continue
        slots[o : o + c.model.size] = 4 * i + np.arange(c.model.size)
        d[o + 2] = c.mu
        if c.model is ContactModel.SFCE:
            d[o + 3] = c.mu / c.mu_torsion  # type: ignore[operator]
    return slots, d


def closure_margin(problem: GraspProblem) -> float:
    """t* = max lambda_min(Q(x)) over internal forces x (G x = 0) with every x_n <= 1.

    0.0 when rank G < 6 (no internal force can make the grasp force closure then).
    """
    if problem.rank_G < 6:
        return 0.0
    k = problem.k
    slots, d = _slots(problem)
    A = np.zeros((6, 4 * k))
    A[:, slots] = problem.G / d
    cap = np.where(problem.mu > 0, problem.mu, 1.0)
    scale = float(cap.max())  # the problem is homogeneous: solve with caps <= 1
    try:
        A = np.linalg.svd(A, full_matrices=False)[2][:6]
    except (np.linalg.LinAlgError, ValueError):
        A = np.full((6, 4 * k), np.nan)
    if not (np.all(np.isfinite(A)) and np.isfinite(scale)):
        raise InvalidProblem(f"{problem.name}: grasp data not finite (numbers too large)")
    absent = np.ones(4 * k)
    absent[slots] = 0.0
    lmi = _closure_lmi(k)
    lmi.A.value = A
    lmi.absent.value = absent
    lmi.cap.value = cap / scale
    try:
        lmi.problem.solve(solver=cp.CLARABEL)
    except cp.SolverError as exc:
        raise GfobenchError(f"force-closure LMI failed: {exc}") from None
    if lmi.problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or lmi.t.value is None:
        raise GfobenchError(f"force-closure LMI ended with status {lmi.problem.status}")
    return max(float(lmi.t.value), 0.0) * scale


def force_closure(problem: GraspProblem, tol: float = TOL) -> bool:
    """Remark 1: rank G = 6 and an internal force x with Q(x) > 0."""
    return problem.rank_G == 6 and closure_margin(problem) > tol
