"""The harness's per-solve numbers, compiled: phi(x), lambda_min(Q(x)) and the relative,
length-normalized balance residual in one call (algorithms.claims explains the measures)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels import cones, dense

BALANCE_RTOL = 1e-7  # the harness refuses a claim whose relative balance exceeds this
ROUNDOFF = 8 * 2.0**-52 / math.sqrt(6.0)  # round-off of G x at 8 ulp of ||G||_2 ||x||
#: weight of ||G||_F ||x|| in the balance's scale: r <= BALANCE_RTOL ||f_o|| + ROUNDOFF
#: ||G||_F ||x||, so forces far larger than the wrench are held to the round-off of G x
FLOOR_W = ROUNDOFF / BALANCE_RTOL


@njit(cache=True)
def evaluate(blk, par, e0, G, f, rows, cols, x, out):
    """out = (phi(x), lambda_min(Q(x)), relative balance); phi inf outside the open cone."""
    n = x.shape[0]
    phi, lam = 0.0, np.inf
    v = np.empty(4)
    for q in range(n):
        phi += e0[q] * x[q]
    for i in range(blk.shape[0]):
        model, o, s = blk[i, 0], blk[i, 1], blk[i, 2]
        xi = x[o:o + s]
        ld = cones.logdet(model, par[i, 0], par[i, 1], xi)
        phi = np.inf if ld == -np.inf else phi - ld
        lam = min(lam, cones.min_eig(model, par[i, 0], par[i, 1], xi, v))
    r2, f2, g2, x2 = 0.0, 0.0, 0.0, 0.0
    for j in range(6):
        s = -f[j]
        for q in range(n):
            s += G[j, q] * x[q]
            g = G[j, q] * rows[j] * cols[q]
            g2 += g * g
        r2 += (rows[j] * s) ** 2
        f2 += (rows[j] * f[j]) ** 2
    for q in range(n):
        x2 += (x[q] / cols[q]) ** 2
    scale = math.sqrt(f2) + FLOOR_W * math.sqrt(g2) * math.sqrt(x2)
    out[0], out[1] = phi, lam
    out[2] = math.sqrt(r2) / scale if scale > 0.0 else 0.0


@njit(cache=True)
def check_arrays(G, f, P, model, mu, c, off, tau, x, out):
    """out = (lambda_min(Q(x)), relative balance) from the contact-model arrays of the
    compiled paths (controller, batch): the measures of ``evaluate``, L = max |p_i|."""
    n, k = x.shape[0], model.shape[0]
    L = 0.0
    for i in range(k):
        L = max(L, math.sqrt(P[i, 0] ** 2 + P[i, 1] ** 2 + P[i, 2] ** 2))
    if not L > 0.0:
        L = 1.0
    lam = np.inf
    v = np.empty(4)
    for i in range(k):
        lam = min(lam, cones.min_eig(model[i], mu[i], c[i], x[off[i]:off[i + 1]], v))
    r2, f2, g2, x2 = 0.0, 0.0, 0.0, 0.0
    for j in range(6):
        rj = 1.0 if j < 3 else 1.0 / L
        s = -f[j]
        for q in range(n):
            s += G[j, q] * x[q]
        r2 += (rj * s) ** 2
        f2 += (rj * f[j]) ** 2
    for q in range(n):
        cq = 1.0
        for t in tau:
            if t == q:
                cq = L
        x2 += (x[q] / cq) ** 2
        for j in range(6):
            g = G[j, q] * (1.0 if j < 3 else 1.0 / L) * cq
            g2 += g * g
    scale = math.sqrt(f2) + FLOOR_W * math.sqrt(g2) * math.sqrt(x2)
    out[0] = lam
    out[1] = math.sqrt(r2) / scale if scale > 0.0 else 0.0


@njit(cache=True)
def decrement_terms(G, rows, e0, model, mu, c, off, x, nu, S, u):
    """The parts of phi's Newton decrement on {G x = f_o} at x, for multipliers nu: returns
    r^T H^-1 r for r = g - (R G)^T nu, and writes u = R G H^-1 r, S = R G H^-1 G^T R
    (g = grad phi, H its block-diagonal Hessian, R = diag(rows)).  With nu += S^+ u
    (repeated) r^T H^-1 r -> lambda^2; the residual form avoids the cancellation of
    g^T H^-1 g - u^T S^+ u.  inf outside the open cones."""
    S[:, :] = 0.0
    u[:] = 0.0
    rHr = 0.0
    g, H, L, col, Z = np.empty(4), np.empty((4, 4)), np.empty((4, 4)), np.empty(4), np.empty(4)
    Hr = np.empty(4)
    RG = np.empty((6, 4))
    for i in range(model.shape[0]):
        o, s = off[i], off[i + 1] - off[i]
        if cones.neg_logdet_derivs(model[i], mu[i], c[i], x[o:o + s], g, H) == -np.inf:
            return np.inf
        for j in range(6):
            for q in range(s):
                RG[j, q] = rows[j] * G[j, o + q]
        for q in range(s):
            g[q] += e0[o + q]
            for j in range(6):
                g[q] -= RG[j, q] * nu[j]
            for p in range(s):
                L[q, p] = H[q, p]
        if not dense.chol(L, s):
            return np.inf
        dense.chol_solve(L, s, g, Hr)
        for q in range(s):
            rHr += g[q] * Hr[q]
        for j in range(6):
            for q in range(s):
                u[j] += RG[j, q] * Hr[q]
            for q in range(s):
                col[q] = RG[j, q]
            dense.chol_solve(L, s, col, Z)  # H_i^-1 (R G_i)^T e_j
            for l in range(6):
                t = 0.0
                for q in range(s):
                    t += RG[l, q] * Z[q]
                S[l, j] += t
    return rHr
