"""The kernels' linear algebra, hand-written loops with no allocation (callers pass the
work arrays; matrices C-ordered, a CSR matrix the triple (indptr, indices, data)): the one
dot product, the one Cholesky (``chol``, its regularized variant ``chol_reg``, its solve
``chol_solve``, a copy's factor ``cholesky`` and the inverse from it), the range basis of
a pivoted QR, the least-norm point of a convex hull (Wolfe's algorithm), dense and CSR
products."""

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


@njit(cache=True, inline="always")
def col_dot(A, v, q, s):
    """s + A[0, q] v[0] + A[1, q] v[1] + ... in that order (column q of A against v):
    unrolled for A of 6 rows, kkt.solve's common case (the same sums, the same bits)."""
    if A.shape[0] == 6:
        return (((((s + A[0, q] * v[0]) + A[1, q] * v[1]) + A[2, q] * v[2])
                 + A[3, q] * v[3]) + A[4, q] * v[4]) + A[5, q] * v[5]
    for j in range(A.shape[0]):
        s += A[j, q] * v[j]
    return s


@njit(cache=True)
def _affine_minimizer(K, S, ns, A, beta):
    """Weights beta (sum 1) of the point of least norm in the affine hull of the points S
    (Gram matrix K): (K_SS + 1 1^T) beta = 1, normalized.  False if degenerate."""
    for a in range(ns):
        for b in range(a + 1):
            A[a, b] = K[S[a], S[b]] + 1.0
    if not chol(A, ns):
        return False
    for a in range(ns):
        beta[a] = 1.0
    chol_solve(A, ns, beta, beta)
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
    m = G.shape[0]
    return _range_basis(G, U, rtol, 6) if m == 6 else _range_basis(G, U, rtol, m)


@njit(cache=True, inline="always")
def _range_basis(G, U, rtol, m):
    """``range_basis`` with G's m rows (inlined with m = 6 a constant: the loops unroll,
    the same sums)."""
    n = G.shape[1]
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
        for col in range(n):  # M <- (I - 2 v v^T / v^T v) M, on the columns still read
            if used[col]:  # (a pivot's column is never read again: only G and U are)
                continue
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
    return _chol(H, 6) if n == 6 else _chol(H, n)  # 6: the loops' bounds as constants


@njit(cache=True, inline="always")
def _chol(H, n):
    """``chol``'s loops (inlined with n a constant, they unroll: the same sums)."""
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
    """out = (L L^T)^-1 b for the factor of ``chol`` (b, out may alias): forward, then a
    column-oriented back substitution (the rows of L, contiguous)."""
    if n == 6:  # the loops' bounds as constants
        _chol_solve(L, 6, b, out)
    else:
        _chol_solve(L, n, b, out)


@njit(cache=True, inline="always")
def _chol_solve(L, n, b, out):
    """``chol_solve``'s loops (inlined with n a constant, they unroll: the same sums)."""
    for i in range(n):
        s = b[i]
        for l in range(i):
            s -= L[i, l] * out[l]
        out[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        out[i] /= L[i, i]
        z = out[i]
        for l in range(i):
            out[l] -= L[i, l] * z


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
    for i in range(n):  # (loops, not slices: no broadcasting code in the Newton step)
        for j in range(n):
            S0[i, j] = S[i, j]
    reg = 0.0
    while not chol(S, n):
        reg = max(1e2 * reg, 1e-14 * dmax)
        if reg > rmax * dmax:
            return -1.0
        for i in range(n):
            for j in range(n):
                S[i, j] = S0[i, j]
            S[i, i] += reg
    return reg


@njit(cache=True)
def cholesky(A, L):
    """L lower with A = L L^T from the lower triangle of A; False if A is not > 0
    (``chol`` on a copy)."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            L[i, j] = A[i, j]
        for j in range(i + 1, n):
            L[i, j] = 0.0
    return chol(L, n)


@njit(cache=True)
def triangular_inverse(L, Li):
    """Li = L^-1 for L lower triangular (only L's lower triangle is read)."""
    n = L.shape[0]
    for j in range(n):
        for i in range(j):
            Li[i, j] = 0.0
        Li[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * Li[k, j]
            Li[i, j] = s / L[i, i]


@njit(cache=True)
def inverse_from_cholesky(L, Li, Ai):
    """Ai = A^-1 (exactly symmetric) from A = L L^T; Li receives L^-1."""
    n = L.shape[0]
    triangular_inverse(L, Li)
    for a in range(n):  # A^-1 = L^-T L^-1
        for b in range(a, n):
            s = 0.0
            for k in range(b, n):
                s += Li[k, a] * Li[k, b]
            Ai[a, b] = s
            Ai[b, a] = s


@njit(cache=True)
def matmul(A, B, C):
    """C = A B (C distinct from A and B)."""
    n, m = A.shape
    p = B.shape[1]
    for i in range(n):
        for j in range(p):
            C[i, j] = 0.0
        for k in range(m):
            a = A[i, k]
            for j in range(p):
                C[i, j] += a * B[k, j]


@njit(cache=True)
def csr_matvec(indptr, indices, data, v, out, offset):
    """out[offset + r] = (M v)_r for every row r of the CSR matrix M."""
    for r in range(indptr.size - 1):
        s = 0.0
        for p in range(indptr[r], indptr[r + 1]):
            s += data[p] * v[indices[p]]
        out[offset + r] = s


@njit(cache=True)
def csr_rmatvec_sub(indptr, indices, data, u, offset, out):
    """out -= M^T u[offset:]: a scatter over the rows of the CSR matrix M."""
    for r in range(indptr.size - 1):
        ur = u[offset + r]
        for p in range(indptr[r], indptr[r + 1]):
            out[indices[p]] -= data[p] * ur
