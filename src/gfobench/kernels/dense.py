"""Small dense linear algebra for the kernels (numba): Cholesky and a rank-revealing QR."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def range_basis(G, U, rtol):
    """Orthogonal U (6 x 6) with range(G) = span U[:, :r]; returns r (Householder QR of G
    with column pivoting, stopping at a diagonal <= rtol times the first)."""
    m, n = G.shape
    M = G.copy()
    used = np.zeros(n, np.bool_)
    v = np.empty(m)
    for i in range(m):
        for j in range(m):
            U[i, j] = 1.0 if i == j else 0.0
    first = 0.0
    for j in range(m):
        best, p = -1.0, -1
        for col in range(n):
            if not used[col]:
                s = 0.0
                for i in range(j, m):
                    s += M[i, col] * M[i, col]
                if s > best:
                    best, p = s, col
        nrm = math.sqrt(best) if p >= 0 else 0.0
        if j == 0:
            first = nrm
        if p < 0 or nrm <= rtol * first or nrm == 0.0:
            return j
        used[p] = True
        alpha = -math.copysign(nrm, M[j, p])
        for i in range(m):
            v[i] = M[i, p] if i >= j else 0.0
        v[j] -= alpha
        vtv = 0.0
        for i in range(j, m):
            vtv += v[i] * v[i]
        for col in range(n):  # M <- (I - 2 v v^T / v^T v) M
            d = 0.0
            for i in range(j, m):
                d += v[i] * M[i, col]
            d *= 2.0 / vtv
            for i in range(j, m):
                M[i, col] -= d * v[i]
        for i in range(m):  # U <- U (I - 2 v v^T / v^T v)
            d = 0.0
            for l in range(j, m):
                d += U[i, l] * v[l]
            d *= 2.0 / vtv
            for l in range(j, m):
                U[i, l] -= d * v[l]
    return m


@njit(cache=True)
def chol(H, n):
    """In-place Cholesky of H[:n, :n] (lower); False if not positive definite."""
    for j in range(n):
        d = H[j, j]
        for l in range(j):
            d -= H[j, l] * H[j, l]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        H[j, j] = d
        for i in range(j + 1, n):
            s = H[i, j]
            for l in range(j):
                s -= H[i, l] * H[j, l]
            H[i, j] = s / d
    return True


@njit(cache=True)
def chol_solve(L, n, b, out):
    """out = (L L^T)^-1 b for the factor of ``chol`` (b, out may alias)."""
    for i in range(n):
        s = b[i]
        for l in range(i):
            s -= L[i, l] * out[l]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for l in range(i + 1, n):
            s -= L[l, i] * out[l]
        out[i] = s / L[i, i]


@njit(cache=True)
def chol_reg(S, S0, n, rmax):
    """Cholesky of S[:n, :n] (in place), adding reg I with the least reg in 1e-14 * 100^j
    times max diag S when S is numerically singular; S0 is scratch.  Returns reg, or -1
    when even rmax * max diag S is not enough."""
    dmax = 0.0
    for j in range(n):
        dmax = max(dmax, S[j, j])
    if not dmax > 0.0:  # also NaN
        return -1.0
    S0[:n, :n] = S[:n, :n]
    reg = 0.0
    while not chol(S, n):
        reg = max(1e2 * reg, 1e-14 * dmax)
        if reg > rmax * dmax:
            return -1.0
        S[:n, :n] = S0[:n, :n]
        for j in range(n):
            S[j, j] += reg
    return reg
