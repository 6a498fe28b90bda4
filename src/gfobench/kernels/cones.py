"""Closed forms for ONE contact's LMI block (conventions.md section 2), compiled with numba.

A contact is (model, mu, c): model 0 FPC (n_i = 1), 1 PCWF (3), 2 SFCE (4); c = mu / mu_t
for SFCE (ignored otherwise).  x is the contact's x_i in the order of conventions.md
section 1.  The block is the arrow matrix Q_i = [[a I_{s-1}, w], [w^T, a]] with a = mu x_n,
w = (x_t1, x_t2[, c x_tau]) (FPC: Q_i = [x_n]); det Q_i = a^(s-2) (a^2 - |w|^2), eigenvalues
a - |w|, a (s - 2 times), a + |w|.  Q-space rows are (w rows..., a row).

Outputs go into caller-provided arrays (their leading n_i or s entries); nothing allocates.
The small closed forms are inlined into their callers (``inline="always"``): a call on a
slice of a caller's array then costs no array view (measured: ~15 ns a slice, a third of a
certificate check on three contacts).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

FPC, PCWF, SFCE = 0, 1, 2
MODEL_CODE = {"FPC": FPC, "PCWF": PCWF, "SFCE": SFCE}


@njit(cache=True, inline="always")
def size(model):
    """n_i, also the block size s."""
    return 1 if model == FPC else (3 if model == PCWF else 4)


@njit(cache=True, inline="always")
def arrow(model, mu, c, x):
    """(a, w0, w1, w2) of the block (w2 = 0 for PCWF; FPC: a = x_n, w = 0)."""
    if model == FPC:
        return x[0], 0.0, 0.0, 0.0
    w2 = c * x[3] if model == SFCE else 0.0
    return mu * x[2], x[0], x[1], w2


@njit(cache=True, inline="always")
def logdet(model, mu, c, x):
    """log det Q_i(x_i), or -inf outside the open cone."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    if model == FPC:
        return math.log(a) if a > 0.0 else -math.inf
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if not a > nw:
        return -math.inf
    return (size(model) - 2) * math.log(a) + math.log(a - nw) + math.log(a + nw)


@njit(cache=True)
def neg_logdet_derivs(model, mu, c, x, g, H):
    """Gradient g and Hessian H of -log det Q_i w.r.t. x_i (written into g[:n_i],
    H[:n_i, :n_i]); returns log det Q_i, or -inf (g, H untouched) outside the open cone."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)  # (FPC: 0)
    if not a > nw:
        return -math.inf
    if model == FPC:
        g[0], H[0, 0] = -1.0 / a, 1.0 / (a * a)
        return math.log(a)
    s = size(model)
    D = _grad(model, mu, c, a, w0, w1, w2, nw, g)
    faa = (s - 2) / (a * a) + 2.0 * (a * a + nw * nw) / (D * D)
    ia = 2  # x index and chain factor of a (x_n, mu) and of each w_j (x_t1, x_t2, x_tau)
    w = (w0, w1, w2)
    idx = (0, 1, 3)
    fac = (1.0, 1.0, c)
    nwr = s - 1  # number of w rows
    H[ia, ia] = mu * mu * faa
    for j in range(nwr):
        haw = -4.0 * a * w[j] / (D * D) * mu * fac[j]
        H[ia, idx[j]] = haw
        H[idx[j], ia] = haw
        for k in range(nwr):
            hww = 4.0 * w[j] * w[k] / (D * D)
            if j == k:
                hww += 2.0 / D
            H[idx[j], idx[k]] = fac[j] * fac[k] * hww
    return (s - 2) * math.log(a) + math.log(a - nw) + math.log(a + nw)


@njit(cache=True, inline="always")
def neg_logdet_grad(model, mu, c, x, g):
    """``neg_logdet_derivs``' gradient (no Hessian, no log); False outside the open cone."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)  # (FPC: 0)
    if not a > nw:
        return False
    if model == FPC:
        g[0] = -1.0 / a
    elif model == PCWF:
        _grad(PCWF, mu, c, a, w0, w1, w2, nw, g)
    else:
        _grad(SFCE, mu, c, a, w0, w1, w2, nw, g)
    return True


