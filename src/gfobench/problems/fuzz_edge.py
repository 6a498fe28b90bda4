"""What the fuzz generator needs beside sampling: forces strictly inside the cones, and the
edge of the set of holdable wrenches along a segment.

The wrenches a grasp can hold form the convex cone W = G(K) (K: the closed friction cones).
For w_in = G x_in with x_in strictly inside K and a direction d, the wrenches
w_in + s d with 0 <= s < s* are holdable (strictly, when rank G = 6) and those with s > s*
are not; ``boundary_step`` finds s* by one second-order-cone program (Clarabel):

    max s  s.t.  G x - s d = w_in,  x in K,  s <= 1,

with K written as in eqs. (2)-(5): (x_n, x_t / mu[, x_tau / mu_t]) in a second-order cone,
x_n >= 0 for a frictionless contact.  Clarabel finds s* to ~1e-9 relative, so a wrench at
s* (1 +- delta) with delta >= 1e-6 is on the side it is meant to be.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
import scipy.sparse as sp

from gfobench.problems.contact import ContactModel
from gfobench.problems.problem import GraspProblem

FPC, PCWF, SFCE = ContactModel.FPC, ContactModel.PCWF, ContactModel.SFCE
EDGE_TOL = 1e-10  # Clarabel's gap and feasibility tolerances for s*


def interior_forces(problem: GraspProblem, rng: np.random.Generator, scale: float,
                    depth: float = 0.8) -> np.ndarray:
    """Forces strictly inside every cone: x_n in scale * [0.3, 1.5], the tangential part at
    a random fraction (< ``depth``) of the cone's edge in a random direction."""
    x = np.zeros(problem.n)
    for c, o in zip(problem.contacts, problem.lmi.offsets, strict=True):
        xn = scale * float(rng.uniform(0.3, 1.5))
        if c.model is FPC:
            x[o] = xn
            continue
        r = depth * float(rng.uniform())
        u = rng.normal(size=3 if c.model is SFCE else 2)
        u *= r * xn / np.linalg.norm(u)
        x[o : o + 2] = c.mu * u[:2]
        x[o + 2] = xn
        if c.model is SFCE:
            x[o + 3] = c.mu_torsion * u[2]
    return x


def _cone_rows(problem: GraspProblem) -> tuple[sp.coo_matrix, list, int]:
    """Rows -A_K of the cone constraints (slack = A_K x in K), the cones, and the number of
    nonnegative rows (FPC contacts), which come first."""
    fpc_rows, soc_rows, cones_soc = [], [], []
    for c, o in zip(problem.contacts, problem.lmi.offsets, strict=True):
        if c.model is FPC:
            fpc_rows.append([(o, 1.0)])
            continue
        rows = [[(o + 2, 1.0)], [(o, 1.0 / c.mu)], [(o + 1, 1.0 / c.mu)]]
        if c.model is SFCE:
            rows.append([(o + 3, 1.0 / c.mu_torsion)])  # type: ignore[operator]
        soc_rows.extend(rows)
        cones_soc.append(clarabel.SecondOrderConeT(len(rows)))
    all_rows = fpc_rows + soc_rows
    r, cidx, v = [], [], []
    for i, row in enumerate(all_rows):
        for col, val in row:
            r.append(i)
            cidx.append(col)
            v.append(-val)
    A = sp.coo_matrix((v, (r, cidx)), shape=(len(all_rows), problem.n + 1))
    return A, cones_soc, len(fpc_rows)


def boundary_step(problem: GraspProblem, w_in: np.ndarray, d: np.ndarray) -> float | None:
    """s* = max {s in [0, 1]: w_in + s d holdable}; None when the solve does not end solved."""
    n = problem.n
    eq = sp.coo_matrix(np.hstack((problem.G, -d[:, None])))
    cap = sp.coo_matrix(([1.0], ([0], [n])), shape=(1, n + 1))
    K, socs, n_fpc = _cone_rows(problem)
    A = sp.vstack((eq, cap, K)).tocsc()
    b = np.concatenate((w_in, [1.0], np.zeros(K.shape[0])))
    cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(1 + n_fpc), *socs]
    q = np.zeros(n + 1)
    q[n] = -1.0
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = EDGE_TOL
    st.max_iter = 200
    try:
        sol = clarabel.DefaultSolver(sp.csc_matrix((n + 1, n + 1)), q, A, b, cones, st).solve()
    except Exception:  # a numerical failure of the search: the caller draws again
        return None
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        return None
    s = float(np.asarray(sol.x)[n])
    return s if math.isfinite(s) else None
