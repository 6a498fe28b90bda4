"""kkt.solve in units where the forces and lengths of the problem are O(1).

Forces are divided by F and lengths by L (x_tau by F L, the moments of f_o by L, mu_t by
L) and e0, of unit 1/force, is multiplied by F.  Q(x) = F Q_s(x_s), so phi(x) = phi_s(x_s)
- n log F, and the forces found do not depend on the units of the problem (with e0
converted along).  F = (|f| + |m| / L) / k + n / |e0|_1: the scale f_o sets, plus the one
e0 sets (with f_o = 0 the optimum has e0.x = n); L = max |p_i| (else max mu_t, else 1).
The other solvers' twin (problems/scaled.py) takes one of the two scales, rounded to a power
of two (exact scaling, shared contact models); here both are needed, for the first weight
stage tau0 = TAU0 F_e / F, and the kernel converts back in the same call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gfobench.kernels import cones, dual_start, kkt

TAU0 = 0.1  # first weight stage: TAU0 * F_e / F (kkt.solve's tau0), measured best


@njit(cache=True)
def scales(f_o, e0, pos, model, mu, c, tau):
    """(F, L, tau0) of a problem (see the module docstring)."""
    k, n = model.shape[0], e0.shape[0]
    L = 0.0
    for i in range(k):
        L = max(L, math.sqrt(pos[i, 0] ** 2 + pos[i, 1] ** 2 + pos[i, 2] ** 2))
    if not L > 0.0:
        for i in range(k):
            if model[i] == cones.SFCE:
                L = max(L, mu[i] / c[i])
    if not L > 0.0:
        L = 1.0
    F_b = (math.sqrt(f_o[0] ** 2 + f_o[1] ** 2 + f_o[2] ** 2)
           + math.sqrt(f_o[3] ** 2 + f_o[4] ** 2 + f_o[5] ** 2) / L) / k
    e1 = 0.0
    for q in range(n):
        e1 += abs(e0[q])
    for q in tau:
        e1 += abs(e0[q]) * (L - 1.0)
    F_e = n / e1 if e1 > 0.0 else 0.0
    F = F_b + F_e
    if not F > 0.0:
        return 1.0, L, 1.0
    return F, L, (TAU0 * F_e / F if F_e > 0.0 else 1.0)


@njit(cache=True)
def scaled(G, f_o, e0, pos, model, mu, c, tau):
    """(G_s, b_s, e0_s, d, F, L, tau0) of the problem in its units: x = d x_s, c_s = c L."""
    n = e0.shape[0]
    F, L, tau0 = scales(f_o, e0, pos, model, mu, c, tau)
    d = np.full(n, F)  # x = d x_s
    for q in tau:
        d[q] = F * L
    Gs = np.empty((6, n))
    for q in range(n):
        for i in range(6):
            Gs[i, q] = G[i, q] * d[q] / (F if i < 3 else F * L)
    b = np.empty(6)
    for i in range(6):
        b[i] = f_o[i] / (F if i < 3 else F * L)
    return Gs, b, e0 * d, d, F, L, tau0


@njit(cache=True)
def solve(G, f_o, e0, pos, model, mu, c, off, tau, x, tol, max_iter, X_rec, nu_out, w_out,
          info, t_end):
    """kkt.solve on the problem in its own units: G, f_o, e0 as given, pos (k x 3) the
    contact positions, tau the indices of the x_tau; x (start in, result out), the
    recorded iterates, nu and the certificate w (unit norm) are in the problem's units;
    t_end the deadline (kkt.solve)."""
    n = e0.shape[0]
    Gs, b, e0s, d, F, L, tau0 = scaled(G, f_o, e0, pos, model, mu, c, tau)
    for q in range(n):
        x[q] /= d[q]
    kkt.solve(Gs, b, e0s, model, mu, c * L, off, x, tol, max_iter, tau0, X_rec, nu_out,
              w_out, info, t_end)
    for q in range(n):
        x[q] *= d[q]
    for j in range(min(X_rec.shape[0], int(info[kkt.I_ITER]) + 1)):
        for q in range(n):
            X_rec[j, q] *= d[q]
    nw = 0.0
    for i in range(6):
        s = 1.0 if i < 3 else 1.0 / L
        nu_out[i] *= s / F
        w_out[i] *= s
        nw += w_out[i] * w_out[i]
    if nw > 0.0:
        for i in range(6):
            w_out[i] /= math.sqrt(nw)


@njit(cache=True)
def reduced(G):
    """A = U[:, :r]^T G: the r independent rows of the balance kkt.solve uses (same sums)."""
    A, _, _, _ = kkt.reduced_balance(G, np.zeros(6), np.empty((6, 6)), np.empty(6))
    return A


@njit(cache=True)
def ray(G, f_o, e0, pos, model, mu, c, off, tau, ray_out):
    """The certificate of kkt.UNBOUNDED: an internal force d in the cones with e0.d <= 0
    (dual_start.find on the scaled problem, as kkt.solve runs it) into ray_out, unit norm
    in the problem's units; False (ray_out = 0) when dual_start finds none."""
    n = e0.shape[0]
    Gs, _, e0s, d, _, L, _ = scaled(G, f_o, e0, pos, model, mu, c, tau)
    A = reduced(Gs)
    nu = np.zeros(6)
    ray_out[:] = 0.0
    if dual_start.find(A, e0s, model, mu, c * L, off, nu, ray_out) != dual_start.RAY:
        ray_out[:] = 0.0
        return False
    nrm = 0.0
    for q in range(n):
        ray_out[q] *= d[q]
        nrm += ray_out[q] * ray_out[q]
    ray_out[:] /= math.sqrt(nrm)
    return True
