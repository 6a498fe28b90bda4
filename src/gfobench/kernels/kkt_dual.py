"""The dual function of kkt.solve's Newton: x(nu), the minimizer of the Lagrangian in closed
form per contact, with g(nu) = -nu^T beta + n - log det Q(x(nu)); the warm start's nu from
a given x; the first dual-feasible nu (dual phase I where e0 is outside the dual cones);
and how far a direction of nu is from an infeasibility certificate."""

from __future__ import annotations

import math

from numba import njit

from gfobench.kernels import cones, dual_start, farkas
from gfobench.kernels.dense import chol, chol_solve, col_dot

AUX_TRIGGER = 1e-4  # nu / |nu| this close to a certificate: run farkas.search once


@njit(cache=True)
def center(model, mu, c, off, e0, A, nu, z, x, Hb):
    """z = e0 + A^T nu, x = x(nu) and the blocks H_i^-1 at x into Hb (cones.x_of_z_hess_inv
    per contact); returns log det Q(x), -inf when z is outside the open dual cone."""
    n = A.shape[1]
    for q in range(n):
        z[q] = col_dot(A, nu, q, e0[q])
    ld = 0.0
    for i in range(model.shape[0]):
        li = cones.x_of_z_hess_inv(model[i], mu[i], c[i], z, x, off[i], Hb, i)
        if li == -math.inf:
            return -math.inf
        ld += li
    return ld


@njit(cache=True)
def dual_value(beta, nu, n, ld):
    """g(nu) = -nu^T beta + n - log det Q(x(nu))."""
    s = n - ld
    for j in range(beta.shape[0]):
        s -= nu[j] * beta[j]
    return s


@njit(cache=True)
def unit_violation(A, beta, model, mu, c, off, v, col, y, a):
    """farkas.violation of v / |v| (written into col[:r]); inf for v = 0; exact up to
    AUX_TRIGGER (the largest threshold it is compared with), then some value above it."""
    r = A.shape[0]
    nrm = 0.0
    for j in range(r):
        nrm += v[j] * v[j]
    if not nrm > 0.0:
        return math.inf
    for j in range(r):
        col[j] = v[j] / math.sqrt(nrm)
    return farkas.violation(A, beta, model, mu, c, off, col[:r], y, a, AUX_TRIGGER)


@njit(cache=True)
def warm_nu(model, mu, c, off, e0, A, x, nu, z, g, Hb, M):
    """nu with A^T nu closest to grad log det Q(x) - e0 (least squares), centred there:
    z = e0 + A^T nu, x(nu) into g, H_i^-1 into Hb (M: r x r scratch); returns log det
    Q(x(nu)), -inf when x is not strictly inside the cones or z not strictly inside the
    dual cones."""
    r, n = A.shape
    for i in range(model.shape[0]):
        o, o1 = off[i], off[i + 1]
        if not cones.neg_logdet_grad(model[i], mu[i], c[i], x[o:o1], g[o:o1]):
            return -math.inf
    for j in range(r):
        s = 0.0
        for q in range(n):
            s -= A[j, q] * (g[q] + e0[q])
        nu[j] = s
        for l in range(j + 1):  # the lower triangle: all that chol reads
            t = 0.0
            for q in range(n):
                t += A[j, q] * A[l, q]
            M[j, l] = t
    if not chol(M, r):
        return -math.inf
    chol_solve(M, r, nu, nu)
    return center(model, mu, c, off, e0, A, nu, z, g, Hb)


@njit(cache=True, inline="always")
def dual_start_nu(model, mu, c, off, A, eb, ew, nu, z, x, g, Hb, tau):
    """x(nu) for the first weights tau e0: from nu as given, else (nu not dual feasible)
    the dual phase I of dual_start.find; a ray there replaces e0 by normal weights.
    Returns (log det Q, unbounded): -inf when no dual-feasible start exists."""
    ld = center(model, mu, c, off, ew, A, nu, z, x, Hb)
    unbounded = False
    if ld == -math.inf:
        found = dual_start.find(A, eb, model, mu, c, off, nu, g)
        if found == dual_start.FOUND:
            for j in range(nu.shape[0]):
                nu[j] *= tau  # tau e0 + A^T (tau nu) = tau z
        elif found == dual_start.RAY:  # a ray: is the feasible set empty? (any weights)
            unbounded = True
            dual_start.normal_weights(model, off, eb)
            ew[:] = tau * eb
            nu[:] = 0.0
        ld = center(model, mu, c, off, ew, A, nu, z, x, Hb)
    return ld, unbounded
