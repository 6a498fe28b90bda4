"""Small dense linear algebra for the kernels: plain-loop Cholesky and the least-norm point
of a convex hull (Wolfe's algorithm).  No allocation: callers pass the work arrays."""

from __future__ import annotations

import math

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
