"""Dual phase I of the max-det Newton (kernels/kkt.py): a start nu for weights e0 outside
the dual cones, or a proof that there is none.

kkt.solve needs z = e0 + A^T nu strictly inside the dual cones K* (then x(nu) exists).
``find`` solves the small problem (r + 1 <= 7 variables)

    min s  s.t.  y = e0 + A^T nu + s N in K*      (N: 1 on every x_n, inside every K_i*)

by a barrier method (tb s - log det of the dual arrows, farkas._dual_barrier) and stops
at the first centred point with s < 0 (then slack_i(z) = slack_i(y) - s > 0 for every
contact).  Its dual is max -e0.d s.t. A d = 0, N.d = 1, d in K: at a centred point the
Newton system gives d = -(grad + H dy) / tb with A d = 0 and N.d = 1 exactly and d in K,
and e0.d = n / tb - s (the duality gap).  When e0.d <= 0 (``ray_violation``), d is an
internal force in the cones on which e0 is not positive: x + t d stays balanced and in
the cones for t >= 0, log det Q grows and e0.x does not, so phi is unbounded below on
the feasible set (if it is not empty).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels import cones
from gfobench.kernels.dense import chol_reg, chol_solve, col_dot
from gfobench.kernels.farkas import _dual_barrier, dual_point, dual_step, newton_system

FOUND, RAY, UNDECIDED = 0, 1, 2
MAX_STEPS = 120  # Newton steps over all barrier stages
CENTRED = 1e-3  # decrement^2 / 2 of a centred point
RAY_RTOL = 1e-10  # ray_violation accepted (relative to the scales of d, A and e0)


@njit(cache=True)
def ray_violation(A, e0, model, mu, c, off, d):
    """How far d is from a ray of unboundedness (A d = 0, d in K, e0.d <= 0), relative:
    the largest of |A d| / (|A| |d|), the cone slack -(mu d_n - |w|) / (mu |d_n| + |w|)
    per contact, and e0.d / (|e0| |d|); inf for d = 0."""
    r, n = A.shape
    dn, en = 0.0, 0.0
    ed = 0.0
    for q in range(n):
        dn += d[q] * d[q]
        en += e0[q] * e0[q]
        ed += e0[q] * d[q]
    if not dn > 0.0:
        return math.inf
    dn, en = math.sqrt(dn), math.sqrt(en)
    worst = ed / (en * dn) if en > 0.0 else 0.0
    for j in range(r):
        s, rs = 0.0, 0.0
        for q in range(n):
            s += A[j, q] * d[q]
            rs += A[j, q] * A[j, q]
        worst = max(worst, abs(s) / (math.sqrt(rs) * dn) if rs > 0.0 else 0.0)
    for i in range(model.shape[0]):
        a, w0, w1, w2 = cones.arrow(model[i], mu[i], c[i], d[off[i]:off[i + 1]])
        sc = 1.0 + mu[i] + (c[i] if model[i] == cones.SFCE else 0.0)
        worst = max(worst, (math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) - a) / (sc * dn))
    return worst


@njit(cache=True)
def _ray(A, model, off, g, H, tb, dv, dy, d):
    """d = -(g + H dy) / tb for dy = B^T dv (the dual estimate of the Newton system)."""
    r, n = A.shape
    for q in range(n):
        dy[q] = col_dot(A, dv, q, 0.0)  # (dv[:r])
    for i in range(model.shape[0]):
        o, o1 = off[i], off[i + 1]
        dy[o + (0 if model[i] == cones.FPC else 2)] += dv[r]
        for q in range(o, o1):
            t = g[q]
            for l in range(o, o1):
                t += H[i, q - o, l - o] * dy[l]
            d[q] = -t / tb


@njit(cache=True)
def find(A, e0, model, mu, c, off, nu, d):
    """FOUND (nu[:r] with e0 + A^T nu strictly inside K*), RAY (d: ray_violation <=
    RAY_RTOL, unit norm) or UNDECIDED (MAX_STEPS spent, or a singular system)."""
    r, n = A.shape
    k = model.shape[0]
    y, yt, g, gt, dy = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    H, Ht = np.zeros((k, 4, 4)), np.zeros((k, 4, 4))
    yp, d4 = np.zeros(4), np.zeros(4)
    M, M0 = np.zeros((r + 1, r + 1)), np.zeros((r + 1, r + 1))
    grad, dv, v = np.zeros(r + 1), np.zeros(r + 1), np.zeros(r + 1)
    smin, ys = math.inf, 0.0
    for i in range(k):
        smin = min(smin, cones.dual_slack(model[i], mu[i], c[i], e0[off[i]:off[i + 1]]))
    for q in range(n):
        ys += abs(e0[q])
    s0 = max(0.0, -smin) + 1e-3 * ys / k + 1e-300
    v[r] = s0
    tb = n / s0  # the gap n / tb ~ s0
    for _ in range(MAX_STEPS):
        dual_point(A, e0, model, off, v, y)
        f = tb * v[r] + _dual_barrier(model, mu, c, off, y, g, H, yp, d4)
        newton_system(A, model, off, g, H, tb, grad, M)
        if chol_reg(M, M0, r + 1, 1e-4) < 0.0:
            return UNDECIDED
        chol_solve(M, r + 1, grad, dv)
        lam2 = 0.0
        for p in range(r + 1):
            dv[p] = -dv[p]
            lam2 -= grad[p] * dv[p]
        if v[r] < 0.0 and (lam2 / 2.0 < CENTRED or v[r] < -0.1 * s0):
            nu[:r] = v[:r]
            return FOUND
        if lam2 / 2.0 < CENTRED:  # centred: the dual estimate, then the next stage
            _ray(A, model, off, g, H, tb, dv, dy, d)
            if ray_violation(A, e0, model, mu, c, off, d) <= RAY_RTOL:
                dn = math.sqrt(np.sum(d * d))
                d[:] /= dn
                return RAY
            tb *= 8.0
            continue
        _ray(A, model, off, g, H, tb, dv, dy, d)  # dy = B^T dv
        t = dual_step(model, mu, c, off, y, dy, tb, v[r], dv[r], f, lam2, yt, gt, Ht, yp, d4)
        if not t > 1e-12:
            return UNDECIDED
        for p in range(r + 1):
            v[p] += t * dv[p]
    return UNDECIDED


@njit(cache=True)
def normal_weights(model, off, e):
    """e := |e|_1 / k on every x_n and 0 elsewhere (inside every K_i*, at e's scale)."""
    k = model.shape[0]
    s = 0.0
    for q in range(e.shape[0]):
        s += abs(e[q])
    s = s / k if s > 0.0 else 1.0
    e[:] = 0.0
    for i in range(k):
        e[off[i] + (0 if model[i] == cones.FPC else 2)] = s
