"""One control step and a batch of grasps as single compiled calls: the grasp map from raw
arrays (kernels.grasp) followed by maxdet-kkt's Newton (kernels.units), no Python object per
contact or per grasp."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from gfobench.kernels import kkt, units
from gfobench.kernels.claims import measure
from gfobench.kernels.grasp import OK, grasp_map


@njit(cache=True)
def control_step(P, N, T, f_o, e0, model, mu, c, off, tau, x, tol, max_iter, G, frames,
                 bad, rec, nu, w, info):
    """Grasp data and forces of one configuration; x holds the warm start in and the forces
    out.  Returns grasp.OK or the grasp map's error code (contact in bad[0])."""
    code = grasp_map(P, N, T, model, off, G, frames, bad)
    if code != OK:
        return code
    units.solve(G, f_o, e0, P, model, mu, c, off, tau, x, tol, max_iter, rec, nu, w, info)
    return OK


@njit(cache=True)
def _one(b, P, N, T, F, e0, model, mu, c, off, tau, X, tol, max_iter, INFO, OBJ, W, BAD,
         CHK):
    n = e0.shape[0]
    G = np.empty((6, n))
    frames = np.empty((model.shape[0], 3, 3))
    bad = np.zeros(1, np.int64)
    rec = np.empty((0, n))
    nu = np.empty(6)
    w = np.empty(6)
    info = np.zeros(kkt.INFO_SIZE)
    X[b, :] = 0.0
    code = grasp_map(P[b], N[b], T[b], model, off, G, frames, bad)
    if code != OK:
        BAD[b, 0], BAD[b, 1] = code, bad[0]
        OBJ[b] = np.inf
        return
    units.solve(G, F[b], e0, P[b], model, mu, c, off, tau, X[b], tol, max_iter, rec, nu, w,
                info)
    INFO[b, :] = info
    W[b, :] = w
    measure(G, F[b], P[b], e0, model, mu, c, off, X[b], CHK[b])
    OBJ[b] = CHK[b, 0]  # phi(x)


@njit(cache=True)
def solve_many(P, N, T, F, e0, model, mu, c, off, tau, X, tol, max_iter, INFO, OBJ, W, BAD,
               CHK):
    """maxdet-kkt on B grasps of one contact-model list, one after another."""
    for b in range(P.shape[0]):
        _one(b, P, N, T, F, e0, model, mu, c, off, tau, X, tol, max_iter, INFO, OBJ, W, BAD,
             CHK)


@njit(cache=True, parallel=True)
def solve_many_parallel(P, N, T, F, e0, model, mu, c, off, tau, X, tol, max_iter, INFO, OBJ,
                        W, BAD, CHK):
    """solve_many on every core (numba prange)."""
    for b in prange(P.shape[0]):
        _one(b, P, N, T, F, e0, model, mu, c, off, tau, X, tol, max_iter, INFO, OBJ, W, BAD,
             CHK)
