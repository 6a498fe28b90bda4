"""Drop-in replacements of ``algorithms.newton``'s maxdet_newton, htl_phase1 and
min_eig_ascent on the compiled kernels: same signatures and return dataclasses.

The contact list is converted once per BlockLMI (off-line: it depends only on the contact
models) to the kernels' flat arrays; x0, V and w are passed as they are (float64,
C-contiguous).  ``record=False`` (an extra keyword) skips the history (the iterates or the
path), which is what a timed solve wants; the default keeps the numpy versions' output.

Deadlines: the kernels poll ``Deadline.t_end`` each iteration on clock.monotonic (the
perf_counter clock, read in nopython code), so a solve overshoots its limit by at most one
iteration (about 0.1 ms at 30 contacts, 1.3 ms at 60).  The rank test is one SVD and cannot
be interrupted (0.5-1 ms at 30 contacts, 4 ms at 60).  The kernels are compiled or loaded
from numba's cache when this module is imported, never inside a timed call.

Also here: ``singular_direction`` (the rank test) and ``min_eig``, which a whole liu-li / htl
solve needs besides the three algorithms.
"""

from __future__ import annotations

import math
import time
from functools import lru_cache

import numpy as np

from gfobench.algorithms.base import Deadline
from gfobench.algorithms.newton import GradientOutput, NewtonOutput, Phase1Output
from gfobench.kernels import ascent, nullspace, rank
from gfobench.problems.grasp import BlockLMI

STATUS = ("optimal", "max_iter", "time_limit", "failed", "infeasible")
CODE = {1: 0, 3: 1, 4: 2}  # block size -> model code (FPC, PCWF, SFCE)


@lru_cache(maxsize=256)
def contact_arrays(lmi: BlockLMI) -> tuple[np.ndarray, np.ndarray]:
    """(blk, par): rows (model code, offset, n_i) and (mu, mu / mu_t) in group order."""
    blk, par = [], []
    for g in lmi.groups:
        for c, E in zip(g.contacts, g.E, strict=True):
            mu = float(E[2, 0, 0]) if g.s > 1 else 1.0  # E_n = mu I
            cpl = float(E[3, 2, 3]) if g.s == 4 else 0.0  # x_tau enters as (mu / mu_t) x_tau
            blk.append((CODE[g.s], lmi.offsets[c], g.s))
            par.append((mu, cpl))
    b = np.array(blk, dtype=np.int64).reshape(-1, 3)
    p = np.array(par, dtype=np.float64).reshape(-1, 2)
    b.setflags(write=False)
    p.setflags(write=False)
    return b, p


_NO_ROWS, _NO_TIMES = np.empty((0, 0)), np.empty(0)  # record=False: nothing is written


