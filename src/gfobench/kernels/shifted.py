"""One contact's block shifted by t I (the HTL phase I, eqs. (18)-(20)), and the gradients of
its eigenvalues (Algorithm 1), built on the closed forms of ``cones``.

Q_i(x_i) + t I is Q_i at x_n + t / mu (x_n + t for FPC): mu x_n is the whole diagonal.
"""

from __future__ import annotations

import math

from numba import njit

from gfobench.kernels.cache import ensure_fresh
from gfobench.kernels.cones import logdet, min_eig, neg_logdet_derivs

NORMAL = (0, 2, 2)  # index of x_n in x_i per model code (FPC, PCWF, SFCE)


@njit(cache=True)
def _shift(code, mu, xi, t, xs):
    """xs = x_i with the shift moved into x_n; returns d x_n / d t."""
    s = xi.shape[0]
    for a in range(s):
        xs[a] = xi[a]
    r = 1.0 if code == 0 else 1.0 / mu
    xs[NORMAL[code]] += t * r
    return r


@njit(cache=True)
def logdet_shifted(code, mu, c, xi, t, xs):
    """log det (Q_i(x_i) + t I), -inf outside the cone."""
    _shift(code, mu, xi, t, xs)
    return logdet(code, mu, c, xs[: xi.shape[0]])


@njit(cache=True)
def grad_hess_shifted(code, mu, c, xi, t, xs, g, H, hxt):
    """g, H of -log det (Q_i + t I) in x_i, hxt = d2/dx_i dt; returns (ok, g_t, H_tt)."""
    r = _shift(code, mu, xi, t, xs)
    s = xi.shape[0]
    ok = neg_logdet_derivs(code, mu, c, xs[:s], g, H) > -math.inf
    if not ok:
        return False, 0.0, 0.0
    q = NORMAL[code]
    for a in range(s):
        hxt[a] = H[a, q] * r
    return ok, g[q] * r, H[q, q] * r * r


@njit(cache=True)
def eig_gradient(code, mu, c, v, d):
    """d_q = v^T E_q v: the gradient in x_i of the eigenvalue of a unit eigenvector v."""
    if code == 0:
        d[0] = v[0] * v[0]
        return
    s = v.shape[0]
    last = s - 1
    vv = 0.0
    for a in range(s):
        vv += v[a] * v[a]
    d[0] = 2.0 * v[0] * v[last]
    d[1] = 2.0 * v[1] * v[last]
    d[2] = mu * vv
    if code == 2:
        d[3] = 2.0 * c * v[2] * v[last]


@njit(cache=True)
def eig_gradients_below(code, mu, c, xi, bound, v, D, row):
    """Rows D[row:] = gradients in x_i of the eigenvalues <= bound, in ascending order
    (a - |w|, a with multiplicity r - 1, a + |w|); returns the number of rows written."""
    s = xi.shape[0]
    lam = min_eig(code, mu, c, xi, v[:s])
    if lam > bound:
        return 0
    eig_gradient(code, mu, c, v[:s], D[row])
    if code == 0:
        return 1
    a = mu * xi[2]
    nw = a - lam  # |w|
    k = 1
    if a <= bound:
        for _ in range(s - 2):  # eigenvectors (u, 0), u orthogonal to w: gradient mu e_n
            for q in range(s):
                D[row + k, q] = 0.0
            D[row + k, 2] = mu
            k += 1
        if a + nw <= bound:  # (w / |w|, 1) / sqrt 2: the tangential part flips sign
            for q in range(s):
                D[row + k, q] = D[row, q] if q == 2 else -D[row, q]
            k += 1
    return k


ensure_fresh(logdet_shifted)  # before nullspace / ascent load their cached kernels
