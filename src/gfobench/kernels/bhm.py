"""Compiled BHM: the two projections of (12) and the discretized flow in vec(Q) space.

Projection data ``proj`` = (B1p, B1i, B1x, B2p, B2i, B2x, L, Bip, Bii, Bix, E, Er, Dinv):
B1, B2 and B11^-1 as CSR triples; ``L`` the Cholesky factor of the whole B B^T (FULL, else
(0, 0)); ``E`` = B11^-1 B12, ``Er`` its nonzero rows, ``Dinv`` = Delta^-1 (LIQIN, else
empty).  The flow is split into ``flow_start`` and ``flow_chunk`` (iterations up to
``k_stop``) so that the Python driver can poll the clock between chunks; all work arrays come
in from the driver, allocated once.  The full projection's build is in ``bhm_full``.
Step rules: ABBmin Barzilai-Borwein with the nonmonotone Armijo search of algorithms/bhm.py
(BB), or a fixed alpha halved only when a step would leave Q > 0 (FIXED).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels.bhm_gaps import inverse_gap, logdet_gap, newton_gap
from gfobench.kernels.dense import (
    chol_solve,
    cholesky,
    csr_matvec,
    csr_rmatvec_sub,
    dot,
    inverse_from_cholesky,
    matmul,
)

FULL, LIQIN = 0, 1
BB, FIXED = 0, 1
MEMORY, ARMIJO, TAU, BB_WINDOW, ROUNDING, CERTIFY_EVERY = 30, 1e-4, 0.5, 5, 1e-12, 50
# flow_* return codes
RUNNING, OPTIMAL_DUAL, OPTIMAL_NEWTON, STALLED, MAX_ITER, BAD_START = 0, 1, 2, 3, 4, 5
# state[6] (floats) and state[7] (ints) slots
F, ALPHA, A_LO, A_HI, GAP, A_FIXED = 0, 1, 2, 3, 4, 5
K, NHIST, NSHORT, NREC, CHECKED, HALVINGS = 0, 1, 2, 3, 4, 5


@njit(cache=True)
def liqin_factor(B1p, B1i, B1x, Bip, Bii, Bix, B2p, B2i, B2x, l):
    """Li-Qin on-line: E = B11^-1 B12 (and its nonzero rows Er), Delta^-1 with
    Delta = B22 - B12^T B11^-1 B12; sparse: only rows of B1 that meet a column of B2 count."""
    m1, nb = B1p.size - 1, B2p.size - 1
    B2T = np.zeros((l, nb))
    touched = np.zeros(l, np.bool_)
    for i in range(nb):
        for p in range(B2p[i], B2p[i + 1]):
            B2T[B2i[p], i] += B2x[p]
            touched[B2i[p]] = True
    B12 = np.zeros((m1, nb))  # B1 B2^T
    nz = np.zeros(m1, np.bool_)
    for r in range(m1):
        for p in range(B1p[r], B1p[r + 1]):
            if touched[B1i[p]]:
                nz[r] = True
                for i in range(nb):
                    B12[r, i] += B1x[p] * B2T[B1i[p], i]
    Delta = np.zeros((nb, nb))  # B22 = B2 B2^T
    for i in range(nb):
        for p in range(B2p[i], B2p[i + 1]):
            for j in range(nb):
                Delta[i, j] += B2x[p] * B2T[B2i[p], j]
    E = np.zeros((m1, nb))
    Er = np.empty(m1, np.int64)
    count = 0
    for r in range(m1):
        hit = False
        for p in range(Bip[r], Bip[r + 1]):
            if nz[Bii[p]]:
                hit = True
                for i in range(nb):
                    E[r, i] += Bix[p] * B12[Bii[p], i]
        if hit:
            Er[count] = r
            count += 1
            if nz[r]:
                for i in range(nb):
                    for j in range(nb):
                        Delta[i, j] -= B12[r, i] * E[r, j]
    L6, Li6, Dinv = np.empty((nb, nb)), np.empty((nb, nb)), np.empty((nb, nb))
    if not cholesky(Delta, L6):
        raise np.linalg.LinAlgError("Delta is not positive definite")
    inverse_from_cholesky(L6, Li6, Dinv)
    return E, Er[:count].copy(), Dinv


@njit(cache=True)
def project(kind, proj, v, out, w):
    """out = P v = v - B^T (B B^T)^-1 B v; w: work of length 2 m + 6."""
    B1p, B1i, B1x, B2p, B2i, B2x, L, Bip, Bii, Bix, E, Er, Dinv = proj
    m1, nb = B1p.size - 1, B2p.size - 1
    m = m1 + nb
    a, u, t = w[:m], w[m:2 * m], w[2 * m:2 * m + nb]
    csr_matvec(B1p, B1i, B1x, v, a, 0)
    csr_matvec(B2p, B2i, B2x, v, a, m1)
    if kind == FULL:
        chol_solve(L, L.shape[0], a, u)
    else:  # u2 = Delta^-1 (B2 v - E^T B1 v), u1 = B11^-1 B1 v - E u2
        for i in range(nb):
            s = a[m1 + i]
            for r in Er:
                s -= E[r, i] * a[r]
            t[i] = s
        for i in range(nb):
            s = 0.0
            for j in range(nb):
                s += Dinv[i, j] * t[j]
            u[m1 + i] = s
        csr_matvec(Bip, Bii, Bix, a, u, 0)
        for r in Er:
            s = u[r]
            for i in range(nb):
                s -= E[r, i] * u[m1 + i]
            u[r] = s
    out[:] = v
    csr_rmatvec_sub(B1p, B1i, B1x, u, 0, out)
    csr_rmatvec_sub(B2p, B2i, B2x, u, m1, out)


@njit(cache=True)
def _value(q, wp, Wi, inverse, L, Li, Qi):
    """(f(Q), Q > 0); L = chol(Q), and Qi = Q^-1 for the inverse barrier."""
    l0 = L.shape[0]
    if not cholesky(q.reshape((l0, l0)), L):
        return math.inf, False
    f = dot(wp, q, wp.size)
    if inverse:
        inverse_from_cholesky(L, Li, Qi)
        for a in range(l0):
            for b in range(l0):
                f += Wi[a, b] * Qi[a, b]
    else:
        for a in range(l0):
            f -= 2.0 * math.log(L[a, a])
    return f, True


@njit(cache=True)
def _gradient(wp, Wi, inverse, wi_eye, L, Li, Qi, g, T, K):
    """g = vec(Wp - Q^-1) or vec(Wp - Q^-1 Wi Q^-1) (Qi made here for the log-det barrier)."""
    l0 = L.shape[0]
    if inverse:
        if wi_eye:
            matmul(Qi, Qi, K)
        else:
            matmul(Qi, Wi, T)
            matmul(T, Qi, K)
    else:
        inverse_from_cholesky(L, Li, Qi)
        K[:, :] = Qi
    for a in range(l0):
        for b in range(l0):
            g[a * l0 + b] = wp[a * l0 + b] - K[a, b]


@njit(cache=True)
def _record(q, ridx, rcoef, xs, si):
    if si[NREC] < xs.shape[0] and xs.shape[1] == ridx.size:
        for i in range(ridx.size):
            xs[si[NREC], i] = q[ridx[i]] / rcoef[i]
        si[NREC] += 1


@njit(cache=True)
def flow_start(kind, proj, data, opt, iopt, state, work, xs):
    """Evaluate the start point: f, P g, the first step length; BAD_START outside Q > 0."""
    wp, Wi, Wh, Whi, Ep, Ei, Ex, V, e0, ridx, rcoef = data
    q, pg, L, Qi, hist, short, sf, si = state
    q_new, g, pg_new, L_new, Qi_new, Li, T1, T2, T3, w = work[:10]
    inverse, fixed, wi_eye = iopt[1], iopt[2], Wh.shape[0] == 0
    f, ok = _value(q, wp, Wi, inverse, L, Li, Qi)
    if not ok:
        sf[F] = f
        return BAD_START
    _gradient(wp, Wi, inverse, wi_eye, L, Li, Qi, g, T1, T2)
    project(kind, proj, g, pg, w)
    qi = math.sqrt(dot(Qi.ravel(), Qi.ravel(), Qi.size))  # >= lambda_max(Q^-1)
    hess = 2.0 * qi**3 * opt[1] if inverse else qi**2
    sf[F], sf[ALPHA] = f, 1.0 / max(hess, 1e-300)  # 1 / (a bound on the Hessian)
    sf[A_LO], sf[A_HI], sf[GAP] = sf[ALPHA] * 1e-10, sf[ALPHA] * 1e10, math.inf
    hist[0] = f
    si[K], si[NHIST], si[NSHORT], si[CHECKED], si[HALVINGS] = 0, 1, 0, 0, 0
    if fixed:  # provable for the first step; see algorithms/drivers/bhm_flow.py (its docstring)
        lam0 = np.linalg.eigvalsh(q.reshape(L.shape))[0]
        a = opt[2] * lam0**3 / opt[1] if inverse else opt[2] * lam0**2
        dn = math.sqrt(dot(pg, pg, pg.size))
        sf[A_FIXED] = min(a, 0.5 * lam0 / dn) if dn > 0.0 else a
    _record(q, ridx, rcoef, xs, si)
    return RUNNING


@njit(cache=True)
def flow_chunk(kind, proj, data, opt, iopt, state, work, xs, k_stop):
    """Iterations of (12) until a verdict or k = k_stop (then RUNNING: poll, call again)."""
    wp, Wi, Wh, Whi, Ep, Ei, Ex, V, e0, ridx, rcoef = data
    q, pg, L, Qi, hist, short, sf, si = state
    q_new, g, pg_new, L_new, Qi_new, Li, T1, T2, T3, w, gx, H, HV, Hy, Ly, gy = work
    tol, max_iter, inverse, fixed, certify = opt[0], iopt[0], iopt[1], iopt[2], iopt[3]
    wi_eye = Wh.shape[0] == 0
    n_q = q.size
    while True:
        k = si[K]
        if si[CHECKED] == 0:
            if inverse:
                gap = inverse_gap(L, Qi, pg, Wh, Whi, T1, T2, T3)
            else:
                gap = logdet_gap(q, pg, T1)
            sf[GAP] = gap
            if gap <= tol:
                return OPTIMAL_DUAL
            if certify and (k == max_iter or (k > 0 and k % CERTIFY_EVERY == 0)):
                sf[GAP] = min(gap, newton_gap(Qi, Wi, inverse, Ep, Ei, Ex, V, e0, T1, T2,
                                              gx, H, HV, Hy, Ly, gy))
                if sf[GAP] <= tol:
                    return OPTIMAL_NEWTON
            if k == max_iter:
                return MAX_ITER
            if k >= k_stop:
                si[CHECKED] = 1
                return RUNNING
        si[CHECKED] = 0
        pg2, qn = dot(pg, pg, pg.size), math.sqrt(dot(q, q, q.size))
        f_ref = -math.inf
        for j in range(min(si[NHIST], MEMORY)):
            f_ref = max(f_ref, hist[j])
        f_ref += ROUNDING * abs(f_ref)  # f is only known to rounding: don't stall there
        a = sf[A_FIXED] if fixed else sf[ALPHA]
        while True:
            for i in range(n_q):
                q_new[i] = q[i] - a * pg[i]
            f_new, ok = _value(q_new, wp, Wi, inverse, L_new, Li, Qi_new)
            if ok and (fixed or f_new <= f_ref - ARMIJO * a * pg2):
                break
            a *= 0.5
            if fixed:
                sf[A_FIXED] = a
                si[HALVINGS] += 1
            if a * math.sqrt(pg2) <= 1e-15 * qn:
                if certify:
                    sf[GAP] = min(sf[GAP], newton_gap(Qi, Wi, inverse, Ep, Ei, Ex, V, e0, T1,
                                                      T2, gx, H, HV, Hy, Ly, gy))
                return STALLED
        _gradient(wp, Wi, inverse, wi_eye, L_new, Li, Qi_new, g, T1, T2)
        project(kind, proj, g, pg_new, w)
        if not fixed:  # ABBmin: the short BB step when the two BB lengths disagree
            sy, yy = 0.0, 0.0
            for i in range(n_q):
                y = pg_new[i] - pg[i]
                sy += -a * pg[i] * y
                yy += y * y
            if sy > 0.0:
                bb1, bb2 = a * a * pg2 / sy, sy / yy
                short[si[NSHORT] % BB_WINDOW] = bb2
                si[NSHORT] += 1
                alpha = bb1
                if bb2 < TAU * bb1:
                    alpha = math.inf
                    for j in range(min(si[NSHORT], BB_WINDOW)):
                        alpha = min(alpha, short[j])
                sf[ALPHA] = min(max(alpha, sf[A_LO]), sf[A_HI])
            else:
                sf[ALPHA] = sf[A_HI]
        q[:] = q_new
        pg[:] = pg_new
        L[:, :] = L_new
        Qi[:, :] = Qi_new
        sf[F] = f_new
        hist[si[NHIST] % MEMORY] = f_new
        si[NHIST] += 1
        si[K] = k + 1
        _record(q, ridx, rcoef, xs, si)
