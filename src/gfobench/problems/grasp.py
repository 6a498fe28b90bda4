"""The grasp model as pure functions over numpy arrays (conventions.md sections 1-3).

The friction cones are kept in the reduced, mu-scaled LMI form of the paper's Example 1:
every contact contributes one block Q_i(x_i) of size n_i, so l0 = n.  Blocks of one size
are stacked, so per-contact work is a batched numpy operation.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from gfobench.problems.contact import ContactModel


def hat(p: np.ndarray) -> np.ndarray:
    """The skew matrix with hat(p) @ v = p x v."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


@lru_cache(maxsize=256)
def _wrench_columns(models: tuple[ContactModel, ...]) -> np.ndarray:
    """Flat indices into the stacked (k, 6, 6) adjoints picking the columns B_i keeps."""
    cols = [6 * i + b for i, m in enumerate(models) for b in m.wrench_basis]
    return np.array(cols, dtype=int)


def grasp_map(
    positions: np.ndarray, frames: np.ndarray, models: tuple[ContactModel, ...]
) -> np.ndarray:
    """G = [G_1 ... G_k] with G_i = [[R_i, 0], [hat(p_i) R_i, R_i]] B_i (eq. (1))."""
    k = len(models)
    Ad = np.zeros((6, k, 6))
    Rt = frames.transpose(1, 0, 2)  # (3, k, 3): Rt[:, i, :] = R_i
    p = positions.T[:, :, None]  # (3, k, 1)
    Ad[:3, :, :3] = Rt
    Ad[3:, :, 3:] = Rt
    # hat(p) R = p x (columns of R), row-wise cross product
    Ad[3, :, :3] = p[1] * Rt[2] - p[2] * Rt[1]
    Ad[4, :, :3] = p[2] * Rt[0] - p[0] * Rt[2]
    Ad[5, :, :3] = p[0] * Rt[1] - p[1] * Rt[0]
    return Ad.reshape(6, 6 * k)[:, _wrench_columns(models)]


def _block_basis(model: ContactModel, mu: float, mu_t: float | None) -> np.ndarray:
    """E with Q_i(x_i) = sum_a x_i[a] E[a] (n_i matrices of size n_i x n_i).

    PCWF: [[mu x_n I2, x_t], [x_t^T, mu x_n]]; SFCE: [[mu x_n I3, w], [w^T, mu x_n]] with
    w = (x_t1, x_t2, (mu / mu_t) x_tau); FPC: [x_n].
    """
    s = model.size
    E = np.zeros((s, s, s))
    if model is ContactModel.FPC:
        E[0, 0, 0] = 1.0
        return E
    last = s - 1
    E[2] = mu * np.eye(s)
    couplings = [(0, 0, 1.0), (1, 1, 1.0)]  # (component, row of w, coefficient)
    if model is ContactModel.SFCE:
        couplings.append((3, 2, mu / mu_t))  # type: ignore[operator]
    for a, row, coef in couplings:
        E[a, row, last] = E[a, last, row] = coef
    return E


@dataclass(frozen=True, eq=False)
class BlockGroup:
    """All contacts whose LMI blocks have size ``s``: Q_c = sum_a x[idx[c, a]] E[c, a]."""

    s: int
    contacts: np.ndarray  # (k_s,) contact indices
    idx: np.ndarray  # (k_s, s) indices into x
    E: np.ndarray  # (k_s, s, s, s)


@dataclass(frozen=True, eq=False)
class BlockLMI:
    """Q(x) = diag(Q_1(x_1), ..., Q_k(x_k)) as groups of equal-size blocks."""

    groups: tuple[BlockGroup, ...]
    sizes: tuple[int, ...]  # n_i per contact
    offsets: tuple[int, ...]  # start of x_i in x (and of Q_i in Q)

    @property
    def n(self) -> int:
        return sum(self.sizes)

    def blocks(self, x: np.ndarray) -> list[np.ndarray]:
        """Q_i(x_i) stacked per group: a list of (k_s, s, s) arrays."""
        return [np.einsum("cakl,ca->ckl", g.E, x[g.idx]) for g in self.groups]

    def full(self, x: np.ndarray) -> np.ndarray:
        """Q(x) as one dense l0 x l0 block-diagonal matrix."""
        Q = np.zeros((self.n, self.n))
        for g, Qg in zip(self.groups, self.blocks(x), strict=True):
            for c, Qc in zip(g.contacts, Qg, strict=True):
                o = self.offsets[c]
                Q[o : o + g.s, o : o + g.s] = Qc
        return Q

    def basis_full(self) -> np.ndarray:
        """The n base matrices G_q of eq. (13): Q(x) = sum_q x_q G_q, shape (n, l0, l0)."""
        return np.stack([self.full(np.eye(self.n)[q]) for q in range(self.n)])

    def min_eig(self, x: np.ndarray) -> float:
        """lambda_min(Q(x)), blockwise."""
        return min(float(np.linalg.eigvalsh(Qg).min()) for Qg in self.blocks(x))


