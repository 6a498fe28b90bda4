"""Algorithm 1 (Liu & Li): ascent on the minimal eigenvalue of Q~(y) = Q(x0 + V y)
(Theorem 1) to a strictly feasible point; it works where the HTL phase I is singular."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gfobench.algorithms.base import Deadline
from gfobench.problems.grasp import BlockLMI


@dataclass
class GradientOutput:
    status: str  # optimal (lambda_min > 0) | failed (||dy|| < delta) | max_iter
    y: np.ndarray
    lam: float
    iterations: int
    message: str = ""
    path: list[tuple[np.ndarray, float]] = field(default_factory=list)  # (y_k, lambda_k)


def _min_eig(lmi: BlockLMI, x: np.ndarray, V: np.ndarray, eps_rel: float | None):
    """lambda_min(Q(x)) and the gradients w^T G~j w of its eigenvectors: of the first block's
    (eps_rel None: Theorem 1 as printed) or of every eigenvalue within eps_rel |lambda_min|
    of the minimum."""
    eig = [(grp, *np.linalg.eigh(Qg)) for grp, Qg in zip(lmi.groups, lmi.blocks(x),
                                                           strict=True)]
    lam = min(float(w.min()) for _, w, _ in eig)
    eps = None if eps_rel is None else eps_rel * abs(lam)
    grads = []
    for grp, w, U in eig:
        if eps is None:
            c = np.nonzero(w[:, 0] == lam)[0][:1]
            j = np.zeros(c.size, dtype=int)
        else:
            c, j = np.nonzero(w <= lam + eps)
        if c.size:
            om = U[c, :, j]  # (p, s) unit eigenvectors
            d = np.einsum("pk,pakl,pl->pa", om, grp.E[c], om)  # w^T G_q w per component q
            grads.append(np.einsum("pam,pa->pm", V[grp.idx[c]], d))
        if eps is None and grads:
            break
    return lam, np.vstack(grads)


def _min_norm_point(P: np.ndarray) -> np.ndarray:
    """The point of least norm in the convex hull of the rows of P (steepest ascent of a
    minimum of smooth functions); NNLS with the simplex constraint as a heavy row."""
    if P.shape[0] == 1:
        return P[0]
    from scipy.optimize import nnls

    M = 1e3 * max(float(np.abs(P).max()), 1e-300)
    A = np.vstack((P.T, np.full((1, P.shape[0]), M)))
    b = np.zeros(A.shape[0])
    b[-1] = M
    lam, _ = nnls(A, b)
    return (lam / lam.sum()) @ P


def min_eig_ascent(
    lmi: BlockLMI,
    x0: np.ndarray,
    V: np.ndarray,
    y0: np.ndarray | None = None,
    *,
    h: float | None = None,
    delta: float = 1e-9,
    N: int = 1000,
    deadline: Deadline | None = None,
) -> GradientOutput:
    """Algorithm 1: y(k+1) = y(k) + h dy(k) until lambda_min(Q~(y)) > 0 (Theorem 1).

    With a step ``h``: the algorithm as printed, dy_j = w^T G~j w for the unit eigenvector w
    of the minimal eigenvalue (blockwise; of a minimum shared by several blocks the first
    block's).  With ``h=None``: lambda_min is concave and nonsmooth, so dy is the steepest
    ascent direction over the eigenvalues within 10 % of the minimum (least-norm point of
    their gradients) and h the Polyak step toward the target |lambda_min(G~0)|, which
    keeps the iteration from zigzagging across the kinks.  Stops with failure when
    ||dy|| < delta or after N steps.
    """
    deadline = deadline or Deadline(None)
    m = V.shape[1]
    y = np.zeros(m) if y0 is None else np.array(y0, dtype=float)
    path: list[tuple[np.ndarray, float]] = []
    target = None
    for k in range(N + 1):
        lam, grads = _min_eig(lmi, x0 + V @ y, V, None if h is not None else 0.1)
        path.append((y.copy(), lam))
        if lam > 0:
            return GradientOutput("optimal", y, lam, k, f"lambda_min = {lam:.3e} > 0", path)
        if k == N or deadline.passed():
            break
        dy = grads[0] if h is not None else _min_norm_point(grads)
        norm = float(np.linalg.norm(dy))
        if norm < delta:
            return GradientOutput("failed", y, lam, k, f"||dy|| = {norm:.2e} < delta: stuck "
                                  "at a maximum of lambda_min <= 0", path)
        if h is None:
            if target is None:  # as far above 0 as Q~ starts below it
                target = max(abs(lam), abs(lmi.min_eig(x0)), 1e-12)
            y = y + (target - lam) / norm**2 * dy
        else:
            y = y + h * dy
    status = "time_limit" if deadline.passed() else "max_iter"
    return GradientOutput(status, y, path[-1][1], len(path) - 1,
                          f"lambda_min = {path[-1][1]:.3e} after {N} steps", path)
