"""``solve_batch``: many grasps in one call, results as arrays (no object per grasp).

Input: a list of GraspProblems, or stacked arrays of one contact-model list
(``positions`` (B, k, 3), ``normals`` (B, k, 3), ``wrenches`` (B, 6), optional
``tangents``) with a ``template`` problem for the contact models, friction and weights.
With ``maxdet-kkt`` (the default) the problems of one list of contact models (FPC, PCWF,
SFCE per contact) are one compiled loop, every grasp with its own friction (mu,
mu_torsion), wrench, geometry and weights e0 (``parallel=True``: over every core, numba prange), and
each claim is checked as ``Solver.solve`` checks it (kernels.claims.check from the
multipliers, the rank-aware bound where that is too loose); other algorithms are solved
one by one through ``Solver.solve``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial

import numpy as np

from gfobench import algorithms
from gfobench.algorithms.arguments import solve_limits
from gfobench.algorithms.maxdet_kkt import KKT_STATUS, MaxDetKKT, judged
from gfobench.errors import InvalidProblem
from gfobench.kernels import claims as kclaims
from gfobench.kernels import cones, kkt
from gfobench.kernels.control import solve_many, solve_many_parallel
from gfobench.kernels.grasp import OK
from gfobench.problems.contact import Contact, ContactModel, kernel_ready
from gfobench.problems.problem import GraspProblem

#: status names indexed by the kernel's code; the last entry: bad grasp data
_NAMES = np.array([KKT_STATUS[c] for c in range(len(KKT_STATUS))] + ["failed"], dtype=object)
_NAN3 = np.full(3, np.nan)
_CODE = {m: cones.MODEL_CODE[m.value] for m in ContactModel}  # the one model-code table
_SIZES = np.array([m.size for m in sorted(ContactModel, key=_CODE.__getitem__)], np.int64)


@dataclass
class BatchResult:
    """One row per grasp: forces (NaN where none), status, iterations, phi."""

    x: np.ndarray  # (B, n); for mixed contact-model lists: (B, n_max), NaN-padded
    status: np.ndarray  # (B,) of str
    iterations: np.ndarray  # (B,) int
    objective: np.ndarray  # (B,) phi(x), inf without forces

    def __len__(self) -> int:
        return self.status.shape[0]


@dataclass
class Stacked:
    """B grasps as the batch kernel's arrays, padded to the largest k and n (kernels.control
    .solve_many): geometry P, N, T (B, k, 3) (T NaN: no tangent), wrenches F (B, 6),
    weights E0 (B, n), per contact MODEL codes, MU and C = mu / mu_t (B, k), offsets OFF
    (B, k + 1), the x_tau indices TAU (B, k) (the first NTAU[b] of row b), K[b] contacts."""

    P: np.ndarray
    N: np.ndarray
    T: np.ndarray
    F: np.ndarray
    E0: np.ndarray
    MODEL: np.ndarray
    MU: np.ndarray
    C: np.ndarray
    OFF: np.ndarray
    TAU: np.ndarray
    NTAU: np.ndarray
    K: np.ndarray

    @property
    def n(self) -> np.ndarray:
        """(B,) the number of forces of each grasp."""
        return self.OFF[np.arange(self.K.size), self.K]


def _padded(v: np.ndarray, rows: np.ndarray, cols: np.ndarray, B: int, k: int,
            fill: float = 0) -> np.ndarray:
    """Per-contact values ``v`` (M, ...) as (B, k, ...), ``fill`` past each grasp's K[b]."""
    if v.shape[0] == B * k:  # every grasp with k contacts: a reshape
        return v.reshape(B, k, *v.shape[1:])
    out = np.full((B, k, *v.shape[1:]), fill, v.dtype)
    out[rows, cols] = v
    return out


