"""The stopping certificates of the BHM flow, compiled (same formulas as algorithms/bhm.py).

``logdet_gap`` and ``inverse_gap`` bound f - f* from the dual point Z = grad + mat(P g);
``newton_gap`` is the exact reduced Newton decrement in x = x0 + V y, with the E_q read from
their CSR rows (each E_q has a handful of entries, so H costs O(nnz(E)^2), not O(n l0^3)).
Work arrays are passed in; only ``np.linalg.eigh`` allocates (its own outputs).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels.dense import chol_solve, cholesky, matmul


@njit(cache=True)
def logdet_gap(q, pg, T):
    """d^2 / (2 (1 - d)) with d^2 = Tr(Q D Q D), D = mat(P g); inf when d >= 1."""
    l0 = T.shape[0]
    matmul(q.reshape((l0, l0)), pg.reshape((l0, l0)), T)
    d2 = 0.0
    for a in range(l0):
        for b in range(l0):
            d2 += T[a, b] * T[b, a]
    d2 = max(d2, 0.0)
    d = math.sqrt(d2)
    return d2 / (2.0 * (1.0 - d)) if d < 1.0 else math.inf


@njit(cache=True)
def inverse_gap(L, Qi, pg, Wh, Whi, Z, C, T):
    """||R W^-1 C - R^-T W||_F^2, C = (W Z W)^1/2, Z = Q^-1 Wi Q^-1 + mat(P g), R = L^T.

    Wh = Wi^1/2 and Whi = Wi^-1/2, or (0, 0) arrays for Wi = I; inf if Z is not > 0.
    """
    l0 = L.shape[0]
    D = pg.reshape((l0, l0))
    eye = Wh.shape[0] == 0
    if eye:
        matmul(Qi, Qi, Z)
    else:
        matmul(Qi, Wh, T)
        matmul(T, Wh, C)
        matmul(C, Qi, Z)
    for a in range(l0):  # symmetrize Z + D
        for b in range(a + 1):
            s = 0.5 * (Z[a, b] + Z[b, a] + D[a, b] + D[b, a])
            Z[a, b] = s
            Z[b, a] = s
    if not eye:
        matmul(Wh, Z, T)
        matmul(T, Wh, Z)
    mu, U = np.linalg.eigh(Z)
    if mu[0] <= 0.0:
        return math.inf
    for a in range(l0):  # T = U diag(sqrt(mu))
        for j in range(l0):
            T[a, j] = U[a, j] * math.sqrt(mu[j])
    for a in range(l0):  # C = T U^T
        for b in range(l0):
            s = 0.0
            for j in range(l0):
                s += T[a, j] * U[b, j]
            C[a, b] = s
    if not eye:
        matmul(Whi, C, T)
        matmul(Qi, Wh, Z)
    else:
        T[:, :] = C
        Z[:, :] = Qi
    total = 0.0
    for a in range(l0):  # F = L^T (C - Qi W)
        for b in range(l0):
            s = 0.0
            for k in range(a, l0):
                s += L[k, a] * (T[k, b] - Z[k, b])
            total += s * s
    return total


@njit(cache=True)
def newton_gap(Qi, Wi, inverse, Ep, Ei, Ex, V, e0, K, T, gx, H, HV, Hy, Ly, gy):
    """The reduced Newton decrement bound: -lam - log(1 - lam) (log det), lam^2 / 2 (inverse)."""
    n, nv = V.shape
    if nv == 0:
        return 0.0
    l0 = Qi.shape[0]
    if inverse:
        matmul(Qi, Wi, T)
        matmul(T, Qi, K)  # K = Qi Wi Qi
    else:
        K[:, :] = Qi
    for i in range(n):  # g_i = e0_i - Tr(E_i K)
        s = e0[i]
        for p in range(Ep[i], Ep[i + 1]):
            s -= Ex[p] * K[Ei[p] % l0, Ei[p] // l0]
        gx[i] = s
    for i in range(n):  # H_ij = Tr(Qi E_i Qi E_j) or Tr(K E_i Qi E_j) + Tr(K E_j Qi E_i)
        for j in range(i + 1):
            s = 0.0
            for p in range(Ep[i], Ep[i + 1]):
                ai, bi = Ei[p] // l0, Ei[p] % l0
                for r in range(Ep[j], Ep[j + 1]):
                    aj, bj = Ei[r] // l0, Ei[r] % l0
                    t = K[bj, ai] * Qi[bi, aj]
                    if inverse:
                        t += K[bi, aj] * Qi[bj, ai]
                    s += Ex[p] * Ex[r] * t
            H[i, j] = s
            H[j, i] = s
    matmul(H, V, HV)
    for a in range(nv):
        s = 0.0
        for i in range(n):
            s += V[i, a] * gx[i]
        gy[a] = s
        for b in range(a + 1):
            s = 0.0
            for i in range(n):
                s += V[i, a] * HV[i, b]
            Hy[a, b] = s
            Hy[b, a] = s
    if not cholesky(Hy, Ly):
        return math.inf
    sol = gx[:nv]
    sol[:] = gy
    chol_solve(Ly, Ly.shape[0], sol, sol)
    lam2 = 0.0
    for a in range(nv):
        lam2 += gy[a] * sol[a]
    lam2 = max(lam2, 0.0)
    if inverse:
        return 0.5 * lam2
    lam = math.sqrt(lam2)
    return -lam - math.log1p(-lam) if lam < 0.68 else math.inf