@njit(cache=True, inline="always")
def _grad(model, mu, c, a, w0, w1, w2, nw, g):
    """g = grad of -(s-2) log a - log D in x at |w| = nw < a; returns D = a^2 - |w|^2."""
    s = size(model)
    D = (a - nw) * (a + nw)
    g[2] = mu * (-(s - 2) / a - 2.0 * a / D)
    w = (w0, w1, w2)
    idx = (0, 1, 3)
    fac = (1.0, 1.0, c)
    for j in range(s - 1):
        g[idx[j]] = fac[j] * 2.0 * w[j] / D
    return D


@njit(cache=True, inline="always")
def _hess_inv(model, mu, c, a, w0, w1, w2, hg, H, i):
    """``_hess_inv_of`` with the model (PCWF or SFCE) a constant: its loops unroll."""
    if model == PCWF:
        _hess_inv_of(PCWF, mu, c, a, w0, w1, w2, hg, H, i)
    else:
        _hess_inv_of(SFCE, mu, c, a, w0, w1, w2, hg, H, i)


@njit(cache=True, inline="always")
def _hess_inv_of(model, mu, c, a, w0, w1, w2, hg, H, i):
    """H[i] = H^-1 from the arrow (a, w) and gamma / 2 = (a^2 - |w|^2) / 2 (H: a stack of
    4 x 4 blocks, written by index: no view of it).

    In u = (a, w): H = (s-2)/a^2 e_a e_a^T + H_soc with H_soc^-1 = u u^T - (gamma/2) J,
    J = diag(1, -1, ...); Sherman-Morrison adds the first term; then u = T x (diagonal)."""
    s = size(model)
    w = (w0, w1, w2)
    idx = (0, 1, 3)
    fac = (1.0, 1.0, c)  # a = mu x_n, w_j = fac_j x_j
    beta = (s - 2) / (a * a)
    p0 = 0.5 * (a * a + w0 * w0 + w1 * w1 + w2 * w2)  # H_soc^-1 e_a = (p0, a w)
    den = 1.0 + beta * p0
    H[i, 2, 2] = (p0 - beta * p0 * p0 / den) / (mu * mu)
    for j in range(s - 1):
        v = (a * w[j] - beta * p0 * a * w[j] / den) / (mu * fac[j])
        H[i, 2, idx[j]] = v
        H[i, idx[j], 2] = v
        for l in range(j, s - 1):
            v = w[j] * w[l] - beta * a * a * w[j] * w[l] / den
            if j == l:
                v += hg
            H[i, idx[j], idx[l]] = v / (fac[j] * fac[l])
            H[i, idx[l], idx[j]] = v / (fac[j] * fac[l])


@njit(cache=True)
def neg_logdet_hess_inv(model, mu, c, x, Hinv):
    """The inverse Hessian of -log det Q_i w.r.t. x_i into Hinv[:n_i, :n_i], in closed form
    (no factorization); False outside the open cone."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)  # (FPC: 0)
    if not a > nw:
        return False
    if model == FPC:
        Hinv[0, 0] = a * a
    else:
        _hess_inv(model, mu, c, a, w0, w1, w2, 0.5 * (a - nw) * (a + nw), Hinv[np.newaxis], 0)
    return True


@njit(cache=True)
def block(model, mu, c, x, Q):
    """The dense block Q_i(x_i) into Q[:s, :s]."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    s = size(model)
    w = (w0, w1, w2)
    for i in range(s):
        for j in range(s):
            Q[i, j] = 0.0
        Q[i, i] = a
    for j in range(s - 1):
        Q[j, s - 1] = w[j]
        Q[s - 1, j] = w[j]