def stack(problems: list[GraspProblem]) -> Stacked:
    """The padded arrays of ``problems`` (any mix of contact models and sizes), in a few
    passes over the contacts."""
    B = len(problems)
    K = np.array([p.k for p in problems], np.int64)
    k = int(K.max())
    contacts = [c for p in problems for c in p.contacts]
    rows = np.repeat(np.arange(B), K)
    cols = np.arange(len(contacts)) - np.repeat(np.cumsum(K) - K, K)
    P = _padded(np.concatenate([c.position for c in contacts]).reshape(-1, 3), rows, cols, B, k)
    N = _padded(np.concatenate([c.normal for c in contacts]).reshape(-1, 3), rows, cols, B, k)
    T = _padded(np.concatenate([_NAN3 if c.tangent is None else c.tangent for c in contacts]
                               ).reshape(-1, 3), rows, cols, B, k, np.nan)
    MODEL = _padded(np.array([_CODE[c.model] for c in contacts], np.int64), rows, cols, B, k)
    live = _padded(np.ones(len(contacts), bool), rows, cols, B, k)
    sfce = live & (MODEL == cones.SFCE)
    MU = _padded(np.array([c.mu for c in contacts]), rows, cols, B, k)
    MT = _padded(np.array([c.mu_torsion or 1.0 for c in contacts]), rows, cols, B, k, 1.0)
    C = np.where(sfce, MU / MT, 0.0)
    size = np.where(live, _SIZES[MODEL], 0)
    OFF = np.zeros((B, k + 1), np.int64)
    np.cumsum(size, axis=1, out=OFF[:, 1:])
    TAU = np.where(sfce, OFF[:, :-1] + 3, np.iinfo(np.int64).max)
    TAU.sort(axis=1)  # row b: its SFCE contacts' x_tau indices first, in contact order
    E0 = np.zeros((B, int(OFF[:, -1].max())))
    normal = OFF[:, :-1] + np.where(MODEL == cones.FPC, 0, 2)
    # GraspProblem.weights' rule (1 on every normal force) on the padded arrays at once:
    # p.weights of 1,000 fresh problems costs 13 ms, the whole batch's solve about 25 ms
    E0[rows, normal[rows, cols]] = 1.0
    for b, p in enumerate(problems):
        if p.e0 is not None:
            E0[b] = 0.0
            E0[b, :p.e0.size] = p.e0
    F = np.concatenate([p.wrench for p in problems]).reshape(B, 6)
    return Stacked(P, N, T, F, E0, MODEL, MU, C, OFF, TAU, sfce.sum(axis=1), K)


def _kkt_arrays(st: Stacked, tol: float, max_iter: int, parallel: bool,
                problem: Callable[[int], GraspProblem]) -> tuple[np.ndarray, ...]:
    """maxdet-kkt on the stacked grasps in one compiled call; ``problem(b)``: grasp b as a
    GraspProblem (built only where a claim needs the Python check)."""
    B, n = st.P.shape[0], st.E0.shape[1]
    X, INFO = np.zeros((B, n)), np.zeros((B, kkt.INFO_SIZE))
    W, NU, BAD = np.zeros((B, 6)), np.zeros((B, 6)), np.zeros((B, 2), np.int64)
    CHK = np.empty((B, kclaims.CHECK_SIZE))
    run = solve_many_parallel if parallel else solve_many
    run(st.P, st.N, st.T, st.F, st.E0, st.MODEL, st.MU, st.C, st.OFF, st.TAU, st.NTAU, st.K,
        X, float(tol), int(max_iter), INFO, W, NU, BAD, CHK)
    codes = INFO[:, kkt.I_STATUS].astype(np.int64)
    codes[BAD[:, 0] != OK] = len(_NAMES) - 1
    status = _NAMES[codes]
    _judge(status, CHK, X, INFO, tol, problem)
    bad = status != "optimal"
    X[bad] = np.nan
    X[np.arange(n) >= st.n[:, None]] = np.nan  # the padding of smaller grasps
    obj = CHK[:, kclaims.I_PHI].copy()
    obj[bad] = np.inf
    return X, status, INFO[:, kkt.I_ITER].astype(np.int64), obj


def _judge(status: np.ndarray, CHK: np.ndarray, X: np.ndarray, INFO: np.ndarray, tol: float,
           problem: Callable[[int], GraspProblem]) -> None:
    """Each claim judged as GraspController.step judges it (``maxdet_kkt.judged``, in
    place): a claim whose compiled verdict holds, vectorized; every other one (and every
    unbounded one: its ray) through ``judged``; a refuted claim is ``failed``."""
    claims = np.isin(status, ("optimal", "infeasible", "unbounded"))  # (bad data: failed)
    settled = (status != "unbounded") & (CHK[:, kclaims.I_VERDICT] == kclaims.HOLDS)
    for b in np.flatnonzero(claims & ~settled):
        st, _ = judged(int(INFO[b, kkt.I_STATUS]), CHK[b], X[b], tol, partial(problem, int(b)))
        status[b] = str(st)