@lru_cache(maxsize=256)
def block_lmi(
    models: tuple[ContactModel, ...], mu: tuple[float, ...], mu_t: tuple[float | None, ...]
) -> BlockLMI:
    """The LMI basis of a list of contacts: depends only on the models and mu (off-line)."""
    sizes = tuple(m.size for m in models)
    offsets = tuple(int(o) for o in np.concatenate(([0], np.cumsum(sizes)[:-1])))
    groups = []
    for s in sorted(set(sizes)):
        cs = np.array([i for i, m in enumerate(models) if m.size == s], dtype=int)
        idx = np.array([[offsets[c] + a for a in range(s)] for c in cs], dtype=int)
        E = np.stack([_block_basis(models[c], mu[c], mu_t[c]) for c in cs])
        for arr in (cs, idx, E):
            arr.setflags(write=False)
        groups.append(BlockGroup(s=s, contacts=cs, idx=idx, E=E))
    return BlockLMI(groups=tuple(groups), sizes=sizes, offsets=offsets)


def soc_slack(
    x: np.ndarray, models: tuple[ContactModel, ...], mu: np.ndarray, mu_t: np.ndarray,
    offsets: tuple[int, ...],
) -> np.ndarray:
    """Per contact, the slack of the second-order cone (5): x_n - ||x_t||_s (eqs. (2)-(4))."""
    out = np.empty(len(models))
    for i, (m, o) in enumerate(zip(models, offsets, strict=True)):
        xi = x[o : o + m.size]
        if m is ContactModel.FPC:
            out[i] = xi[0]
        elif m is ContactModel.PCWF:
            out[i] = xi[2] - np.hypot(xi[0], xi[1]) / mu[i]
        else:
            out[i] = xi[2] - np.sqrt((xi[0] ** 2 + xi[1] ** 2) / mu[i] ** 2
                                     + xi[3] ** 2 / mu_t[i] ** 2)
    return out


@dataclass(frozen=True, eq=False)
class Reduction:
    """x = x0 + V y (section 3): x0 = G^+ f_o, V an orthonormal basis of null(G)."""

    x0: np.ndarray
    V: np.ndarray
    rank_G: int
    balance_residual: float  # ||G x0 - f_o|| / max(1, ||f_o||): > 0 when f_o is not in range(G)


def reduce(G: np.ndarray, f_o: np.ndarray, rtol: float = 1e-10) -> Reduction:
    """The null-space reduction from one SVD of G."""
    U, S, Vt = np.linalg.svd(G)
    r = int(np.sum(S > rtol * max(S[0], 1e-300))) if S.size else 0
    x0 = Vt[:r].T @ ((U[:, :r].T @ f_o) / S[:r])
    V = Vt[r:].T.copy()
    res = float(np.linalg.norm(G @ x0 - f_o)) / max(1.0, float(np.linalg.norm(f_o)))
    return Reduction(x0=x0, V=V, rank_G=r, balance_residual=res)


def reduced_basis(lmi: BlockLMI, x0: np.ndarray, V: np.ndarray) -> list[np.ndarray]:
    """G~0 = Q(x0) and G~j = Q(V e_j) (eq. (14)), per block group: (k_s, m + 1, s, s)."""
    X = np.column_stack((x0, V))  # (n, m + 1)
    return [np.einsum("cakl,cam->cmkl", g.E, X[g.idx]) for g in lmi.groups]


def reduced_full(lmi: BlockLMI, x0: np.ndarray, V: np.ndarray) -> np.ndarray:
    """G~0, ..., G~m as dense l0 x l0 matrices, shape (m + 1, l0, l0)."""
    X = np.column_stack((x0, V))
    return np.stack([lmi.full(X[:, j]) for j in range(X.shape[1])])


def singular_direction(lmi: BlockLMI, V: np.ndarray, rtol: float = 1e-9) -> np.ndarray | None:
    """The rank test of Section III.A: None when [vec G~1 ... vec G~m vec I] has full rank
    m + 1, else y_I with Q(V y_I) = I.

    The G~j are independent (x -> Q(x) is injective and V has full column rank), so any
    dependency involves I: a singular configuration is exactly one where the identity is
    an internal-force direction, and x0 + s V y_I is strictly feasible for
    s > -lambda_min(G~0).
    """
    m = V.shape[1]
    if m == 0:
        return None
    cols = []
    for g, Gt in zip(lmi.groups, reduced_basis(lmi, np.zeros(V.shape[0]), V), strict=True):
        # vec of each block, G~1..G~m then I, stacked over the blocks of the group
        vecs = Gt[:, 1:].reshape(len(g.contacts), m, g.s * g.s)
        eye = np.broadcast_to(np.eye(g.s).reshape(1, 1, -1), (len(g.contacts), 1, g.s * g.s))
        cols.append(np.concatenate((vecs, eye), axis=1).transpose(0, 2, 1).reshape(-1, m + 1))
    A = np.vstack(cols)
    _, S, Vt = np.linalg.svd(A, full_matrices=False)
    if int(np.sum(S > rtol * S[0])) == m + 1:
        return None
    alpha, beta = Vt[-1, :m], Vt[-1, m]
    return -alpha / beta


def is_singular(lmi: BlockLMI, V: np.ndarray, rtol: float = 1e-9) -> bool:
    """HTL phase I is singular iff rank [vec G~1 ... vec G~m vec I] < m + 1 (Section III.A)."""
    return singular_direction(lmi, V, rtol) is not None
