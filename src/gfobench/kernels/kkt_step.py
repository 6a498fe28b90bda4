"""The Newton system of kkt.solve: Z = H^-1 A^T blockwise, S = A Z, the dual gradient
rp = A x - beta, and the direction dn = S^-1 rp from S's (regularized) Cholesky.

r = 6 (G of full rank: nearly every grasp) has its own loops, unrolled over the six rows
with scalar accumulators (measured 2.3x faster than the general loops); they form the
same sums in the same order, so both give the same bits (tests/algorithms/
test_kernels_kkt_step.py)."""

from __future__ import annotations

import math

from numba import njit

from gfobench.kernels.dense import chol_reg, chol_solve


@njit(cache=True, inline="always")
def schur(off, Hb, At, x, beta, Z, S, rp):
    """Z = H^-1 A^T blockwise, S = A Z (its lower triangle: all that chol reads),
    rp = A x - beta (the dual gradient); returns (|rp|, |x|^2)."""
    n, r = Z.shape
    if r == 6:
        _system6(off, Hb, At, x, beta, Z, S, rp)
    else:
        _system(off, Hb, At, x, beta, Z, S, rp)
    rpn, xn = 0.0, 0.0
    for j in range(r):
        rpn += rp[j] * rp[j]
    for q in range(n):
        xn += x[q] * x[q]
    return math.sqrt(rpn), xn


@njit(cache=True, inline="always")
def _system(off, Hb, At, x, beta, Z, S, rp):
    """Z, S's lower triangle and rp for any r (each sum over q in increasing order)."""
    n, r = Z.shape
    S[:, :] = 0.0
    for j in range(r):
        rp[j] = -beta[j]
    for i in range(off.shape[0] - 1):
        o, o1 = off[i], off[i + 1]
        for q in range(o, o1):
            Z[q, :] = 0.0
            for l in range(o, o1):
                h = Hb[i, q - o, l - o]
                for j in range(r):
                    Z[q, j] += h * At[l, j]
    for q in range(n):
        for j in range(r):
            rp[j] += At[q, j] * x[q]
            for l in range(j + 1):
                S[j, l] += At[q, j] * Z[q, l]


@njit(cache=True, inline="always")
def _system6(off, Hb, At, x, beta, Z, S, rp):
    """``_system`` for r = 6: Z's row in six scalars, the loops over rows of fixed length
    (the same sums in the same order)."""
    n = Z.shape[0]
    for j in range(6):
        rp[j] = -beta[j]
        for l in range(6):
            S[j, l] = 0.0
    for i in range(off.shape[0] - 1):
        o, o1 = off[i], off[i + 1]
        for q in range(o, o1):
            z0 = z1 = z2 = z3 = z4 = z5 = 0.0
            for l in range(o, o1):
                h = Hb[i, q - o, l - o]
                z0 += h * At[l, 0]
                z1 += h * At[l, 1]
                z2 += h * At[l, 2]
                z3 += h * At[l, 3]
                z4 += h * At[l, 4]
                z5 += h * At[l, 5]
            Z[q, 0], Z[q, 1], Z[q, 2], Z[q, 3], Z[q, 4], Z[q, 5] = z0, z1, z2, z3, z4, z5
    for q in range(n):
        xq = x[q]
        for j in range(6):
            a = At[q, j]
            rp[j] += a * xq
            for l in range(j + 1):
                S[j, l] += a * Z[q, l]


@njit(cache=True, inline="always")
def direction(S, S0, rp, dn, lam2):
    """The Newton step dn = S^-1 rp (S regularized where x(nu) degenerates) and
    lambda^2 = rp.dn; returns (reg, lambda^2): reg < 0 (lambda^2 as given) or lambda^2 not
    >= 0 when S is not positive definite."""
    r = rp.shape[0]
    reg = chol_reg(S, S0, r, 1e-6)
    if reg < 0.0:
        return reg, lam2
    chol_solve(S, r, rp, dn)
    lam2 = 0.0
    for j in range(r):
        lam2 += rp[j] * dn[j]
    return reg, lam2
