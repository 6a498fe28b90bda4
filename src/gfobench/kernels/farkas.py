"""Infeasibility certificates (Farkas): w with A^T w in the dual cones K* and beta.w < 0.

For x in K, (A^T w).x >= 0, so A x = beta has no solution in K.  ``violation`` measures a
candidate; ``search`` is the short auxiliary computation that turns a near-certificate
(the diverging dual iterate of the max-det Newton) into one: a barrier method on
min s  s.t.  A^T w + s N in K*,  beta.w = -1  (N: 1 on every x_n, inside every K_i*),
stopped as soon as s <= 0 (then A^T w is in K*) or the candidate passes ``violation``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels import cones
from gfobench.kernels.dense import chol_reg, chol_solve, col_dot

MAX_STEPS = 60  # Newton steps of the search, over all barrier stages
BETA_RTOL = 1e-10  # a certificate needs beta.w < -BETA_RTOL |beta|.|w|


@njit(cache=True)
def violation(A, beta, model, mu, c, off, w, y, a, enough):
    """How far w is from a certificate: max_i -slack_i(A^T w) / scale_i, scale_i the dual
    norm of |A_i|^T |w| (unit-free); inf unless beta.w < -BETA_RTOL |beta|.|w|.  w is a
    certificate up to tol when this is <= tol.  Contact by contact, the scale only where
    the slack is negative (-inf when it is nowhere), and a return as soon as the maximum
    passes ``enough`` (a value > enough, not the maximum): the same answer to ``<= tol``
    as the maximum for any 0 <= tol <= enough.
    y, a: n-vectors of scratch."""
    r = A.shape[0]
    bw, bs = 0.0, 0.0
    for j in range(r):
        bw += beta[j] * w[j]
        bs += abs(beta[j] * w[j])
    if not bw < -BETA_RTOL * bs:
        return math.inf
    worst = -math.inf
    for i in range(model.shape[0]):
        o, o1 = off[i], off[i + 1]
        for q in range(o, o1):  # the sums of A^T w in the same order as ever (j = 0, 1, ...)
            y[q] = col_dot(A, w, q, 0.0)
        slack = cones.dual_slack_at(model[i], mu[i], c[i], y, o)
        if slack >= 0.0:  # -slack / scale <= 0 <= tol: left out (the maximum is > 0 or
            continue  # every contact passes, and either way the answer is the same)
        for q in range(o, o1):
            s = 0.0
            for j in range(r):
                s += abs(A[j, q] * w[j])
            a[q] = s
        an = a[o] if model[i] == cones.FPC else a[o + 2]
        scale = 2.0 * an - cones.dual_slack_at(model[i], mu[i], c[i], a, o)
        if scale > 0.0:
            worst = max(worst, -slack / scale)
            if worst > enough:
                return worst
    return worst


@njit(cache=True)
def _dual_barrier(model, mu, c, off, y, g, H, yp, d):
    """-sum_i log det of the dual arrow at y (inf outside), gradient g, Hessian blocks H
    (k x 4 x 4): the primal kernel on y' = D y with mu' = 1, c' = 1 / c.  yp, d: scratch
    4-vectors."""
    f = 0.0
    for i in range(model.shape[0]):
        o, o1 = off[i], off[i + 1]
        ni = o1 - o
        d[:] = 1.0
        if model[i] != cones.FPC:
            d[0] = d[1] = d[3] = mu[i]
        for q in range(ni):
            yp[q] = d[q] * y[o + q]
        cp = 1.0 / c[i] if model[i] == cones.SFCE else 0.0
        ld = cones.neg_logdet_derivs(model[i], 1.0, cp, yp[:ni], g[o:o1], H[i])
        if ld == -math.inf:
            return math.inf
        f -= ld
        for q in range(ni):
            g[o + q] *= d[q]
            for p in range(ni):
                H[i, q, p] *= d[q] * d[p]
    return f


@njit(cache=True)
def dual_point(A, e0, model, off, v, y):
    """y = e0 + A^T nu + s N for v = (nu, s) (N: 1 on every x_n, inside every K_i*)."""
    r, n = A.shape
    for q in range(n):
        y[q] = col_dot(A, v, q, e0[q])  # (v[:r]: nu)
    for i in range(model.shape[0]):
        y[off[i] + (0 if model[i] == cones.FPC else 2)] += v[r]


@njit(cache=True)
def newton_system(A, model, off, g, H, tb, grad, M):
    """The Newton system of the dual barrier in v = (w, s) (the certificate search here and
    dual_start.find): grad = (A g, tb + N.g) and M = B H B^T, B = [A; N^T]."""
    r = A.shape[0]
    for p in range(r + 1):
        grad[p] = tb if p == r else 0.0
        for l in range(r + 1):
            M[p, l] = 0.0
    for i in range(model.shape[0]):
        o, o1 = off[i], off[i + 1]
        ni = o1 - o
        jn = 0 if model[i] == cones.FPC else 2
        for q in range(ni):
            for p in range(r + 1):
                bq = (1.0 if q == jn else 0.0) if p == r else A[p, o + q]
                grad[p] += bq * g[o + q]
                for l in range(p, r + 1):
                    for qq in range(ni):
                        bl = (1.0 if qq == jn else 0.0) if l == r else A[l, o + qq]
                        M[p, l] += bq * H[i, q, qq] * bl
    for p in range(r + 1):
        for l in range(p):
            M[p, l] = M[l, p]


@njit(cache=True)
def dual_step(model, mu, c, off, y, dy, tb, s, ds, f, lam2, yt, gt, Ht, yp, d4):
    """The damped Newton step t along (dy, ds) from (y, s) on tb s - log det of the dual
    arrows (the certificate search here and dual_start.find): 0.99 of the largest step
    inside K*, halved to sufficient decrease below f (the value at t = 0; lam2: the
    squared decrement); t <= 1e-12 when there is none."""
    tmax = math.inf
    for i in range(model.shape[0]):
        o, o1 = off[i], off[i + 1]
        tmax = min(tmax, cones.dual_max_step(model[i], mu[i], c[i], y[o:o1], dy[o:o1]))
    t = 1.0 if tmax > 1.0 else 0.99 * tmax
    while t > 1e-12:
        for q in range(y.shape[0]):
            yt[q] = y[q] + t * dy[q]
        ft = tb * (s + t * ds) + _dual_barrier(model, mu, c, off, yt, gt, Ht, yp, d4)
        if ft <= f - 0.01 * t * lam2:
            break
        t *= 0.5
    return t


@njit(cache=True)
def search(A, beta, model, mu, c, off, w, tol):
    """Look for a certificate from w (beta.w < 0 needed); True with it in w (unit norm)."""
    r, n = A.shape
    k = model.shape[0]
    y, a, g, gt, dy = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    H, Ht = np.zeros((k, 4, 4)), np.zeros((k, 4, 4))
    yp, d4 = np.zeros(4), np.zeros(4)
    M, M0 = np.zeros((r + 1, r + 1)), np.zeros((r + 1, r + 1))
    grad, u1, u2, d, cvec = (np.zeros(r + 1), np.zeros(r + 1), np.zeros(r + 1),
                             np.zeros(r + 1), np.zeros(r + 1))
    v, zero = np.zeros(r + 1), np.zeros(n)  # (w, s); no e0 here
    bw = 0.0
    for j in range(r):
        bw += beta[j] * w[j]
    if not bw < 0.0:
        return False
    for j in range(r):
        v[j] = -w[j] / bw  # beta.w = -1
        cvec[j] = beta[j]
    for q in range(n):  # s0: just inside, slack_i(A^T w + s N) = slack_i(A^T w) + s
        y[q] = col_dot(A, v, q, 0.0)
    smin, ys = math.inf, 0.0
    for i in range(k):
        o, o1 = off[i], off[i + 1]
        smin = min(smin, cones.dual_slack(model[i], mu[i], c[i], y[o:o1]))
        for q in range(o, o1):
            ys += abs(y[q])
    v[r] = max(0.0, -smin) + 1e-3 * ys + 1e-300
    tb = n / v[r]  # barrier weight: duality gap n / tb ~ s0
    f = math.inf
    for _ in range(MAX_STEPS):
        dual_point(A, zero, model, off, v, y)  # y = A^T w + s N
        for j in range(r):
            u1[j] = v[j]
        if violation(A, beta, model, mu, c, off, u1[:r], g, a, tol) <= tol:  # A^T w in K*
            nrm = 0.0
            for j in range(r):
                nrm += v[j] * v[j]
            for j in range(r):
                w[j] = v[j] / math.sqrt(nrm)
            return True
        f = tb * v[r] + _dual_barrier(model, mu, c, off, y, g, H, yp, d4)
        newton_system(A, model, off, g, H, tb, grad, M)  # gradient and Hessian in (w, s)
        if chol_reg(M, M0, r + 1, 1e-4) < 0.0:  # singular where N is in range(A^T)
            return False
        chol_solve(M, r + 1, grad, u1)
        chol_solve(M, r + 1, cvec, u2)
        c1, c2 = 0.0, 0.0
        for p in range(r + 1):
            c1 += cvec[p] * u1[p]
            c2 += cvec[p] * u2[p]
        lam2 = 0.0
        for p in range(r + 1):
            d[p] = -u1[p] + (c1 / c2) * u2[p]
            lam2 -= grad[p] * d[p]
        if lam2 / 2.0 < 1e-3:  # centred: s* >= s - n / tb, else the next barrier stage
            if v[r] - n / tb > 0.0:
                return False  # no certificate: A x = beta has a solution inside the cones
            tb *= 8.0
            continue
        for q in range(n):  # dy = A^T d + d_s N
            dy[q] = col_dot(A, d, q, 0.0)
        for i in range(k):
            dy[off[i] + (0 if model[i] == cones.FPC else 2)] += d[r]
        t = dual_step(model, mu, c, off, y, dy, tb, v[r], d[r], f, lam2, a, gt, Ht, yp, d4)
        if not t > 1e-12:
            return False
        for p in range(r + 1):
            v[p] += t * d[p]
    return False