def _from_arrays(template: GraspProblem, P, N, T, F, b: int) -> GraspProblem:
    contacts = tuple(Contact.create(P[b, i], N[b, i], c.model, c.mu, c.mu_torsion,
                                    None if np.isnan(T[b, i, 0]) else T[b, i], index=i)
                     for i, c in enumerate(template.contacts))
    return GraspProblem(contacts, F[b], template.e0, f"{template.name} [{b}]")


def solve_batch(problems: Sequence[GraspProblem] | None = None, algorithm: str = "maxdet-kkt",
                *, positions: np.ndarray | None = None, normals: np.ndarray | None = None,
                wrenches: np.ndarray | None = None, tangents: np.ndarray | None = None,
                template: GraspProblem | None = None, tol: float = 1e-6,
                max_iter: int | None = None, parallel: bool = False) -> BatchResult:
    """Solve many grasps; see the module docstring.  Array input needs ``template``: a
    GraspProblem whose contact models, friction and weights the rows share."""
    tol, max_iter, _ = solve_limits(tol, max_iter, None, 1e-6, MaxDetKKT.default_max_iter)
    if problems is None:
        return _solve_arrays(algorithm, positions, normals, wrenches, tangents, template,
                             tol, max_iter, parallel)
    problems = list(problems)
    if not all(isinstance(p, GraspProblem) for p in problems):
        raise InvalidProblem("solve_batch: every problem must be a GraspProblem")
    B = len(problems)
    n_max = max((p.n for p in problems), default=0)
    X = np.full((B, n_max), np.nan)
    status = np.empty(B, dtype=object)
    iters, obj = np.zeros(B, np.int64), np.full(B, np.inf)
    if algorithm == "maxdet-kkt" and B:  # one compiled call for any mix of contacts
        X, status, iters, obj = _kkt_arrays(stack(problems), tol, max_iter, parallel,
                                            lambda b: problems[b])
        return BatchResult(X, status, iters, obj)
    solver = algorithms.get(algorithm)
    for i, p in enumerate(problems):
        r = solver.solve(p, tol=tol, max_iter=max_iter)
        status[i], iters[i], obj[i] = str(r.status), r.iterations, r.objective
        if r.x is not None:
            X[i, :p.n] = r.x
    return BatchResult(X, status, iters, obj)


def _solve_arrays(algorithm, positions, normals, wrenches, tangents, template, tol,
                  max_iter, parallel) -> BatchResult:
    if template is None or positions is None or normals is None or wrenches is None:
        raise InvalidProblem("solve_batch: give problems, or positions, normals, "
                             "wrenches and a template problem")
    if not isinstance(template, GraspProblem):
        raise InvalidProblem("solve_batch: template must be a GraspProblem")
    try:
        P, N, F = (kernel_ready(a) for a in (positions, normals, wrenches))
        T = np.full(P.shape, np.nan) if tangents is None else kernel_ready(tangents)
    except (TypeError, ValueError):
        raise InvalidProblem("solve_batch: positions, normals, wrenches and tangents must "
                             "be arrays of numbers") from None
    B, k = P.shape[0], template.k
    if P.shape != (B, k, 3) or N.shape != (B, k, 3) or T.shape != (B, k, 3) or (
            F.shape != (B, 6)):
        raise InvalidProblem(f"solve_batch: positions, normals and tangents must be "
                             f"(B, {k}, 3) and wrenches (B, 6), got {P.shape}, {N.shape}, "
                             f"{T.shape}, {F.shape}")
    if not np.isfinite(F).all():
        raise InvalidProblem("solve_batch: wrenches must be finite")
    if algorithm != "maxdet-kkt":
        raise InvalidProblem("solve_batch: array input is for maxdet-kkt; pass problems")
    fl = template.flat
    E0, MODEL, MU, C, OFF = (np.tile(a, (B, 1)) for a in (template.weights, fl.model, fl.mu,
                                                          fl.c, fl.off))
    TAU = np.tile(np.concatenate([fl.tau, np.zeros(k - fl.tau.size, np.int64)]), (B, 1))
    stacked = Stacked(P, N, T, F, E0, MODEL, MU, C, OFF, TAU, np.full(B, fl.tau.size),
                      np.full(B, k))
    X, st, it, obj = _kkt_arrays(stacked, tol, max_iter, parallel,
                                 lambda b: _from_arrays(template, P, N, T, F, b))
    return BatchResult(X, st, it, obj)