@njit(cache=True)
def min_eig(model, mu, c, x, v):
    """lambda_min(Q_i) = a - |w|, and a unit eigenvector of it in Q-space into v[:s]."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    s = size(model)
    if model == FPC:
        v[0] = 1.0
        return a
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    w = (w0, w1, w2)
    if nw == 0.0:  # Q_i = a I: any unit vector
        for j in range(s - 1):
            v[j] = 0.0
        v[s - 1] = 1.0
        return a
    r = 1.0 / math.sqrt(2.0)
    for j in range(s - 1):
        v[j] = -r * w[j] / nw
    v[s - 1] = r
    return a - nw


@njit(cache=True)
def inverse(model, mu, c, x, Qinv):
    """Q_i^-1 into Qinv[:s, :s]; returns det Q_i (Qinv untouched when det = 0)."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    s = size(model)
    if model == FPC:
        if a != 0.0:
            Qinv[0, 0] = 1.0 / a
        return a
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    D = (a - nw) * (a + nw)
    det = a ** (s - 2) * D
    if det == 0.0:
        return 0.0
    w = (w0, w1, w2)
    # [[I/a + w w^T / (a D), -w / D], [-w^T / D, a / D]]
    for i in range(s - 1):
        for j in range(s - 1):
            Qinv[i, j] = w[i] * w[j] / (a * D)
        Qinv[i, i] += 1.0 / a
        Qinv[i, s - 1] = -w[i] / D
        Qinv[s - 1, i] = -w[i] / D
    Qinv[s - 1, s - 1] = a / D
    return det


@njit(cache=True, inline="always")
def _arrow_step(a, w0, w1, w2, da, d0, d1, d2):
    """The first t > 0 with a + t da = |w + t dw| (inf: none), for a > |w|."""
    # q(t) = (a + t da)^2 - |w + t dw|^2 = A t^2 + 2 B t + C, C > 0: its first positive root
    A = da * da - (d0 * d0 + d1 * d1 + d2 * d2)
    B = a * da - (w0 * d0 + w1 * d1 + w2 * d2)
    nw = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    C = (a - nw) * (a + nw)
    disc = B * B - A * C
    if disc < 0.0:
        return math.inf
    q = -(B + math.copysign(math.sqrt(disc), B))
    t = math.inf
    if A != 0.0 and q / A > 0.0:
        t = q / A
    if q != 0.0 and C / q > 0.0:
        t = min(t, C / q)
    return t


@njit(cache=True, inline="always")
def max_step(model, mu, c, x, dx):
    """The largest t with x + t dx in the closed cone, for x in the open cone (inf: none)."""
    a, w0, w1, w2 = arrow(model, mu, c, x)
    da, d0, d1, d2 = arrow(model, mu, c, dx)
    if model == FPC:
        return -a / da if da < 0.0 else math.inf
    return _arrow_step(a, w0, w1, w2, da, d0, d1, d2)


@njit(cache=True, inline="always")
def dual_arrow(model, mu, c, y, o):
    """(a, w0, w1, w2) of the dual cone's arrow of the contact whose entries start at y[o]:
    y_i in K* iff a >= |w|, a = y_n, w = mu (y_t1, y_t2[, y_tau / c])."""
    if model == FPC:
        return y[o], 0.0, 0.0, 0.0
    w2 = mu * y[o + 3] / c if model == SFCE else 0.0
    return y[o + 2], mu * y[o], mu * y[o + 1], w2


@njit(cache=True, inline="always")
def dual_max_step(model, mu, c, y, dy):
    """The largest t with y + t dy in the closed dual cone, for y in its interior."""
    return dual_max_step_at(model, mu, c, y, dy, 0)


