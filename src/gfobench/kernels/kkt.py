"""Newton on the max-det KKT system, min phi(x) = e0^T x - log det Q(x) s.t. G x = b.

The Hessian H of -log det Q is block diagonal (one n_i x n_i block per contact), so a KKT
step eliminates H contact by contact and solves the r x r Schur complement S = A H^-1 A^T
(A: r <= 6 independent combinations of the rows of G, from one pivoted QR): O(contacts).

Infeasible start: x is never balanced before the last step.  Every iterate is the exact
minimizer x(nu) of the Lagrangian phi(x) + nu^T (A x - beta), i.e. grad log det Q(x) =
z = e0 + A^T nu, in closed form per contact (cones.x_of_z_hess_inv), so x is strictly
inside the cones and the dual residual is zero; the KKT step in nu is the Newton step of the dual
function g(nu) = -nu^T beta + n - log det Q(x(nu)) (gradient A x - beta, Hessian -S), and
the line search is on g (x(nu), g and the certificate distance: kkt_dual.py).  The last
step is the primal KKT step, which balances x.  nu = 0
is dual feasible when e0 is in the open dual cone (e.g. the default e0); else see below.
When G x = b has no solution in the cones, g is unbounded along a ray w (A^T w in K*,
w.beta < 0): the Newton direction and nu / |nu| are checked as certificates every step,
until a step's decrement lambda is below 1 (BOUNDED, with margin): -g is self-concordant,
so lambda < 1 anywhere means g has a maximizer (Nesterov, Introductory Lectures, Thm
4.1.11), x is strictly feasible there and no certificate exists; the checks stop.
Weight stages (tau < 1): each new stage starts from the tangent predictor of the path
nu(tau) (S nu' = -A H^-1 e0) after the last Newton step dn of the old stage, which keeps
A x(nu) ~ beta to first order (scaling nu along, the fallback, divides x by 10).
e0 outside the open dual cones: the dual phase I of kernels/dual_start.py (through
kkt_dual.dual_start_nu) finds a start nu, or a ray d that makes phi unbounded below; then
the weights are replaced by normal ones to decide feasibility, and a strictly feasible x is
returned with UNBOUNDED.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels import cones, farkas
from gfobench.kernels.clock import monotonic
from gfobench.kernels.dense import chol_solve, col_dot, range_basis
from gfobench.kernels.kkt_dual import (
    AUX_TRIGGER,
    center,
    dual_start_nu,
    dual_value,
    unit_violation,
    warm_nu,
)
from gfobench.kernels.kkt_step import direction, schur
from gfobench.kernels.kkt_work import work_arrays

ALPHA, BETA = 0.01, 0.5  # backtracking (Boyd & Vandenberghe, Alg. 9.2)
RANK_RTOL = 1e-10  # pivoted-QR diagonal below this (relative) means a dependent row of G
CERT_RTOL = 1e-10  # certificate: dual-cone slack relative to its scale (farkas.violation)
EPS_P = 1e-10  # optimal: |A x - beta| <= EPS_P (|beta| + |x|) (scaled units)
T_MIN = 1e-12  # shortest step before the line search is said to stall
FULL = 0.04  # lambda^2 below this: the full step, untested (quadratic phase)
STAGE_TOL = 0.5  # decrement^2/2 that ends a stage of the weights (tau < 1)
BOUNDED = 0.5  # a Newton decrement below this (unregularized S): g has a maximizer
STAGE_STEP = 10.0  # the weights' factor from stage to stage
PREDICT = True  # a stage starts from the tangent predictor (else from nu scaled along)

# info[] slots and status codes
I_STATUS, I_ITER, I_DEC, I_RES, I_RANK, I_WARM, I_EVALS, I_SEARCH = range(8)
INFO_SIZE = 8
OPTIMAL, INFEASIBLE_RANGE, INFEASIBLE_CONE, MAX_ITER, STALLED, NOT_PD, E0_OUTSIDE = range(7)
UNBOUNDED = 7  # no dual-feasible nu: a ray d (dual_start); x strictly feasible
TIME_LIMIT = 8  # the deadline t_end passed (polled once per Newton step)


@njit(cache=True, inline="always")
def reduced_balance(G, b, U, w_out):
    """A = U_r^T G, beta = U_r^T b: the r independent rows of the balance (pivoted QR);
    w_out = -(b's part outside range G).  Returns (A, beta, |b|^2, |that part|^2)."""
    r, n = range_basis(G, U, RANK_RTOL), G.shape[1]
    A = np.empty((r, n))
    beta = np.empty(r)
    for j in range(r):  # each sum from 0, i = 0, ..., 5 (scalar accumulators)
        s = 0.0
        for i in range(6):
            s += U[i, j] * b[i]
        beta[j] = s
        for q in range(n):
            s = 0.0
            for i in range(6):
                s += U[i, j] * G[i, q]
            A[j, q] = s
    nb, nperp = 0.0, 0.0
    for i in range(6):
        p = b[i]
        for j in range(r):
            p -= U[i, j] * beta[j]
        w_out[i] = -p  # b's part outside range(G), negated: G^T w = 0, w.b < 0
        nb += b[i] * b[i]
        nperp += p * p
    return A, beta, nb, nperp


@njit(cache=True, inline="always")
def _next_stage(model, mu, c, off, eb, ew, A, Z, S, nu, dn, nt, z, x, Hb, tau):
    """The weights x STAGE_STEP (at most 1): nu from the tangent predictor of nu(tau)
    (S nu' = -A H^-1 e0, from nu + dn), else nu scaled along (z -> m z stays inside the
    dual cones); x, z, Hb centred there.  Returns (tau, log det Q)."""
    n, r = Z.shape
    m10 = min(1.0, STAGE_STEP * tau) / tau
    ld = -math.inf
    if PREDICT:
        for j in range(r):
            s = 0.0
            for q in range(n):
                s -= Z[q, j] * eb[q]
            nt[j] = s
        chol_solve(S, r, nt, nt)
        for j in range(r):
            nt[j] = nu[j] + dn[j] + (m10 - 1.0) * tau * nt[j]
        for q in range(n):
            ew[q] = m10 * tau * eb[q]
        ld = center(model, mu, c, off, ew, A, nt, z, x, Hb)
        if ld > -math.inf:
            nu[:] = nt
    tau *= m10
    if ld == -math.inf:
        for q in range(n):
            ew[q] = tau * eb[q]
        for j in range(r):
            nu[j] *= m10
        ld = center(model, mu, c, off, ew, A, nu, z, x, Hb)
    return tau, ld


@njit(cache=True, inline="always")
def _balance(model, mu, c, off, A, beta, Z, dn, nu, x, xt, rpn, nb, xn):
    """The primal KKT step x - H^-1 A^T dn, which balances x (taken if strictly inside
    the cones, nu += dn); returns OPTIMAL or STALLED (by |A x - beta|) and |A x - beta|."""
    n, r = Z.shape
    for q in range(n):
        s = x[q]
        for j in range(r):
            s -= Z[q, j] * dn[j]
        xt[q] = s
    inside = True
    for i in range(model.shape[0]):
        o, o1 = off[i], off[i + 1]
        inside = inside and cones.logdet(model[i], mu[i], c[i], xt[o:o1]) > -math.inf
    if inside:
        x[:] = xt
        rpn = 0.0
        for j in range(r):
            s = -beta[j]
            for q in range(n):
                s += A[j, q] * x[q]
            rpn += s * s
            nu[j] += dn[j]
        rpn = math.sqrt(rpn)
    ok = rpn <= EPS_P * (math.sqrt(nb) + math.sqrt(xn))
    return (OPTIMAL if ok else STALLED), rpn


@njit(cache=True, inline="always")
def _max_step(model, mu, c, off, A, dn, z, dz):
    """The largest t with z + t dz (dz = A^T dn) in the closed dual cones (inf: none)."""
    n = A.shape[1]
    tmax = math.inf
    for q in range(n):
        dz[q] = col_dot(A, dn, q, 0.0)
    for i in range(model.shape[0]):
        tmax = min(tmax, cones.dual_max_step_at(model[i], mu[i], c[i], z, dz, off[i]))
    return tmax


@njit(cache=True)
def solve(G, b, e0, model, mu, c, off, x, tol, max_iter, tau0, X_rec, nu_out, w_out,
          info, t_end):
    """min e0^T x - log det Q(x) s.t. G x = b.  x: a warm start on entry (used if strictly
    inside the cones and its multipliers are dual feasible), the result on exit.
    nu_out: multipliers (e0 - grad log det Q + G^T nu = 0); w_out: the certificate
    (G^T w in K*, w.b < 0) when infeasible; info: the I_* slots.  X_rec (m x n, m may be 0)
    receives the first m iterates.  tau0 < 1: the weights go tau0 e0, 10 tau0 e0, ..., e0
    (``_next_stage``), each stage centred roughly: the barrier-method path for problems
    whose f_o outweighs e0 by far.  t_end: the deadline (perf_counter seconds,
    kernels.clock; inf for none), polled before every line search."""
    k, n = model.shape[0], x.shape[0]
    U = np.empty((6, 6))
    A, beta, nb, nperp = reduced_balance(G, b, U, w_out)
    r = A.shape[0]
    info[I_RANK], info[I_ITER], info[I_EVALS], info[I_SEARCH] = r, 0, 0, 0
    info[I_DEC], info[I_RES], info[I_WARM] = 0.0, 0.0, 0.0  # (set on every return)
    nu_out[:] = 0.0
    if nperp > (1e2 * CERT_RTOL) ** 2 * nb:
        info[I_STATUS] = INFEASIBLE_RANGE
        return
    w_out[:] = 0.0
    (z, dz, g, y, a, xt, zt, eb, ew, Z, At, Hb, Ht, S, S0, rp, nu, dn, nt,
     col) = work_arrays(k, n, r)
    ld = warm_nu(model, mu, c, off, e0, A, x, nu, z, g, Hb, S0)  # x(nu) in g
    info[I_WARM] = 1.0 if ld > -math.inf else 0.0
    tau = 1.0 if info[I_WARM] or not tau0 > 0.0 else min(1.0, tau0)
    for q in range(n):
        eb[q] = e0[q]  # the weights (the normal ones where phi is unbounded below)
        ew[q] = tau * eb[q]  # the weights of the current stage
        for j in range(r):
            At[q, j] = A[j, q]  # rows contiguous
    unbounded = False
    if info[I_WARM]:  # centred at the warm nu already (z, Hb; the weights e0 = ew)
        x[:] = g
    else:
        nu[:] = 0.0
        ld, unbounded = dual_start_nu(model, mu, c, off, A, eb, ew, nu, z, x, g, Hb, tau)
    if ld == -math.inf:
        info[I_STATUS] = E0_OUTSIDE
        return
    status, it, lam2, rpn, bounded = _newton(
        model, mu, c, off, A, beta, nb, eb, ew, tau, ld, x, nu, z, Hb, tol, max_iter, X_rec,
        t_end, info, (dz, y, a, xt, zt, Ht, Z, At, S, S0, rp, dn, nt, col))
    if status in (MAX_ITER, STALLED, NOT_PD) and not bounded:  # last chance: the search
        if unit_violation(A, beta, model, mu, c, off, nu, col, y, a) < math.inf:
            info[I_SEARCH] += 1
            if farkas.search(A, beta, model, mu, c, off, col[:r], CERT_RTOL):
                status = INFEASIBLE_CONE
    if unbounded and status == OPTIMAL:
        status = UNBOUNDED
    _outputs(U, r, col, nu, status, it, lam2, rpn, w_out, nu_out, info)


@njit(cache=True, inline="always")
def _newton(model, mu, c, off, A, beta, nb, eb, ew, tau, ld, x, nu, z, Hb, tol, max_iter,
            X_rec, t_end, info, work):
    """Newton on g from nu (x = x(nu), z, Hb there), weights tau eb (ew) up to eb, until
    the primal KKT step balances x, a certificate (nu / |nu| or the Newton direction, in
    col), the deadline or max_iter.  Returns (status, steps, lambda^2, |A x - beta|,
    bounded: a decrement below BOUNDED was seen, so no certificate exists)."""
    dz, y, a, xt, zt, Ht, Z, At, S, S0, rp, dn, nt, col = work
    n = x.shape[0]
    gv = dual_value(beta, nu, n, ld)
    status, it, lam2, rpn, searched, bounded = MAX_ITER, 0, math.inf, math.inf, False, False
    while True:
        if it < X_rec.shape[0]:
            X_rec[it, :] = x
        if it > 0 and not bounded:  # nu / |nu| before x(nu) degenerates; near a ray: search
            v = unit_violation(A, beta, model, mu, c, off, nu, col, y, a)
            if v <= CERT_RTOL:
                return INFEASIBLE_CONE, it, lam2, rpn, bounded
            if v < AUX_TRIGGER and not searched:
                searched = True
                info[I_SEARCH] += 1
                if farkas.search(A, beta, model, mu, c, off, col[:A.shape[0]], CERT_RTOL):
                    return INFEASIBLE_CONE, it, lam2, rpn, bounded
        rpn, xn = schur(off, Hb, At, x, beta, Z, S, rp)
        reg, lam2 = direction(S, S0, rp, dn, lam2)
        if reg < 0.0 or not lam2 >= 0.0:
            return NOT_PD, it, lam2, rpn, bounded
        bounded = bounded or (reg == 0.0 and lam2 < BOUNDED ** 2)
        if not bounded and unit_violation(A, beta, model, mu, c, off, dn, col, y,
                                          a) <= CERT_RTOL:
            return INFEASIBLE_CONE, it, lam2, rpn, bounded  # the Newton direction
        if tau < 1.0 and lam2 / 2.0 <= max(tol, STAGE_TOL):  # next stage: weights x 10
            tau, ld = _next_stage(model, mu, c, off, eb, ew, A, Z, S, nu, dn, nt, z, x, Hb,
                                  tau)
            gv = dual_value(beta, nu, n, ld)
            continue
        if lam2 / 2.0 <= tol:  # the primal KKT step balances x
            status, rpn = _balance(model, mu, c, off, A, beta, Z, dn, nu, x, xt, rpn, nb, xn)
            return status, it, lam2, rpn, bounded
        if it == max_iter:
            return MAX_ITER, it, lam2, rpn, bounded
        if t_end < math.inf and monotonic() > t_end:
            return TIME_LIMIT, it, lam2, rpn, bounded
        # line search on g inside the open dual cones: the full step (or 0.99 of the way
        # to the boundary), then the damped step 1 / (1 + lambda), which self-concordance
        # guarantees (B & V 9.6.4), then halving
        tmax = _max_step(model, mu, c, off, A, dn, z, dz)
        t = 1.0 if tmax > 1.0 else 0.99 * tmax
        damped = 1.0 / (1.0 + math.sqrt(lam2))
        while t >= T_MIN:
            for j in range(A.shape[0]):
                nt[j] = nu[j] + t * dn[j]
            lt = center(model, mu, c, off, ew, A, nt, zt, xt, Ht)
            info[I_EVALS] += 1
            if lt > -math.inf:
                gt = dual_value(beta, nt, n, lt)
                if (t == 1.0 and lam2 < FULL) or gt >= gv + ALPHA * t * lam2:
                    break
            t = min(BETA * t, damped) if t > damped else BETA * t
        if t < T_MIN:
            return STALLED, it, lam2, rpn, bounded
        nu[:] = nt
        x[:] = xt
        z[:] = zt
        Hb[:] = Ht
        gv = gt
        it += 1


@njit(cache=True, inline="always")
def _outputs(U, r, col, nu, status, it, lam2, rpn, w_out, nu_out, info):
    """The certificate w = U_r col (INFEASIBLE_CONE), nu_out = U_r nu and the info slots."""
    if status == INFEASIBLE_CONE:
        for i in range(6):
            w_out[i] = 0.0
            for j in range(r):
                w_out[i] += U[i, j] * col[j]
    info[I_STATUS] = status
    info[I_ITER] = it
    info[I_DEC] = lam2 / 2.0
    info[I_RES] = rpn
    for i in range(6):
        nu_out[i] = 0.0
        for j in range(r):
            nu_out[i] += U[i, j] * nu[j]
