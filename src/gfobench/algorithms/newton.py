"""Damped Newton on the self-concordant max-det objective (eq. (15)) and the HTL phase I
(eqs. (18)-(20)), both on the null-space form x = x0 + V y.

The Hessian of -log det Q(x) is block diagonal in x (one n_i x n_i block per contact), so
the y-space Hessian is V^T H_x V: exact Newton steps at the cost of a few tiny batched ops.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from gfobench.algorithms.barrier import logdet, logdet_derivs
from gfobench.algorithms.base import Deadline
from gfobench.problems.grasp import BlockLMI

ALPHA, BETA = 0.01, 0.5  # backtracking (Boyd & Vandenberghe, Alg. 9.2)


def newton_step(value, f: float, lam2: float) -> tuple[float | None, float]:
    """Step length along a Newton direction with decrement^2 ``lam2``: the full step if it
    decreases enough, else the damped step 1 / (1 + lambda) that self-concordance
    guarantees (Boyd & Vandenberghe 9.6.3), then backtracking if round-off defeats it.
    ``value(s)`` is the objective at step s (inf outside the domain).  (None, f) if no
    step decreases the objective."""
    fn = value(1.0)
    if fn <= f - ALPHA * lam2:
        return 1.0, fn
    s = 1.0 / (1.0 + math.sqrt(lam2))
    while s >= 1e-14:
        fn = value(s)
        if fn <= f - ALPHA * s * lam2:
            return s, fn
        s *= BETA
    return None, f


@dataclass
class NewtonOutput:
    status: str  # optimal | max_iter | time_limit | failed | infeasible
    y: np.ndarray
    x: np.ndarray
    iterations: int
    value: float
    message: str = ""
    iterates: list[tuple[float, np.ndarray]] = field(default_factory=list)


def maxdet_newton(
    lmi: BlockLMI,
    x0: np.ndarray,
    V: np.ndarray,
    w: np.ndarray,
    y0: np.ndarray,
    *,
    tol: float,
    max_iter: int,
    deadline: Deadline,
    t_start: float | None = None,
    record: bool = True,
) -> NewtonOutput:
    """min_y phi = w^T x - log det Q(x), x = x0 + V y, from a strictly feasible y0.

    Stops when the Newton decrement satisfies lambda^2 / 2 <= tol: for a self-concordant
    objective that bounds phi(y) - phi* (to first order), so ``tol`` is the phi accuracy.
    """
    t_start = time.perf_counter() if t_start is None else t_start
    y = np.array(y0, dtype=float)
    x = x0 + V @ y
    f = float(w @ x) - logdet(lmi, x)
    iterates = [(time.perf_counter() - t_start, x.copy())] if record else []
    if not math.isfinite(f):
        return NewtonOutput("failed", y, x, 0, f, "start is not strictly feasible", iterates)
    for k in range(max_iter + 1):
        g, H, _ = logdet_derivs(lmi, x)
        gy = V.T @ (w + g)
        Hy = V.T @ H @ V
        try:
            dy = -np.linalg.solve(Hy, gy)
        except np.linalg.LinAlgError:
            return NewtonOutput("failed", y, x, k, f, "singular Newton system", iterates)
        lam2 = float(-gy @ dy)
        if not lam2 >= 0:  # also catches NaN
            return NewtonOutput("failed", y, x, k, f, "Hessian not positive definite", iterates)
        if lam2 / 2 <= tol:
            return NewtonOutput("optimal", y, x, k, f, f"Newton decrement^2/2 = {lam2/2:.2e}",
                                iterates)
        if k == max_iter:
            break
        if deadline.passed():
            return NewtonOutput("time_limit", y, x, k, f, "time limit reached", iterates)
        dx = V @ dy
        s, fn = newton_step(lambda a, x=x, dx=dx: float(w @ (x + a * dx)) - logdet(lmi, x + a * dx),
                            f, lam2)
        if s is None:
            # at the limit of float precision the decrement is ~0: accept the point
            status = "optimal" if lam2 < 1e-10 * max(1.0, abs(f)) else "failed"
            return NewtonOutput(status, y, x, k, f, "line search stalled", iterates)
        xn = x + s * dx
        y = y + s * dy
        x, f = xn, fn
        if record:
            iterates.append((time.perf_counter() - t_start, x.copy()))
    return NewtonOutput("max_iter", y, x, max_iter, f, f"no convergence in {max_iter} steps",
                        iterates)


@dataclass
class Phase1Output:
    status: str  # optimal (t < 0 reached) | infeasible | max_iter | time_limit | failed
    y: np.ndarray
    t: float
    iterations: int
    message: str = ""
    path: list[tuple[np.ndarray, float]] = field(default_factory=list)  # (y_k, t_k)


def htl_phase1(
    lmi: BlockLMI,
    x0: np.ndarray,
    V: np.ndarray,
    *,
    max_iter: int = 200,
    deadline: Deadline | None = None,
    mu: float = 10.0,
) -> Phase1Output:
    """min t s.t. Q(x0 + V y) + t I >= 0 (eqs. (18)-(20)) by a barrier method, from
    z = (0, ..., 0, t0) with t0 > -lambda_min(G~0); stops as soon as t < 0.

    Infeasible (optimal t >= 0) when a centred point certifies t* >= t - l0 / tau >= 0.
    The caller must rule out the singular configuration first (the rank test): there the
    Newton system of this problem is singular.
    """
    deadline = deadline or Deadline(None)
    m, l0 = V.shape[1], lmi.n
    lam0 = lmi.min_eig(x0)
    scale = max(abs(lam0), float(np.linalg.norm(x0)) / math.sqrt(max(l0, 1)), 1e-9)
    y = np.zeros(m)
    if lam0 > 0:  # any t0 in (-lam0, 0) is already negative
        return Phase1Output("optimal", y, -lam0, 0, "G~0 > 0", [(y.copy(), -lam0)])
    t = -lam0 + 0.1 * scale
    x = x0.copy()
    g, H, ex = logdet_derivs(lmi, x, shift=t)
    assert ex is not None
    tau = -ex[l0]  # tr(F^-1): the start is then on the central path's t-gradient condition
    path = [(y.copy(), t)]

    def neg_logdet(a: float, dx: np.ndarray, dt: float) -> float:
        return -logdet(lmi, x + a * dx, shift=t + a * dt)  # noqa: B023 (x, t: the current point)

    ld = logdet(lmi, x, shift=t)
    it = 0
    while it < max_iter:
        if deadline.passed():
            return Phase1Output("time_limit", y, t, it, "time limit reached", path)
        g, H, ex = logdet_derivs(lmi, x, shift=t)
        assert ex is not None
        Hz = np.empty((m + 1, m + 1))
        Hz[:m, :m] = V.T @ H @ V
        Hz[:m, m] = Hz[m, :m] = V.T @ ex[:l0]
        Hz[m, m] = ex[l0 + 1]
        gy = V.T @ g
        while True:  # the derivatives do not depend on tau: raise it without new ones
            gz = np.append(gy, tau + ex[l0])
            try:
                dz = -np.linalg.solve(Hz, gz)
            except np.linalg.LinAlgError:
                return Phase1Output("failed", y, t, it, "singular phase-I Newton system", path)
            lam2 = float(-gz @ dz)
            if not lam2 >= 0:
                return Phase1Output("failed", y, t, it, "phase-I Hessian not positive definite",
                                    path)
            if lam2 / 2 > 0.05:  # far from the central path: a Newton step first
                break
            gap = l0 / tau  # t* >= t - gap on the central path
            if t - gap >= 0 or (gap < 1e-10 * scale and t > -1e-10 * scale):
                if lam2 / 2 <= 1e-9:  # centred accurately enough to certify
                    return Phase1Output("infeasible", y, t, it,
                                        f"phase I optimum t* >= {t - gap:.3e} >= 0", path)
                break
            tau *= mu
        dx, dt = V @ dz[:m], float(dz[m])
        s, fn = newton_step(
            lambda a, dx=dx, dt=dt, tau=tau, t=t: tau * (t + a * dt) + neg_logdet(a, dx, dt),
            tau * t - ld, lam2)
        if s is None:
            return Phase1Output("failed", y, t, it, "phase-I line search stalled", path)
        y = y + s * dz[:m]
        x, t = x + s * dx, t + s * dt
        ld = tau * t - fn
        it += 1
        path.append((y.copy(), t))
        if t < 0:
            return Phase1Output("optimal", y, t, it, f"t = {t:.3e} < 0", path)
    return Phase1Output("max_iter", y, t, it, f"t = {t:.3e} after {it} steps", path)