def _records(record: bool, rows: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """The per-iterate output arrays, allocated once before the kernel's loop."""
    if not record:
        return _NO_ROWS, _NO_TIMES
    return np.empty((rows, width)), np.empty(rows)


def _f64(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _t_end(deadline: Deadline | None) -> float:
    return math.inf if deadline is None else deadline.t_end


def maxdet_newton(lmi: BlockLMI, x0: np.ndarray, V: np.ndarray, w: np.ndarray,
                  y0: np.ndarray, *, tol: float, max_iter: int, deadline: Deadline,
                  t_start: float | None = None, record: bool = True) -> NewtonOutput:
    """min_y phi = w^T x - log det Q(x), x = x0 + V y, from a strictly feasible y0: damped
    Newton, stopping when lambda^2 / 2 <= tol (newton.maxdet_newton)."""
    t_start = time.perf_counter() if t_start is None else t_start
    blk, par = contact_arrays(lmi)
    x0, V = _f64(x0), _f64(V)
    n, m = V.shape
    X, TX = _records(record, max_iter + 1, n)
    y, x = np.empty(m), np.empty(n)
    st, why, k, f, lam2, nrec = nullspace.maxdet_newton(
        blk, par, x0, V, _f64(w), _f64(y0), float(tol), int(max_iter), _t_end(deadline),
        float(t_start), record, X, TX, y, x)
    status = STATUS[st]
    if why == 1:
        msg = "start is not strictly feasible"
    elif why == 2:
        msg = "Hessian not positive definite"
    elif why == 3:
        msg = "line search stalled"
    elif status == "optimal":
        msg = f"Newton decrement^2/2 = {lam2 / 2:.2e}"
    elif status == "time_limit":
        msg = "time limit reached"
    else:
        msg = f"no convergence in {max_iter} steps"
    iterates = list(zip(TX[:nrec].tolist(), X[:nrec], strict=True)) if nrec else []
    return NewtonOutput(status, y, x, k, f, msg, iterates)


def htl_phase1(lmi: BlockLMI, x0: np.ndarray, V: np.ndarray, *, max_iter: int = 200,
               deadline: Deadline | None = None, mu: float = 10.0,
               record: bool = True) -> Phase1Output:
    """min t s.t. Q(x0 + V y) + t I >= 0 by a barrier method, stopping once t < 0; infeasible
    when a centred point certifies t* >= 0 (newton.htl_phase1)."""
    blk, par = contact_arrays(lmi)
    x0, V = _f64(x0), _f64(V)
    m = V.shape[1]
    Y, TY = _records(record, max_iter + 1, m)
    y = np.empty(m)
    st, why, it, t, bound, npath = nullspace.htl_phase1(
        blk, par, x0, V, int(max_iter), _t_end(deadline), float(mu), record, Y, TY, y)
    status = STATUS[st]
    if why == 4:
        msg = "G~0 > 0"
    elif why == 2:
        msg = "phase-I Hessian not positive definite"
    elif why == 3:
        msg = "phase-I line search stalled"
    elif status == "time_limit":
        msg = "time limit reached"
    elif status == "infeasible":
        msg = f"phase I optimum t* >= {bound:.3e} >= 0"
    elif status == "optimal":
        msg = f"t = {t:.3e} < 0"
    else:
        msg = f"t = {t:.3e} after {it} steps"
    path = list(zip(Y[:npath], TY[:npath].tolist(), strict=True)) if record else []
    return Phase1Output(status, y, t, it, msg, path)


def min_eig_ascent(lmi: BlockLMI, x0: np.ndarray, V: np.ndarray, y0: np.ndarray | None = None,
                   *, h: float | None = None, delta: float = 1e-9, N: int = 1000,
                   deadline: Deadline | None = None, record: bool = True) -> GradientOutput:
    """Algorithm 1: y(k+1) = y(k) + h dy(k) until lambda_min(Q~(y)) > 0; h=None: steepest
    ascent over the eigenvalues within 10 % of the minimum, Polyak step
    (newton.min_eig_ascent)."""
    blk, par = contact_arrays(lmi)
    x0, V = _f64(x0), _f64(V)
    m = V.shape[1]
    y0 = np.zeros(m) if y0 is None else _f64(y0)
    Y, LY = _records(record, N + 1, m)
    y = np.empty(m)
    st, k, lam, norm, npath = ascent.min_eig_ascent(
        blk, par, x0, V, y0, 0.0 if h is None else float(h), h is None, float(delta), int(N),
        _t_end(deadline), record, Y, LY, y)
    status = STATUS[st]
    if status == "optimal":
        msg = f"lambda_min = {lam:.3e} > 0"
    elif status == "failed":
        msg = f"||dy|| = {norm:.2e} < delta: stuck at a maximum of lambda_min <= 0"
    else:
        msg = f"lambda_min = {lam:.3e} after {N} steps"
    path = list(zip(Y[:npath], LY[:npath].tolist(), strict=True)) if record else []
    return GradientOutput(status, y, lam, k, msg, path)


def singular_direction(lmi: BlockLMI, V: np.ndarray, rtol: float = 1e-9) -> np.ndarray | None:
    """The rank test (grasp.singular_direction): None if phase I is nonsingular, else y_I
    with Q(V y_I) = I."""
    blk, par = contact_arrays(lmi)
    V = _f64(V)
    y_I = np.empty(V.shape[1])
    return y_I if rank.singular_direction(blk, par, V, float(rtol), y_I) else None


def min_eig(lmi: BlockLMI, x: np.ndarray) -> float:
    """lambda_min(Q(x)) (BlockLMI.min_eig)."""
    blk, par = contact_arrays(lmi)
    return float(rank.lambda_min(blk, par, _f64(x)))
