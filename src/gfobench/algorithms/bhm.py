"""Buss-Hashimoto-Moore: the constrained gradient flow (12) in vec(Q) space with the full
projection P = I - B^T (B B^T)^-1 B, (B B^T) formed and factored on-line for every grasp.

Barriers (conventions.md section 4): ``barrier="logdet"`` (default, the [38] variant)
minimizes f(Q) = Tr(Wp Q) - log det Q over B vec(Q) = r, the max-det optimum; ``"inverse"``
(eq. (9)) minimizes Tr(Wp Q + Wi Q^-1), its own optimum (Wi = I unless given).

Discretization: q_{k+1} = q_k + a_k d_k with d_k = P vec(-grad f(Q_k)), the direction of (12),
and a_k a Barzilai-Borwein length (ABBmin: s.s / s.y, or the smallest recent s.y / y.y when
the two disagree), halved until Q_{k+1} > 0 (Cholesky) and the nonmonotone Armijo test
f_{k+1} <= max(last 30 f) (1 + 1e-12) - 1e-4 a_k ||P g||^2 holds (the 1e-12: log det of an
ill-conditioned Q is only known to ~1e-13 relative).  Started from a strictly feasible point:
``start`` projected onto G x = f_o if inside the cones, else the Liu-Li initial point.

Stopping, ``tol`` = target absolute suboptimality in f (= phi for the log-det barrier, since
Tr(Wp Q(x)) = e0^T x): Z = Q^-1 + mat(P g) (log det) or Q^-1 Wi Q^-1 + mat(P g) (inverse) is
dual feasible (Z - Wp in range(B^T)), so its duality gap bounds f - f*; stop when it is
<= tol.  Log det: gap <= d^2 / (2 (1 - d)) with d^2 = Tr(Q D Q D), D = mat(P g); inverse:
gap = ||R W^-1 (W Z W)^1/2 - R^-T W||_F^2 with Q = R^T R, W = Wi^1/2.  That bound is loose
when Q is ill-conditioned, so every 50 iterations and before giving up the exact reduced
Newton decrement (in x = x0 + V y) is also tried: f - f* <= -lambda - log(1 - lambda) for
log det, ~ lambda^2 / 2 for the inverse barrier.  Neither certificate changes the steps.
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.linalg.lapack import dpotrf, dpotrs

from gfobench.algorithms.base import Deadline, Option, RunOutput, Solver, Status, WarmStart
from gfobench.algorithms.bhm_structure import (
    VecStructure,
    balance_matrix,
    balance_rows,
    vec_structure,
)
from gfobench.algorithms.initial_point import initial_point
from gfobench.problems.problem import GraspProblem

Projection = Callable[[np.ndarray], np.ndarray]

BARRIERS = ("logdet", "inverse")
MEMORY = 30  # nonmonotone window
ARMIJO = 1e-4
TAU = 0.5  # ABBmin switch
BB_WINDOW = 5  # ABBmin: smallest short step of the last few
ROUNDING = 1e-12  # relative noise of log det at cond(Q) ~ 1e5 is ~ 1e-13
CERTIFY_EVERY = 50

def full_projection(B1: sp.csr_matrix, B2: sp.csr_matrix) -> Projection:
    """v -> P v with P = I - B^T (B B^T)^-1 B, B = [B1; B2], B B^T formed and factored here."""
    B = sp.vstack((B1, B2), format="csr")
    BT = B.T.tocsr()
    L, info = dpotrf((B @ BT).toarray(), lower=1, clean=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"B B^T is not positive definite (potrf info {info})")

    def project(v: np.ndarray) -> np.ndarray:
        z, _ = dpotrs(L, B @ v, lower=1)
        return v - BT @ z

    return project


@dataclass
class FlowResult:
    status: str
    q: np.ndarray
    value: float
    iterations: int
    gap: float  # the suboptimality estimate at the end
    message: str = ""
    iterates: list[tuple[float, np.ndarray]] = field(default_factory=list)


def _evaluate(q: np.ndarray, wp: np.ndarray, l0: int, Wi: np.ndarray | None):
    """f(Q), vec(grad f), the Cholesky factor R (Q = R^T R) and Q^-1; f = inf outside Q > 0.
    Wi None: the log-det barrier."""
    Q = q.reshape(l0, l0)
    R, info = dpotrf(Q, lower=0, clean=1)
    d = np.diagonal(R)
    if info != 0 or np.any(d <= 0):
        return math.inf, None, None, None
    Qi, info = dpotrs(R, np.eye(l0), lower=0)  # (dpotri is ~1000x slower with threaded BLAS)
    if info != 0:
        return math.inf, None, None, None
    Qi = 0.5 * (Qi + Qi.T)
    if Wi is None:
        return float(wp @ q) - 2.0 * float(np.log(d).sum()), wp - Qi.reshape(-1), R, Qi
    QiWQi = Qi @ Wi @ Qi
    return float(wp @ q) + float(np.sum(Wi * Qi)), wp - QiWQi.reshape(-1), R, Qi


def logdet_gap(q: np.ndarray, pg: np.ndarray, l0: int) -> float:
    """A bound on f(Q) - f* (log-det barrier) from the dual point Z = Q^-1 + mat(P g).

    Z - Wp is in range(B^T), so the duality gap is sum(t - log(1 + t)) over the eigenvalues
    t of Q^1/2 mat(Pg) Q^1/2; with delta^2 = Tr(Q D Q D) >= max t^2 that is
    <= delta^2 / (2 (1 - delta)) for delta < 1.
    """
    Q, D = q.reshape(l0, l0), pg.reshape(l0, l0)
    QD = Q @ D
    d2 = max(float(np.sum(QD * QD.T)), 0.0)
    d = math.sqrt(d2)
    return d2 / (2.0 * (1.0 - d)) if d < 1.0 else math.inf


def inverse_gap(R: np.ndarray, Qi: np.ndarray, pg: np.ndarray, Wh: np.ndarray | None,
                Wh_inv: np.ndarray | None) -> float:
    """The duality gap of the inverse barrier at the dual point Z = Q^-1 Wi Q^-1 + mat(P g):
    Tr(Z Q) + Tr(Wi Q^-1) - 2 Tr((W Z W)^1/2) = ||R W^-1 C - R^-T W||_F^2 with W = Wi^1/2,
    C = (W Z W)^1/2 and Q = R^T R (a sum of squares: no cancellation); inf if Z is not > 0.
    """
    l0 = R.shape[0]
    W = np.eye(l0) if Wh is None else Wh
    Z = (Qi @ W @ W @ Qi) + pg.reshape(l0, l0)
    Z = W @ (0.5 * (Z + Z.T)) @ W
    mu, U = np.linalg.eigh(Z)
    if mu[0] <= 0:
        return math.inf
    C = (U * np.sqrt(mu)) @ U.T
    if Wh_inv is not None:
        C = Wh_inv @ C
    F = R @ (C - Qi @ W)  # R^-T = R Q^-1
    return float(np.sum(F * F))


def newton_gap(st: VecStructure, V: np.ndarray, e0: np.ndarray, Wi: np.ndarray | None
               ) -> Callable[[np.ndarray], float]:
    """The exact reduced Newton decrement as a final certificate (not used for steps).

    In y (x = x0 + V y): lambda^2 = g_y^T H_y^-1 g_y with the x-gradient and Hessian of
    f(Q(x)); f - f* <= -lambda - log(1 - lambda) for the self-concordant log-det barrier,
    ~ lambda^2 / 2 (the quadratic model) for the inverse barrier.
    """
    E = st.basis

    def gap(Qi: np.ndarray) -> float:
        if V.shape[1] == 0:
            return 0.0
        if Wi is None:
            A = Qi @ E  # Qi E_i
            g = e0 - np.einsum("iab,ba->i", E, Qi)
            H = np.einsum("iab,jba->ij", A, A)
        else:
            K = Qi @ Wi @ Qi
            g = e0 - np.einsum("iab,ba->i", E, K)
            T = np.einsum("iab,jba->ij", K @ E, Qi @ E)
            H = T + T.T
        gy, Hy = V.T @ g, V.T @ H @ V
        try:
            c = sla.cho_factor(Hy, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            return math.inf
        lam2 = max(float(gy @ sla.cho_solve(c, gy, check_finite=False)), 0.0)
        if Wi is not None:
            return 0.5 * lam2
        lam = math.sqrt(lam2)
        return -lam - math.log1p(-lam) if lam < 0.68 else math.inf

    return gap


def bhm_flow(
    q0: np.ndarray,
    wp: np.ndarray,
    project: Projection,
    *,
    l0: int,
    read_x: Callable[[np.ndarray], np.ndarray],
    Wi: np.ndarray | None,
    tol: float,
    max_iter: int,
    deadline: Deadline,
    t_start: float,
    certify: Callable[[np.ndarray], float] | None = None,
) -> FlowResult:
    """The discretized flow (12) from a strictly feasible vec(Q0); Wi None: log-det barrier.

    The cheap dual certificate is checked every iteration; ``certify(Q^-1)``, a tighter one,
    every CERTIFY_EVERY iterations and before giving up.
    """
    Wh = Wh_inv = None
    if Wi is not None and not np.array_equal(Wi, np.eye(l0)):
        w, U = np.linalg.eigh(0.5 * (Wi + Wi.T))
        Wh, Wh_inv = (U * np.sqrt(w)) @ U.T, (U / np.sqrt(w)) @ U.T

    q = np.array(q0, float)
    f, g, R, Qi = _evaluate(q, wp, l0, Wi)
    if g is None:
        return FlowResult("failed", q, f, 0, math.inf, "start point is not inside the cones")
    pg = project(g)
    qi = float(np.linalg.norm(Qi))  # >= lambda_max(Q^-1)
    hess = qi**2 if Wi is None else 2.0 * qi**3 * float(np.linalg.norm(Wi, 2))
    alpha = 1.0 / max(hess, 1e-300)  # 1 / (a bound on the Hessian): a safe first step
    a_lo, a_hi = alpha * 1e-10, alpha * 1e10
    history = [f]
    short: list[float] = []
    iterates = [(time.perf_counter() - t_start, read_x(q))]
    gap = math.inf
    for k in range(max_iter + 1):
        gap = logdet_gap(q, pg, l0) if Wi is None else inverse_gap(R, Qi, pg, Wh, Wh_inv)
        if gap <= tol:
            return FlowResult("optimal", q, f, k, gap, f"duality gap {gap:.1e}", iterates)
        if certify is not None and (k == max_iter or (k > 0 and k % CERTIFY_EVERY == 0)):
            gap = min(gap, certify(Qi))
            if gap <= tol:
                return FlowResult("optimal", q, f, k, gap, f"Newton decrement gap {gap:.1e}",
                                  iterates)
        if k == max_iter:
            break
        if deadline.passed():
            return FlowResult("time_limit", q, f, k, gap, "deadline passed", iterates)
        pg2 = float(pg @ pg)
        f_ref = max(history[-MEMORY:])
        f_ref += ROUNDING * abs(f_ref)  # f is only known to rounding: don't stall there
        a = alpha
        while True:
            q_new = q - a * pg
            f_new, g_new, R_new, Qi_new = _evaluate(q_new, wp, l0, Wi)
            if g_new is not None and f_new <= f_ref - ARMIJO * a * pg2:
                break
            a *= 0.5
            if a * math.sqrt(pg2) <= 1e-15 * math.sqrt(float(q @ q)):
                if certify is not None:
                    gap = min(gap, certify(Qi))
                status = "optimal" if gap <= tol else "failed"
                return FlowResult(status, q, f, k, gap,
                                  f"line search stalled at duality gap {gap:.1e}", iterates)
        pg_new = project(g_new)
        s = -a * pg
        yv = pg_new - pg
        sy = float(s @ yv)
        if sy > 0:  # ABBmin: the short BB step when the two BB lengths disagree
            bb1, bb2 = float(s @ s) / sy, sy / float(yv @ yv)
            short.append(bb2)
            alpha = min(short[-BB_WINDOW:]) if bb2 < TAU * bb1 else bb1
            alpha = min(max(alpha, a_lo), a_hi)
        else:
            alpha = a_hi
        q, f, pg, R, Qi = q_new, f_new, pg_new, R_new, Qi_new
        history.append(f)
        iterates.append((time.perf_counter() - t_start, read_x(q)))
    return FlowResult("max_iter", q, f, max_iter, gap,
                      f"duality gap {gap:.1e} > tol after {max_iter} iterations", iterates)


class BHM(Solver):
    name = "bhm"
    description = "Buss-Hashimoto-Moore gradient flow (12), full projection formed on-line"
    stopping = ("duality gap of the dual point Z (every iteration) or the reduced Newton "
                "decrement (every 50 iterations) <= tol, in the barrier's own objective; "
                "max_iter flow steps.")
    variant = ("log-det barrier (the [38] variant, max-det optimum); flow (12), BB step with "
               "nonmonotone search (gfobench's); full projection on-line; start: Liu-Li "
               "initial point; stop: duality gap <= tol")
    warm_start = WarmStart.PROJECTED
    default_tol = 1e-11
    default_max_iter = 5000
    max_contacts = 12  # (B B^T) has ~ (3k)^2 rows: factoring it is O(k^6)
    OPTIONS = (
        Option("barrier", str, "logdet", "logdet: Tr(Wp Q) - log det Q (max-det optimum); "
               "inverse: Tr(Wp Q + Wi Q^-1) (eq. (9), its own optimum)", choices=BARRIERS),
        Option("Wi", np.ndarray, None, "the inverse barrier's weight (None: I)", nullable=True),
    )

    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        self.barrier = self.options["barrier"]
        self.Wi = self.options["Wi"]
        self.maxdet = self.barrier == "logdet"  # the inverse barrier has its own optimum

    def setup(self, problem: GraspProblem) -> Any:
        return self.cached_offline(problem, lambda p: vec_structure(p.lmi))

    def structure_of(self, offline: Any) -> VecStructure:
        return offline

    def projection(self, problem: GraspProblem, offline: Any, B2: sp.csr_matrix) -> Projection:
        """On-line: the full projection, (B B^T) from the whole B of this grasp."""
        return full_projection(offline.B1, B2)

    def run(
        self,
        problem: GraspProblem,
        offline: Any,
        *,
        start: np.ndarray | None,
        tol: float,
        max_iter: int,
        deadline: Deadline,
    ) -> RunOutput:
        t_start = time.perf_counter()
        st = self.structure_of(offline)
        init = initial_point(problem, start, deadline=deadline)
        if init.status != Status.OPTIMAL or init.x is None:
            return RunOutput(init.status, message=f"initial point ({init.method}): "
                             f"{init.message}", iterations=init.iterations)
        Wi = None
        if self.barrier == "inverse":
            Wi = np.eye(st.l0) if self.Wi is None else self.Wi
            if Wi.shape != (st.l0, st.l0):
                raise ValueError(f"Wi must be {st.l0} x {st.l0}, got {Wi.shape}")
        G, _ = balance_rows(problem)
        project = self.projection(problem, offline, balance_matrix(st, G))  # on-line
        res = bhm_flow(st.vec_Q(init.x), st.wp(problem.weights), project, l0=st.l0,
                       read_x=st.read_x, Wi=Wi, tol=tol, max_iter=max_iter,
                       deadline=deadline, t_start=t_start,
                       certify=newton_gap(st, problem.V, problem.weights, Wi))
        x = st.read_x(res.q)
        return RunOutput(
            status=Status(res.status),
            x=x,
            y=problem.V.T @ (x - problem.x0),
            message=f"{res.message}; start: {init.method}",
            iterations=res.iterations,
            own_objective=res.value,
            iterates=res.iterates if self.options["record"] else [],
        )
