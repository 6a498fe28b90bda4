"""The rank test of Section III.A as a compiled kernel (grasp.singular_direction): is the
identity an internal-force direction, rank [vec G~1 ... vec G~m vec I] < m + 1?

vec Q(x) = E x with orthogonal columns (each x_q fills its own entries of its block), so
E^T E = M is diagonal, M_q = ||Q(e_q)||_F^2, and A = [vec G~1 ... vec G~m vec I] = E [V x_I]
with Q(x_I) = I has the singular values and right singular vectors of M^1/2 [V x_I]: an
n x (m + 1) SVD instead of a (sum n_i^2) x (m + 1) one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba import types as nt

from gfobench.kernels.cones import block
from gfobench.kernels.nullspace import F8, IN1, IN2, IN_BLK, OUT1, min_eig


@njit(nt.boolean(IN_BLK, IN2, IN2, F8, OUT1), cache=True)
def singular_direction(blk, par, V, rtol, y_I):
    """True (and y_I with Q(V y_I) = I) when [vec G~1 ... vec G~m vec I] has rank < m + 1,
    by the SVD test of grasp.singular_direction (on M^1/2 [V x_I])."""
    n, m = V.shape
    if m == 0:
        return False
    C = np.empty((n, m + 1))
    Q, e = np.empty((4, 4)), np.zeros(4)
    for b in range(blk.shape[0]):
        code, o, sz = blk[b, 0], blk[b, 1], blk[b, 2]
        for a in range(sz):
            e[a] = 1.0
            block(code, par[b, 0], par[b, 1], e[:sz], Q)
            e[a] = 0.0
            Mq, tr = 0.0, 0.0
            for k in range(sz):
                tr += Q[k, k]
                for l in range(sz):
                    Mq += Q[k, l] * Q[k, l]
            r = math.sqrt(Mq)
            for j in range(m):
                C[o + a, j] = r * V[o + a, j]
            C[o + a, m] = tr / r  # M^1/2 x_I, x_I = tr Q(e_q) / M_q
    _, S, Vt = np.linalg.svd(C, full_matrices=False)
    rank = 0
    for s in S:
        rank += s > rtol * S[0]
    if rank == m + 1:
        return False
    for j in range(m):
        y_I[j] = -Vt[m, j] / Vt[m, m]
    return True


@njit(F8(IN_BLK, IN2, IN1), cache=True)
def lambda_min(blk, par, x):
    """lambda_min(Q(x)), blockwise closed forms."""
    return min_eig(blk, par, x, np.empty(4))
