"""``solve_batch``: many grasps in one call, results as arrays (no object per grasp).

Input: a list of GraspProblems, or stacked arrays of one contact-model list
(``positions`` (B, k, 3), ``normals`` (B, k, 3), ``wrenches`` (B, 6), optional
``tangents``).  With ``maxdet-kkt`` (the default) each group of one contact-model list is a
single compiled loop (``parallel=True``: over every core, numba prange); other algorithms
are solved one by one through ``Solver.solve``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gfobench import algorithms
from gfobench.algorithms.base import Status
from gfobench.algorithms.claims import strict_claims_hold
from gfobench.algorithms.maxdet_kkt import KKT_STATUS
from gfobench.errors import InvalidProblem
from gfobench.kernels import kkt
from gfobench.kernels.control import solve_many, solve_many_parallel
from gfobench.kernels.grasp import OK
from gfobench.problems.flat import flatten
from gfobench.problems.problem import GraspProblem

_STATUS_OF = {code: Status(s) for code, s in KKT_STATUS.items()}


@dataclass
class BatchResult:
    """One row per grasp: forces (NaN where none), status, iterations, phi."""

    x: np.ndarray  # (B, n); for mixed contact-model lists: (B, n_max), NaN-padded
    status: np.ndarray  # (B,) of str
    iterations: np.ndarray  # (B,) int
    objective: np.ndarray  # (B,) phi(x), inf without forces

    def __len__(self) -> int:
        return self.status.shape[0]


def _kkt_group(problems: Sequence[GraspProblem], tol: float, max_iter: int,
               parallel: bool) -> tuple[np.ndarray, ...]:
    p0 = problems[0]
    fl = flatten(p0)
    P = np.stack([p.positions for p in problems])
    N = np.stack([np.stack([c.normal for c in p.contacts]) for p in problems])
    T = np.stack([np.stack([np.full(3, np.nan) if c.tangent is None else c.tangent
                            for c in p.contacts]) for p in problems])
    F = np.stack([p.wrench for p in problems])
    return _kkt_arrays(P, N, T, F, p0.weights, fl, tol, max_iter, parallel)


def _kkt_arrays(P, N, T, F, e0, fl, tol, max_iter, parallel):
    B, n = P.shape[0], e0.shape[0]
    X, INFO = np.zeros((B, n)), np.zeros((B, kkt.INFO_SIZE))
    OBJ, W, BAD = np.empty(B), np.zeros((B, 6)), np.zeros((B, 2), np.int64)
    CHK = np.zeros((B, 4))  # phi, lambda_min(Q(x)), relative balance, max |diag Q(x)|
    run = solve_many_parallel if parallel else solve_many
    run(P, N, T, F, e0, fl.model, fl.mu, fl.c, fl.off, fl.tau, X, float(tol), int(max_iter),
        INFO, OBJ, W, BAD, CHK)
    status = np.array([_STATUS_OF[int(c)].value if BAD[b, 0] == OK else "failed"
                       for b, c in enumerate(INFO[:, kkt.I_STATUS])], dtype=object)
    held = strict_claims_hold(CHK[:, 1], CHK[:, 2], CHK[:, 3])
    status[(status == "optimal") & ~held] = "failed"
    X[status != "optimal"] = np.nan
    OBJ[status != "optimal"] = np.inf
    return X, status, INFO[:, kkt.I_ITER].astype(np.int64), OBJ


def solve_batch(problems: Sequence[GraspProblem] | None = None, algorithm: str = "maxdet-kkt",
                *, positions: np.ndarray | None = None, normals: np.ndarray | None = None,
                wrenches: np.ndarray | None = None, tangents: np.ndarray | None = None,
                template: GraspProblem | None = None, tol: float = 1e-6,
                max_iter: int | None = None, parallel: bool = False) -> BatchResult:
    """Solve many grasps; see the module docstring.  Array input needs ``template``: a
    GraspProblem whose contact models, friction and weights the rows share."""
    if problems is None:
        if template is None or positions is None or normals is None or wrenches is None:
            raise InvalidProblem("solve_batch: give problems, or positions, normals, "
                                 "wrenches and a template problem")
        P, N, F = (np.ascontiguousarray(a, dtype=float) for a in (positions, normals, wrenches))
        B, k = P.shape[0], template.k
        if P.shape != (B, k, 3) or N.shape != (B, k, 3) or F.shape != (B, 6):
            raise InvalidProblem(f"solve_batch: positions and normals must be (B, {k}, 3) and "
                                 f"wrenches (B, 6), got {P.shape}, {N.shape}, {F.shape}")
        T = np.full((B, k, 3), np.nan) if tangents is None else np.ascontiguousarray(
            tangents, dtype=float)
        if algorithm != "maxdet-kkt":
            raise InvalidProblem("solve_batch: array input is for maxdet-kkt; pass problems")
        X, st, it, obj = _kkt_arrays(P, N, T, F, template.weights, flatten(template), tol,
                                     max_iter or 100, parallel)
        return BatchResult(X, st, it, obj)
    problems = list(problems)
    if not all(isinstance(p, GraspProblem) for p in problems):
        raise InvalidProblem("solve_batch: every problem must be a GraspProblem")
    B = len(problems)
    n_max = max((p.n for p in problems), default=0)
    X = np.full((B, n_max), np.nan)
    status = np.empty(B, dtype=object)
    iters, obj = np.zeros(B, np.int64), np.full(B, np.inf)
    if algorithm == "maxdet-kkt":
        groups: dict[tuple, list[int]] = {}
        for i, p in enumerate(problems):
            groups.setdefault((p.model_key, p.e0 is None), []).append(i)
        for idx in groups.values():
            g = [problems[i] for i in idx]
            Xg, sg, ig, og = _kkt_group(g, tol, max_iter or 100, parallel)
            X[np.ix_(idx, range(g[0].n))] = Xg
            status[idx], iters[idx], obj[idx] = sg, ig, og
        return BatchResult(X, status, iters, obj)
    solver = algorithms.get(algorithm)
    for i, p in enumerate(problems):
        r = solver.solve(p, tol=tol, max_iter=max_iter)
        status[i], iters[i], obj[i] = str(r.status), r.iterations, r.objective
        if r.x is not None:
            X[i, :p.n] = r.x
    return BatchResult(X, status, iters, obj)
