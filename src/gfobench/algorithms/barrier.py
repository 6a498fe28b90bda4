"""log det of the block LMI Q(x) + t I and its derivatives, batched over contacts.

These are the only numerics the interior-point algorithms need.  Every block is embedded
in a 4 x 4 matrix, the unused rows and columns holding an identity that the shift t does not
touch (log det and derivatives are unchanged), so all contacts, whatever their models, go
through one batched Cholesky / inverse and a few einsums.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from gfobench.problems.grasp import BlockLMI

S_MAX = 4  # the largest block (SFCE)


@dataclass(frozen=True, eq=False)
class PaddedLMI:
    """Q(x) + t I as C + sum_a x[idx[:, a]] E[:, a] + t S over (k, 4, 4) blocks."""

    n: int
    idx: np.ndarray  # (k, 4) indices into x extended by one zero slot (index n)
    E: np.ndarray  # (k, 4, 4, 4)
    C: np.ndarray  # (k, 4, 4): identity on the padding
    S: np.ndarray  # (k, 4, 4): identity on the real block (where the shift acts)


@lru_cache(maxsize=256)
def padded(lmi: BlockLMI) -> PaddedLMI:
    """The padded form of a BlockLMI (off-line: depends only on the contact models)."""
    k = len(lmi.sizes)
    idx = np.full((k, S_MAX), lmi.n, dtype=int)
    E = np.zeros((k, S_MAX, S_MAX, S_MAX))
    C = np.zeros((k, S_MAX, S_MAX))
    S = np.zeros((k, S_MAX, S_MAX))
    for g in lmi.groups:
        s = g.s
        idx[g.contacts, :s] = g.idx
        E[g.contacts, :s, :s, :s] = g.E
        c = g.contacts[:, None]
        S[c, np.arange(s), np.arange(s)] = 1.0
        C[c, np.arange(s, S_MAX), np.arange(s, S_MAX)] = 1.0
    for a in (idx, E, C, S):
        a.setflags(write=False)
    return PaddedLMI(lmi.n, idx, E, C, S)


def _blocks(P: PaddedLMI, x: np.ndarray, shift: float) -> np.ndarray:
    xe = np.append(x, 0.0)
    F = P.C + np.einsum("cakl,ca->ckl", P.E, xe[P.idx])
    return F + shift * P.S if shift else F


def logdet(lmi: BlockLMI, x: np.ndarray, shift: float = 0.0) -> float:
    """log det (Q(x) + shift I), or -inf when it is not positive definite."""
    try:
        L = np.linalg.cholesky(_blocks(padded(lmi), x, shift))
    except np.linalg.LinAlgError:
        return -math.inf
    return 2.0 * float(np.log(np.diagonal(L, axis1=1, axis2=2)).sum())


def logdet_derivs(
    lmi: BlockLMI, x: np.ndarray, shift: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Gradient and Hessian of -log det (Q(x) + shift I).

    Returns (g, H, extra) with g_q = -tr(F^-1 E_q) and H_qr = tr(F^-1 E_q F^-1 E_r) for
    F = Q(x) + shift I.  With ``shift`` given, the shift is a variable too and ``extra`` holds
    [H_xt (n entries), g_t, H_tt] = [tr(F^-1 E_q F^-1), -tr(F^-1), tr(F^-1 F^-1)].
    """
    P = padded(lmi)
    n = P.n
    Finv = np.linalg.inv(_blocks(P, x, shift or 0.0))
    M = Finv[:, None] @ P.E  # (c, a, 4, 4): F^-1 E_a
    g = np.zeros(n + 1)
    H = np.zeros((n + 1, n + 1))
    g[P.idx] = -np.einsum("caii->ca", M)
    H[P.idx[:, :, None], P.idx[:, None, :]] = np.einsum("caij,cbji->cab", M, M)
    extra = None
    if shift is not None:
        FinvS = Finv * P.S.diagonal(axis1=1, axis2=2)[:, None, :]  # F^-1 S (S diagonal)
        hxt = np.zeros(n + 1)
        hxt[P.idx] = np.einsum("caij,cji->ca", M, FinvS)
        extra = np.empty(n + 2)
        extra[:n] = hxt[:n]
        extra[n] = -float(np.einsum("cii->", FinvS))
        extra[n + 1] = float(np.einsum("cij,cji->", FinvS, FinvS))
    return g[:n], H[:n, :n], extra
