"""The max-det problem through cvxpy: ``min e0^T x - sum_i log det Q_i(x_i)`` s.t. ``G x = f_o``.

This is the x-form of HTL's eq. (15) (conventions.md section 4), written as a careful cvxpy
user would: one ``cp.log_det`` per LMI block (``cp.log`` for a frictionless contact), the blocks
built from the constant basis ``problem.lmi`` (which depends only on the contact models and
mu), and ``G``, ``f_o`` and ``e0`` as cvxpy Parameters.  The problem is built and compiled
(DPP canonicalization, ``get_problem_data``) once per ``problem.model_key`` in ``setup``; a new
grasp only sets the Parameters and calls ``solve``.  ``start`` is ignored (neither solver is
warm-started; every solve is cold so results do not depend on the order of the problems).

Tolerance mapping (``tol`` is the target absolute suboptimality in phi):

- Clarabel stops when ``gap_abs < tol_gap_abs`` *or* ``gap_rel < tol_gap_rel`` (with primal
  and dual residuals below ``tol_feas``).  We set ``tol_gap_abs = tol`` and
  ``tol_gap_rel = tol / 100`` (so the relative rule only stops early once |phi| > 100) and
  ``tol_feas = clip(tol, 1e-12, 1e-8)``; ``max_iter`` and the deadline pass through.
- SCS stops when its residuals and gap are below ``eps_abs + eps_rel * scale``: we set
  ``eps_abs = min(tol, 1e-7)`` (SCS has one tolerance for residuals and gap; the cap keeps
  the balance residual within the harness's 1e-6 at every setting), ``eps_rel = eps_abs / 100``,
  ``max_iters = max_iter``, the deadline as ``time_limit_secs``.  SCS is first order: its
  default ``tol`` is 1e-6.

Status mapping: cvxpy ``optimal``/``optimal_inaccurate`` -> ``optimal`` (the harness verifies
the point independently), unless the iteration or time limit was reached (``max_iter`` /
``time_limit``); ``infeasible``/``infeasible_inaccurate`` -> ``infeasible``; anything else
(unbounded, solver error) -> ``failed``.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import ClassVar

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from gfobench.algorithms.base import Deadline, RunOutput, Solver
from gfobench.problems.grasp import BlockLMI
from gfobench.problems.problem import GraspProblem

CACHE_SIZE = 64  # compiled problems kept per solver instance (one per contact-model list)


def lmi_blocks(lmi: BlockLMI, x: cp.Expression) -> list[tuple[int, cp.Expression]]:
    """``(contact, Q_i(x_i))`` for every contact, Q_i as an affine s x s cvxpy expression."""
    n = lmi.n
    out = []
    for g in lmi.groups:
        for c, idx, E in zip(g.contacts, g.idx, g.E, strict=True):
            M = np.zeros((g.s * g.s, n))  # vec(Q_i) = M x (column-major vec)
            for a in range(g.s):
                M[:, idx[a]] += E[a].ravel(order="F")
            out.append((int(c), cp.reshape(sp.csr_matrix(M) @ x, (g.s, g.s), order="F")))
    out.sort(key=lambda t: t[0])
    return out


def log_det_Q(lmi: BlockLMI, x: cp.Variable) -> cp.Expression:
    """sum_i log det Q_i(x_i): Q is block diagonal, so log det Q splits over the blocks."""
    terms = []
    for c, Qi in lmi_blocks(lmi, x):
        o = lmi.offsets[c]
        terms.append(cp.log(x[o]) if lmi.sizes[c] == 1 else cp.log_det(Qi))
    return cp.sum(cp.hstack(terms))


@dataclass(eq=False)
class MaxdetModel:
    """The cvxpy max-det problem of one contact-model list, re-solved with new Parameters."""

    problem: cp.Problem
    x: cp.Variable
    G: cp.Parameter
    f_o: cp.Parameter
    e0: cp.Parameter

    def assign(self, problem: GraspProblem) -> None:
        self.G.value = problem.G
        self.f_o.value = problem.wrench
        self.e0.value = problem.weights


def build_maxdet(lmi: BlockLMI) -> MaxdetModel:
    """min e0^T x - log det Q(x) s.t. G x = f_o with G, f_o, e0 as Parameters (DPP)."""
    n = lmi.n
    x = cp.Variable(n, name="x")
    G = cp.Parameter((6, n), name="G")
    f_o = cp.Parameter(6, name="f_o")
    e0 = cp.Parameter(n, name="e0")
    prob = cp.Problem(cp.Minimize(e0 @ x - log_det_Q(lmi, x)), [G @ x == f_o])
    return MaxdetModel(prob, x, G, f_o, e0)


def _remaining(deadline: Deadline) -> float | None:
    if deadline.t_end == math.inf:
        return None
    return max(deadline.t_end - time.perf_counter(), 1e-3)


def _status(status: str, iterations: int, max_iter: int, deadline: Deadline) -> str:
    if status == cp.OPTIMAL:
        return "optimal"
    if status in (cp.OPTIMAL_INACCURATE, cp.USER_LIMIT):
        if deadline.passed():
            return "time_limit"
        if status == cp.USER_LIMIT or iterations >= max_iter:
            return "max_iter"
        return "optimal"
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return "infeasible"
    return "failed"


class _CvxpyMaxdet(Solver):
    """Shared setup/run; subclasses name the cvxpy solver and map ``tol`` onto its options."""

    solver: ClassVar[str]
    maxdet = True
    strict = True

    offline_cache_size = CACHE_SIZE

    def solver_options(self, tol: float, max_iter: int, time_limit: float | None) -> dict:
        raise NotImplementedError

    def setup(self, problem: GraspProblem) -> MaxdetModel:
        return self.cached_offline(problem, self.build)

    def build(self, problem: GraspProblem) -> MaxdetModel:
        model = build_maxdet(problem.lmi)
        model.assign(problem)  # DPP compilation needs values; run() sets them again
        model.problem.get_problem_data(self.solver)
        return model

    def run(self, problem, offline, *, start, tol, max_iter, deadline) -> RunOutput:
        model: MaxdetModel = offline
        model.assign(problem)
        opts = self.solver_options(tol, max_iter, _remaining(deadline))
        try:
            with warnings.catch_warnings():  # "may be inaccurate": the status says so
                warnings.simplefilter("ignore", UserWarning)
                model.problem.solve(solver=self.solver, warm_start=False, **opts)
        except cp.error.SolverError as exc:
            if not problem.balance_feasible:  # Clarabel gives up on inconsistent G x = f_o
                return RunOutput("infeasible", message=f"{self.solver} failed; G x = f_o has "
                                 "no solution (least-squares residual > 0)")
            return RunOutput("failed", message=f"{self.solver}: {exc}")
        stats = model.problem.solver_stats
        iterations = int(stats.num_iters or 0) if stats is not None else 0
        status = _status(model.problem.status, iterations, max_iter, deadline)
        x = model.x.value
        if status == "infeasible" or x is None or not np.all(np.isfinite(x)):
            x = None
        value = model.problem.value
        own = float(value) if x is not None and value is not None else None
        return RunOutput(status, x=None if x is None else np.array(x, float),
                         message=f"cvxpy/{self.solver}: {model.problem.status}",
                         iterations=iterations, own_objective=own)


class CvxpyClarabel(_CvxpyMaxdet):
    name = "cvxpy-clarabel"
    description = "max-det problem via cvxpy log_det (Parameters, built once) solved by Clarabel"
    solver = cp.CLARABEL
    default_max_iter = 200
    stopping = ("Stopping: Clarabel tol_gap_abs = tol, tol_gap_rel = tol/100, "
                "tol_feas = clip(tol, 1e-12, 1e-8); max_iter and time limit pass through.")

    def solver_options(self, tol, max_iter, time_limit):
        opts = {"tol_gap_abs": tol, "tol_gap_rel": tol / 100,
                "tol_feas": min(max(tol, 1e-12), 1e-8), "max_iter": max_iter}
        if time_limit is not None:
            opts["time_limit"] = time_limit
        return opts


class CvxpySCS(_CvxpyMaxdet):
    name = "cvxpy-scs"
    description = "max-det problem via cvxpy log_det (Parameters, built once) solved by SCS"
    solver = cp.SCS
    default_tol = 1e-6
    default_max_iter = 100_000
    stopping = ("Stopping: SCS eps_abs = min(tol, 1e-7), eps_rel = eps_abs/100 (one tolerance for "
                "residuals and gap); max_iters = max_iter, time_limit_secs from the deadline.")

    def solver_options(self, tol, max_iter, time_limit):
        eps = min(tol, 1e-7)
        opts = {"eps_abs": eps, "eps_rel": eps / 100, "max_iters": max_iter}
        if time_limit is not None:
            opts["time_limit_secs"] = time_limit
        return opts


def _block_weights(Wi: np.ndarray | None, lmi: BlockLMI) -> list[np.ndarray]:
    """The diagonal blocks of Wi: Q^{-1} is block diagonal, so only they enter tr(Wi Q^-1)."""
    n = lmi.n
    W = np.eye(n) if Wi is None else np.asarray(Wi, float)
    if W.shape != (n, n):
        raise ValueError(f"Wi must be {n} x {n}, got shape {W.shape}")
    W = 0.5 * (W + W.T)
    return [W[o : o + s, o : o + s] for o, s in zip(lmi.offsets, lmi.sizes, strict=True)]


def tr_inv_value(problem: GraspProblem, x: np.ndarray, Wi: np.ndarray | None = None) -> float:
    """e0^T x + tr(Wi Q(x)^{-1}) (eq. (9) with Tr(Wp Q) = e0^T x); inf outside the open cone."""
    lmi = problem.lmi
    total = float(problem.weights @ x)
    Q = problem.Q(x)
    for Wc, o, s in zip(_block_weights(Wi, lmi), lmi.offsets, lmi.sizes, strict=True):
        Qc = Q[o : o + s, o : o + s]
        try:
            L = np.linalg.cholesky(Qc)
        except np.linalg.LinAlgError:
            return math.inf
        total += float(np.trace(Wc @ np.linalg.solve(L.T, np.linalg.solve(L, np.eye(s)))))
    return total


def tr_inv_reference(
    problem: GraspProblem, Wi: np.ndarray | None = None, *, tol: float = 1e-10
) -> tuple[np.ndarray | None, float]:
    """The BHM inverse-barrier optimum: min e0^T x + tr(Wi Q(x)^{-1}) s.t. G x = f_o.

    Solved by Clarabel through cvxpy ``matrix_frac`` (tr(L^T Q_i^{-1} L) = tr(Wi_i Q_i^{-1})
    with Wi_i = L L^T per diagonal block; Wi = I by default, must be PSD).  Returns
    ``(x, value)`` with value recomputed from x in numpy, or ``(None, inf)`` when the solve
    does not end optimal (e.g. the grasp cannot hold its wrench).
    """
    lmi = problem.lmi
    x = cp.Variable(problem.n, name="x")
    terms = []
    blocks = lmi_blocks(lmi, x)
    for (c, Qc), Wc in zip(blocks, _block_weights(Wi, lmi), strict=True):
        w, U = np.linalg.eigh(Wc)
        if w.min() < -1e-12 * max(1.0, abs(w).max()):
            raise ValueError(f"Wi is not positive semidefinite on the block of contact {c}")
        L = U * np.sqrt(np.clip(w, 0.0, None))
        if lmi.sizes[c] == 1:
            terms.append(float(L[0, 0] ** 2) * cp.inv_pos(x[lmi.offsets[c]]))
        else:
            terms.append(cp.matrix_frac(L, Qc))
    prob = cp.Problem(cp.Minimize(problem.weights @ x + cp.sum(cp.hstack(terms))),
                      [problem.G @ x == problem.wrench])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL, tol_gap_abs=tol, tol_gap_rel=tol,
                       tol_feas=min(max(tol, 1e-12), 1e-8), max_iter=500)
    except cp.error.SolverError:
        return None, math.inf
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or x.value is None:
        return None, math.inf
    xv = np.array(x.value, float)
    return _newton_polish(problem, xv, Wi)


def _newton_polish(
    problem: GraspProblem, x: np.ndarray, Wi: np.ndarray | None, max_iter: int = 20
) -> tuple[np.ndarray, float]:
    """Damped Newton steps on f(x0 + V y) = e0^T x + tr(Wi Q^-1) from the conic solution:
    the conic solver leaves ~1e-6 relative in the forces, Newton takes them to round-off.

    Blockwise: df/dx_a = e0_a - tr(M E_a), d2f/dx_a dx_b = 2 tr(M E_a Q^-1 E_b) with
    M = Q^-1 Wi Q^-1 on each block.
    """
    lmi, V = problem.lmi, problem.V
    Wb = _block_weights(Wi, lmi)
    f = tr_inv_value(problem, x, Wi)
    for _ in range(max_iter):
        if V.shape[1] == 0 or not math.isfinite(f):
            break
        g = problem.weights.copy()
        H = np.zeros((problem.n, problem.n))
        for grp, Qg in zip(lmi.groups, lmi.blocks(x), strict=True):
            Qi = np.linalg.inv(Qg)
            W = np.stack([Wb[c] for c in grp.contacts])
            M = Qi @ W @ Qi
            ME = np.einsum("ckl,calm->cakm", M, grp.E)  # M E_a
            QE = np.einsum("ckl,calm->cakm", Qi, grp.E)  # Q^-1 E_b
            g_blk = np.einsum("cakk->ca", ME)
            H_blk = 2 * np.einsum("cakl,cblk->cab", ME, QE)
            np.subtract.at(g, grp.idx, g_blk)
            H[grp.idx[:, :, None], grp.idx[:, None, :]] += H_blk
        gy, Hy = V.T @ g, V.T @ H @ V
        dy = -np.linalg.solve(Hy, gy)
        dec = -float(gy @ dy)  # Newton decrement squared
        if dec <= 1e-22 * max(1.0, abs(f)):
            break
        t, dx = 1.0, V @ dy
        while t > 1e-8:
            f_new = tr_inv_value(problem, x + t * dx, Wi)
            if f_new <= f - 0.25 * t * dec:
                break
            t *= 0.5
        else:
            break
        x, f = x + t * dx, f_new
    return x, f
