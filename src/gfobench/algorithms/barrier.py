"""log det of the block LMI Q(x) + t I and its derivatives, batched over contacts.

These are the only numerics the interior-point algorithms need: for every group of
equal-size blocks, one batched Cholesky / inverse and two einsums.
"""

from __future__ import annotations

import math

import numpy as np

from gfobench.problems.grasp import BlockLMI


def logdet(lmi: BlockLMI, x: np.ndarray, shift: float = 0.0) -> float:
    """log det (Q(x) + shift I), or -inf when it is not positive definite."""
    total = 0.0
    for g in lmi.groups:
        Qg = np.einsum("cakl,ca->ckl", g.E, x[g.idx])
        if shift:
            Qg = Qg + shift * np.eye(g.s)
        try:
            L = np.linalg.cholesky(Qg)
        except np.linalg.LinAlgError:
            return -math.inf
        total += 2.0 * float(np.log(np.diagonal(L, axis1=1, axis2=2)).sum())
    return total


def logdet_derivs(
    lmi: BlockLMI, x: np.ndarray, shift: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Gradient and Hessian of -log det (Q(x) + shift I).

    Returns (g, H, extra) with g_q = -tr(F^-1 E_q) and H_qr = tr(F^-1 E_q F^-1 E_r) for
    F = Q(x) + shift I.  With ``shift`` given, the shift is a variable too and ``extra`` holds
    (g_t, H_xt, H_tt) stacked as an (n + 2,) array: [H_xt..., g_t, H_tt].
    """
    n = lmi.n
    g = np.zeros(n)
    H = np.zeros((n, n))
    extra = None if shift is None else np.zeros(n + 2)
    for grp in lmi.groups:
        Fg = np.einsum("cakl,ca->ckl", grp.E, x[grp.idx])
        if shift is not None:
            Fg = Fg + shift * np.eye(grp.s)
        Finv = np.linalg.inv(Fg)
        M = Finv[:, None] @ grp.E  # (c, a, s, s): F^-1 E_a
        g[grp.idx] = -np.einsum("caii->ca", M)
        H[grp.idx[:, :, None], grp.idx[:, None, :]] = np.einsum("caij,cbji->cab", M, M)
        if extra is not None:
            extra[grp.idx] = np.einsum("caij,cji->ca", M, Finv)  # tr(F^-1 E_a F^-1)
            extra[n] -= float(np.einsum("cii->", Finv))
            extra[n + 1] += float(np.einsum("cij,cji->", Finv, Finv))
    return g, H, extra
