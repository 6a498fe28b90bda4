"""Force closure (Remark 1): rank G = 6 and an internal force strictly inside every cone.

Decided by one conic feasibility problem (Clarabel), not by sampling:

    t* = max t  s.t.  Q_i(x) - t I >= 0 for every contact,  G x = 0,  x_n <= 1,

and the grasp is force closure iff rank G = 6 and t* > ``TOL``.  The bound on x_n makes
the homogeneous problem bounded; t = 0 at x = 0 keeps it feasible.

Every block Q_i(x_i) is the arrow matrix [[z_n I, w], [w^T, z_n]] of z = D x (D: mu on x_n,
mu / mu_t on x_tau, 1 elsewhere; conventions.md section 2), whose eigenvalues are z_n
(repeated) and z_n +- ||w||: Q_i - t I >= 0 iff z_n - t >= ||w||, a second-order cone.
Each contact gets the 4 slots (z_t1, z_t2, z_n, z_tau), the components its model lacks
held at 0 (which leaves lambda_min that of Q_i), and the cone (z_n - t, z_t1, z_t2, z_tau)
in SOC(4); A (6 x 4k, orthonormal rows spanning the rows of G D^-1) gives A z = 0 iff
G x = 0.  In Clarabel's form ``M v + s = b, s in K`` with v = (z, t): the zero cone
(A z = 0, absent slots 0), the bounds z_n <= mu_i (x_n <= 1), then k SOC(4).
"""

from __future__ import annotations

import clarabel
import numpy as np
import scipy.sparse as sp

from gfobench.errors import GfobenchError, InvalidProblem
from gfobench.problems.contact import ContactModel
from gfobench.problems.problem import GraspProblem

TOL = 1e-6  # t* above this (in N, with x_n <= 1) means an internal force inside every cone


def _margin_socp(A: np.ndarray, absent: np.ndarray, cap: np.ndarray) -> float:
    """max t s.t. (z_n - t, z_t1, z_t2, z_tau) in SOC(4) per contact, A z = 0, absent
    slots 0, z_n <= cap (z_n: slot 4 i + 2); t* by Clarabel with its default settings."""
    k = cap.size
    nz, t = 4 * k, 4 * k  # z is v[:4k], t is v[4k]
    gone = np.flatnonzero(absent)
    normal = 4 * np.arange(k) + 2
    soc = np.zeros((nz, nz + 1))
    soc[np.arange(nz), np.arange(nz)] = -1.0  # s = -(z slots), reordered below
    order = (4 * np.arange(k)[:, None] + np.array([2, 0, 1, 3])).ravel()  # z_n first
    soc = soc[order]
    soc[4 * np.arange(k), t] = 1.0  # s_0 = t - ... -> -(z_n - t)
    M = np.vstack([np.hstack([A, np.zeros((6, 1))]),
                   np.eye(nz + 1)[gone],
                   np.eye(nz + 1)[normal],
                   soc])
    b = np.concatenate([np.zeros(6 + gone.size), cap, np.zeros(nz)])
    cones = [clarabel.ZeroConeT(6 + gone.size), clarabel.NonnegativeConeT(k),
             *[clarabel.SecondOrderConeT(4) for _ in range(k)]]
    q = np.zeros(nz + 1)
    q[t] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    sol = clarabel.DefaultSolver(sp.csc_matrix((nz + 1, nz + 1)), q, sp.csc_matrix(M), b,
                                 cones, settings).solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        raise GfobenchError(f"force-closure problem ended with status {sol.status}")
    return float(sol.x[t])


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
    return max(_margin_socp(A, absent, cap / scale), 0.0) * scale


def force_closure(problem: GraspProblem, tol: float = TOL) -> bool:
    """Remark 1: rank G = 6 and an internal force x with Q(x) > 0."""
    return problem.rank_G == 6 and closure_margin(problem) > tol
