"""Small dense linear algebra for the kernels: plain-loop Cholesky and the least-norm point
of a convex hull (Wolfe's algorithm).  No allocation: callers pass the work arrays."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

FAST = {"reassoc", "contract"}  # reorder sums (SIMD), keep inf / NaN semantics


@njit(cache=True, fastmath=FAST)
def dot(a, b, n):
    """sum a[:n] * b[:n]."""
    s = 0.0
    for i in range(n):
        s += a[i] * b[i]
    return s


@njit(cache=True, fastmath=FAST)
def cholesky(A, m):
    """A[:m, :m] = L L^T in place (L in the lower triangle, read from the lower triangle);
    False if not positive definite.  Left-looking: the inner loops are row dot products."""
    for j in range(m):
        rj = A[j]
        d = rj[j]
        for p in range(j):
            d -= rj[p] * rj[p]
        if not d > 0.0:  # also NaN
            return False
        d = math.sqrt(d)
        rj[j] = d
        for i in range(j + 1, m):
            ri = A[i]
            s = ri[j]
            for p in range(j):
                s -= ri[p] * rj[p]
            ri[j] = s / d
    return True


@njit(cache=True, fastmath=FAST)
def cho_solve(L, m, b, out):
    """out = (L L^T)^-1 b for the factor of ``cholesky``; out may be b."""
    for i in range(m):  # L z = b
        ri = L[i]
        s = b[i]
        for p in range(i):
            s -= ri[p] * out[p]
        out[i] = s / ri[i]
    for i in range(m - 1, -1, -1):  # L^T x = z, by columns of L^T (rows of L)
        ri = L[i]
        out[i] /= ri[i]
        z = out[i]
        for p in range(i):
            out[p] -= ri[p] * z


@njit(cache=True)
def _affine_minimizer(K, S, ns, A, beta):
    """Weights beta (sum 1) of the point of least norm in the affine hull of the points S
    (Gram matrix K): (K_SS + 1 1^T) beta = 1, normalized.  False if degenerate."""
    for a in range(ns):
        for b in range(a + 1):
            A[a, b] = K[S[a], S[b]] + 1.0
    if not cholesky(A, ns):
        return False
    for a in range(ns):
        beta[a] = 1.0
    cho_solve(A, ns, beta, beta)
    total = 0.0
    for a in range(ns):
        total += beta[a]
    if not total > 0.0:
        return False
    for a in range(ns):
        beta[a] /= total
    return True


@njit(cache=True)
def min_norm_weights(K, p, lam, S, A, beta, Klam):
    """Convex weights lam[:p] of the point of least norm in the hull of p points with Gram
    matrix K (Wolfe 1976).  Work arrays: S (int, p), A (p, p), beta (p), Klam (p).
    Returns the number of major iterations (-1 if a corral was degenerate)."""
    j0 = 0
    for j in range(1, p):
        if K[j, j] < K[j0, j0]:
            j0 = j
    for j in range(p):
        lam[j] = 0.0
    lam[j0] = 1.0
    S[0] = j0
    ns = 1
    scale = 0.0
    for j in range(p):
        scale = max(scale, K[j, j])
    for major in range(4 * p + 10):
        xx = 0.0  # ||x||^2 and x . P_j = (K lam)_j
        for j in range(p):
            s = 0.0
            for a in range(ns):
                s += K[j, S[a]] * lam[S[a]]
            Klam[j] = s
        for a in range(ns):
            xx += lam[S[a]] * Klam[S[a]]
        jmin = 0
        for j in range(1, p):
            if Klam[j] < Klam[jmin]:
                jmin = j
        if xx - Klam[jmin] <= 1e-12 * scale:
            return major
        for a in range(ns):
            if S[a] == jmin:
                return major  # round-off: the best point is in the corral already
        S[ns] = jmin
        ns += 1
        for _minor in range(p + 1):
            if not _affine_minimizer(K, S, ns, A, beta):
                return -1
            theta = 1.0
            for a in range(ns):
                if beta[a] <= 0.0:
                    la = lam[S[a]]
                    theta = min(theta, la / (la - beta[a]))
            if theta >= 1.0:
                for a in range(ns):
                    lam[S[a]] = beta[a]
                break
            keep = 0
            for a in range(ns):
                v = (1.0 - theta) * lam[S[a]] + theta * beta[a]
                if v > 1e-14:
                    lam[S[a]] = v
                    S[keep] = S[a]
                    keep += 1
                else:
                    lam[S[a]] = 0.0
            ns = keep
    return major


# -- the KKT kernels (maxdet-kkt): a rank-revealing range basis and small Choleskys --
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
