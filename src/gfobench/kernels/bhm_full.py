"""The paper's full projection, built on-line: B B^T formed densely from the sparse rows of
B = [B1; B2] (m x m, m = l - n + rank G) and Cholesky-factored, for every new grasp.

LAPACK dpotrf and BLAS dgemm are called through the helper symbols that numba's own
np.linalg / np.dot use (cache-safe): in place on the C-ordered lower triangle (the F-ordered
upper one), without the copy and strided zeroing of np.linalg.cholesky (~40% at m ~ 1500).
``factor_panels`` is the same factorization in panels (right-looking, gemm updates) so that a
driver with a deadline can read the clock between panels.  Only the lower triangle of the
result is L; the strict upper one is scratch.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

from gfobench.kernels.dense import triangular_inverse

_P = types.CPointer(types.float64)
_potrf = types.ExternalFunction("numba_xxpotrf", types.intc(
    types.char, types.char, types.intp, _P, types.intp))
_gemm = types.ExternalFunction("numba_xxgemm", types.intc(
    types.char, types.char, types.char, types.intp, types.intp, types.intp, _P, _P,
    types.intp, _P, types.intp, _P, _P, types.intp))
D, U, N, T = ord("d"), ord("U"), ord("N"), ord("T")


@njit(cache=True)
def _to_columns(indptr, indices, data, row0, fill, rows, vals):
    for r in range(indptr.size - 1):
        for p in range(indptr[r], indptr[r + 1]):
            c = indices[p]
            rows[fill[c]] = row0 + r
            vals[fill[c]] = data[p]
            fill[c] += 1


@njit(cache=True)
def gram(B1p, B1i, B1x, B2p, B2i, B2x, l):
    """The lower triangle of B B^T (dense m x m) from the sparse columns of B = [B1; B2]."""
    m1, nb = B1p.size - 1, B2p.size - 1
    start = np.zeros(l + 1, np.int64)
    for p in range(B1p[m1]):
        start[B1i[p] + 1] += 1
    for p in range(B2p[nb]):
        start[B2i[p] + 1] += 1
    for c in range(l):
        start[c + 1] += start[c]
    fill = start[:l].copy()
    rows = np.empty(start[l], np.int64)
    vals = np.empty(start[l])
    _to_columns(B1p, B1i, B1x, 0, fill, rows, vals)  # rows ascend within a column
    _to_columns(B2p, B2i, B2x, m1, fill, rows, vals)
    M = np.zeros((m1 + nb, m1 + nb))
    for c in range(l):  # sum_c b_c b_c^T
        for a in range(start[c], start[c + 1]):
            for b in range(start[c], a + 1):
                M[rows[a], rows[b]] += vals[a] * vals[b]
    return M


@njit(cache=True)
def factor(M):
    """M = L L^T in place (one dpotrf); False if M is not > 0."""
    m = M.shape[0]
    return _potrf(D, U, m, M.ctypes, m) == 0


@njit(cache=True)
def factor_panels(M, k, k_end, X, Li, W, coef):
    """Panels of X.shape[0] columns from column k until k_end; False if M is not > 0.

    coef = (1, 0, -1).  Panel [k, k1): L_kk by dpotrf, L_rk = M_rk L_kk^-T by one gemm with
    L_kk^-1, then the trailing lower triangle -= L_rk L_rk^T by gemm, block column by column.
    """
    m, b = M.shape[0], X.shape[0]
    while k < k_end:
        k1 = min(k + b, m)
        nk, r = k1 - k, m - k1
        if _potrf(D, U, nk, M[k:, k:].ctypes, m) != 0:
            return False
        if r > 0:
            triangular_inverse(M[k:k1, k:k1], Li)
            X[:, :] = Li.T  # column-major L_kk^-1
            _gemm(D, N, N, nk, r, nk, coef[0:].ctypes, X.ctypes, nk, M[k1:, k:].ctypes, m,
                  coef[1:].ctypes, W.ctypes, nk)
            M[k1:, k:k1] = W[:r]
            jb = k1
            while jb < m:  # column-major: C(k1:j1, jb:j1) -= P(:, k1:j1)^T P(:, jb:j1)
                j1 = min(jb + b, m)
                _gemm(D, T, N, j1 - k1, j1 - jb, nk, coef[2:].ctypes, M[k1:, k:].ctypes, m,
                      M[jb:, k:].ctypes, m, coef[0:].ctypes, M[jb:, k1:].ctypes, m)
                jb = j1
        k = k1
    return True