@njit(cache=True, inline="always")
def dual_max_step_at(model, mu, c, y, dy, o):
    """dual_max_step of the contact whose entries start at y[o], dy[o] (no views: a loop
    over contacts, kkt.solve's line search, measured a few per cent faster)."""
    a, w0, w1, w2 = dual_arrow(model, mu, c, y, o)
    da, d0, d1, d2 = dual_arrow(model, mu, c, dy, o)
    if model == FPC:
        return -a / da if da < 0.0 else math.inf
    return _arrow_step(a, w0, w1, w2, da, d0, d1, d2)


@njit(cache=True, inline="always")
def x_of_z_hess_inv(model, mu, c, z, x, o, H, i):
    """x_of_z for the contact whose entries start at z[o], x[o], and the inverse Hessian of
    -log det Q_i at x_i into H[i, :n_i, :n_i] (from z, which stays accurate where x_i is
    numerically on the boundary; skipped for an H of size 0).  By index, no views: this
    runs per contact in every line search step of kkt.solve (kkt_dual.center)."""
    if model == FPC:
        if not z[o] > 0.0:
            return -math.inf
        x[o] = 1.0 / z[o]
        if H.shape[1] > 0:
            H[i, 0, 0] = x[o] * x[o]
        return -math.log(z[o])
    s = size(model)
    zh, r0, r1, r2 = dual_arrow(model, 1.0, c, z, o)  # zeta = (z_t1, z_t2[, z_tau / c])
    zh /= mu
    rho = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if not zh > rho:
        return -math.inf
    # a solves zh a = s - 1 + sqrt(1 + rho^2 a^2); D = a^2 - |w|^2, w = -zeta D / 2
    m2 = (s - 1) * (s - 1) - 1
    a = ((s - 1) * zh + math.sqrt(zh * zh + m2 * rho * rho)) / ((zh - rho) * (zh + rho))
    D = 2.0 * a * a / (1.0 + math.sqrt(1.0 + rho * rho * a * a))
    x[o] = -0.5 * D * r0
    x[o + 1] = -0.5 * D * r1
    x[o + 2] = a / mu
    if model == SFCE:
        x[o + 3] = -0.5 * D * r2 / c
    if H.shape[1] > 0:
        _hess_inv(model, mu, c, a, -0.5 * D * r0, -0.5 * D * r1, -0.5 * D * r2, 0.5 * D, H, i)
    return (s - 2) * math.log(a) + math.log(D)


@njit(cache=True)
def x_of_z(model, mu, c, z, x):
    """The x_i with grad log det Q_i(x_i) = z_i (the minimizer of z.x - log det Q_i) into
    x[:n_i], for z_i in the open dual cone; returns log det Q_i(x_i), -inf (x untouched)
    when z_i is not in it.  z.x = n_i there (log det is homogeneous of degree n_i)."""
    return x_of_z_hess_inv(model, mu, c, z, x, 0, np.empty((0, 0, 0)), 0)


@njit(cache=True, inline="always")
def dual_slack(model, mu, c, y):
    """y_n - ||y_t||_*: >= 0 iff y_i is in the dual cone K_i* (PCWF: mu |y_t| <= y_n;
    SFCE: sqrt(mu^2 |y_t|^2 + mu_t^2 y_tau^2) <= y_n with mu_t = mu / c; FPC: y_n >= 0)."""
    return dual_slack_at(model, mu, c, y, 0)


@njit(cache=True, inline="always")
def dual_slack_at(model, mu, c, y, o):
    """dual_slack of the contact whose entries start at y[o]: no view of y (a loop over
    the contacts of an n-vector, farkas.violation, runs twice as fast without them)."""
    if model == FPC:
        return y[o]
    r2 = y[o] * y[o] + y[o + 1] * y[o + 1]
    if model == SFCE:
        r2 += (y[o + 3] / c) ** 2
    return y[o + 2] - mu * math.sqrt(r2)


@njit(cache=True, inline="always")
def in_dual(model, mu, c, y, tol):
    """y_i in K_i* up to ``tol``: dual_slack >= -tol (tol < 0 asks for the interior)."""
    return dual_slack(model, mu, c, y) >= -tol
