"""The null-space algorithms as compiled kernels: max-det Newton (eq. (15)), the HTL phase I
(eqs. (18)-(20)) and Algorithm 1 (ascent on lambda_min(Q~(y))), on x = x0 + V y.

Arrays in, arrays out.  A contact list is ``blk`` (k, 3) int64 rows (model code, offset of
x_i, n_i) in the group order of BlockLMI (sizes ascending) and ``par`` (k, 2) rows (mu,
c = mu / mu_t).  Work arrays are allocated once per call, before the iteration loop.
Deadlines: ``t_end`` in perf_counter seconds (inf: none), polled once per iteration.
The y-Hessian V^T H V = V^T (H V) comes from the n_i x n_i blocks and row dot products, then
a plain-loop Cholesky.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba import types as nt

from gfobench.kernels.clock import monotonic
from gfobench.kernels.cones import min_eig as block_min_eig
from gfobench.kernels.dense import chol, chol_solve, dot
from gfobench.kernels.shifted import grad_hess_shifted, logdet_shifted

OPTIMAL, MAX_ITER, TIME_LIMIT, FAILED, INFEASIBLE = 0, 1, 2, 3, 4
# why: 0 none, 1 start not strictly feasible, 2 Hessian not PD, 3 line search stalled
ALPHA, BETA = 0.01, 0.5  # backtracking (Boyd & Vandenberghe, Alg. 9.2)

# explicit signatures: compiled (or loaded from the cache) at import, never inside a solve
I8, F8 = nt.int64, nt.float64
IN_BLK = nt.Array(I8, 2, "C", readonly=True)
IN1, IN2 = nt.Array(F8, 1, "C", readonly=True), nt.Array(F8, 2, "C", readonly=True)
OUT1, OUT2 = F8[::1], F8[:, ::1]


@njit(cache=True)
def affine(x0, V, y, x):
    """x = x0 + V y."""
    n, m = V.shape
    for i in range(n):
        x[i] = x0[i] + dot(V[i], y, m)


@njit(cache=True)
def _value(blk, par, w, x, dx, s, tau, t, dt, xt, xs):
    """w^T x' + tau t' - log det (Q(x') + t' I) at x' = x + s dx, t' = t + s dt (inf outside)."""
    f = 0.0
    for i in range(x.shape[0]):
        xt[i] = x[i] + s * dx[i]
        f += w[i] * xt[i]
    ts = t + s * dt
    f += tau * ts
    for b in range(blk.shape[0]):
        o, sz = blk[b, 1], blk[b, 2]
        ld = logdet_shifted(blk[b, 0], par[b, 0], par[b, 1], xt[o:o + sz], ts, xs)
        if ld == -math.inf:
            return math.inf
        f -= ld
    return f


@njit(cache=True)
def _line_search(blk, par, w, x, dx, tau, t, dt, f, lam2, xt, xs):
    """newton.newton_step: (step, value), step -1 when no step decreases the value."""
    fn = _value(blk, par, w, x, dx, 1.0, tau, t, dt, xt, xs)
    if fn <= f - ALPHA * lam2:
        return 1.0, fn
    s = 1.0 / (1.0 + math.sqrt(lam2))
    while s >= 1e-14:
        fn = _value(blk, par, w, x, dx, s, tau, t, dt, xt, xs)
        if fn <= f - ALPHA * s * lam2:
            return s, fn
        s *= BETA
    return -1.0, f


@njit(cache=True)
def _derivs(blk, par, Vt, w, x, t, gz, Hz, xs, gb, Hb, hb, TT, gw, hw):
    """For g, H of -log det (Q(x) + t I): gz[:m] = V^T (w + g), lower triangle of
    Hz[:m, :m] = V^T H V, Hz[m, :m] = V^T H_xt; returns (ok, g_t, H_tt).  Vt = V^T;
    TT (m, n) receives (H V)^T, gw, hw (n) w + g and H_xt."""
    m, n = Vt.shape
    gt, htt = 0.0, 0.0
    for b in range(blk.shape[0]):
        o, sz = blk[b, 1], blk[b, 2]
        ok, gti, htti = grad_hess_shifted(blk[b, 0], par[b, 0], par[b, 1], x[o:o + sz], t,
                                          xs, gb, Hb, hb)
        if not ok:
            return False, gt, htt
        gt += gti
        htt += htti
        for a in range(sz):
            gw[o + a] = w[o + a] + gb[a]
            hw[o + a] = hb[a]
            for l in range(m):
                s = 0.0
                for c in range(sz):
                    s += Hb[a, c] * Vt[l, o + c]
                TT[l, o + a] = s
    for j in range(m):
        vj = Vt[j]
        gz[j] = dot(vj, gw, n)
        Hz[m, j] = dot(vj, hw, n)
        for l in range(j, m):
            Hz[l, j] = dot(vj, TT[l], n)
    Hz[m, m] = htt
    return True, gt, htt


@njit(cache=True)
def _trace_inv(blk, par, x, t, xs, gb, Hb, hb):
    """tr (Q(x) + t I)^-1 = -g_t."""
    tr = 0.0
    for b in range(blk.shape[0]):
        o, sz = blk[b, 1], blk[b, 2]
        tr -= grad_hess_shifted(blk[b, 0], par[b, 0], par[b, 1], x[o:o + sz], t, xs, gb, Hb,
                                hb)[1]
    return tr


@njit(nt.Tuple((I8, I8, I8, F8, F8, I8))(
    IN_BLK, IN2, IN1, IN2, IN1, IN1, F8, I8, F8, F8, nt.boolean, OUT2, OUT1, OUT1, OUT1),
    cache=True)
def maxdet_newton(blk, par, x0, V, w, y0, tol, max_iter, t_end, t_start, record, X, TX,
                  y, x):
    """Damped Newton on phi = w^T x - log det Q(x), x = x0 + V y, from y0 (y, x: outputs).
    X, TX: x_k and its time since t_start per iterate, when ``record``.
    Returns (status, why, iterations, phi, lambda^2, number of iterates recorded)."""
    n, m = V.shape
    gz, dz, dx = np.empty(m + 1), np.empty(m + 1), np.empty(n)
    Hz, Vt, TT = np.empty((m + 1, m + 1)), np.ascontiguousarray(V.T), np.empty((m, n))
    xt, gw, hw = np.empty(n), np.empty(n), np.empty(n)
    xs, gb, Hb, hb = np.empty(4), np.empty(4), np.empty((4, 4)), np.empty(4)
    zero = np.zeros(n)
    for j in range(m):
        y[j] = y0[j]
    affine(x0, V, y, x)
    f = _value(blk, par, w, x, zero, 0.0, 0.0, 0.0, 0.0, xt, xs)
    nrec = 0
    if record:
        X[0, :] = x
        TX[0] = monotonic() - t_start
        nrec = 1
    if not math.isfinite(f):
        return FAILED, 1, 0, f, 0.0, nrec
    lam2 = 0.0
    for k in range(max_iter + 1):
        ok = _derivs(blk, par, Vt, w, x, 0.0, gz, Hz, xs, gb, Hb, hb, TT, gw, hw)[0]
        if not (ok and chol(Hz, m)):
            return FAILED, 2, k, f, lam2, nrec
        chol_solve(Hz, m, gz, dz)
        lam2 = 0.0
        for j in range(m):
            lam2 += gz[j] * dz[j]
            dz[j] = -dz[j]
        if not lam2 >= 0.0:
            return FAILED, 2, k, f, lam2, nrec
        if lam2 / 2.0 <= tol:
            return OPTIMAL, 0, k, f, lam2, nrec
        if k == max_iter:
            break
        if monotonic() > t_end:
            return TIME_LIMIT, 0, k, f, lam2, nrec
        for i in range(n):
            dx[i] = dot(V[i], dz, m)
        s, fn = _line_search(blk, par, w, x, dx, 0.0, 0.0, 0.0, f, lam2, xt, xs)
        if s < 0.0:
            st = OPTIMAL if lam2 < 1e-10 * max(1.0, abs(f)) else FAILED
            return st, 3, k, f, lam2, nrec
        for i in range(n):
            x[i] += s * dx[i]
        for j in range(m):
            y[j] += s * dz[j]
        f = fn
        if record:
            X[nrec, :] = x
            TX[nrec] = monotonic() - t_start
            nrec += 1
    return MAX_ITER, 0, max_iter, f, lam2, nrec


@njit(cache=True)
def min_eig(blk, par, x, v):
    """lambda_min(Q(x)), blockwise closed forms (v: work, length 4)."""
    lam = math.inf
    for b in range(blk.shape[0]):
        o, sz = blk[b, 1], blk[b, 2]
        lam = min(lam, block_min_eig(blk[b, 0], par[b, 0], par[b, 1], x[o:o + sz], v[:sz]))
    return lam


@njit(nt.Tuple((I8, I8, I8, F8, F8, I8))(
    IN_BLK, IN2, IN1, IN2, IN1, I8, F8, F8, nt.boolean, OUT2, OUT1, OUT1), cache=True)
def htl_phase1(blk, par, x0, V, w, max_iter, t_end, mu, record, Y, TY, y):
    """min t s.t. Q(x0 + V y) + t I >= 0 by a barrier method (newton.htl_phase1), y: output;
    w != 0: barrier tau t + w^T x - log det (Q(x) + t I), tau raised where t grows, never
    certifying infeasibility.  Returns (status, why, iterations, t, t - l0 / tau, path)."""
    n, m = V.shape
    gz, dz, dx, x = np.empty(m + 1), np.empty(m + 1), np.empty(n), np.empty(n)
    Hz, Vt, TT = np.empty((m + 1, m + 1)), np.ascontiguousarray(V.T), np.empty((m, n))
    xt, gw, hw = np.empty(n), np.empty(n), np.empty(n)
    xs, gb, Hb, hb = np.empty(4), np.empty(4), np.empty((4, 4)), np.empty(4)
    zero, l0 = np.zeros(n), n
    weighted = bool(np.any(w != 0.0))
    y[:m] = 0.0
    lam0 = min_eig(blk, par, x0, xs)
    nx0 = 0.0
    for i in range(n):
        nx0 += x0[i] * x0[i]
    scale = max(abs(lam0), math.sqrt(nx0) / math.sqrt(max(l0, 1)), 1e-9)
    if lam0 > 0:
        if record:
            Y[0, :] = y
            TY[0] = -lam0
        return OPTIMAL, 4, 0, -lam0, 0.0, 1
    t = -lam0 + 0.1 * scale
    x[:] = x0
    tau = _trace_inv(blk, par, x, t, xs, gb, Hb, hb)
    ld = -_value(blk, par, zero, x, zero, 0.0, 0.0, t, 0.0, xt, xs)
    wx = dot(w, x, n) if weighted else 0.0
    nrec = 0
    if record:
        Y[0, :] = y
        TY[0] = t
        nrec = 1
    it = 0
    while it < max_iter:
        if monotonic() > t_end:
            return TIME_LIMIT, 0, it, t, 0.0, nrec
        ok, gt, _ = _derivs(blk, par, Vt, w, x, t, gz, Hz, xs, gb, Hb, hb, TT, gw, hw)
        if not (ok and chol(Hz, m + 1)):
            return FAILED, 2, it, t, 0.0, nrec
        while True:  # the derivatives do not depend on tau: raise it without new ones
            gz[m] = tau + gt
            chol_solve(Hz, m + 1, gz, dz)
            lam2 = 0.0
            for j in range(m + 1):
                lam2 += gz[j] * dz[j]
                dz[j] = -dz[j]
            if not lam2 >= 0.0:
                return FAILED, 2, it, t, 0.0, nrec
            if lam2 / 2.0 > 0.05:  # far from the central path: a Newton step first
                break
            gap = l0 / tau  # t* >= t - gap on the central path
            if not weighted and (t - gap >= 0 or (gap < 1e-10 * scale
                                                  and t > -1e-10 * scale)):
                if lam2 / 2.0 <= 1e-9:  # centred accurately enough to certify
                    return INFEASIBLE, 0, it, t, t - gap, nrec
                break
            tau *= mu
        for i in range(n):
            dx[i] = dot(V[i], dz, m)
        dt = dz[m]
        s, fn = _line_search(blk, par, w, x, dx, tau, t, dt, tau * t + wx - ld, lam2, xt, xs)
        if s < 0.0:
            return FAILED, 3, it, t, 0.0, nrec
        for j in range(m):
            y[j] += s * dz[j]
        for i in range(n):
            x[i] += s * dx[i]
        t += s * dt
        wx = dot(w, x, n) if weighted else 0.0
        ld = tau * t + wx - fn
        if weighted and dt > 0.0:  # tau too small to bound tau t + w^T x: raise it
            tau *= mu
        it += 1
        if record:
            Y[nrec, :] = y
            TY[nrec] = t
            nrec += 1
        if t < 0:
            return OPTIMAL, 0, it, t, 0.0, nrec
    return MAX_ITER, 0, it, t, 0.0, nrec
