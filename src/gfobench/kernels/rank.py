"""The rank test of Section III.A as a compiled kernel (grasp.singular_direction): is the
identity an internal-force direction, rank [vec G~1 ... vec G~m vec I] < m + 1?"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba import types as nt

from gfobench.kernels.cones import block
from gfobench.kernels.nullspace import F8, IN1, IN2, IN_BLK, OUT1, min_eig


@njit(nt.boolean(IN_BLK, IN2, IN2, F8, OUT1), cache=True)
def singular_direction(blk, par, V, rtol, y_I):
    """True (and y_I with Q(V y_I) = I) when [vec G~1 ... vec G~m vec I] has rank < m + 1:
    the same SVD test as grasp.singular_direction, on the same matrix."""
    m = V.shape[1]
    if m == 0:
        return False
    rows = 0
    for b in range(blk.shape[0]):
        rows += blk[b, 2] * blk[b, 2]
    A = np.zeros((rows, m + 1))
    Q, v = np.empty((4, 4)), np.empty(4)
    r = 0
    for b in range(blk.shape[0]):
        code, o, sz = blk[b, 0], blk[b, 1], blk[b, 2]
        for j in range(m):
            for a in range(sz):
                v[a] = V[o + a, j]
            block(code, par[b, 0], par[b, 1], v[:sz], Q)
            for k in range(sz):
                for l in range(sz):
                    A[r + k * sz + l, j] = Q[k, l]
        for k in range(sz):
            A[r + k * sz + k, m] = 1.0
        r += sz * sz
    _, S, Vt = np.linalg.svd(A, full_matrices=False)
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
