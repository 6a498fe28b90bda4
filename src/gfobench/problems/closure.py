"""Force closure (Remark 1): rank G = 6 and an internal force strictly inside every cone.

Decided by one LMI feasibility problem (cvxpy + Clarabel), not by sampling:

    t* = max t  s.t.  Q_i(x) - t I >= 0 for every contact,  G x = 0,  x_n <= 1,

and the grasp is force closure iff rank G = 6 and t* > ``TOL``.  The bound on x_n makes
the homogeneous problem bounded; t = 0 at x = 0 keeps it feasible.

Every block Q_i(x_i) is the arrow matrix [[z_n I, w], [w^T, z_n]] of z = D x (D: mu on x_n,
mu / mu_t on x_tau, 1 elsewhere; conventions.md section 2), so the cvxpy problem depends
only on how many contacts have each block size.  It is built once per such pattern, with
contacts reordered by block size, and re-solved for every grasp with two Parameters: A
(6 x n, orthonormal rows spanning the rows of G D^-1, so A z = 0 iff G x = 0) and the bounds
z_n <= mu_i.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cvxpy as cp
import numpy as np

from gfobench.errors import GfobenchError
from gfobench.problems.contact import ContactModel
from gfobench.problems.problem import GraspProblem

TOL = 1e-6  # t* above this (in N, with x_n <= 1) means an internal force inside every cone
_SIZES = (1, 3, 4)  # FPC, PCWF, SFCE


@dataclass(frozen=True, eq=False)
class _ClosureLMI:
    """The cached cvxpy problem for one block-size pattern."""

    problem: cp.Problem
    A: cp.Parameter  # (6, n)
    cap: cp.Parameter  # (k,), upper bound of z_n = mu_i x_n
    t: cp.Variable


def _arrow(z: cp.Expression, t: cp.Variable, o: int, s: int) -> cp.Expression:
    """Q_i - t I for the block at offset o of size s, in z = D x (normal slot 2)."""
    d = z[o + 2] - t
    w = [z[o], z[o + 1]] + ([z[o + 3]] if s == 4 else [])
    rows = []
    for r in range(s - 1):
        row = [d if c == r else 0 for c in range(s - 1)]
        rows.append(row + [w[r]])
    rows.append(w + [d])
    return cp.bmat(rows)


@lru_cache(maxsize=64)
def _closure_lmi(counts: tuple[int, int, int]) -> _ClosureLMI:
    """Build max t s.t. Q_i(z) - t I >= 0, A z = 0, z_n <= cap for contacts sorted by size."""
    sizes = [s for s, c in zip(_SIZES, counts, strict=True) for _ in range(c)]
    n, k = sum(sizes), len(sizes)
    z, t = cp.Variable(n), cp.Variable()
    A, cap = cp.Parameter((6, n)), cp.Parameter(k, nonneg=True)
    cons = [A @ z == 0]
    normals, o = [], 0
    for s in sizes:
        if s == 1:
            normals.append(o)
            cons.append(z[o] >= t)
        else:
            normals.append(o + 2)
            cons.append(_arrow(z, t, o, s) >> 0)
        o += s
    cons.append(z[normals] <= cap)
    return _ClosureLMI(cp.Problem(cp.Maximize(t), cons), A, cap, t)


def _scaling(problem: GraspProblem) -> np.ndarray:
    """The diagonal of D with z = D x (Q_i is the arrow matrix of z_i)."""
    d = np.ones(problem.n)
    for o, c in zip(problem.lmi.offsets, problem.contacts, strict=True):
        if c.model is ContactModel.FPC:
            continue
        d[o + 2] = c.mu
        if c.model is ContactModel.SFCE:
            d[o + 3] = c.mu / c.mu_torsion  # type: ignore[operator]
    return d


def closure_margin(problem: GraspProblem) -> float:
    """t* = max lambda_min(Q(x)) over internal forces x (G x = 0) with every x_n <= 1.

    0.0 when rank G < 6 (no internal force can make the grasp force closure then).
    """
    if problem.rank_G < 6:
        return 0.0
    sizes = np.array(problem.lmi.sizes)
    order = np.argsort(sizes, kind="stable")
    cols = np.concatenate([np.arange(o, o + s) for o, s in
                           zip(np.array(problem.lmi.offsets)[order], sizes[order], strict=True)])
    d = _scaling(problem)
    A = (problem.G / d)[:, cols]
    A = np.linalg.svd(A, full_matrices=False)[2][:6]
    cap = np.where(sizes == 1, 1.0, problem.mu)[order]
    counts = tuple(int(np.sum(sizes == s)) for s in _SIZES)
    lmi = _closure_lmi(counts)
    lmi.A.value = A
    lmi.cap.value = cap
    try:
        lmi.problem.solve(solver=cp.CLARABEL)
    except cp.SolverError as exc:
        raise GfobenchError(f"force-closure LMI failed: {exc}") from None
    if lmi.problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or lmi.t.value is None:
        raise GfobenchError(f"force-closure LMI ended with status {lmi.problem.status}")
    return max(float(lmi.t.value), 0.0)


def force_closure(problem: GraspProblem, tol: float = TOL) -> bool:
    """Remark 1: rank G = 6 and an internal force x with Q(x) > 0."""
    return problem.rank_G == 6 and closure_margin(problem) > tol
