"""The harness's per-solve numbers, compiled: phi(x), lambda_min(Q(x)), the relative,
length-normalized balance residual and the scale of Q(x) in one call; the gap bound from
the multipliers a solver hands with its claim (``check``: one O(contacts) pass); and the
rank-aware gap bound that needs no multipliers (``gap_bound``: an SVD and refinements).
``algorithms.claims`` explains the measures."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels import cones, dense

# -- the harness's tolerances: the one table (algorithms.claims re-exports and explains them;
#    reliability/verify.py and reliability/judge.py read theirs from there) --
BALANCE_RTOL = 1e-7  # the harness refuses a claim whose relative balance exceeds this
ROUNDOFF = 8 * 2.0**-52  # the round-off of G x every judge allows: 8 ulp of ||G||_2 ||x||
#: weight of ||G||_F ||x|| in the harness's balance scale: r <= BALANCE_RTOL ||f_o|| +
#: ROUNDOFF / sqrt(6) ||G||_F ||x|| (||G||_F <= sqrt(6) ||G||_2: the same 8 ulp, on the
#: norm the kernel sums), so forces far larger than the wrench are held to that round-off
FLOOR_W = ROUNDOFF / math.sqrt(6.0) / BALANCE_RTOL
CONE_RTOL = 1e-7  # boundary solvers: lambda_min(Q(x)) >= -CONE_RTOL max |diag Q(x)|
STRICT_RTOL = 1e-12  # strict claims: lambda_min(Q(x)) > STRICT_RTOL max |diag Q(x)|
GAP_RTOL = 1e-6  # max-det claims: the gap bound <= GAP_RTOL max(1, |phi|) + tol
RANK_RTOL = 1e-10  # singular values of R G below this (relative) span no direction

# -- the judges' looser thresholds (the cone and strict ones are the harness's above) --
VERIFY_BALANCE_TOL = 1e-6  # verify: the claim's relative balance (relative_balance)
VERIFY_GAP_TOL = 10.0  # verify: phi - phi* <= VERIFY_GAP_TOL tol + VERIFY_GAP_RTOL max(1, |phi*|)
VERIFY_GAP_RTOL = 1e-8
JUDGE_BALANCE_TOL = 1e-6  # the fuzz judge: ||G x - f_o|| against it times ||f_o|| (or ||G|| ||x||)
JUDGE_REFERENCE_BALANCE_TOL = 1e-9  # the fuzz judge: the reference's own x (else re-balanced)

CERT_RTOL = 1e-9  # a certificate w: dual-cone slack >= -CERT_RTOL times its scale
CERT_ROUND = 64 * 2.0**-52  # ... and the rounding of G^T w (relative to max |G_q| |w|)

#: ``verdict`` codes: the strict max-det claim holds, or why it needs a closer look;
#: CERT_REFUTED: an infeasible claim's certificate w fails ``certificate_holds``
HOLDS, UNBALANCED, NOT_STRICT, GAP_UNSETTLED, CERT_REFUTED = 0, 1, 2, 3, 4


@njit(cache=True)
def measure(G, f, P, e0, model, mu, c, off, x, out):
    """out = (phi(x), lambda_min(Q(x)), relative balance, max |diag Q(x)|) from the
    contact-model arrays (``maxdet_kkt.Flat``), L = max |p_i|: the one measure of the
    harness (``algorithms.claims``), the controller and the batch.  phi is inf outside the
    open cone; max |diag Q(x)| = max_i |a_i| (a_i = mu_i x_n,i, FPC: x_n,i)."""
    n, k = x.shape[0], model.shape[0]
    L = 0.0
    for i in range(k):
        L = max(L, math.sqrt(P[i, 0] ** 2 + P[i, 1] ** 2 + P[i, 2] ** 2))
    if not L > 0.0:
        L = 1.0
    phi, lam, qs = 0.0, np.inf, 0.0
    v = np.empty(4)
    for q in range(n):
        phi += e0[q] * x[q]
    for i in range(k):
        xi = x[off[i]:off[i + 1]]
        ld = cones.logdet(model[i], mu[i], c[i], xi)
        phi = np.inf if ld == -np.inf else phi - ld
        lam = min(lam, cones.min_eig(model[i], mu[i], c[i], xi, v))
        qs = max(qs, abs(xi[0]) if model[i] == cones.FPC else mu[i] * abs(xi[2]))
    r2, f2, g2, x2 = 0.0, 0.0, 0.0, 0.0
    for j in range(6):
        rj = 1.0 if j < 3 else 1.0 / L
        s = -f[j]
        for q in range(n):
            s += G[j, q] * x[q]
        r2 += (rj * s) ** 2
        f2 += (rj * f[j]) ** 2
    for i in range(k):
        for q in range(off[i], off[i + 1]):
            cq = L if model[i] == cones.SFCE and q == off[i] + 3 else 1.0  # x_tau = L force
            x2 += (x[q] / cq) ** 2
            for j in range(6):
                g = G[j, q] * (1.0 if j < 3 else 1.0 / L) * cq
                g2 += g * g
    scale = math.sqrt(f2) + FLOOR_W * math.sqrt(g2) * math.sqrt(x2)
    out[0], out[1], out[3] = phi, lam, qs
    out[2] = math.sqrt(r2) / scale if scale > 0.0 else 0.0


I_PHI, I_LAM, I_BAL, I_SCALE, I_BOUND, I_VERDICT = range(6)  # slots of check's out
CHECK_SIZE = 6


@njit(cache=True)
def verdict(out, tol):
    """The strict max-det claim of ``check``'s out at ``tol``: HOLDS, or UNBALANCED,
    NOT_STRICT, GAP_UNSETTLED (the multipliers' bound is too loose: the rank-aware
    ``gap_bound`` decides) - the rule of ``algorithms.claims.refuted``, compiled."""
    if not out[I_BAL] <= BALANCE_RTOL:
        return UNBALANCED
    if not out[I_LAM] > STRICT_RTOL * out[I_SCALE]:
        return NOT_STRICT
    allowed = GAP_RTOL * max(1.0, abs(out[I_PHI])) + (tol if math.isfinite(tol) else 0.0)
    return HOLDS if out[I_BOUND] <= allowed else GAP_UNSETTLED


@njit(cache=True)
def check(G, f, P, e0, model, mu, c, off, x, nu, tol, out):
    """``measure`` into out[:4], into out[I_VERDICT] the ``verdict`` of a strict max-det
    claim at ``tol``, and into out[I_BOUND] the gap bound of x from multipliers
    nu (e0 - grad log det Q(x) + G^T nu = 0 at the optimum, maxdet-kkt's convention):
    lambda^2 <= r^T H^-1 r for r = grad phi(x) + G^T nu and any nu (the decrement of phi on
    {G x = G x} is the least such value), so -l - log(1 - l) + |nu . (G x - f_o)| with
    l = sqrt(r^T H^-1 r) bounds phi(x) - phi* like ``gap_bound``; inf outside the open
    cones, for l >= 1 or a non-finite nu.  H^-1 in closed form per contact: no
    factorization, no allocation but two 4-vectors and a 4 x 4."""
    measure(G, f, P, e0, model, mu, c, off, x, out)
    out[I_BOUND] = np.inf
    _bound(G, f, e0, model, mu, c, off, x, nu, out)
    out[I_VERDICT] = verdict(out, tol)


@njit(cache=True)
def _bound(G, f, e0, model, mu, c, off, x, nu, out):
    """out[I_BOUND]: ``check``'s bound (left as it is outside the cones or for l >= 1)."""
    if out[I_PHI] == np.inf:
        return
    g, Hinv = np.empty(4), np.empty((4, 4))
    lam2 = 0.0
    for i in range(model.shape[0]):
        o, s = off[i], off[i + 1] - off[i]
        cones.neg_logdet_grad(model[i], mu[i], c[i], x[o:o + s], g)
        if not cones.neg_logdet_hess_inv(model[i], mu[i], c[i], x[o:o + s], Hinv):
            return
        for q in range(s):
            t = g[q] + e0[o + q]
            for j in range(6):
                t += G[j, o + q] * nu[j]
            g[q] = t  # r_i
        for q in range(s):
            t = 0.0
            for p in range(s):
                t += Hinv[q, p] * g[p]
            lam2 += g[q] * t
    moved = 0.0
    for j in range(6):
        t = -f[j]
        for q in range(x.shape[0]):
            t += G[j, q] * x[q]
        moved += nu[j] * t
    lam = math.sqrt(max(lam2, 0.0))
    if lam < 1.0 and math.isfinite(moved):
        out[I_BOUND] = -lam - math.log1p(-lam) + abs(moved)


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


@njit(cache=True)
def gap_bound(G, rows, f, e0, model, mu, c, off, x, rank_rtol, refinements):
    """``algorithms.claims.gap_bound`` compiled: the Newton decrement lambda of phi on
    {G x = G x} from multipliers nu refined ``refinements`` times on range(R G) (no cut-off
    of S's small eigenvalues: S is as ill-conditioned as H^-1 near the cones' edge), then
    -lambda - log(1 - lambda) + |nu . R (G x - f_o)|; inf outside the cones or lambda >= 1
    (a singular S on range(R G) raises np.linalg.LinAlgError)."""
    n = x.shape[0]
    RG = np.empty((6, n))
    for j in range(6):
        for q in range(n):
            RG[j, q] = rows[j] * G[j, q]
    U, sv, _ = np.linalg.svd(RG)
    r = 0
    for j in range(sv.shape[0]):
        if sv[j] > rank_rtol * max(sv[0], 1e-300):
            r += 1
    U = np.ascontiguousarray(U[:, :r])
    S, u, nu = np.empty((6, 6)), np.empty(6), np.zeros(6)
    lam2 = decrement_terms(G, rows, e0, model, mu, c, off, x, nu, S, u)
    if not math.isfinite(lam2):
        return np.inf
    Sr = U.T @ S @ U  # S does not depend on nu
    for _ in range(refinements):
        if r > 0:  # a singular Sr raises LinAlgError
            nu += U @ np.linalg.solve(Sr, U.T @ u)
        lam2 = decrement_terms(G, rows, e0, model, mu, c, off, x, nu, S, u)
    lam = math.sqrt(max(lam2, 0.0))
    if not lam < 1.0:
        return np.inf
    moved = 0.0
    for j in range(6):
        s = -f[j]
        for q in range(n):
            s += G[j, q] * x[q]
        moved += nu[j] * rows[j] * s
    return -lam - math.log1p(-lam) + abs(moved)


@njit(cache=True)
def certificate_holds(G, f, model, mu, c, off, w, rtol, round_rel):
    """``gfobench.certificate.check_certificate``, compiled: w finite, w.f < -rtol |w| |f|,
    and per contact the dual slack y_n - ||y_t||_* of y = G_i^T w at least -(rtol times
    the same measure of |G_i|^T |w| (plus its normal part) + round_rel max_q |G_q| |w|).
    Dual norms: FPC 0, PCWF mu |y_t|, SFCE sqrt(mu^2 |y_t|^2 + (mu / c)^2 y_tau^2)."""
    wf, w2, f2 = 0.0, 0.0, 0.0
    for j in range(6):
        if not math.isfinite(w[j]):
            return False
        wf += w[j] * f[j]
        w2 += w[j] * w[j]
        f2 += f[j] * f[j]
    nw = math.sqrt(w2)
    if not wf < -rtol * (nw * math.sqrt(f2)):
        return False
    gmax = 0.0
    for q in range(G.shape[1]):
        s = 0.0
        for j in range(6):
            s += G[j, q] * G[j, q]
        gmax = max(gmax, math.sqrt(s))
    floor = round_rel * gmax * nw
    y, a = np.empty(4), np.empty(4)
    for i in range(model.shape[0]):
        o, ni = off[i], off[i + 1] - off[i]
        for q in range(ni):
            s, t = 0.0, 0.0
            for j in range(6):
                s += G[j, o + q] * w[j]
                t += abs(G[j, o + q]) * abs(w[j])
            y[q], a[q] = s, t
        if model[i] == cones.FPC:
            slack, scale = y[0], a[0]
        else:
            m2 = mu[i] * mu[i]
            ty, ta = m2 * (y[0] ** 2 + y[1] ** 2), m2 * (a[0] ** 2 + a[1] ** 2)
            if model[i] == cones.SFCE:
                mt = mu[i] / c[i]
                ty += (mt * y[3]) ** 2
                ta += (mt * a[3]) ** 2
            slack, scale = y[2] - math.sqrt(ty), a[2] + math.sqrt(ta)
        if not slack >= -(rtol * scale + floor):
            return False
    return True
